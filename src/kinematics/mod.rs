//! Kinematics of the SP-120 (Section 3 of the paper).
//!
//! - [`inverse`]: slider positions for a cockpit pose (Eq. 13-15), with the stroke and gap
//!   checks that keep a pose inside the workspace.
//! - [`InverseJacobian`]: the analytic J^-1 of Eq. 16-27, mapping the cockpit twist
//!   `[v_G; omega]` (both in the base frame) to slider rates, and J = (J^-1)^-1.
//! - [`forward`]: the cockpit pose for measured slider positions, by Newton-Raphson on the
//!   inverse kinematics.

mod euler;
mod forward;
pub mod interference;
mod inverse;
mod jacobian;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3, Vector6};

pub use euler::{angles_from_rotation, EulerAngles};
pub use forward::{forward, ForwardSolution};
pub use inverse::{
    check_limits, inverse, inverse_unchecked, slider_rates_and_accels, InverseSolution,
};
pub use jacobian::{InverseJacobian, Jacobian};

/// Six slider positions (m), rates (m/s) or forces (N), in the paper's axis order.
pub type SliderVector = Vector6<f64>;

/// A cockpit pose: the position of G in the base frame and the paper's Euler angles.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Pose {
    /// Position of the cockpit's mass centre G in the base frame (m).
    pub position_base: Vector3<f64>,
    /// Attitude of the cockpit frame relative to the base frame (rad).
    pub angles: EulerAngles,
}

impl Pose {
    /// From `[X_G, Y_G, Z_G, roll, pitch, yaw]` (m, rad), the paper's X.
    pub fn from_array(x: [f64; 6]) -> Self {
        Self {
            position_base: Vector3::new(x[0], x[1], x[2]),
            angles: EulerAngles::from_array([x[3], x[4], x[5]]),
        }
    }

    /// As `[X_G, Y_G, Z_G, roll, pitch, yaw]`.
    pub fn to_array(&self) -> [f64; 6] {
        let a = self.angles;
        let p = self.position_base;
        [p.x, p.y, p.z, a.roll, a.pitch, a.yaw]
    }

    /// As the paper's 6-vector X.
    pub fn to_vector(&self) -> Vector6<f64> {
        Vector6::from(self.to_array())
    }

    /// Whether every component is finite.
    pub fn is_finite(&self) -> bool {
        self.to_array().iter().all(|v| v.is_finite())
    }

    /// The rigid transform from the cockpit frame to the base frame.
    pub fn to_isometry(&self) -> Isometry3<f64> {
        let r = nalgebra::Rotation3::from_matrix_unchecked(self.angles.rotation());
        Isometry3::from_parts(
            Translation3::from(self.position_base),
            UnitQuaternion::from_rotation_matrix(&r),
        )
    }

    /// From a rigid transform, or `None` at the Euler singularity.
    pub fn from_isometry(iso: &Isometry3<f64>) -> Option<Self> {
        let r = iso.rotation.to_rotation_matrix();
        Some(Self {
            position_base: iso.translation.vector,
            angles: angles_from_rotation(r.matrix())?,
        })
    }
}

/// Errors of the kinematics. Each names the axis (slider, 1-based) or the quantity at fault.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum KinematicsError {
    /// An input is NaN or infinite.
    #[error("{what} is not finite")]
    NonFinite {
        /// Which input.
        what: &'static str,
    },
    /// The upper joint is farther from the rail than the link can reach.
    #[error(
        "pose unreachable: link {slider} cannot reach its ball joint (L^2 - q_x^2 - q_z^2 = {discriminant_m2:.4e} m^2 < 0)"
    )]
    Unreachable {
        /// The slider (1-based).
        slider: usize,
        /// The negative discriminant of Eq. 13 (m^2).
        discriminant_m2: f64,
    },
    /// A slider would pass a limit switch.
    #[error("slider {slider} at {position_m:.6} m is past its limit switches [{lower_m:.6}, {upper_m:.6}] m")]
    Stroke {
        /// The slider (1-based).
        slider: usize,
        /// Its position (m).
        position_m: f64,
        /// Lower limit switch (m).
        lower_m: f64,
        /// Upper limit switch (m).
        upper_m: f64,
    },
    /// Two sliders of one guideway would come too close.
    #[error("sliders {lower} and {upper} are {gap_m:.6} m apart, closer than the minimum {min_gap_m:.6} m")]
    Gap {
        /// The slider at smaller y (1-based).
        lower: usize,
        /// The slider at larger y (1-based).
        upper: usize,
        /// Their distance (m).
        gap_m: f64,
        /// The configured minimum (m).
        min_gap_m: f64,
    },
    /// |pitch| = pi/2, where the Euler-angle rates are undefined (Eq. 22).
    #[error("pitch {pitch_rad} rad is at the Euler-angle singularity")]
    EulerSingular {
        /// The pitch (rad).
        pitch_rad: f64,
    },
    /// J^-1 is (nearly) singular: J is not computed.
    #[error(
        "the pose is near a singularity: cond(J^-1) = {condition_number:.3e} exceeds {limit:.3e}"
    )]
    Singular {
        /// The 2-norm condition number of J^-1.
        condition_number: f64,
        /// The configured limit.
        limit: f64,
    },
    /// Forward kinematics did not converge.
    #[error("forward kinematics did not converge in {iterations} iterations (residual {residual_m:.3e} m)")]
    NotConverged {
        /// Iterations done.
        iterations: usize,
        /// The largest slider residual left (m).
        residual_m: f64,
    },
}
