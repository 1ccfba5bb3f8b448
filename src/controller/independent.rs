//! Independent tracking: each axis follows its own plan by wall-clock time, with no ECAM. The
//! baseline that shows what the cam coupling buys (or costs).

use super::predict::LoadPredictor;
use super::{Controller, ControllerError, CycleReport};
use crate::axis::AxisCommand;
use crate::axis::{AxisCommands, AxisStates};
use crate::platform::AXES;

/// The independent controller.
#[derive(Debug, Clone)]
pub struct IndependentController {
    predictor: LoadPredictor,
}

impl IndependentController {
    /// A controller for the predictor's plan.
    pub fn new(predictor: LoadPredictor) -> Self {
        Self { predictor }
    }
}

impl Controller for IndependentController {
    fn payload_estimate_kg(&self) -> Option<f64> {
        self.predictor.online_payload_kg()
    }

    fn name(&self) -> String {
        "independent".into()
    }

    fn update(
        &mut self,
        k: usize,
        states: &AxisStates,
        commands: &mut AxisCommands,
    ) -> Result<CycleReport, ControllerError> {
        let (now, t) = {
            let plan = self.predictor.plan();
            let at = |k: usize| (k as f64 * plan.period_s()).min(plan.end_s());
            (at(k), at(k + 1))
        };
        self.predictor.observe(now, states)?;
        let loads = self.predictor.loads_at(t)?;
        let plan = self.predictor.plan();
        for i in 0..AXES {
            let (p, v, _) = plan.axis_at(i, t);
            commands[i] = AxisCommand {
                position_m: p,
                velocity_m_s: v,
                force_n: loads[i],
            };
        }
        Ok(CycleReport {
            time_index_s: t,
            master: None,
            switch: None,
            outcome: None,
            predicted_loads_n: loads,
        })
    }
}
