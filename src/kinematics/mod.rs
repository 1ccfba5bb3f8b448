//! Kinematics of the SP-120 (Section 3 of the paper).
//!
//! - [`inverse`]: slider positions for a cockpit pose (Eq. 13-15), with the stroke and gap
//!   checks that keep a pose inside the workspace.
//! - [`InverseJacobian`]: the analytic J^-1 of Eq. 16-27, mapping the cockpit twist
//!   `[v_G; omega]` (both in the base frame) to slider rates, and J = (J^-1)^-1.
//! - [`forward`]: the cockpit pose for measured slider positions, by Newton-Raphson on the
//!   inverse kinematics.

mod forward;
pub mod interference;
mod inverse;
mod jacobian;

use serde::Deserialize;

use crate::settings::{invalid, positive, InvalidSetting};
use nalgebra::Vector6;

pub use crate::pose::{angles_from_rotation, EulerAngles, Pose};
pub use forward::{forward, ForwardSolution};
pub use inverse::{
    check_limits, inverse, inverse_unchecked, slider_rates_and_accels, InverseSolution,
};
pub use jacobian::{InverseJacobian, Jacobian};

/// Whether `pose` keeps every slider `stroke_margin_m` inside its limit switches, every two
/// sliders on a guideway `gap_margin_m` more than their smallest gap apart, and every two links
/// `min_link_clearance_m` apart: the margins a replayed motion (a ground motion's scale, a
/// flight's washout) is fitted to.
pub fn within_margins(
    platform: &crate::platform::Platform,
    pose: &Pose,
    stroke_margin_m: f64,
    gap_margin_m: f64,
    min_link_clearance_m: f64,
) -> bool {
    let Ok(ik) = inverse(platform, pose) else {
        return false;
    };
    let strokes = platform.sliders.iter().enumerate().all(|(i, sl)| {
        let p = ik.sliders_m[i];
        p >= sl.stroke_m[0] + stroke_margin_m && p <= sl.stroke_m[1] - stroke_margin_m
    });
    let gaps = platform.gap_pairs.iter().all(|&(a, b)| {
        ik.sliders_m[b] - ik.sliders_m[a] >= platform.min_slider_gap_m + gap_margin_m
    });
    // The clearance costs ten times the inverse kinematics: only for poses that pass.
    strokes
        && gaps
        && interference::link_clearance(platform, &ik).distance_m >= min_link_clearance_m
}

/// The largest `s` in [0, 1] with `admits(s)`, to `tolerance`, given `admits(0)`: how far
/// along a motion from home a pose may go and stay inside the workspace (the flight source's
/// fit, the live limiter, the MPC's fallback). Bisection, so it assumes the admitted part is
/// a segment from home; callers check the result where it may not be.
pub fn largest_scale(admits: impl Fn(f64) -> bool, tolerance: f64) -> f64 {
    if admits(1.0) {
        return 1.0;
    }
    let (mut lo, mut hi) = (0.0, 1.0);
    while hi - lo > tolerance {
        let mid = 0.5 * (lo + hi);
        if admits(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

/// Numerical settings of the kinematics.
#[derive(Debug, Clone, Deserialize, serde::Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct KinematicsSettings {
    /// Forward kinematics stops when every slider residual is below this (m).
    pub fk_tolerance_m: f64,
    /// Forward kinematics gives up after this many Newton-Raphson iterations.
    pub fk_max_iterations: usize,
    /// A pose whose inverse Jacobian has a larger 2-norm condition number is reported as
    /// near-singular instead of being inverted.
    pub max_condition_number: f64,
}

impl KinematicsSettings {
    /// Range checks, naming the dotted key of the first bad value.
    pub fn validate(&self) -> Result<(), InvalidSetting> {
        positive("kinematics.fk_tolerance_m", self.fk_tolerance_m, false)?;
        positive(
            "kinematics.max_condition_number",
            self.max_condition_number,
            false,
        )?;
        if self.fk_max_iterations == 0 {
            return Err(invalid(
                "kinematics.fk_max_iterations",
                "must be at least 1",
            ));
        }
        Ok(())
    }
}

/// Six slider positions (m), rates (m/s) or forces (N), in the paper's axis order.
pub type SliderVector = Vector6<f64>;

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
    /// The pose is the platform's mirror image: a link's ball joint on the other side of its
    /// guideway's plane than in the assembled platform (the same slider positions reach it, so
    /// it cannot be told apart from them, and no real rig can pass through its base to get there).
    #[error(
        "pose unreachable: it is the mirrored assembly: the ball joint of link {slider} is {side_m:.4} m from its guideway's plane, on the side opposite to the assembled platform's"
    )]
    Mirrored {
        /// The slider (1-based).
        slider: usize,
        /// The ball joint's signed distance from the guideway plane, positive on the assembled
        /// side (m).
        side_m: f64,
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
    /// Two links would pass through each other: the inverse kinematics solves each link on its
    /// own, so it admits such poses.
    #[error("links {first} and {second} pass through each other (clearance {clearance_m:.4} m)")]
    LinksCross {
        /// The first link (1-based).
        first: usize,
        /// The second link (1-based).
        second: usize,
        /// Their capsules' surface distance (m), negative.
        clearance_m: f64,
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
