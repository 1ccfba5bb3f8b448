//! Forward kinematics by Newton-Raphson on the inverse kinematics.
//!
//! The unknown is the paper's X = [X_G, Y_G, Z_G, alpha, beta, gamma]. Since
//! `p_dot = J^-1 [v_G; omega]` and `omega = M [alpha_dot, beta_dot, gamma_dot]`, the derivative
//! of the slider positions with respect to X is `J^-1 diag(I, M)`: each step solves that 6x6
//! system for the correction.

use nalgebra::{Matrix6, Vector3};

use super::{inverse_unchecked, InverseJacobian, KinematicsError, Pose, SliderVector};
use crate::kinematics::KinematicsSettings;
use crate::platform::Platform;

/// The result of forward kinematics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForwardSolution {
    /// The cockpit pose.
    pub pose: Pose,
    /// Newton-Raphson iterations used.
    pub iterations: usize,
    /// The largest slider residual |p_i(pose) - p_i measured| (m).
    pub residual_m: f64,
}

/// The cockpit pose for slider positions `sliders_m`, starting from `seed`.
pub fn forward(
    platform: &Platform,
    sliders_m: &SliderVector,
    seed: &Pose,
    settings: &KinematicsSettings,
) -> Result<ForwardSolution, KinematicsError> {
    if sliders_m.iter().any(|p| !p.is_finite()) {
        return Err(KinematicsError::NonFinite {
            what: "slider positions",
        });
    }
    if !seed.is_finite() {
        return Err(KinematicsError::NonFinite { what: "seed pose" });
    }
    let mut pose = *seed;
    let mut residual_m = f64::INFINITY;
    for iteration in 0..=settings.fk_max_iterations {
        let ik = inverse_unchecked(platform, &pose)?;
        let err = ik.sliders_m - sliders_m;
        residual_m = err.amax();
        if residual_m < settings.fk_tolerance_m {
            return Ok(ForwardSolution {
                pose,
                iterations: iteration,
                residual_m,
            });
        }
        if iteration == settings.fk_max_iterations {
            break;
        }
        let j_inv = InverseJacobian::new(platform, &ik)?;
        let mut d = Matrix6::identity();
        d.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&pose.angles.rate_to_omega());
        let jac = j_inv.matrix * d;
        let step = jac.lu().solve(&err).ok_or(KinematicsError::Singular {
            condition_number: f64::INFINITY,
            limit: settings.max_condition_number,
        })?;
        // Backtracking: a full Newton step from a far seed can leave the workspace (a link
        // that cannot reach); halve it until the iterate is reachable again.
        let mut scale = 1.0;
        loop {
            let mut trial = pose;
            trial.position_base -= Vector3::new(step[0], step[1], step[2]) * scale;
            trial.angles.roll -= step[3] * scale;
            trial.angles.pitch -= step[4] * scale;
            trial.angles.yaw -= step[5] * scale;
            match inverse_unchecked(platform, &trial) {
                Ok(_) => {
                    pose = trial;
                    break;
                }
                Err(e) if scale < 1e-6 => return Err(e),
                Err(_) => scale *= 0.5,
            }
        }
    }
    Err(KinematicsError::NotConverged {
        iterations: settings.fk_max_iterations,
        residual_m,
    })
}
