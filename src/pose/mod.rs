//! Cockpit poses and the paper's Euler angles: the one pose type every layer shares.
//!
//! A [`Pose`] is the position of the cockpit's mass centre G in the base frame O and the
//! attitude R = Rx(roll) Ry(pitch) Rz(yaw) of the cockpit frame G relative to O. It sits below
//! the platform model (whose home is a pose) and the kinematics (which map poses to sliders).

mod euler;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3, Vector6};

pub use euler::{angles_from_rotation, EulerAngles};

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
