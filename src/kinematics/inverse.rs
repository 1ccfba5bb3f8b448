//! Inverse kinematics (Eq. 13-15).

use nalgebra::Vector3;

use super::{KinematicsError, Pose, SliderVector};
use crate::platform::{Platform, AXES};

/// The inverse kinematics of one pose, with the intermediate quantities the Jacobian reuses.
#[derive(Debug, Clone, PartialEq)]
pub struct InverseSolution {
    /// The pose solved for.
    pub pose: Pose,
    /// Slider positions p_i along their rails (m).
    pub sliders_m: SliderVector,
    /// Each slider's upper joint relative to its lower joint at p = 0, in its guideway frame
    /// S_k (m): the paper's `(q_x, q_y, q_z)` of Eq. 13-14.
    pub upper_rel_guideway: [Vector3<f64>; AXES],
    /// Each slider's upper joint relative to G, in the base frame: `R(alpha, beta, gamma) Q_i` (m).
    pub upper_arm_base: [Vector3<f64>; AXES],
}

/// Slider positions for `pose` with no limit checks (used inside forward kinematics, where
/// intermediate iterates may leave the stroke). Fails only for a non-finite or unreachable pose.
pub fn inverse_unchecked(
    platform: &Platform,
    pose: &Pose,
) -> Result<InverseSolution, KinematicsError> {
    if !pose.is_finite() {
        return Err(KinematicsError::NonFinite { what: "pose" });
    }
    let r = pose.angles.rotation();
    let mut sliders_m = SliderVector::zeros();
    let mut upper_rel_guideway = [Vector3::zeros(); AXES];
    let mut upper_arm_base = [Vector3::zeros(); AXES];
    for (i, s) in platform.sliders.iter().enumerate() {
        let g = &platform.guideways[s.guideway];
        let arm = r * platform.upper_joints_cockpit[s.upper_joint].coords;
        let q_base = pose.position_base + arm;
        // Eq. 14: the upper joint in S_k, relative to the lower joint centre at p = 0.
        let q =
            g.rotation_base.inverse() * (q_base - g.origin_base.coords) - s.lower_joint_guideway;
        let l = s.link.length_m;
        if !(q.z * s.assembly_side > 0.0) {
            return Err(KinematicsError::Mirrored {
                slider: i + 1,
                side_m: q.z * s.assembly_side,
            });
        }
        let disc = l * l - q.x * q.x - q.z * q.z;
        if !(disc >= 0.0) {
            return Err(KinematicsError::Unreachable {
                slider: i + 1,
                discriminant_m2: disc,
            });
        }
        sliders_m[i] = q.y + s.branch * disc.sqrt();
        upper_rel_guideway[i] = q;
        upper_arm_base[i] = arm;
    }
    Ok(InverseSolution {
        pose: *pose,
        sliders_m,
        upper_rel_guideway,
        upper_arm_base,
    })
}

/// Slider positions for `pose`, rejecting a pose that is unreachable, puts a slider past its
/// limit switches, or brings two sliders of a guideway closer than the minimum gap.
pub fn inverse(platform: &Platform, pose: &Pose) -> Result<InverseSolution, KinematicsError> {
    let sol = inverse_unchecked(platform, pose)?;
    check_limits(platform, &sol.sliders_m)?;
    Ok(sol)
}

/// Checks slider positions against the limit switches and the minimum gap.
pub fn check_limits(platform: &Platform, sliders_m: &SliderVector) -> Result<(), KinematicsError> {
    for (i, s) in platform.sliders.iter().enumerate() {
        let p = sliders_m[i];
        if !p.is_finite() {
            return Err(KinematicsError::NonFinite {
                what: "slider position",
            });
        }
        let [lower_m, upper_m] = s.stroke_m;
        if p < lower_m || p > upper_m {
            return Err(KinematicsError::Stroke {
                slider: i + 1,
                position_m: p,
                lower_m,
                upper_m,
            });
        }
    }
    for &(a, b) in &platform.gap_pairs {
        let gap_m = sliders_m[b] - sliders_m[a];
        if gap_m < platform.min_slider_gap_m {
            return Err(KinematicsError::Gap {
                lower: a + 1,
                upper: b + 1,
                gap_m,
                min_gap_m: platform.min_slider_gap_m,
            });
        }
    }
    Ok(())
}

/// Slider velocities and accelerations for a cockpit motion at the pose of `ik`: the exact
/// second derivative of Eq. 13 along the motion (the link lengths held fixed), so that
/// `p_ddot = J^-1 [a; alpha] + (dJ^-1/dt) [v; omega]`.
///
/// `velocity_base`/`omega_base` are the twist of G (m/s, rad/s) and `accel_base`/`alpha_base`
/// its derivative (m/s^2, rad/s^2), all in the base frame. Returns `(p_dot, p_ddot)`.
pub fn slider_rates_and_accels(
    platform: &Platform,
    ik: &InverseSolution,
    velocity_base: &Vector3<f64>,
    omega_base: &Vector3<f64>,
    accel_base: &Vector3<f64>,
    alpha_base: &Vector3<f64>,
) -> (SliderVector, SliderVector) {
    let mut rates = SliderVector::zeros();
    let mut accels = SliderVector::zeros();
    for (i, s) in platform.sliders.iter().enumerate() {
        let to_guideway = platform.guideways[s.guideway].rotation_base.inverse();
        let arm = ik.upper_arm_base[i];
        let q = ik.upper_rel_guideway[i];
        let w_arm = omega_base.cross(&arm);
        let qd = to_guideway * (velocity_base + w_arm);
        let qdd = to_guideway * (accel_base + alpha_base.cross(&arm) + omega_base.cross(&w_arm));
        let l = s.link.length_m;
        let d = l * l - q.x * q.x - q.z * q.z;
        let sqrt_d = d.sqrt();
        let d_dot = -2.0 * (q.x * qd.x + q.z * qd.z);
        let d_ddot = -2.0 * (qd.x * qd.x + q.x * qdd.x + qd.z * qd.z + q.z * qdd.z);
        rates[i] = qd.y + s.branch * d_dot / (2.0 * sqrt_d);
        accels[i] =
            qdd.y + s.branch * (d_ddot / (2.0 * sqrt_d) - d_dot * d_dot / (4.0 * d * sqrt_d));
    }
    (rates, accels)
}
