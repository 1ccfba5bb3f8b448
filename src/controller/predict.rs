//! Predicted joint loads for the planned motion (Section 3.4 of the paper).

use std::sync::Arc;

use super::ControllerError;
use crate::config::KinematicsSettings;
use crate::kinematics::{inverse_unchecked, InverseJacobian, Jacobian, SliderVector};
use crate::loads::{cockpit_joint_loads, slider_inertia_loads, CockpitMotion};
use crate::plan::Plan;
use crate::platform::{Platform, AXES};

/// Computes `tau = J^T F` for the cockpit plus each slider's own inertia, for the planned motion
/// at a time index. This is both the master-selection criterion and the force feed-forward.
#[derive(Debug, Clone)]
pub struct LoadPredictor {
    platform: Arc<Platform>,
    plan: Arc<Plan>,
    max_condition_number: f64,
}

impl LoadPredictor {
    /// A predictor for `plan` on `platform`.
    pub fn new(platform: Arc<Platform>, plan: Arc<Plan>, kinematics: &KinematicsSettings) -> Self {
        Self {
            platform,
            plan,
            max_condition_number: kinematics.max_condition_number,
        }
    }

    /// The plan.
    pub fn plan(&self) -> &Plan {
        &self.plan
    }

    /// The planned motion at `t_s`, its Jacobian and the planned slider accelerations.
    fn at(&self, t_s: f64) -> Result<(CockpitMotion, Jacobian, SliderVector), ControllerError> {
        let err = |source| ControllerError::Kinematics { t_s, source };
        let motion = self.plan.motion_at(t_s);
        let ik = inverse_unchecked(&self.platform, &motion.pose).map_err(err)?;
        let j = InverseJacobian::new(&self.platform, &ik)
            .and_then(|ji| ji.invert(self.max_condition_number))
            .map_err(err)?;
        let accels = SliderVector::from_fn(|i, _| self.plan.axis_at(i, t_s).2);
        Ok((motion, j, accels))
    }

    /// The planned loads at time index `t_s` (N).
    pub fn loads_at(&self, t_s: f64) -> Result<SliderVector, ControllerError> {
        let (motion, j, accels) = self.at(t_s)?;
        Ok(cockpit_joint_loads(&self.platform, &j, &motion)
            + slider_inertia_loads(&self.platform, &accels))
    }

    /// The planned loads at `t_s` split into the static part `g` (the weights held still at the
    /// planned pose) and the motion part `d`, so that following the plan at `r` times its speed
    /// (a constant time-scaling rate) needs `g + r^2 d`: every acceleration and every
    /// velocity-product term of a time-scaled path scales with `r^2`.
    pub fn static_and_motion_loads_at(
        &self,
        t_s: f64,
    ) -> Result<(SliderVector, SliderVector), ControllerError> {
        let (motion, j, accels) = self.at(t_s)?;
        let full = cockpit_joint_loads(&self.platform, &j, &motion)
            + slider_inertia_loads(&self.platform, &accels);
        let still = cockpit_joint_loads(&self.platform, &j, &CockpitMotion::at_rest(motion.pose))
            + slider_inertia_loads(&self.platform, &SliderVector::zeros());
        Ok((still, full - still))
    }
}

/// `|tau_i| / F_max,i`: how heavily each axis is loaded relative to its limit.
pub(crate) fn normalised(loads: &SliderVector, force_limits_n: &[f64; AXES]) -> [f64; AXES] {
    std::array::from_fn(|i| loads[i].abs() / force_limits_n[i])
}
