//! Predicted joint loads for the planned motion (Section 3.4 of the paper).

use std::sync::Arc;

use super::{ControllerError, LoadModel};
use crate::axis::AxisStates;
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
    /// The payload believed to ride at G (kg): a point mass, so it adds `m (a_G - g)` to the
    /// cockpit's force and nothing to its moment about G, exactly as `Platform::with_payload`.
    payload_kg: f64,
    online: Option<OnlineEstimate>,
}

/// The online payload estimate: the least-squares mass that best explains the measured axis
/// forces beyond the nominal prediction, `F - tau_0 = m u` (u the loads of one kilogram at G),
/// with exponential forgetting.
#[derive(Debug, Clone, Copy)]
struct OnlineEstimate {
    /// Forgetting factor per observation.
    forget: f64,
    /// sum u . (F - tau_0)
    s_ur: f64,
    /// sum u . u
    s_uu: f64,
}

/// The largest payload an estimate may reach (kg), as `controller.payload_model_kg`.
pub const MAX_PAYLOAD_KG: f64 = 10_000.0;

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
            payload_kg: 0.0,
            online: None,
        }
    }

    /// The same predictor believing the cockpit carries `payload_kg` at G.
    pub fn with_payload_kg(mut self, payload_kg: f64) -> Self {
        self.payload_kg = payload_kg;
        self
    }

    /// The same predictor estimating the payload online from the measured axis forces
    /// ([`LoadPredictor::observe`]), starting from its belief, with a forgetting time constant
    /// of `time_constant_s` at `period_s` per observation.
    pub fn with_online_estimate(mut self, time_constant_s: f64, period_s: f64) -> Self {
        self.online = Some(OnlineEstimate {
            forget: (-period_s / time_constant_s).exp(),
            s_ur: 0.0,
            s_uu: 0.0,
        });
        self
    }

    /// The payload believed now (kg).
    pub fn payload_kg(&self) -> f64 {
        self.payload_kg
    }

    /// The payload believed now, when it is estimated online (kg).
    pub fn online_payload_kg(&self) -> Option<f64> {
        self.online.map(|_| self.payload_kg)
    }

    /// With the online estimate, takes one observation: the axis forces `states` measured
    /// while the sliders followed the plan at time index `t_s`. Cycles with an axis at its
    /// force or command limit are left out (the force then says nothing about the mass).
    pub fn observe(&mut self, t_s: f64, states: &AxisStates) -> Result<(), ControllerError> {
        let Some(mut est) = self.online else {
            return Ok(());
        };
        if states
            .iter()
            .any(|s| s.flags.force_saturated || s.flags.command_saturated)
        {
            return Ok(());
        }
        let p = self.at(t_s)?;
        let nominal = self.nominal_loads(&p, &p.motion, &p.accels);
        let unit = self.unit_loads(&p, &p.motion);
        let (mut ur, mut uu) = (0.0, 0.0);
        for i in 0..AXES {
            ur += unit[i] * (states[i].force_n - nominal[i]);
            uu += unit[i] * unit[i];
        }
        est.s_ur = est.forget * est.s_ur + ur;
        est.s_uu = est.forget * est.s_uu + uu;
        if est.s_uu > 0.0 {
            self.payload_kg = (est.s_ur / est.s_uu).clamp(0.0, MAX_PAYLOAD_KG);
        }
        self.online = Some(est);
        Ok(())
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

    /// The loads of the configured model for `p` with its motion replaced by `motion`, with
    /// the believed payload.
    fn loads(&self, p: &Planned, motion: &CockpitMotion, accels: &SliderVector) -> SliderVector {
        let nominal = self.nominal_loads(p, motion, accels);
        if self.payload_kg == 0.0 {
            return nominal;
        }
        nominal + self.unit_loads(p, motion) * self.payload_kg
    }

    /// The loads of the nominal platform (no payload).
    fn nominal_loads(
        &self,
        p: &Planned,
        motion: &CockpitMotion,
        accels: &SliderVector,
    ) -> SliderVector {
        let base = cockpit_joint_loads(&self.platform, &p.jacobian, motion)
            + slider_inertia_loads(&self.platform, accels);
        match self.model {
            LoadModel::Cockpit => base,
            LoadModel::Full => {
                base + link_loads(&self.platform, &p.ik, &p.jacobian, motion, accels)
            }
        }
    }

    /// The loads one kilogram at G adds (N/kg): `J^T [a_G - g; 0]`.
    fn unit_loads(&self, p: &Planned, motion: &CockpitMotion) -> SliderVector {
        let mut wrench = nalgebra::Vector6::zeros();
        wrench
            .fixed_rows_mut::<3>(0)
            .copy_from(&(motion.accel_base - self.platform.gravity_base));
        p.jacobian.joint_loads(&wrench)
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
