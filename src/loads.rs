//! Joint loads: `tau = J^T F` (Eq. 28).
//!
//! F is the wrench the six links must exert on the cockpit for it to follow a motion: by the
//! Newton-Euler equations about G, `F = [m (a_G - g); I alpha + omega x (I omega)]` with the
//! inertia I rotated into the base frame. By virtual work (`tau . dp = F . dX` for the links
//! taken as massless) the force each slider's actuator must exert along +y_k is `J^T F`.

use nalgebra::{Vector3, Vector6};

use crate::kinematics::{Jacobian, Pose, SliderVector};
use crate::platform::Platform;

/// The cockpit's motion at one instant, everything in the base frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CockpitMotion {
    /// The pose.
    pub pose: Pose,
    /// Velocity of G (m/s).
    pub velocity_base: Vector3<f64>,
    /// Angular velocity (rad/s).
    pub omega_base: Vector3<f64>,
    /// Acceleration of G (m/s^2).
    pub accel_base: Vector3<f64>,
    /// Angular acceleration (rad/s^2).
    pub alpha_base: Vector3<f64>,
}

impl CockpitMotion {
    /// The cockpit at rest at `pose`.
    pub fn at_rest(pose: Pose) -> Self {
        Self {
            pose,
            ..Default::default()
        }
    }

    /// The twist `[v_G; omega]`.
    pub fn twist_base(&self) -> Vector6<f64> {
        let mut t = Vector6::zeros();
        t.fixed_rows_mut::<3>(0).copy_from(&self.velocity_base);
        t.fixed_rows_mut::<3>(3).copy_from(&self.omega_base);
        t
    }
}

/// The wrench `[force; moment about G]` (N, N m, base frame) that the links must exert on the
/// cockpit for it to move as `motion`.
pub fn cockpit_wrench(platform: &Platform, motion: &CockpitMotion) -> Vector6<f64> {
    let c = &platform.cockpit;
    let r = motion.pose.angles.rotation();
    let inertia_base = r * c.inertia_cockpit * r.transpose();
    let force = c.mass_kg * (motion.accel_base - platform.gravity_base);
    let w = motion.omega_base;
    let moment = inertia_base * motion.alpha_base + w.cross(&(inertia_base * w));
    let mut f = Vector6::zeros();
    f.fixed_rows_mut::<3>(0).copy_from(&force);
    f.fixed_rows_mut::<3>(3).copy_from(&moment);
    f
}

/// The force each slider's actuator must exert along +y_k to move the cockpit as `motion`
/// (N): `J^T F` with F from [`cockpit_wrench`].
pub fn cockpit_joint_loads(
    platform: &Platform,
    jacobian: &Jacobian,
    motion: &CockpitMotion,
) -> SliderVector {
    jacobian.joint_loads(&cockpit_wrench(platform, motion))
}

/// The force to accelerate each slider's own moving mass along its rail against gravity's
/// component along the rail (N), for slider accelerations `accel_m_s2`.
pub fn slider_inertia_loads(platform: &Platform, accel_m_s2: &SliderVector) -> SliderVector {
    SliderVector::from_fn(|i, _| {
        let s = &platform.sliders[i];
        let rail = platform.guideways[s.guideway].rotation_base * Vector3::y();
        s.moving_mass_kg * (accel_m_s2[i] - rail.dot(&platform.gravity_base))
    })
}
