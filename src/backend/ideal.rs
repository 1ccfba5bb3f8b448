//! The ideal backend: each slider is exactly where it was last commanded. It separates what
//! the cueing and the controller ask for from what a servo makes of it: the objective motion
//! tests prove their estimator on it (`sp120 omct --backend ideal`), and the loop's own tests
//! use it.

use super::{check_commands, BackendError, Lifecycle, LifecycleMachine, ServoBackend};
use crate::axis::{AxisCommands, AxisState, AxisStates};
use crate::platform::{Platform, AXES};

/// Positions follow commands with no dynamics; velocity is the commanded step over the period.
pub struct IdealBackend {
    period_s: f64,
    lifecycle: LifecycleMachine,
    states: AxisStates,
    strokes: [[f64; 2]; AXES],
}

impl IdealBackend {
    /// A backend with the sliders at `start_m`.
    pub fn new(platform: &Platform, period_s: f64, start_m: [f64; AXES]) -> Self {
        Self {
            period_s,
            lifecycle: LifecycleMachine::new("ideal"),
            states: std::array::from_fn(|i| AxisState {
                position_m: start_m[i],
                ..Default::default()
            }),
            strokes: std::array::from_fn(|i| platform.sliders[i].stroke_m),
        }
    }
}

impl ServoBackend for IdealBackend {
    fn name(&self) -> &str {
        "ideal"
    }
    fn period_s(&self) -> f64 {
        self.period_s
    }
    fn lifecycle(&self) -> Lifecycle {
        self.lifecycle.state()
    }
    fn configure(&mut self) -> Result<(), BackendError> {
        self.lifecycle.configure()
    }
    fn enable(&mut self) -> Result<(), BackendError> {
        self.lifecycle.enable()
    }
    fn disable(&mut self) -> Result<(), BackendError> {
        self.lifecycle.disable()
    }
    fn reset_fault(&mut self) -> Result<(), BackendError> {
        self.lifecycle.reset_fault()
    }
    fn read(&mut self) -> Result<AxisStates, BackendError> {
        self.lifecycle.check_read()?;
        Ok(self.states)
    }
    fn write(&mut self, commands: &AxisCommands) -> Result<(), BackendError> {
        self.lifecycle.check_write()?;
        check_commands("ideal", commands, &self.strokes)?;
        for (s, c) in self.states.iter_mut().zip(commands) {
            s.velocity_m_s = (c.position_m - s.position_m) / self.period_s;
            s.position_m = c.position_m;
            s.force_n = c.force_n;
        }
        Ok(())
    }
}
