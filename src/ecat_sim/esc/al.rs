//! The application layer's state machine of an emulated SubDevice: the transitions a master
//! requests through AL control, the checks a drive makes before it takes one, the AL status
//! codes it refuses with, and the sync manager watchdog that takes it out of OP.

use std::time::Instant;

use super::{rd32, reg, Esc, MIN_CYCLE_NS, SM_WATCHDOG};
use crate::cia402::{objects, PdoEntry, PdoMapping};
use crate::ecat_sim::sii::SM;

/// AL status codes (ETG.1000.6 Table 11) the emulator reports.
pub mod al_code {
    /// Invalid requested state change.
    pub const INVALID_CHANGE: u16 = 0x0011;
    /// Unknown requested state.
    pub const UNKNOWN_STATE: u16 = 0x0012;
    /// Invalid mailbox configuration (PRE-OP).
    pub const MAILBOX: u16 = 0x0016;
    /// Synchronisation error.
    pub const SYNC: u16 = 0x001A;
    /// Sync manager watchdog.
    pub const SM_WATCHDOG: u16 = 0x001B;
    /// Invalid output configuration.
    pub const OUTPUTS: u16 = 0x001D;
    /// Invalid input configuration.
    pub const INPUTS: u16 = 0x001E;
    /// Invalid DC SYNC configuration.
    pub const DC_SYNC: u16 = 0x0030;
}

/// AL states.
pub mod state {
    /// INIT.
    pub const INIT: u8 = 1;
    /// PRE-OP.
    pub const PRE_OP: u8 = 2;
    /// SAFE-OP.
    pub const SAFE_OP: u8 = 4;
    /// OP.
    pub const OP: u8 = 8;
}

impl Esc {
    pub(super) fn refuse(&mut self, code: u16) {
        self.error = true;
        self.code = code;
    }

    pub(super) fn al_request(&mut self, v: u16) {
        let target = (v & 0x0F) as u8;
        if v & 0x10 != 0 {
            self.error = false;
            self.code = 0;
        } else if self.error {
            // An error must be acknowledged before the state can change.
            return;
        }
        if target == self.state {
            return;
        }
        use state::*;
        match (self.state, target) {
            (_, INIT) => {
                self.state = INIT;
                self.leave_op();
                self.mapping = None;
                self.replies.clear();
                self.sm1_full = false;
            }
            (INIT, PRE_OP) => match self.check_mailbox() {
                Ok(()) => self.state = PRE_OP,
                Err(c) => self.refuse(c),
            },
            (PRE_OP, SAFE_OP) => match self.enter_safe_op() {
                Ok(()) => self.state = SAFE_OP,
                Err(c) => self.refuse(c),
            },
            (SAFE_OP, OP) => match self.faults.refuse_op {
                Some(c) => self.refuse(c),
                None => {
                    self.state = OP;
                    self.last_outputs = Some(Instant::now());
                }
            },
            (OP | SAFE_OP, PRE_OP) | (OP, SAFE_OP) => {
                self.leave_op();
                self.state = target;
            }
            // BOOT (3) is not supported; the rest skip a state.
            (_, 3 | PRE_OP | SAFE_OP | OP) => self.refuse(al_code::INVALID_CHANGE),
            _ => self.refuse(al_code::UNKNOWN_STATE),
        }
    }

    pub(super) fn check_mailbox(&self) -> Result<(), u16> {
        for k in 0..2u16 {
            let (start, len, control, on) = self.sm(k);
            let want = SM[usize::from(k)];
            if !on
                || start != want.start
                || len != want.length
                || control & 0x0F != want.control & 0x0F
            {
                return Err(al_code::MAILBOX);
            }
        }
        Ok(())
    }

    /// The PDO mapping and the process-data sync managers must agree; the DC configuration
    /// must be one the drive can run.
    pub(super) fn enter_safe_op(&mut self) -> Result<(), u16> {
        if let Some(c) = self.faults.refuse_safe_op {
            return Err(c);
        }
        let entries = |assign| -> Vec<PdoEntry> {
            self.od
                .assigned(assign)
                .into_iter()
                .map(|(index, sub, bits)| PdoEntry { index, sub, bits })
                .collect()
        };
        let mapping = PdoMapping {
            rx: entries(objects::SM2_ASSIGN),
            tx: entries(objects::SM3_ASSIGN),
        };
        for (k, bytes, code) in [
            (2u16, mapping.rx_len(), al_code::OUTPUTS),
            (3, mapping.tx_len(), al_code::INPUTS),
        ] {
            let (start, len, _, on) = self.sm(k);
            if start != SM[usize::from(k)].start || usize::from(len) != bytes || (bytes > 0 && !on)
            {
                return Err(code);
            }
        }
        if mapping.validate().is_err() {
            return Err(al_code::OUTPUTS);
        }
        let activation = self.mem[usize::from(reg::DC_ACTIVATION)];
        let cycle = rd32(&self.mem, reg::DC_SYNC0_CYCLE);
        let sync0 = activation & 0x03 == 0x03;
        if activation & 0x02 != 0 && (!sync0 || cycle < MIN_CYCLE_NS) {
            return Err(al_code::DC_SYNC);
        }
        // 0x1C32/0x1C33: the sync mode the drive now runs in (2: DC SYNC0, 1: SM-synchronous)
        // and its cycle time.
        for sm in [0x1C32u16, 0x1C33] {
            self.od
                .set_local(sm, 1, &(if sync0 { 2u16 } else { 1 }).to_le_bytes());
            self.od.set_local(sm, 2, &cycle.to_le_bytes());
        }
        let inputs = self.drive.inputs();
        self.write_inputs(&mapping, &inputs);
        self.mapping = Some(mapping);
        Ok(())
    }

    /// Leaving OP, the drive no longer has valid outputs: it brakes on its quick-stop ramp.
    pub(super) fn leave_op(&mut self) {
        if self.state == state::OP {
            self.step(Some(0x0002));
        }
    }

    /// The sync manager watchdog: in OP, outputs must keep coming.
    pub(super) fn watchdog(&mut self) {
        if self.state != state::OP {
            return;
        }
        if self.last_outputs.is_some_and(|t| t.elapsed() > SM_WATCHDOG) {
            self.leave_op();
            self.state = state::SAFE_OP;
            self.refuse(al_code::SM_WATCHDOG);
        }
    }
}
