//! One emulated EtherCAT SubDevice: the ESC's register file and process RAM, its AL state
//! machine with the checks a real application layer makes, the SII interface, sync managers
//! with mailbox semantics, FMMUs, distributed clocks, and the CiA 402 drive behind it.
//!
//! Memory is the ESC's 64 KiB address space (registers below 0x1000, RAM above). Computed
//! registers (AL status, SII status, sync manager status, system time) are refreshed before a
//! read; writes to registers with side effects (AL control, SII control, the DC latch, the
//! mailbox buffer) act after the bytes are stored.

use std::collections::VecDeque;
use std::time::{Duration, Instant};

mod al;
mod pdi;

pub use al::{al_code, state};

use super::coe::SdoServer;
use super::frame::{Access, Command, Datagram, SubDevice};
use super::od::{Identity, ObjectDictionary};
use super::sii::{self, SiiContents, SiiPdo};
use crate::cia402::{objects, EmulatedDrive, PdoMapping};

/// Register addresses.
pub mod reg {
    /// ESC type.
    pub const TYPE: u16 = 0x0000;
    /// Supported features.
    pub const FEATURES: u16 = 0x0008;
    /// Configured station address.
    pub const STATION: u16 = 0x0010;
    /// Station alias.
    pub const ALIAS: u16 = 0x0012;
    /// DL status.
    pub const DL_STATUS: u16 = 0x0110;
    /// AL control.
    pub const AL_CONTROL: u16 = 0x0120;
    /// AL status.
    pub const AL_STATUS: u16 = 0x0130;
    /// AL status code.
    pub const AL_CODE: u16 = 0x0134;
    /// SII control/status.
    pub const SII_CONTROL: u16 = 0x0502;
    /// SII address.
    pub const SII_ADDRESS: u16 = 0x0504;
    /// SII data.
    pub const SII_DATA: u16 = 0x0508;
    /// FMMU 0.
    pub const FMMU: u16 = 0x0600;
    /// Sync manager 0.
    pub const SM: u16 = 0x0800;
    /// DC receive times (port 0 to 3, u32 each); a write latches them.
    pub const DC_RECEIVE: u16 = 0x0900;
    /// DC system time (u64).
    pub const DC_SYSTEM_TIME: u16 = 0x0910;
    /// DC receive time at the processing unit (u64).
    pub const DC_RECEIVE_PU: u16 = 0x0918;
    /// DC system time offset (i64).
    pub const DC_OFFSET: u16 = 0x0920;
    /// DC system time delay (u32).
    pub const DC_DELAY: u16 = 0x0928;
    /// DC activation (bit 0 cyclic unit, bit 1 SYNC0, bit 2 SYNC1).
    pub const DC_ACTIVATION: u16 = 0x0981;
    /// SYNC0 start time (u64).
    pub const DC_SYNC0_START: u16 = 0x0990;
    /// SYNC0 cycle time (u32, ns).
    pub const DC_SYNC0_CYCLE: u16 = 0x09A0;
}

/// The ESC's supported features: DC, 64-bit DC, enhanced DC sync activation.
pub const FEATURES: u16 = 0x010C;
/// Propagation delay of one SubDevice and its cable, each way (ns).
pub const HOP_NS: u64 = 100;
/// The sync manager watchdog: OP falls back to SAFE-OP when no outputs came for this long
/// (the ESC default, 1000 x 100 us).
pub const SM_WATCHDOG: Duration = Duration::from_millis(100);
/// The shortest SYNC0 cycle the drive accepts (ns), 0x1C32:5.
pub const MIN_CYCLE_NS: u32 = 125_000;

/// Faults a test can set on one SubDevice.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct EscFaults {
    /// Refuse PRE-OP -> SAFE-OP with this AL status code.
    pub refuse_safe_op: Option<u16>,
    /// Refuse SAFE-OP -> OP with this AL status code.
    pub refuse_op: Option<u16>,
    /// Take no part in logical (process data) datagrams: the working counter comes up short.
    pub ignore_process_data: bool,
}

/// When the drive's inputs are taken, relative to the frame that brings its outputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum InputLatch {
    /// The drive runs its cycle as the frame passes, and the same frame carries the inputs
    /// after it: the timing of `--backend emulated` and the simulated plants (a write, then
    /// the state at the end of that cycle), so that the runs compare.
    #[default]
    SameFrame,
    /// The frame carries the inputs latched before its outputs are applied, as a real drive
    /// synchronised to SYNC0 does: the feedback is one cycle older.
    PreviousCycle,
}

/// How an emulated SubDevice is built.
#[derive(Debug, Clone)]
pub struct EscConfig {
    /// Identity (SII and 0x1018).
    pub identity: Identity,
    /// Name (SII string, 0x1008).
    pub name: String,
    /// Whether the drive has 0x60FD digital inputs.
    pub digital_inputs: bool,
    /// Whether distributed clocks are supported.
    pub dc: bool,
    /// Whether a mapping with entries it cannot take is shortened instead of refused.
    pub lenient_mapping: bool,
    /// The drive.
    pub drive: EmulatedDrive,
    /// When its inputs are latched.
    pub latch: InputLatch,
}

/// One SubDevice.
pub struct Esc {
    mem: Vec<u8>,
    sii: Vec<u16>,
    state: u8,
    error: bool,
    code: u16,
    od: ObjectDictionary,
    sdo: SdoServer,
    replies: VecDeque<Vec<u8>>,
    sm1_full: bool,
    drive: EmulatedDrive,
    mapping: Option<PdoMapping>,
    latch: InputLatch,
    clock_base_ns: u64,
    position: usize,
    after: usize,
    last: bool,
    last_outputs: Option<Instant>,
    /// Faults to act out.
    pub faults: EscFaults,
    /// Process-data exchanges the drive ran.
    pub cycles: u64,
}

fn rd16(m: &[u8], a: u16) -> u16 {
    let a = usize::from(a);
    u16::from_le_bytes([m[a], m[a + 1]])
}

fn rd32(m: &[u8], a: u16) -> u32 {
    let a = usize::from(a);
    u32::from_le_bytes([m[a], m[a + 1], m[a + 2], m[a + 3]])
}

fn rd64(m: &[u8], a: u16) -> u64 {
    u64::from(rd32(m, a)) | (u64::from(rd32(m, a + 4)) << 32)
}

/// Overlap of `[a, a + n)` with `[b, b + m)` (u32 addresses), as (start, len).
fn overlap(a: u32, n: u32, b: u32, m: u32) -> Option<(u32, u32)> {
    let s = a.max(b);
    let e = (a + n).min(b + m);
    (e > s).then(|| (s, e - s))
}

impl Esc {
    /// A SubDevice built from `config`, at `position` of a chain of `len`.
    pub fn new(config: EscConfig, position: usize, len: usize) -> Self {
        let mut od =
            ObjectDictionary::cia402_drive(config.identity, &config.name, config.digital_inputs);
        od.lenient_mapping = config.lenient_mapping;
        let tx = vec![SiiPdo {
            index: objects::TXPDO_MAPPING,
            sm: 3,
            entries: od.assigned(objects::SM3_ASSIGN),
        }];
        let rx = vec![SiiPdo {
            index: objects::RXPDO_MAPPING,
            sm: 2,
            entries: od.assigned(objects::SM2_ASSIGN),
        }];
        let sii = sii::image(&SiiContents {
            identity: config.identity,
            alias: 0,
            name: config.name.clone(),
            description: format!("{} (sp120 emulated CiA 402 drive)", config.name),
            coe: true,
            tx,
            rx,
        });
        let mut e = Self {
            mem: vec![0; 0x10000],
            sii,
            state: state::INIT,
            error: false,
            code: 0,
            od,
            sdo: SdoServer::default(),
            replies: VecDeque::new(),
            sm1_full: false,
            drive: config.drive,
            mapping: None,
            latch: config.latch,
            // Each ESC's local clock starts somewhere else, as after power-on.
            clock_base_ns: (position as u64 + 1) * 1_000_000_007,
            position,
            after: len.saturating_sub(position + 1),
            last: position + 1 >= len,
            last_outputs: None,
            faults: EscFaults::default(),
            cycles: 0,
        };
        // ESC information: type, revision, build, 8 FMMUs, 8 SMs, 8 KiB RAM, ports 0/1 MII.
        e.mem[0..8].copy_from_slice(&[0x98, 0x01, 0x01, 0x00, 8, 8, 8, 0x0F]);
        let features = if config.dc { FEATURES } else { 0 };
        e.mem[8..10].copy_from_slice(&features.to_le_bytes());
        e
    }

    /// The AL state (1, 2, 4, 8), whether the error flag is set, and the AL status code.
    pub fn al_status(&self) -> (u8, bool, u16) {
        (self.state, self.error, self.code)
    }

    /// The drive.
    pub fn drive(&self) -> &EmulatedDrive {
        &self.drive
    }

    /// The drive, to inject faults.
    pub fn drive_mut(&mut self) -> &mut EmulatedDrive {
        &mut self.drive
    }

    /// The object dictionary.
    pub fn od(&self) -> &ObjectDictionary {
        &self.od
    }

    /// SDO requests served and aborts sent.
    pub fn sdo_counts(&self) -> (u64, u64) {
        self.sdo.counts
    }

    fn local_ns(&self, t: u64) -> u64 {
        t + self.clock_base_ns + self.position as u64 * HOP_NS
    }

    fn system_ns(&self, t: u64) -> u64 {
        let offset = rd64(&self.mem, reg::DC_OFFSET) as i64;
        let delay = u64::from(rd32(&self.mem, reg::DC_DELAY));
        self.local_ns(t)
            .wrapping_add_signed(offset)
            .wrapping_sub(delay)
    }

    fn sm(&self, k: u16) -> (u16, u16, u8, bool) {
        let a = reg::SM + 8 * k;
        let m = &self.mem;
        (
            rd16(m, a),
            rd16(m, a + 2),
            m[usize::from(a + 4)],
            m[usize::from(a + 6)] & 1 != 0,
        )
    }

    /// Fills the computed registers at time `t`.
    fn refresh(&mut self, t: u64) {
        let dl: u16 = 0x0003 | 0x0010 | 0x0200 | if self.last { 0x0400 } else { 0x0820 };
        self.put(reg::DL_STATUS, &dl.to_le_bytes());
        let al = u16::from(self.state) | if self.error { 0x10 } else { 0 };
        self.put(reg::AL_STATUS, &al.to_le_bytes());
        self.put(reg::AL_CODE, &self.code.to_le_bytes());
        let sys = self.system_ns(t);
        self.put(reg::DC_SYSTEM_TIME, &sys.to_le_bytes());
        // Sync manager status: SM0 (to the SubDevice) is always empty, it is read at once;
        // SM1 is full while a reply waits.
        for k in 0..8u16 {
            let full = k == 1 && self.sm1_full;
            self.mem[usize::from(reg::SM + 8 * k + 5)] = if full { 0x08 } else { 0 };
        }
    }

    fn put(&mut self, a: u16, bytes: &[u8]) {
        let a = usize::from(a);
        self.mem[a..a + bytes.len()].copy_from_slice(bytes);
    }

    /// Reads `out.len()` bytes at `ado`; false when the ESC refuses (an empty mailbox).
    fn read(&mut self, ado: u16, out: &mut [u8], t: u64) -> bool {
        self.refresh(t);
        let n = out.len() as u32;
        let (start, len, _, on) = self.sm(1);
        let in_mailbox =
            on && overlap(u32::from(ado), n, u32::from(start), u32::from(len)).is_some();
        if in_mailbox && !self.sm1_full {
            return false;
        }
        for (i, b) in out.iter_mut().enumerate() {
            *b = self.mem[(usize::from(ado) + i) & 0xFFFF];
        }
        if in_mailbox && u32::from(ado) + n >= u32::from(start) + u32::from(len) {
            self.sm1_full = false;
            self.next_reply();
        }
        true
    }

    fn next_reply(&mut self) {
        if self.sm1_full {
            return;
        }
        if let Some(r) = self.replies.pop_front() {
            let (start, len, _, _) = self.sm(1);
            let s = usize::from(start);
            let n = usize::from(len).min(r.len());
            self.mem[s..s + usize::from(len)].fill(0);
            self.mem[s..s + n].copy_from_slice(&r[..n]);
            self.sm1_full = true;
        }
    }

    /// Writes `data` at `ado`; false when the ESC refuses (a write to the read mailbox).
    fn write(&mut self, ado: u16, data: &[u8], t: u64) -> bool {
        let n = data.len() as u32;
        let a = u32::from(ado);
        let (s1, l1, _, on1) = self.sm(1);
        if on1 && overlap(a, n, u32::from(s1), u32::from(l1)).is_some() {
            return false;
        }
        let writable = |r: u32| -> bool {
            // Read-only registers: ESC information, DL status, AL status and code, SII
            // status bits are taken as a command, DC receive times and local time.
            !((r < 0x0010)
                || (0x0110..0x0112).contains(&r)
                || (0x0130..0x0136).contains(&r)
                || (0x0900..0x0910).contains(&r)
                || (0x0918..0x0920).contains(&r))
        };
        for (i, b) in data.iter().enumerate() {
            let r = (a + i as u32) & 0xFFFF;
            if writable(r) {
                self.mem[r as usize] = *b;
            }
        }
        let touches = |r: u16, len: u32| overlap(a, n, u32::from(r), len).is_some();
        if touches(reg::AL_CONTROL, 2) {
            let v = rd16(&self.mem, reg::AL_CONTROL);
            self.al_request(v);
        }
        if touches(reg::SII_CONTROL, 2) && self.mem[usize::from(reg::SII_CONTROL) + 1] & 0x01 != 0 {
            self.sii_read();
        }
        if touches(reg::DC_RECEIVE, 4) && a == u32::from(reg::DC_RECEIVE) {
            self.latch(t);
        }
        let (s0, l0, _, on0) = self.sm(0);
        if on0 && l0 > 0 && touches(s0, u32::from(l0)) && a + n >= u32::from(s0) + u32::from(l0) {
            self.mailbox(s0, l0);
        }
        true
    }

    fn sii_read(&mut self) {
        let w = rd32(&self.mem, reg::SII_ADDRESS) as usize;
        let mut data = [0u8; 8];
        for k in 0..4 {
            let v = self.sii.get(w + k).copied().unwrap_or(0xFFFF);
            data[2 * k..2 * k + 2].copy_from_slice(&v.to_le_bytes());
        }
        self.put(reg::SII_DATA, &data);
        // Done at once: not busy, 8-byte reads (bit 6), the read command bit cleared.
        self.put(reg::SII_CONTROL, &0x0040u16.to_le_bytes());
    }

    /// A write to 0x0900 latches the receive times: port 0 as the frame enters, port 1 as it
    /// comes back from the rest of the chain; the processing unit's 64-bit local time.
    fn latch(&mut self, t: u64) {
        let p0 = self.local_ns(t);
        // Out to the end of the chain and back, past each later SubDevice twice.
        let back = 2 * HOP_NS * self.after as u64;
        let mut b = [0u8; 16];
        b[0..4].copy_from_slice(&(p0 as u32).to_le_bytes());
        if !self.last {
            b[4..8].copy_from_slice(&((p0 + back) as u32).to_le_bytes());
        }
        self.put(reg::DC_RECEIVE, &b);
        self.put(reg::DC_RECEIVE_PU, &(p0 + 10).to_le_bytes());
    }

    fn mailbox(&mut self, start: u16, len: u16) {
        let s = usize::from(start);
        let request = self.mem[s..s + usize::from(len)].to_vec();
        let capacity = usize::from(self.sm(1).1);
        let preop = self.state == state::PRE_OP;
        if let Some(r) = self.sdo.serve(&request, capacity, &mut self.od, preop) {
            self.replies.push_back(r);
            self.forward_parameters();
            self.next_reply();
        }
    }

    /// The drive takes its parameters from the dictionary.
    fn forward_parameters(&mut self) {
        for index in [
            objects::MODES_OF_OPERATION,
            objects::FOLLOWING_ERROR_WINDOW,
            objects::FOLLOWING_ERROR_TIMEOUT,
        ] {
            if let Ok(v) = self.od.read(index, 0) {
                let _ = self.drive.sdo_write(index, 0, &v);
            }
        }
    }
}

impl SubDevice for Esc {
    fn datagram(&mut self, d: &mut Datagram<'_>) -> u16 {
        self.watchdog();
        let me = rd16(&self.mem, reg::STATION);
        let t = d.time_ns;
        let (addressed, access) = match d.command {
            Command::Nop => return 0,
            Command::L(a) => return self.logical(d, a),
            Command::Ap(a) => (d.adp == 0, a),
            Command::Fp(a) => (d.adp == me, a),
            Command::B(a) => (true, a),
            Command::Armw => (
                true,
                if d.adp == 0 {
                    Access::Read
                } else {
                    Access::Write
                },
            ),
            Command::Frmw => (
                true,
                if d.adp == me {
                    Access::Read
                } else {
                    Access::Write
                },
            ),
        };
        if !addressed {
            return 0;
        }
        let broadcast = matches!(d.command, Command::B(_));
        match access {
            Access::Read => {
                let mut buf = vec![0u8; d.data.len()];
                if !self.read(d.ado, &mut buf, t) {
                    return 0;
                }
                if broadcast {
                    d.data.iter_mut().zip(&buf).for_each(|(x, y)| *x |= y);
                } else {
                    d.data.copy_from_slice(&buf);
                }
                1
            }
            Access::Write => u16::from(self.write(d.ado, d.data, t)),
            Access::ReadWrite => {
                let mut old = vec![0u8; d.data.len()];
                let r = self.read(d.ado, &mut old, t);
                let new = d.data.to_vec();
                let w = self.write(d.ado, &new, t);
                if broadcast {
                    d.data.iter_mut().zip(&old).for_each(|(x, y)| *x |= y);
                } else if r {
                    d.data.copy_from_slice(&old);
                }
                u16::from(r) + 2 * u16::from(w)
            }
        }
    }
}
