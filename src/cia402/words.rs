//! The CiA 402 controlword (0x6040) and statusword (0x6041), and the drive states they encode.

use serde::Serialize;

/// The states of the CiA 402 power drive state machine.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum DriveState {
    /// Initialising; the drive moves on by itself.
    NotReadyToSwitchOn,
    /// Power stage off, high voltage may be off.
    SwitchOnDisabled,
    /// High voltage may be applied; power stage off.
    ReadyToSwitchOn,
    /// Power stage on, no torque.
    SwitchedOn,
    /// Torque on, following setpoints.
    OperationEnabled,
    /// Braking on the quick-stop ramp, then holding.
    QuickStopActive,
    /// Reacting to a fault (braking).
    FaultReactionActive,
    /// Faulted; power stage off until a fault reset.
    Fault,
}

/// Statusword bits.
pub mod status {
    /// Bit 0: ready to switch on.
    pub const READY_TO_SWITCH_ON: u16 = 1 << 0;
    /// Bit 1: switched on.
    pub const SWITCHED_ON: u16 = 1 << 1;
    /// Bit 2: operation enabled.
    pub const OPERATION_ENABLED: u16 = 1 << 2;
    /// Bit 3: fault.
    pub const FAULT: u16 = 1 << 3;
    /// Bit 4: voltage enabled.
    pub const VOLTAGE_ENABLED: u16 = 1 << 4;
    /// Bit 5: quick stop, active low (0 = quick stop in progress).
    pub const QUICK_STOP: u16 = 1 << 5;
    /// Bit 6: switch on disabled.
    pub const SWITCH_ON_DISABLED: u16 = 1 << 6;
    /// Bit 7: warning.
    pub const WARNING: u16 = 1 << 7;
    /// Bit 9: remote (the controlword is obeyed).
    pub const REMOTE: u16 = 1 << 9;
    /// Bit 10: target reached.
    pub const TARGET_REACHED: u16 = 1 << 10;
    /// Bit 11: internal limit active (a limit switch, a software position limit).
    pub const INTERNAL_LIMIT: u16 = 1 << 11;
    /// Bit 12 in CSP: the drive follows the target position.
    pub const CSP_FOLLOWING: u16 = 1 << 12;
    /// Bit 13 in CSP: following error.
    pub const CSP_FOLLOWING_ERROR: u16 = 1 << 13;
}

/// Controlword bits and the commands of the state machine.
pub mod control {
    /// Bit 0: switch on.
    pub const SWITCH_ON: u16 = 1 << 0;
    /// Bit 1: enable voltage.
    pub const ENABLE_VOLTAGE: u16 = 1 << 1;
    /// Bit 2: quick stop, active low (0 = quick stop).
    pub const QUICK_STOP: u16 = 1 << 2;
    /// Bit 3: enable operation.
    pub const ENABLE_OPERATION: u16 = 1 << 3;
    /// Bit 7: fault reset, on its rising edge.
    pub const FAULT_RESET: u16 = 1 << 7;

    /// Shutdown: to ready to switch on.
    pub const SHUTDOWN: u16 = ENABLE_VOLTAGE | QUICK_STOP;
    /// Switch on: to switched on.
    pub const SWITCH_ON_CMD: u16 = SWITCH_ON | ENABLE_VOLTAGE | QUICK_STOP;
    /// Enable operation: to operation enabled.
    pub const ENABLE_OPERATION_CMD: u16 =
        SWITCH_ON | ENABLE_VOLTAGE | QUICK_STOP | ENABLE_OPERATION;
    /// Disable operation: operation enabled to switched on.
    pub const DISABLE_OPERATION: u16 = SWITCH_ON_CMD;
    /// Disable voltage: to switch on disabled.
    pub const DISABLE_VOLTAGE: u16 = 0;
    /// Quick stop: operation enabled to quick stop active.
    pub const QUICK_STOP_CMD: u16 = ENABLE_VOLTAGE;
}

/// A controlword command, as the drive decodes it (fault reset aside).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Command {
    /// Shutdown.
    Shutdown,
    /// Switch on.
    SwitchOn,
    /// Enable operation.
    EnableOperation,
    /// Disable voltage.
    DisableVoltage,
    /// Quick stop.
    QuickStop,
}

/// Decodes the command bits of a controlword (bits 0-3; the table of CiA 402, with
/// "switch on" and "disable operation" sharing one pattern).
pub fn decode_command(cw: u16) -> Command {
    let ev = cw & control::ENABLE_VOLTAGE != 0;
    let qs = cw & control::QUICK_STOP != 0;
    let so = cw & control::SWITCH_ON != 0;
    let eo = cw & control::ENABLE_OPERATION != 0;
    match (ev, qs, so, eo) {
        (false, _, _, _) => Command::DisableVoltage,
        (true, false, _, _) => Command::QuickStop,
        (true, true, false, _) => Command::Shutdown,
        (true, true, true, false) => Command::SwitchOn,
        (true, true, true, true) => Command::EnableOperation,
    }
}

/// The drive state a statusword reports.
pub fn decode_state(sw: u16) -> DriveState {
    if sw & 0x4F == 0x00 {
        DriveState::NotReadyToSwitchOn
    } else if sw & 0x4F == 0x40 {
        DriveState::SwitchOnDisabled
    } else if sw & 0x6F == 0x21 {
        DriveState::ReadyToSwitchOn
    } else if sw & 0x6F == 0x23 {
        DriveState::SwitchedOn
    } else if sw & 0x6F == 0x27 {
        DriveState::OperationEnabled
    } else if sw & 0x6F == 0x07 {
        DriveState::QuickStopActive
    } else if sw & 0x4F == 0x0F {
        DriveState::FaultReactionActive
    } else if sw & 0x4F == 0x08 {
        DriveState::Fault
    } else {
        // Patterns the standard leaves undefined are treated as the safe reading.
        DriveState::Fault
    }
}

/// The state bits of a statusword for `state` (without the other flags), as a drive sets them.
pub fn encode_state(state: DriveState) -> u16 {
    match state {
        DriveState::NotReadyToSwitchOn => 0x00,
        DriveState::SwitchOnDisabled => 0x40,
        DriveState::ReadyToSwitchOn => 0x21,
        DriveState::SwitchedOn => 0x23,
        DriveState::OperationEnabled => 0x27,
        DriveState::QuickStopActive => 0x07,
        DriveState::FaultReactionActive => 0x0F,
        DriveState::Fault => 0x08,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_state_round_trips_with_other_bits_set() {
        use DriveState::*;
        for s in [
            NotReadyToSwitchOn,
            SwitchOnDisabled,
            ReadyToSwitchOn,
            SwitchedOn,
            OperationEnabled,
            QuickStopActive,
            FaultReactionActive,
            Fault,
        ] {
            // Voltage enabled, remote and target reached do not change the state.
            let sw =
                encode_state(s) | status::VOLTAGE_ENABLED | status::REMOTE | status::TARGET_REACHED;
            assert_eq!(decode_state(sw), s, "{sw:#06x}");
        }
    }

    #[test]
    fn commands_decode_as_in_the_standard_table() {
        assert_eq!(decode_command(0x0006), Command::Shutdown);
        assert_eq!(decode_command(0x0007), Command::SwitchOn);
        assert_eq!(decode_command(0x000F), Command::EnableOperation);
        assert_eq!(decode_command(0x0000), Command::DisableVoltage);
        assert_eq!(decode_command(0x0002), Command::QuickStop);
        assert_eq!(decode_command(0x008F), Command::EnableOperation);
    }
}
