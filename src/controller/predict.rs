//! Predicted joint loads for the planned motion (Section 3.4 of the paper).

use std::sync::Arc;

use super::{ControllerError, LoadModel};
use crate::kinematics::KinematicsSettings;
use crate::kinematics::{
    inverse_unchecked, InverseJacobian, InverseSolution, Jacobian, SliderVector,
};
use crate::loads::{cockpit_joint_loads, link_loads, slider_inertia_loads, CockpitMotion};
use crate::plan::{Plan, SharedPlan};
use crate::platform::{Platform, AXES};

/// Computes `tau = J^T F` for the cockpit plus each slider's own inertia (and, with
/// [`LoadModel::Full`], the links' weight and inertia), for the planned motion at a time index.
/// This is both the master-selection criterion and the force feed-forward.
#[derive(Debug, Clone)]
pub struct LoadPredictor {
    platform: Arc<Platform>,
    plan: SharedPlan,
    max_condition_number: f64,
    model: LoadModel,
}

/// The planned state at one time index that the loads are computed from.
struct Planned {
    motion: CockpitMotion,
    ik: InverseSolution,
    jacobian: Jacobian,
    accels: SliderVector,
}

impl LoadPredictor {
    /// A predictor for `plan` on `platform`.
    pub fn new(
        platform: Arc<Platform>,
        plan: SharedPlan,
        kinematics: &KinematicsSettings,
        model: LoadModel,
    ) -> Self {
        Self {
            platform,
            plan,
            max_condition_number: kinematics.max_condition_number,
            model,
        }
    }

    /// The plan.
    pub fn plan(&self) -> std::sync::RwLockReadGuard<'_, Plan> {
        self.plan.read()
    }

    /// The planned motion at `t_s`, its inverse kinematics and Jacobian, and the planned slider
    /// accelerations.
    fn at(&self, t_s: f64) -> Result<Planned, ControllerError> {
        let err = |source| ControllerError::Kinematics { t_s, source };
        let plan = self.plan.read();
        let motion = plan.motion_at(t_s);
        let ik = inverse_unchecked(&self.platform, &motion.pose).map_err(err)?;
        let jacobian = InverseJacobian::new(&self.platform, &ik)
            .and_then(|ji| ji.invert(self.max_condition_number))
            .map_err(err)?;
        let accels = SliderVector::from_fn(|i, _| plan.axis_at(i, t_s).2);
        Ok(Planned {
            motion,
            ik,
            jacobian,
            accels,
        })
    }

    /// The loads of the configured model for `p` with its motion replaced by `motion`.
    fn loads(&self, p: &Planned, motion: &CockpitMotion, accels: &SliderVector) -> SliderVector {
        let base = cockpit_joint_loads(&self.platform, &p.jacobian, motion)
            + slider_inertia_loads(&self.platform, accels);
        match self.model {
            LoadModel::Cockpit => base,
            LoadModel::Full => {
                base + link_loads(&self.platform, &p.ik, &p.jacobian, motion, accels)
            }
        }
    }

    /// The planned loads at time index `t_s` (N).
    pub fn loads_at(&self, t_s: f64) -> Result<SliderVector, ControllerError> {
        let p = self.at(t_s)?;
        Ok(self.loads(&p, &p.motion, &p.accels))
    }

    /// The planned loads at `t_s` split into the static part `g` (the weights held still at the
    /// planned pose) and the motion part `d`, so that following the plan at `r` times its speed
    /// (a constant time-scaling rate) needs `g + r^2 d`: every acceleration and every
    /// velocity-product term of a time-scaled path scales with `r^2`.
    pub fn static_and_motion_loads_at(
        &self,
        t_s: f64,
    ) -> Result<(SliderVector, SliderVector), ControllerError> {
        let p = self.at(t_s)?;
        let full = self.loads(&p, &p.motion, &p.accels);
        let still = self.loads(
            &p,
            &CockpitMotion::at_rest(p.motion.pose),
            &SliderVector::zeros(),
        );
        Ok((still, full - still))
    }
}

/// `|tau_i| / F_max,i`: how heavily each axis is loaded relative to its limit.
pub(crate) fn normalised(loads: &SliderVector, force_limits_n: &[f64; AXES]) -> [f64; AXES] {
    std::array::from_fn(|i| loads[i].abs() / force_limits_n[i])
}
