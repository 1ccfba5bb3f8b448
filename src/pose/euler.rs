//! The paper's Euler angles: R(alpha, beta, gamma) = Rx(alpha) Ry(beta) Rz(gamma) (Eq. 15), its
//! partial derivatives (Eq. 18) and the map M between Euler-angle rates and the angular velocity
//! in the base frame (Eq. 20-22).

use nalgebra::{Matrix3, Vector3};

/// Roll, pitch and yaw of the cockpit (rad): R = Rx(roll) Ry(pitch) Rz(yaw).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct EulerAngles {
    /// alpha, about the base x axis (rad).
    pub roll: f64,
    /// beta, about the once-rotated y axis (rad).
    pub pitch: f64,
    /// gamma, about the twice-rotated z axis (rad).
    pub yaw: f64,
}

/// Sines and cosines of the three angles, computed once per pose.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Trig {
    pub sa: f64,
    pub ca: f64,
    pub sb: f64,
    pub cb: f64,
    pub sg: f64,
    pub cg: f64,
}

impl EulerAngles {
    /// The angles as `[roll, pitch, yaw]`.
    pub fn to_array(self) -> [f64; 3] {
        [self.roll, self.pitch, self.yaw]
    }

    /// From `[roll, pitch, yaw]`.
    pub fn from_array(a: [f64; 3]) -> Self {
        Self {
            roll: a[0],
            pitch: a[1],
            yaw: a[2],
        }
    }

    pub(crate) fn trig(self) -> Trig {
        let (sa, ca) = self.roll.sin_cos();
        let (sb, cb) = self.pitch.sin_cos();
        let (sg, cg) = self.yaw.sin_cos();
        Trig {
            sa,
            ca,
            sb,
            cb,
            sg,
            cg,
        }
    }

    /// The rotation matrix from the cockpit frame to the base frame (Eq. 15).
    pub fn rotation(self) -> Matrix3<f64> {
        self.trig().rotation()
    }

    /// M of Eq. 20: `omega_base = M * [roll_rate, pitch_rate, yaw_rate]`.
    pub fn rate_to_omega(self) -> Matrix3<f64> {
        self.trig().m()
    }

    /// M^-1 of Eq. 22, or `None` at the Euler singularity (|pitch| = pi/2).
    pub fn omega_to_rate(self) -> Option<Matrix3<f64>> {
        self.trig().m_inv()
    }

    /// The angular velocity in the base frame for the given Euler-angle rates (rad/s).
    pub fn angular_velocity_base(self, rates: Vector3<f64>) -> Vector3<f64> {
        self.rate_to_omega() * rates
    }

    /// The angular acceleration in the base frame for the given Euler-angle rates and their
    /// derivatives: `M * accel + dM/dt * rates`.
    pub fn angular_acceleration_base(
        self,
        rates: Vector3<f64>,
        accels: Vector3<f64>,
    ) -> Vector3<f64> {
        let t = self.trig();
        let (da, db) = (rates.x, rates.y);
        // dM/dt, from differentiating the entries of M in Eq. 20.
        let m_dot = Matrix3::new(
            0.0,
            0.0,
            t.cb * db,
            0.0,
            -t.sa * da,
            -t.ca * t.cb * da + t.sa * t.sb * db,
            0.0,
            t.ca * da,
            -t.sa * t.cb * da - t.ca * t.sb * db,
        );
        t.m() * accels + m_dot * rates
    }
}

/// The cosine of pitch below which the Euler-angle rate map is treated as singular.
pub(crate) const EULER_SINGULAR_COS: f64 = 1e-9;

impl Trig {
    pub fn rotation(&self) -> Matrix3<f64> {
        let Trig {
            sa,
            ca,
            sb,
            cb,
            sg,
            cg,
        } = *self;
        Matrix3::new(
            cb * cg,
            -cb * sg,
            sb,
            sa * sb * cg + ca * sg,
            -sa * sb * sg + ca * cg,
            -sa * cb,
            -ca * sb * cg + sa * sg,
            ca * sb * sg + sa * cg,
            ca * cb,
        )
    }

    /// dR/d alpha (Eq. 18).
    pub fn r_alpha(&self) -> Matrix3<f64> {
        let Trig {
            sa,
            ca,
            sb,
            cb,
            sg,
            cg,
        } = *self;
        // The paper prints a 1 in the top-left entry; the first row of R does not depend on
        // alpha, so that row is zero.
        Matrix3::new(
            0.0,
            0.0,
            0.0,
            ca * sb * cg - sa * sg,
            -ca * sb * sg - sa * cg,
            -ca * cb,
            sa * sb * cg + ca * sg,
            -sa * sb * sg + ca * cg,
            -sa * cb,
        )
    }

    /// dR/d beta.
    pub fn r_beta(&self) -> Matrix3<f64> {
        let Trig {
            sa,
            ca,
            sb,
            cb,
            sg,
            cg,
        } = *self;
        Matrix3::new(
            -sb * cg,
            sb * sg,
            cb,
            sa * cb * cg,
            -sa * cb * sg,
            sa * sb,
            -ca * cb * cg,
            ca * cb * sg,
            -ca * sb,
        )
    }

    /// dR/d gamma.
    pub fn r_gamma(&self) -> Matrix3<f64> {
        let Trig {
            sa,
            ca,
            sb,
            cb,
            sg,
            cg,
        } = *self;
        Matrix3::new(
            -cb * sg,
            -cb * cg,
            0.0,
            -sa * sb * sg + ca * cg,
            -sa * sb * cg - ca * sg,
            0.0,
            ca * sb * sg + sa * cg,
            ca * sb * cg - sa * sg,
            0.0,
        )
    }

    pub fn m(&self) -> Matrix3<f64> {
        Matrix3::new(
            1.0,
            0.0,
            self.sb,
            0.0,
            self.ca,
            -self.sa * self.cb,
            0.0,
            self.sa,
            self.ca * self.cb,
        )
    }

    pub fn m_inv(&self) -> Option<Matrix3<f64>> {
        let Trig { sa, ca, sb, cb, .. } = *self;
        if cb.abs() < EULER_SINGULAR_COS {
            return None;
        }
        Some(Matrix3::new(cb, sa * sb, -ca * sb, 0.0, ca * cb, sa * cb, 0.0, -sa, ca) / cb)
    }
}

/// Extracts the paper's Euler angles from a rotation matrix, or `None` at the singularity.
pub fn angles_from_rotation(r: &Matrix3<f64>) -> Option<EulerAngles> {
    let sb = r[(0, 2)].clamp(-1.0, 1.0);
    let pitch = sb.asin();
    if pitch.cos() < EULER_SINGULAR_COS {
        return None;
    }
    Some(EulerAngles {
        roll: (-r[(1, 2)]).atan2(r[(2, 2)]),
        pitch,
        yaw: (-r[(0, 1)]).atan2(r[(0, 0)]),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;

    fn angles() -> EulerAngles {
        EulerAngles {
            roll: 0.3,
            pitch: -0.2,
            yaw: 0.7,
        }
    }

    #[test]
    fn rotation_is_rx_ry_rz() {
        let a = angles();
        let expect = Rotation3::from_axis_angle(&Vector3::x_axis(), a.roll)
            * Rotation3::from_axis_angle(&Vector3::y_axis(), a.pitch)
            * Rotation3::from_axis_angle(&Vector3::z_axis(), a.yaw);
        assert!((a.rotation() - expect.matrix()).norm() < 1e-15);
    }

    #[test]
    fn partials_match_finite_differences() {
        let a = angles();
        let h = 1e-6;
        let fd = |f: &dyn Fn(f64) -> EulerAngles| (f(h).rotation() - f(-h).rotation()) / (2.0 * h);
        let t = a.trig();
        let da = fd(&|d| EulerAngles {
            roll: a.roll + d,
            ..a
        });
        let db = fd(&|d| EulerAngles {
            pitch: a.pitch + d,
            ..a
        });
        let dg = fd(&|d| EulerAngles {
            yaw: a.yaw + d,
            ..a
        });
        assert!((t.r_alpha() - da).norm() < 1e-9);
        assert!((t.r_beta() - db).norm() < 1e-9);
        assert!((t.r_gamma() - dg).norm() < 1e-9);
    }

    #[test]
    fn m_maps_rates_to_base_angular_velocity() {
        // omega x = dR/dt R^T, so compare the skew part with M * rates.
        let a = angles();
        let rates = Vector3::new(0.4, -1.1, 0.9);
        let t = a.trig();
        let r_dot = t.r_alpha() * rates.x + t.r_beta() * rates.y + t.r_gamma() * rates.z;
        let w = r_dot * a.rotation().transpose();
        let omega = Vector3::new(w[(2, 1)], w[(0, 2)], w[(1, 0)]);
        assert!((a.angular_velocity_base(rates) - omega).norm() < 1e-14);
        let back = a.omega_to_rate().unwrap() * omega;
        assert!((back - rates).norm() < 1e-14);
    }

    #[test]
    fn angular_acceleration_matches_finite_differences() {
        let a = angles();
        let rates = Vector3::new(0.4, -1.1, 0.9);
        let acc = Vector3::new(-2.0, 0.5, 1.5);
        let h = 1e-6;
        let at = |dt: f64| {
            let ang = EulerAngles {
                roll: a.roll + rates.x * dt + 0.5 * acc.x * dt * dt,
                pitch: a.pitch + rates.y * dt + 0.5 * acc.y * dt * dt,
                yaw: a.yaw + rates.z * dt + 0.5 * acc.z * dt * dt,
            };
            ang.angular_velocity_base(rates + acc * dt)
        };
        let fd = (at(h) - at(-h)) / (2.0 * h);
        assert!((a.angular_acceleration_base(rates, acc) - fd).norm() < 1e-8);
    }

    #[test]
    fn angles_round_trip() {
        let a = angles();
        let b = angles_from_rotation(&a.rotation()).unwrap();
        assert!((a.roll - b.roll).abs() < 1e-14);
        assert!((a.pitch - b.pitch).abs() < 1e-14);
        assert!((a.yaw - b.yaw).abs() < 1e-14);
    }
}
