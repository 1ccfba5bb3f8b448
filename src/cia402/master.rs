//! The master's side of one drive: which controlword takes it from the state its statusword
//! reports towards the state wanted, with a timeout on every transition.

use super::words::{control, decode_state, DriveState};

/// Where the master wants a drive.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Target {
    /// Switch on disabled: no torque.
    Disabled,
    /// Operation enabled: following setpoints.
    Enabled,
    /// Quick stop active: braked on the quick-stop ramp, holding.
    QuickStop,
    /// Out of fault (by rising edges of the fault-reset bit) into switch on disabled.
    ResetFault,
}

/// Errors of driving the state machine.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum Cia402Error {
    /// The drive stayed in one state too long on the way to the target.
    #[error("drive stayed in {state:?} for {cycles} cycles on the way to {target:?}")]
    Timeout {
        /// The state it stuck in.
        state: DriveState,
        /// Where it was going.
        target: Target,
        /// Cycles waited.
        cycles: u32,
    },
    /// The drive faulted while it was to be enabled or stopped.
    #[error("drive fault (state {state:?}) on the way to {target:?}")]
    Fault {
        /// Fault or fault reaction active.
        state: DriveState,
        /// Where it was going.
        target: Target,
    },
}

/// The master-side state machine of one drive.
#[derive(Debug, Clone)]
pub struct AxisDriver {
    target: Target,
    state: Option<DriveState>,
    waited: u32,
    timeout_cycles: u32,
    reset_high: bool,
}

impl AxisDriver {
    /// A driver that gives every transition `timeout_cycles` exchanges.
    pub fn new(timeout_cycles: u32) -> Self {
        Self {
            target: Target::Disabled,
            state: None,
            waited: 0,
            timeout_cycles: timeout_cycles.max(1),
            reset_high: false,
        }
    }

    /// Sets where the drive should go; the timeout restarts.
    pub fn set_target(&mut self, target: Target) {
        if target != self.target {
            self.target = target;
            self.waited = 0;
        }
    }

    /// The exchanges every transition is given.
    pub fn timeout_cycles(&self) -> u32 {
        self.timeout_cycles
    }

    /// The target.
    pub fn target(&self) -> Target {
        self.target
    }

    /// The state of the last statusword seen.
    pub fn state(&self) -> Option<DriveState> {
        self.state
    }

    /// Whether the last statusword showed the target state.
    pub fn reached(&self) -> bool {
        self.state.is_some_and(|s| reaches(s, self.target))
    }

    /// Takes this cycle's statusword and returns the controlword to send.
    pub fn step(&mut self, statusword: u16) -> Result<u16, Cia402Error> {
        use DriveState::*;
        let state = decode_state(statusword);
        if self.state != Some(state) {
            self.state = Some(state);
            self.waited = 0;
        }
        let t = self.target;
        if reaches(state, t) {
            self.waited = 0;
            self.reset_high = false;
            return Ok(hold_word(t));
        }
        self.waited += 1;
        if self.waited > self.timeout_cycles {
            return Err(Cia402Error::Timeout {
                state,
                target: t,
                cycles: self.waited - 1,
            });
        }
        Ok(match (state, t) {
            (Fault, Target::ResetFault) => {
                // A rising edge every other cycle: the drive needs the bit low first.
                self.reset_high = !self.reset_high;
                if self.reset_high {
                    control::FAULT_RESET
                } else {
                    control::DISABLE_VOLTAGE
                }
            }
            (FaultReactionActive, Target::ResetFault) | (NotReadyToSwitchOn, _) => {
                control::DISABLE_VOLTAGE
            }
            (Fault | FaultReactionActive, _) => {
                return Err(Cia402Error::Fault { state, target: t })
            }
            (SwitchOnDisabled, Target::Enabled) => control::SHUTDOWN,
            (ReadyToSwitchOn, Target::Enabled) => control::SWITCH_ON_CMD,
            (SwitchedOn, Target::Enabled) => control::ENABLE_OPERATION_CMD,
            // Leaving operation enabled goes through switched on, so the drive brakes on its
            // disable-operation ramp instead of dropping torque at speed.
            (OperationEnabled, Target::Disabled | Target::ResetFault) => control::DISABLE_OPERATION,
            (OperationEnabled, Target::QuickStop) => control::QUICK_STOP_CMD,
            // Quick stop is only reachable from operation enabled; elsewhere the drive has no
            // torque to stop with, so the safe state is switch on disabled.
            (_, Target::QuickStop) => control::DISABLE_VOLTAGE,
            _ => control::DISABLE_VOLTAGE,
        })
    }
}

fn reaches(s: DriveState, t: Target) -> bool {
    use DriveState::*;
    match t {
        Target::Enabled => s == OperationEnabled,
        Target::Disabled | Target::ResetFault => s == SwitchOnDisabled,
        // A drive whose quick-stop option code ends in switch on disabled has stopped too.
        Target::QuickStop => matches!(s, QuickStopActive | SwitchOnDisabled),
    }
}

fn hold_word(t: Target) -> u16 {
    match t {
        Target::Enabled => control::ENABLE_OPERATION_CMD,
        Target::Disabled | Target::ResetFault => control::DISABLE_VOLTAGE,
        Target::QuickStop => control::QUICK_STOP_CMD,
    }
}
