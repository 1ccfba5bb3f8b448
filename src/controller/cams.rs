//! The six axes' cam profiles over a window of the plan that follows the time index.

use crate::axis::AxisCommand;
use crate::axis::AxisCommands;
use crate::cam::{CamMethod, CamProfile, CamWindow, Profile};
use crate::kinematics::SliderVector;
use crate::plan::Plan;
use crate::platform::AXES;

use super::ControllerError;

/// Six cam profiles, refitted in place whenever the time index enters a new window.
#[derive(Debug, Clone)]
pub(crate) struct CamSet {
    method: CamMethod,
    points: usize,
    profiles: Vec<Profile>,
    window_start: Option<usize>,
    /// The plan's revision the profiles were fitted to.
    revision: u64,
}

impl CamSet {
    /// Profiles of `method` over windows of `points` planned points (at most the plan's length).
    pub fn new(plan: &Plan, method: CamMethod, points: usize) -> Result<Self, ControllerError> {
        let n = points.min(plan.len()).max(2);
        let cam = |source| ControllerError::Cam { t_s: 0.0, source };
        let mut profiles = Vec::with_capacity(AXES);
        for i in 0..AXES {
            let values = plan.axis_positions_m(i);
            let window = CamWindow::new(0.0, plan.period_s(), &values[..n.min(values.len())])
                .map_err(cam)?;
            profiles.push(Profile::with_capacity(method, &window, n).map_err(cam)?);
        }
        Ok(Self {
            method,
            points: n,
            profiles,
            window_start: None,
            revision: plan.revision(),
        })
    }

    /// Refits the profiles to the window that starts at or before `time_index_s`, or to the
    /// same window when the plan's samples changed under it (a live plan's revised tail).
    pub fn follow(&mut self, plan: &Plan, time_index_s: f64) -> Result<(), ControllerError> {
        let t = plan.period_s();
        let last_start = plan.len().saturating_sub(self.points);
        let start = ((time_index_s / t + 1e-9).floor() as usize).min(last_start);
        if self.window_start == Some(start) && self.revision == plan.revision() {
            return Ok(());
        }
        let cam = |source| ControllerError::Cam {
            t_s: time_index_s,
            source,
        };
        for (i, profile) in self.profiles.iter_mut().enumerate() {
            let values = &plan.axis_positions_m(i)[start..start + self.points];
            let window = CamWindow::new(start as f64 * t, t, values).map_err(cam)?;
            profile.rebuild(self.method, &window).map_err(cam)?;
        }
        self.window_start = Some(start);
        self.revision = plan.revision();
        Ok(())
    }

    /// The end of the current window (s).
    pub fn window_end_s(&self, plan: &Plan) -> f64 {
        (self.window_start.unwrap_or(0) + self.points - 1) as f64 * plan.period_s()
    }

    /// Axis `i`'s profile.
    pub fn profile(&self, i: usize) -> &Profile {
        &self.profiles[i]
    }

    /// Axis `i`'s cam position at `t_s` (m).
    pub fn eval(&self, i: usize, t_s: f64) -> f64 {
        self.profiles[i].eval(t_s)
    }

    /// The six setpoints at time index `t_s`: each axis's cam position, its planned velocity
    /// scaled by the index `rate` (index seconds per wall second), and the force offset `loads`.
    pub fn commands(
        &self,
        plan: &Plan,
        t_s: f64,
        rate: f64,
        loads: &SliderVector,
        out: &mut AxisCommands,
    ) {
        for (i, cmd) in out.iter_mut().enumerate() {
            *cmd = AxisCommand {
                position_m: self.eval(i, t_s),
                velocity_m_s: plan.axis_at(i, t_s).1 * rate,
                force_n: loads[i],
            };
        }
    }
}
