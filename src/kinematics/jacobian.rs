//! The analytic inverse Jacobian (Eq. 16-27) and the Jacobian J = (J^-1)^-1.
//!
//! Two slips of the paper's text are corrected here: in Eq. 17 the third entry of r is
//! `q_z / (q_y - p_y)`, and in Eq. 27 the "+" is a product, so row i of J^-1 is
//! `r_i R(theta_i) [I, [R_alpha Q_i, R_beta Q_i, R_gamma Q_i] M^-1]`.

use nalgebra::{Matrix3, Matrix6, Vector6};

use super::{InverseSolution, KinematicsError, SliderVector};
use crate::platform::Platform;

/// J^-1 at one pose: `p_dot = J^-1 [v_G; omega]`, with v_G (m/s) and omega (rad/s) in the base
/// frame. Rows are sliders, columns `[vx, vy, vz, wx, wy, wz]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InverseJacobian {
    /// The 6x6 matrix.
    pub matrix: Matrix6<f64>,
}

/// J at one pose: `[v_G; omega] = J p_dot`, and the loads `tau = J^T F` (Eq. 24, 28).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Jacobian {
    /// The 6x6 matrix.
    pub matrix: Matrix6<f64>,
    /// The 1-norm condition number `||J^-1||_1 ||J||_1` (cheap, within a factor of 6 of the
    /// 2-norm one).
    pub condition_number_1: f64,
}

impl InverseJacobian {
    /// Builds J^-1 from an inverse-kinematics solution (Eq. 26-27).
    pub fn new(platform: &Platform, ik: &InverseSolution) -> Result<Self, KinematicsError> {
        let t = ik.pose.angles.trig();
        let m_inv = t.m_inv().ok_or(KinematicsError::EulerSingular {
            pitch_rad: ik.pose.angles.pitch,
        })?;
        let (ra, rb, rg) = (t.r_alpha(), t.r_beta(), t.r_gamma());
        let mut matrix = Matrix6::zeros();
        for (i, s) in platform.sliders.iter().enumerate() {
            let q = ik.upper_rel_guideway[i];
            let dy = q.y - ik.sliders_m[i];
            // Eq. 17: p_dot = r . q_dot, from differentiating Eq. 13.
            let r = nalgebra::RowVector3::new(q.x / dy, 1.0, q.z / dy);
            let r_s = r * platform.guideways[s.guideway]
                .rotation_base
                .matrix()
                .transpose();
            let qc = platform.upper_joints_cockpit[s.upper_joint].coords;
            let partials = Matrix3::from_columns(&[ra * qc, rb * qc, rg * qc]);
            let rot = r_s * partials * m_inv;
            for c in 0..3 {
                matrix[(i, c)] = r_s[c];
                matrix[(i, c + 3)] = rot[c];
            }
        }
        if matrix.iter().any(|v| !v.is_finite()) {
            return Err(KinematicsError::Singular {
                condition_number: f64::INFINITY,
                limit: f64::INFINITY,
            });
        }
        Ok(Self { matrix })
    }

    /// Slider rates for a cockpit twist `[v_G; omega]` in the base frame.
    pub fn slider_rates(&self, twist_base: &Vector6<f64>) -> SliderVector {
        self.matrix * twist_base
    }

    /// The 2-norm condition number (ratio of extreme singular values).
    pub fn condition_number(&self) -> f64 {
        let sv = self.matrix.singular_values();
        let max = sv.max();
        let min = sv.min();
        if min > 0.0 {
            max / min
        } else {
            f64::INFINITY
        }
    }

    /// J = (J^-1)^-1, refused when the 1-norm condition number exceeds `max_condition_number`.
    pub fn invert(&self, max_condition_number: f64) -> Result<Jacobian, KinematicsError> {
        let singular = |c| KinematicsError::Singular {
            condition_number: c,
            limit: max_condition_number,
        };
        let inv = self
            .matrix
            .try_inverse()
            .ok_or_else(|| singular(f64::INFINITY))?;
        let cond = norm_1(&self.matrix) * norm_1(&inv);
        if !(cond <= max_condition_number) {
            return Err(singular(cond));
        }
        Ok(Jacobian {
            matrix: inv,
            condition_number_1: cond,
        })
    }
}

impl Jacobian {
    /// Joint loads `tau = J^T F` (Eq. 28) for a wrench `F = [force; moment]` in the base frame
    /// that the sliders must exert on the cockpit: the force each actuator exerts along +y_k (N).
    pub fn joint_loads(&self, wrench_base: &Vector6<f64>) -> SliderVector {
        self.matrix.tr_mul(wrench_base)
    }

    /// The cockpit twist `[v_G; omega]` for slider rates.
    pub fn twist(&self, slider_rates: &SliderVector) -> Vector6<f64> {
        self.matrix * slider_rates
    }
}

/// The matrix 1-norm (largest absolute column sum).
fn norm_1(m: &Matrix6<f64>) -> f64 {
    m.column_iter()
        .map(|c| c.iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;
    use crate::kinematics::{inverse, Pose};

    #[test]
    fn paper_form_equals_cross_product_form() {
        // omega x (R Q) is the same velocity as [R_a Q, R_b Q, R_g Q] M^-1 omega.
        let cfg = Config::shipped().unwrap();
        let p = Platform::shipped(&cfg.platform).unwrap();
        let pose = Pose::from_array([0.05, -0.03, 1.32, 0.08, -0.05, 0.1]);
        let ik = inverse(&p, &pose).unwrap();
        let j = InverseJacobian::new(&p, &ik).unwrap();
        for (i, s) in p.sliders.iter().enumerate() {
            let q = ik.upper_rel_guideway[i];
            let dy = q.y - ik.sliders_m[i];
            let r = nalgebra::RowVector3::new(q.x / dy, 1.0, q.z / dy);
            let r_base = r * p.guideways[s.guideway].rotation_base.matrix().transpose();
            let arm = ik.upper_arm_base[i];
            // d(omega x arm)/d omega = -[arm]x
            let rot = -(r_base * arm.cross_matrix());
            for c in 0..3 {
                assert!((j.matrix[(i, c)] - r_base[c]).abs() < 1e-14);
                assert!(
                    (j.matrix[(i, c + 3)] - rot[c]).abs() < 1e-12,
                    "row {i} col {c}"
                );
            }
        }
    }
}
