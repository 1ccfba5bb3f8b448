//! Joint loads: `tau = J^T F` (Eq. 28).
//!
//! F is the wrench the six links must exert on the cockpit for it to follow a motion: by the
//! Newton-Euler equations about G, `F = [m (a_G - g); I alpha + omega x (I omega)]` with the
//! inertia I rotated into the base frame. By virtual work (`tau . dp = F . dX` for the links
//! taken as massless) the force each slider's actuator must exert along +y_k is `J^T F`.

use nalgebra::{Vector3, Vector6};

use crate::kinematics::{InverseSolution, Jacobian, Pose, SliderVector};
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

/// The force each slider's actuator must exert along +y_k to move the six links with the cockpit
/// motion `motion` against gravity (N), by virtual work.
///
/// Link i runs from its lower joint A (on the slider, `A_dot = y_k p_dot_i`) to its ball joint B
/// on the cockpit (`B_dot = v_G + omega x r_i`, `r_i = R Q_i`), with length L, direction
/// `u = (B - A) / L`, mass m, mass centre `c = (1 - f) A + f B` and transverse inertia I_t about
/// c. Its angular velocity across the link is `omega_l = u x (B_dot - A_dot) / L` (the spin
/// about the link is fixed by the universal joint and its inertia is negligible) and, because
/// `|B - A| = L`, `omega_l_dot = u x (B_ddot - A_ddot) / L`. The force and moment the link needs
/// are `h = m (c_ddot - g)` and `I_t omega_l_dot`, whose virtual work over `dA`, `dB` is
///
/// ```text
/// dW = ((1 - f) h - k) . dA + (f h + k) . dB,   k = (I_t omega_l_dot) x u / L.
/// ```
///
/// With `dA = y_k dp_i` and `dB = [I, -[r_i]x] J dp`, slider i's actuator carries
/// `y_k . ((1 - f) h - k)` directly and the force `f h + k` at B acts like a force on the
/// cockpit at its ball joint, mapped through `J^T` (Eq. 28). `slider_accels_m_s2` are the
/// slider accelerations of the same motion (from [`crate::kinematics::slider_rates_and_accels`]).
pub fn link_loads(
    platform: &Platform,
    ik: &InverseSolution,
    jacobian: &Jacobian,
    motion: &CockpitMotion,
    slider_accels_m_s2: &SliderVector,
) -> SliderVector {
    let w = motion.omega_base;
    let mut direct = SliderVector::zeros();
    let mut wrench = Vector6::zeros();
    for (i, s) in platform.sliders.iter().enumerate() {
        let g = &platform.guideways[s.guideway];
        let rail = g.rotation_base * Vector3::y();
        let arm = ik.upper_arm_base[i];
        let lower = g.origin_base.coords
            + g.rotation_base * (s.lower_joint_guideway + Vector3::y() * ik.sliders_m[i]);
        let d = motion.pose.position_base + arm - lower;
        let length = d.norm();
        let u = d / length;
        let a_lower = rail * slider_accels_m_s2[i];
        let a_upper = motion.accel_base + motion.alpha_base.cross(&arm) + w.cross(&w.cross(&arm));
        let link = &s.link;
        let f = link.com_fraction;
        let a_com = a_lower * (1.0 - f) + a_upper * f;
        let h = link.mass_kg * (a_com - platform.gravity_base);
        let omega_dot = u.cross(&(a_upper - a_lower)) / length;
        let k = (omega_dot * link.inertia_transverse_kg_m2).cross(&u) / length;
        direct[i] = rail.dot(&(h * (1.0 - f) - k));
        let at_ball = h * f + k;
        let mut wr = Vector6::zeros();
        wr.fixed_rows_mut::<3>(0).copy_from(&at_ball);
        wr.fixed_rows_mut::<3>(3).copy_from(&arm.cross(&at_ball));
        wrench += wr;
    }
    direct + jacobian.joint_loads(&wrench)
}
