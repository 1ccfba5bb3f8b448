//! The one implementation of the backend interface that every simulated plant shares: the
//! lifecycle, the command check, the axis states and the fault on a failed step come from the
//! plant's [`AxisBank`]; a plant only says how it advances one control period and what its
//! ground truth is.

use super::axes::AxisBank;
use crate::axis::{AxisCommands, AxisStates};
use crate::backend::{BackendError, Lifecycle, PlantTruth, ServoBackend};

/// What a simulated plant adds to its axis bank.
pub trait PlantStep {
    /// The axes: lifecycle, held setpoints, last state, strokes.
    fn axes(&self) -> &AxisBank;

    /// The same, mutable.
    fn axes_mut(&mut self) -> &mut AxisBank;

    /// Advances one control period towards `target` (already checked), from the held
    /// setpoints; an error becomes the plant's fault.
    fn advance(&mut self, target: &AxisCommands) -> Result<(), String>;

    /// The simulated cockpit and the plant's own checks.
    fn plant_truth(&self) -> PlantTruth;
}

impl<P: PlantStep> ServoBackend for P {
    fn name(&self) -> &str {
        self.axes().name()
    }

    fn period_s(&self) -> f64 {
        self.axes().period_s
    }

    fn lifecycle(&self) -> Lifecycle {
        self.axes().lifecycle()
    }

    fn configure(&mut self) -> Result<(), BackendError> {
        self.axes_mut().machine().configure()
    }

    fn enable(&mut self) -> Result<(), BackendError> {
        self.axes_mut().enable()
    }

    fn disable(&mut self) -> Result<(), BackendError> {
        self.axes_mut().machine().disable()
    }

    fn reset_fault(&mut self) -> Result<(), BackendError> {
        self.axes_mut().machine().reset_fault()
    }

    fn read(&mut self) -> Result<AxisStates, BackendError> {
        self.axes_mut().read()
    }

    fn write(&mut self, commands: &AxisCommands) -> Result<(), BackendError> {
        self.axes_mut().check_write(commands)?;
        self.advance(commands)
            .map_err(|reason| self.axes_mut().fault(reason))
    }

    fn truth(&self) -> Option<PlantTruth> {
        Some(self.plant_truth())
    }
}
