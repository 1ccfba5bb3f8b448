//! What every simulated plant keeps of its six axes, whatever computes their motion: the
//! lifecycle, the setpoints held since the last write, the last sampled state and the strokes.
//! The plants differ only in how they advance one control period.

use crate::axis::AxisCommand;
use crate::axis::{AxisCommands, AxisFlags, AxisState, AxisStates};
use crate::backend::{check_commands, BackendError, Lifecycle, LifecycleMachine};
use crate::kinematics::SliderVector;
use crate::platform::{Platform, AXES};

/// The six axes of a simulated plant.
#[derive(Debug, Clone)]
pub struct AxisBank {
    name: &'static str,
    /// The control period (s).
    pub period_s: f64,
    /// Physics steps per control period.
    pub substeps: usize,
    lifecycle: LifecycleMachine,
    /// The setpoints of the last write, the start of the next period's interpolation.
    pub held: AxisCommands,
    /// Slider positions (m).
    pub position_m: SliderVector,
    /// Slider velocities (m/s).
    pub velocity_m_s: SliderVector,
    /// The force each actuator applied in the last physics step (N).
    pub force_n: SliderVector,
    /// Flags of the last period.
    pub flags: [AxisFlags; AXES],
    strokes: [[f64; 2]; AXES],
}

impl AxisBank {
    /// Axes at rest at `position_m`, holding it. The control period must be a whole number of
    /// physics steps of `step_s` (the config key `step_key`).
    pub fn new(
        name: &'static str,
        platform: &Platform,
        period_s: f64,
        step_s: f64,
        step_key: &str,
        position_m: SliderVector,
    ) -> Result<Self, BackendError> {
        let ratio = period_s / step_s;
        let substeps = ratio.round();
        if !(substeps >= 1.0) || (ratio - substeps).abs() > 1e-9 {
            return Err(BackendError::Fault {
                backend: name.into(),
                reason: format!(
                    "the control period {period_s} s is not a whole number of {step_key} = {step_s} s"
                ),
            });
        }
        let mut axes = Self {
            name,
            period_s,
            substeps: substeps as usize,
            lifecycle: LifecycleMachine::new(name),
            held: Default::default(),
            position_m,
            velocity_m_s: SliderVector::zeros(),
            force_n: SliderVector::zeros(),
            flags: [AxisFlags::default(); AXES],
            strokes: std::array::from_fn(|i| platform.sliders[i].stroke_m),
        };
        axes.hold_measured();
        Ok(axes)
    }

    fn hold_measured(&mut self) {
        self.held = std::array::from_fn(|i| AxisCommand {
            position_m: self.position_m[i],
            ..Default::default()
        });
    }

    /// The backend's name.
    pub fn name(&self) -> &'static str {
        self.name
    }

    /// The lifecycle state.
    pub fn lifecycle(&self) -> Lifecycle {
        self.lifecycle.state()
    }

    /// The lifecycle machine, for the transitions that need nothing else.
    pub fn machine(&mut self) -> &mut LifecycleMachine {
        &mut self.lifecycle
    }

    /// Powers up holding the measured positions.
    pub fn enable(&mut self) -> Result<(), BackendError> {
        self.lifecycle.enable()?;
        self.hold_measured();
        Ok(())
    }

    /// The last sampled state.
    pub fn read(&self) -> Result<AxisStates, BackendError> {
        self.lifecycle.check_read()?;
        Ok(std::array::from_fn(|i| AxisState {
            position_m: self.position_m[i],
            velocity_m_s: self.velocity_m_s[i],
            force_n: self.force_n[i],
            flags: self.flags[i],
            // A simulated plant's state is always this cycle's.
            age_cycles: 0,
        }))
    }

    /// Refuses a write out of the active state or with a non-finite or out-of-stroke command.
    pub fn check_write(&self, commands: &AxisCommands) -> Result<(), BackendError> {
        self.lifecycle.check_write()?;
        check_commands(self.name, commands, &self.strokes)
    }

    /// The setpoint of axis `i` at `frac` (0 to 1) of the way from the held setpoints to
    /// `target`, as a CSP drive interpolates across the period.
    pub fn setpoint(&self, target: &AxisCommands, i: usize, frac: f64) -> AxisCommand {
        let (a, b) = (&self.held[i], &target[i]);
        AxisCommand {
            position_m: a.position_m + (b.position_m - a.position_m) * frac,
            velocity_m_s: a.velocity_m_s + (b.velocity_m_s - a.velocity_m_s) * frac,
            force_n: a.force_n + (b.force_n - a.force_n) * frac,
        }
    }

    /// Ends a period that reached `target` with the servo `flags` gathered over its steps:
    /// marks the limit switches from the sampled positions and refuses a period that hit one.
    pub fn finish_period(
        &mut self,
        target: &AxisCommands,
        mut flags: [AxisFlags; AXES],
    ) -> Result<(), String> {
        for (i, f) in flags.iter_mut().enumerate() {
            let [lo, hi] = self.strokes[i];
            f.at_limit = self.position_m[i] <= lo || self.position_m[i] >= hi;
        }
        self.flags = flags;
        self.held = *target;
        match flags.iter().position(|f| f.at_limit) {
            Some(i) => Err(format!(
                "slider {} reached its limit switch at {:.6} m",
                i + 1,
                self.position_m[i]
            )),
            None => Ok(()),
        }
    }

    /// Faults the lifecycle and says why.
    pub fn fault(&mut self, reason: String) -> BackendError {
        self.lifecycle.fault();
        BackendError::Fault {
            backend: self.name.into(),
            reason,
        }
    }
}
