//! A sum of sinusoids per pose component, around the home pose, faded in from rest.

use nalgebra::{Vector3, Vector6};
use serde::Deserialize;

use super::{MotionError, MotionSource};
use crate::kinematics::{EulerAngles, Pose};
use crate::loads::CockpitMotion;

/// A pose component.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PoseAxis {
    /// X_G (m).
    X,
    /// Y_G (m).
    Y,
    /// Z_G (m).
    Z,
    /// alpha (rad).
    Roll,
    /// beta (rad).
    Pitch,
    /// gamma (rad).
    Yaw,
}

impl PoseAxis {
    fn index(self) -> usize {
        self as usize
    }
}

/// One sinusoid `amplitude * sin(2 pi f t + phase)` on one pose component.
#[derive(Debug, Clone, Copy, Deserialize, serde::Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SinusoidComponent {
    /// The pose component it moves.
    pub axis: PoseAxis,
    /// Amplitude (m for x, y, z; rad for roll, pitch, yaw).
    pub amplitude: f64,
    /// Frequency (Hz).
    pub frequency_hz: f64,
    /// Phase (rad).
    pub phase_rad: f64,
}

/// The `[motion.sinusoid]` section.
#[derive(Debug, Clone, Deserialize, serde::Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SinusoidSettings {
    /// How long the motion lasts (s).
    pub duration_s: f64,
    /// The amplitude fades in over this time with a raised cosine, so the motion starts at rest
    /// (s; 0 for none).
    pub ramp_s: f64,
    /// The sinusoids.
    pub components: Vec<SinusoidComponent>,
}

/// The sinusoid source.
#[derive(Debug, Clone)]
pub struct Sinusoid {
    home: Pose,
    settings: SinusoidSettings,
}

impl Sinusoid {
    /// A source around `home`.
    pub fn new(home: Pose, settings: SinusoidSettings) -> Result<Self, MotionError> {
        let bad = |key: &str, reason: &str| MotionError::Setting {
            key: format!("motion.sinusoid.{key}"),
            reason: reason.into(),
        };
        if !(settings.duration_s > 0.0 && settings.duration_s.is_finite()) {
            return Err(bad("duration_s", "must be finite and > 0"));
        }
        if !(settings.ramp_s >= 0.0 && settings.ramp_s.is_finite()) {
            return Err(bad("ramp_s", "must be finite and >= 0"));
        }
        for c in &settings.components {
            if !(c.amplitude.is_finite() && c.phase_rad.is_finite()) {
                return Err(bad("components", "amplitude and phase must be finite"));
            }
            if !(c.frequency_hz > 0.0 && c.frequency_hz.is_finite()) {
                return Err(bad("components", "frequency_hz must be finite and > 0"));
            }
        }
        Ok(Self { home, settings })
    }

    /// The fade-in envelope and its first two derivatives.
    fn envelope(&self, t: f64) -> (f64, f64, f64) {
        let tr = self.settings.ramp_s;
        if tr <= 0.0 || t >= tr {
            return (1.0, 0.0, 0.0);
        }
        let w = std::f64::consts::PI / tr;
        let (s, c) = (w * t).sin_cos();
        (0.5 * (1.0 - c), 0.5 * w * s, 0.5 * w * w * c)
    }
}

impl MotionSource for Sinusoid {
    fn duration_s(&self) -> f64 {
        self.settings.duration_s
    }

    fn sample(&self, t_s: f64) -> CockpitMotion {
        let (e, de, dde) = self.envelope(t_s);
        let mut x = Vector6::from(self.home.to_array());
        let mut xd = Vector6::zeros();
        let mut xdd = Vector6::zeros();
        for c in &self.settings.components {
            let w = std::f64::consts::TAU * c.frequency_hz;
            let (s, co) = (w * t_s + c.phase_rad).sin_cos();
            let (f, df, ddf) = (
                c.amplitude * s,
                c.amplitude * w * co,
                -c.amplitude * w * w * s,
            );
            let i = c.axis.index();
            x[i] += e * f;
            xd[i] += de * f + e * df;
            xdd[i] += dde * f + 2.0 * de * df + e * ddf;
        }
        euler_motion(&x, &xd, &xdd)
    }
}

/// The cockpit motion for the paper's X = [X_G, Y_G, Z_G, alpha, beta, gamma] and its first two
/// time derivatives: the Euler-angle rates become the base-frame angular velocity and
/// acceleration through M (Eq. 20).
pub fn euler_motion(x: &Vector6<f64>, xd: &Vector6<f64>, xdd: &Vector6<f64>) -> CockpitMotion {
    let angles = EulerAngles {
        roll: x[3],
        pitch: x[4],
        yaw: x[5],
    };
    let rates = Vector3::new(xd[3], xd[4], xd[5]);
    let accels = Vector3::new(xdd[3], xdd[4], xdd[5]);
    CockpitMotion {
        pose: Pose {
            position_base: Vector3::new(x[0], x[1], x[2]),
            angles,
        },
        velocity_base: Vector3::new(xd[0], xd[1], xd[2]),
        omega_base: angles.angular_velocity_base(rates),
        accel_base: Vector3::new(xdd[0], xdd[1], xdd[2]),
        alpha_base: angles.angular_acceleration_base(rates, accels),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivatives_match_finite_differences_through_the_ramp() {
        let src = Sinusoid::new(
            Pose::from_array([0.0, 0.0, 1.3, 0.0, 0.0, 0.0]),
            SinusoidSettings {
                duration_s: 5.0,
                ramp_s: 1.0,
                components: vec![
                    SinusoidComponent {
                        axis: PoseAxis::X,
                        amplitude: 0.1,
                        frequency_hz: 0.5,
                        phase_rad: 0.3,
                    },
                    SinusoidComponent {
                        axis: PoseAxis::Pitch,
                        amplitude: 0.05,
                        frequency_hz: 0.8,
                        phase_rad: 0.0,
                    },
                ],
            },
        )
        .unwrap();
        let h = 1e-5;
        for &t in &[0.2, 0.7, 1.5] {
            let (a, b, c) = (src.sample(t - h), src.sample(t), src.sample(t + h));
            let v_fd = (c.pose.position_base - a.pose.position_base) / (2.0 * h);
            assert!((v_fd - b.velocity_base).norm() < 1e-8);
            let a_fd = (c.velocity_base - a.velocity_base) / (2.0 * h);
            assert!((a_fd - b.accel_base).norm() < 1e-6);
            let al_fd = (c.omega_base - a.omega_base) / (2.0 * h);
            assert!((al_fd - b.alpha_base).norm() < 1e-6);
        }
        let start = src.sample(0.0);
        assert!(start.velocity_base.norm() < 1e-15 && start.omega_base.norm() < 1e-15);
    }
}
