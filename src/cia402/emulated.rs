//! An in-process CiA 402 drive in CSP mode: a test double that speaks the same process data as
//! a real drive, so the master's state machine, the packing and the unit conversions are
//! exercised end to end without hardware.
//!
//! It has the power state machine with fault reset, a position loop (a critically damped
//! second-order loop of `bandwidth_hz`, acceleration-limited, on an axis of the given moving
//! mass; no gravity or cockpit load), its own following-error monitor (0x6065/0x6066), a quick
//! stop ramp, limit switches at the ends of the travel, and faults a test can inject.

use super::objects;
use super::pdo::{Inputs, PdoError, PdoMapping};
use super::words::{control, decode_command, encode_state, status, Command, DriveState};

/// A drive's refusal of an object access over the mailbox: the CiA 301 SDO abort.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("SDO abort {code:#010x} on object {index:#06x}:{sub}: {}", SdoAbort::meaning(*code))]
pub struct SdoAbort {
    /// The object.
    pub index: u16,
    /// Its subindex.
    pub sub: u8,
    /// The abort code (CiA 301, Table 22).
    pub code: u32,
}

impl SdoAbort {
    /// "Object does not exist in the object dictionary."
    pub const NO_OBJECT: u32 = 0x0602_0000;

    /// What the common abort codes mean.
    pub fn meaning(code: u32) -> &'static str {
        match code {
            0x0601_0000 => "unsupported access to an object",
            0x0601_0002 => "attempt to write a read-only object",
            Self::NO_OBJECT => "object does not exist in the object dictionary",
            0x0604_0041 => "object cannot be mapped to the PDO",
            0x0607_0010 => "data type does not match",
            0x0609_0011 => "subindex does not exist",
            0x0609_0030 => "value range of parameter exceeded",
            0x0800_0022 => "data cannot be transferred because of the present device state",
            _ => "see CiA 301",
        }
    }
}

/// Error code 0x603F of a following error (CiA 402: 0x8611).
pub const ERROR_FOLLOWING: u16 = 0x8611;
/// Error code of a limit switch, in the manufacturer-specific range (0xFF00-0xFFFF) as drives
/// differ here.
pub const ERROR_LIMIT_SWITCH: u16 = 0xFF01;
/// Error code of the over-current an injected fault-on-enable reports (CiA 402: 0x2310).
pub const ERROR_OVER_CURRENT: u16 = 0x2310;

/// Faults a test can inject.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InjectedFault {
    /// The next enable operation faults the drive (over-current).
    FaultOnEnable,
    /// The axis jams: it stops moving, so the following error grows until the drive faults.
    FollowingError,
    /// The next `n` frames in operation enabled are lost: outputs are not applied and inputs
    /// not refreshed.
    LostFrames(u32),
    /// The positive limit switch trips.
    LimitSwitch,
    /// The drive faults at once with this error code (0x603F), e.g. 0x2310 over-current.
    Fault(u16),
    /// The drive ignores the quick-stop command and stays in operation enabled (a drive whose
    /// quick stop is not configured, as one independent SubDevice simulator behaves).
    IgnoreQuickStop,
}

/// Parameters of an emulated drive.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EmulatedDriveParams {
    /// Bandwidth of the position loop (Hz).
    pub bandwidth_hz: f64,
    /// Acceleration limit of the loop (counts/s^2).
    pub max_accel_counts_s2: f64,
    /// Quick-stop deceleration (counts/s^2).
    pub quick_stop_decel_counts_s2: f64,
    /// Moving mass times counts per metre over the rated force: torque per mille per
    /// count/s^2 is `1000 * this`.
    pub rated_torque_per_accel: f64,
    /// Limit-switch positions `[negative, positive]` (counts).
    pub limits_counts: [f64; 2],
    /// Integration sub-steps per cycle.
    pub substeps: usize,
}

/// One emulated drive.
#[derive(Debug, Clone)]
pub struct EmulatedDrive {
    params: EmulatedDriveParams,
    state: DriveState,
    mode: i8,
    position: f64,
    velocity: f64,
    accel: f64,
    target: f64,
    last_cw: u16,
    error_code: u16,
    following_window: u32,
    following_timeout_ms: u16,
    following_over_s: f64,
    fault_on_enable: bool,
    jammed: bool,
    limit_tripped: bool,
    ignore_quick_stop: bool,
    lost_frames: u32,
    inputs: Inputs,
}

impl EmulatedDrive {
    /// A drive at rest at `start_counts`, in switch on disabled.
    pub fn new(params: EmulatedDriveParams, start_counts: i32) -> Self {
        let mut d = Self {
            params,
            state: DriveState::SwitchOnDisabled,
            mode: 0,
            position: f64::from(start_counts),
            velocity: 0.0,
            accel: 0.0,
            target: f64::from(start_counts),
            last_cw: 0,
            error_code: 0,
            following_window: u32::MAX,
            following_timeout_ms: 0,
            following_over_s: 0.0,
            fault_on_enable: false,
            jammed: false,
            limit_tripped: false,
            ignore_quick_stop: false,
            lost_frames: 0,
            inputs: Inputs::default(),
        };
        d.inputs = d.sample();
        d
    }

    /// Injects a fault.
    pub fn inject(&mut self, f: InjectedFault) {
        match f {
            InjectedFault::FaultOnEnable => self.fault_on_enable = true,
            InjectedFault::FollowingError => self.jammed = true,
            InjectedFault::LostFrames(n) => self.lost_frames += n,
            InjectedFault::LimitSwitch => self.limit_tripped = true,
            InjectedFault::Fault(code) => self.fault(code),
            InjectedFault::IgnoreQuickStop => self.ignore_quick_stop = true,
        }
    }

    /// What the drive last reported (its TxPDO objects).
    pub fn inputs(&self) -> Inputs {
        self.inputs
    }

    /// The drive's state.
    pub fn state(&self) -> DriveState {
        self.state
    }

    /// Writes an object over the mailbox (SDO download); values are little-endian.
    pub fn sdo_write(&mut self, index: u16, sub: u8, value: &[u8]) -> Result<(), SdoAbort> {
        let mut w = [0u8; 4];
        let n = value.len().min(4);
        w[..n].copy_from_slice(&value[..n]);
        let v = u32::from_le_bytes(w);
        match (index, sub) {
            (objects::MODES_OF_OPERATION, 0) => self.mode = v as u8 as i8,
            (objects::FOLLOWING_ERROR_WINDOW, 0) => self.following_window = v,
            (objects::FOLLOWING_ERROR_TIMEOUT, 0) => self.following_timeout_ms = v as u16,
            // The emulation takes its PDO mapping and interpolation period from the exchange and
            // always stops on its quick-stop ramp (option code 6); it accepts these writes.
            (objects::QUICK_STOP_OPTION | objects::INTERPOLATION_PERIOD, _)
            | (objects::SM2_ASSIGN | objects::SM3_ASSIGN, _)
            | (objects::RXPDO_MAPPING | objects::TXPDO_MAPPING, _) => {}
            _ => {
                return Err(SdoAbort {
                    index,
                    sub,
                    code: SdoAbort::NO_OBJECT,
                })
            }
        }
        Ok(())
    }

    /// One cycle: takes the RxPDO image, runs `period_s` of the drive, and fills the TxPDO
    /// image. Returns false (and changes nothing) when the frame is lost.
    pub fn exchange(
        &mut self,
        mapping: &PdoMapping,
        outputs: &[u8],
        inputs: &mut [u8],
        period_s: f64,
    ) -> Result<bool, PdoError> {
        let o = mapping.unpack_outputs(outputs)?;
        if self.lost_frames > 0 && self.state == DriveState::OperationEnabled {
            self.lost_frames -= 1;
            // The drive still moves on its last target; the master sees nothing new.
            self.advance(self.target, 0.0, period_s);
            return Ok(false);
        }
        if mapping
            .rx
            .iter()
            .any(|e| e.index == objects::MODES_OF_OPERATION)
        {
            self.mode = o.mode;
        }
        self.command(o.controlword);
        let from = self.target;
        let to = if self.state == DriveState::OperationEnabled {
            f64::from(o.target_position)
        } else {
            // Outside operation enabled the target follows the position, as drives do, so
            // enabling does not jump.
            self.position
        };
        let v_off = f64::from(o.velocity_offset);
        self.target = to;
        let n = self.params.substeps.max(1);
        let dt = period_s / n as f64;
        for s in 1..=n {
            let r = from + (to - from) * s as f64 / n as f64;
            let v_ref = (to - from) / period_s + v_off;
            self.advance(r, v_ref, dt);
        }
        self.monitor(period_s);
        self.inputs = self.sample();
        mapping.pack_inputs(&self.inputs, inputs)?;
        Ok(true)
    }

    fn fault(&mut self, code: u16) {
        if !matches!(
            self.state,
            DriveState::Fault | DriveState::FaultReactionActive
        ) {
            self.error_code = code;
            self.state = DriveState::FaultReactionActive;
        }
    }

    fn command(&mut self, cw: u16) {
        use DriveState::*;
        let rising_reset =
            cw & control::FAULT_RESET != 0 && self.last_cw & control::FAULT_RESET == 0;
        self.last_cw = cw;
        let cmd = decode_command(cw);
        self.state = match (self.state, cmd) {
            (Fault, _) if rising_reset => {
                self.error_code = 0;
                self.jammed = false;
                self.limit_tripped = false;
                self.following_over_s = 0.0;
                SwitchOnDisabled
            }
            (Fault | FaultReactionActive | NotReadyToSwitchOn, _) => self.state,
            (SwitchOnDisabled, Command::Shutdown) => ReadyToSwitchOn,
            (SwitchOnDisabled, _) => SwitchOnDisabled,
            (ReadyToSwitchOn, Command::SwitchOn) => SwitchedOn,
            (ReadyToSwitchOn, Command::EnableOperation) => SwitchedOn,
            (ReadyToSwitchOn, Command::Shutdown) => ReadyToSwitchOn,
            (ReadyToSwitchOn, _) => SwitchOnDisabled,
            (SwitchedOn, Command::EnableOperation) => {
                if self.fault_on_enable {
                    self.fault_on_enable = false;
                    self.fault(ERROR_OVER_CURRENT);
                    return;
                }
                OperationEnabled
            }
            (SwitchedOn, Command::SwitchOn) => SwitchedOn,
            (SwitchedOn, Command::Shutdown) => ReadyToSwitchOn,
            (SwitchedOn, _) => SwitchOnDisabled,
            (OperationEnabled, Command::EnableOperation) => OperationEnabled,
            (OperationEnabled, Command::SwitchOn) => SwitchedOn,
            (OperationEnabled, Command::Shutdown) => ReadyToSwitchOn,
            (OperationEnabled, Command::QuickStop) if self.ignore_quick_stop => OperationEnabled,
            (OperationEnabled, Command::QuickStop) => QuickStopActive,
            (OperationEnabled, Command::DisableVoltage) => SwitchOnDisabled,
            // Quick stop option code 6: brake on the quick-stop ramp and stay.
            (QuickStopActive, Command::DisableVoltage) => SwitchOnDisabled,
            (QuickStopActive, _) => QuickStopActive,
        };
    }

    /// Moves the axis for `dt`: following `r` in operation enabled, braking in quick stop and
    /// fault reaction, held by the brake otherwise.
    fn advance(&mut self, r: f64, v_ref: f64, dt: f64) {
        use DriveState::*;
        let p = &self.params;
        let a = match self.state {
            OperationEnabled if self.mode == objects::MODE_CSP && !self.jammed => {
                let wn = std::f64::consts::TAU * p.bandwidth_hz;
                (wn * wn * (r - self.position) + 2.0 * wn * (v_ref - self.velocity))
                    .clamp(-p.max_accel_counts_s2, p.max_accel_counts_s2)
            }
            QuickStopActive | FaultReactionActive if !self.jammed => {
                let stop = p.quick_stop_decel_counts_s2;
                (-self.velocity / dt).clamp(-stop, stop)
            }
            _ => {
                self.velocity = 0.0;
                self.accel = 0.0;
                return;
            }
        };
        self.accel = a;
        self.position += self.velocity * dt + 0.5 * a * dt * dt;
        self.velocity += a * dt;
    }

    fn monitor(&mut self, period_s: f64) {
        let [lo, hi] = self.params.limits_counts;
        if self.limit_tripped || self.position <= lo || self.position >= hi {
            self.limit_tripped = true;
            self.fault(ERROR_LIMIT_SWITCH);
        }
        if self.state == DriveState::OperationEnabled {
            if (self.target - self.position).abs() > f64::from(self.following_window) {
                self.following_over_s += period_s;
                if self.following_over_s * 1000.0 >= f64::from(self.following_timeout_ms) {
                    self.fault(ERROR_FOLLOWING);
                }
            } else {
                self.following_over_s = 0.0;
            }
        }
        if self.state == DriveState::FaultReactionActive && self.velocity.abs() < 1e-6 {
            self.velocity = 0.0;
            self.state = DriveState::Fault;
        }
    }

    fn sample(&self) -> Inputs {
        let mut sw = encode_state(self.state) | status::REMOTE;
        if !matches!(
            self.state,
            DriveState::SwitchOnDisabled | DriveState::NotReadyToSwitchOn
        ) {
            sw |= status::VOLTAGE_ENABLED;
        }
        if self.state == DriveState::OperationEnabled {
            sw |= status::CSP_FOLLOWING;
            if (self.target - self.position).abs() > f64::from(self.following_window) {
                sw |= status::CSP_FOLLOWING_ERROR;
            }
        }
        if self.limit_tripped {
            sw |= status::INTERNAL_LIMIT;
        }
        let torque = (1000.0 * self.params.rated_torque_per_accel * self.accel)
            .round()
            .clamp(f64::from(i16::MIN), f64::from(i16::MAX));
        Inputs {
            statusword: sw,
            position: self.position.round() as i32,
            velocity: self.velocity.round() as i32,
            torque: torque as i16,
            error_code: self.error_code,
            mode_display: self.mode,
            digital_inputs: if self.limit_tripped { 0b10 } else { 0 },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_unknown_object_is_refused_with_the_cia301_abort_naming_it() {
        let mut d = EmulatedDrive::new(
            EmulatedDriveParams {
                bandwidth_hz: 20.0,
                max_accel_counts_s2: 1e9,
                quick_stop_decel_counts_s2: 1e9,
                rated_torque_per_accel: 1e-6,
                limits_counts: [-1e6, 1e6],
                substeps: 4,
            },
            0,
        );
        let e = d.sdo_write(0x60FD, 0, &[0, 0, 0, 0]).unwrap_err();
        assert_eq!(
            e,
            SdoAbort {
                index: 0x60FD,
                sub: 0,
                code: SdoAbort::NO_OBJECT
            }
        );
        let text = e.to_string();
        assert!(
            text.contains("0x06020000") && text.contains("0x60fd:0"),
            "{text}"
        );
        assert!(text.contains("does not exist"), "{text}");
        d.sdo_write(objects::MODES_OF_OPERATION, 0, &[8]).unwrap();
    }
}
