//! The paper's experiment as a motion source: a ground-motion record replayed as pure
//! translation of the cockpit around its home pose (Section 5, Fig. 12).
//!
//! The record is processed as a shake-table operator would ([`super::ground`]), and the
//! amplitude scale is the largest that keeps every planned pose reachable with every slider at
//! least `stroke_margin_m` inside its limit switches, every slider pair `gap_margin_m` beyond
//! its minimum gap and every pair of links `min_link_clearance_m` apart, checked with the full
//! inverse kinematics (the bisection assumes that scaling a fitting motion down keeps it
//! fitting, which holds for the strokes and gaps and, near home, for the link clearance).

use std::path::PathBuf;

use nalgebra::Vector3;
use serde::Deserialize;

use super::ground::{
    process_ground_motion, ComponentPaths, GroundMotion, GroundMotionError, GroundMotionOptions,
    GroundTrajectory, ProcessingReport, ScalingLaw,
};
use super::{MotionError, MotionSource};
use crate::kinematics::interference::link_clearance;
use crate::kinematics::{inverse, Pose};
use crate::loads::CockpitMotion;
use crate::platform::Platform;
use crate::signal::Interpolation;

/// The `[motion.ground_motion]` section.
#[derive(Debug, Clone, Deserialize, serde::Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GroundMotionSettings {
    /// The record component for the platform's X axis (CSV `time_s,accel_g` or PEER `.AT2`;
    /// relative to the working directory; "" for none).
    pub x: String,
    /// ... for Y.
    pub y: String,
    /// ... for Z (vertical).
    pub z: String,
    /// Degree of the least-squares baseline removed from the acceleration.
    pub baseline_degree: usize,
    /// Zero-phase Butterworth high-pass corner (Hz).
    pub highpass_corner_hz: f64,
    /// Butterworth order.
    pub filter_order: usize,
    /// Optional anti-alias low-pass corner before resampling (Hz; 0 for none).
    pub lowpass_corner_hz: f64,
    /// Length of the smooth fade at each end (s).
    pub taper_s: f64,
    /// `amplitude` (everything scaled) or `similitude` (length l, time sqrt(l)).
    pub scaling: ScalingLaw,
    /// `linear` or `cubic_spline` resampling to the control period.
    pub interpolation: Interpolation,
    /// Every slider stays at least this far inside its limit switches (m).
    pub stroke_margin_m: f64,
    /// Every slider pair stays at least this far beyond its minimum gap (m).
    pub gap_margin_m: f64,
    /// Every pair of links keeps at least this clearance (m), by
    /// [`crate::kinematics::interference`].
    pub min_link_clearance_m: f64,
    /// The share of the largest admissible scale to replay, in (0, 1].
    pub scale_fraction: f64,
    /// Every planned slider speed stays within this share of its URDF velocity rating.
    pub velocity_fraction: f64,
    /// The largest admissible scale: 1 replays a record at most as recorded, above 1 amplifies
    /// one that leaves the workspace unused, up to this factor.
    pub max_scale: f64,
}

impl GroundMotionSettings {
    fn paths(&self) -> ComponentPaths {
        let p = |s: &str| (!s.is_empty()).then(|| PathBuf::from(s));
        ComponentPaths {
            x: p(&self.x),
            y: p(&self.y),
            z: p(&self.z),
        }
    }
}

/// A processed ground motion as a motion source.
#[derive(Debug, Clone)]
pub struct Earthquake {
    home: Pose,
    trajectory: GroundTrajectory,
    report: ProcessingReport,
}

impl Earthquake {
    /// Reads and processes the configured record for `platform` at the control period; a
    /// record of more than `max_cycles` control periods is refused before it is resampled.
    pub fn new(
        platform: &Platform,
        settings: &GroundMotionSettings,
        control_period_s: f64,
        max_cycles: u64,
    ) -> Result<Self, MotionError> {
        let ground = |e: GroundMotionError| {
            // The cause (an I/O error, a bad line) is part of the message users need.
            let mut reason = e.to_string();
            let mut cause = std::error::Error::source(&e);
            while let Some(c) = cause {
                reason = format!("{reason}: {c}");
                cause = c.source();
            }
            MotionError::Setting {
                key: "motion.ground_motion".into(),
                reason,
            }
        };
        let f = settings.velocity_fraction;
        if !(f > 0.0 && f <= 1.0) {
            return Err(MotionError::Setting {
                key: "motion.ground_motion.velocity_fraction".into(),
                reason: format!("must be in (0, 1], got {f}"),
            });
        }
        let motion = GroundMotion::load(&settings.paths()).map_err(ground)?;
        crate::settings::check_cycles(
            motion.duration_s(),
            control_period_s,
            max_cycles,
            "the ground-motion record",
        )
        .map_err(|e| MotionError::Setting {
            key: e.key,
            reason: e.reason,
        })?;
        let options = GroundMotionOptions {
            control_period_s,
            baseline_degree: settings.baseline_degree,
            highpass_corner_hz: settings.highpass_corner_hz,
            filter_order: settings.filter_order,
            lowpass_corner_hz: (settings.lowpass_corner_hz > 0.0)
                .then_some(settings.lowpass_corner_hz),
            taper_s: settings.taper_s,
            scaling: settings.scaling,
            interpolation: settings.interpolation,
            scale_fraction: settings.scale_fraction,
            max_scale: settings.max_scale,
        };
        let home = platform.cockpit.home;
        let fits = |t: &GroundTrajectory| fits_workspace(platform, &home, t, settings);
        let processed = process_ground_motion(&motion, &options, fits).map_err(|e| match e {
            // Say which margins could not be kept, and where they are set.
            GroundMotionError::NoFittingScale { smallest_scale } => MotionError::Setting {
                key: "motion.ground_motion".into(),
                reason: format!(
                    "no amplitude scale down to {smallest_scale:.1e} keeps the motion inside the \
                     workspace with stroke_margin_m = {}, gap_margin_m = {} and \
                     min_link_clearance_m = {} (the links at home are {:.3} m apart): loosen one",
                    settings.stroke_margin_m,
                    settings.gap_margin_m,
                    settings.min_link_clearance_m,
                    inverse(platform, &home)
                        .map(|ik| link_clearance(platform, &ik).distance_m)
                        .unwrap_or(f64::NAN)
                ),
            },
            e => ground(e),
        })?;
        Ok(Self {
            home,
            trajectory: processed.trajectory,
            report: processed.report,
        })
    }

    /// What the processing did: filters, scale factors, peaks before and after scaling.
    pub fn report(&self) -> &ProcessingReport {
        &self.report
    }

    /// The processed translation (base frame, relative to home).
    pub fn trajectory(&self) -> &GroundTrajectory {
        &self.trajectory
    }
}

/// Whether every pose of `t` (as translations from `home`) keeps the margins.
fn fits_workspace(
    platform: &Platform,
    home: &Pose,
    t: &GroundTrajectory,
    s: &GroundMotionSettings,
) -> bool {
    let n = t.position_m[0].len();
    (0..n).all(|k| {
        let offset = Vector3::new(t.position_m[0][k], t.position_m[1][k], t.position_m[2][k]);
        let pose = Pose {
            position_base: home.position_base + offset,
            angles: home.angles,
        };
        let v = Vector3::new(
            t.velocity_m_s[0][k],
            t.velocity_m_s[1][k],
            t.velocity_m_s[2][k],
        );
        within_velocity(platform, &pose, &v, s.velocity_fraction)
            && super::within_margins(
                platform,
                &pose,
                s.stroke_margin_m,
                s.gap_margin_m,
                s.min_link_clearance_m,
            )
    })
}

/// Whether every slider's planned speed at `pose` moving at `velocity_base` (pure translation)
/// is within `fraction` of its URDF velocity rating: a scale past it trips the supervisor on
/// the plan alone.
fn within_velocity(
    platform: &Platform,
    pose: &Pose,
    velocity_base: &Vector3<f64>,
    fraction: f64,
) -> bool {
    let Ok(ik) = inverse(platform, pose) else {
        return false;
    };
    let Ok(ji) = crate::kinematics::InverseJacobian::new(platform, &ik) else {
        return false;
    };
    let mut twist = nalgebra::Vector6::zeros();
    twist.fixed_rows_mut::<3>(0).copy_from(velocity_base);
    let rates = ji.slider_rates(&twist);
    platform
        .sliders
        .iter()
        .enumerate()
        .all(|(i, sl)| rates[i].abs() <= fraction * sl.velocity_rating_m_s)
}

impl MotionSource for Earthquake {
    fn duration_s(&self) -> f64 {
        (self.trajectory.position_m[0].len().saturating_sub(1)) as f64
            * self.trajectory.sample_period_s
    }

    fn sample(&self, t_s: f64) -> CockpitMotion {
        let tr = &self.trajectory;
        let n = tr.position_m[0].len();
        let x = (t_s / tr.sample_period_s).clamp(0.0, (n - 1) as f64);
        let k = (x.floor() as usize).min(n.saturating_sub(2));
        let f = x - k as f64;
        let at = |v: &[Vec<f64>; 3]| {
            let c = |a: &Vec<f64>| {
                if n < 2 {
                    a[0]
                } else {
                    a[k] + (a[k + 1] - a[k]) * f
                }
            };
            Vector3::new(c(&v[0]), c(&v[1]), c(&v[2]))
        };
        CockpitMotion {
            pose: Pose {
                position_base: self.home.position_base + at(&tr.position_m),
                angles: self.home.angles,
            },
            velocity_base: at(&tr.velocity_m_s),
            omega_base: Vector3::zeros(),
            accel_base: at(&tr.accel_m_s2),
            alpha_base: Vector3::zeros(),
        }
    }
}
