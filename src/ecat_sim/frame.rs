//! The EtherCAT frame as it passes a chain of SubDevices: the Ethernet header, the EtherCAT
//! header and the datagrams, each handed to every SubDevice in bus order, with the
//! address-increment and working-counter rules of ETG.1000.4 (5.4).

pub use crate::rawsock::ETHERTYPE;

/// Ethernet (14) plus EtherCAT (2) header bytes.
const HEADERS: usize = 16;
/// A datagram's header (10) and working counter (2).
const DATAGRAM_OVERHEAD: usize = 12;

/// The datagram commands (ETG.1000.4 Table 12).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Command {
    /// No operation.
    Nop,
    /// Auto-increment physical read / write / read-write.
    Ap(Access),
    /// Configured-address physical read / write / read-write.
    Fp(Access),
    /// Broadcast read / write / read-write.
    B(Access),
    /// Logical read / write / read-write, through the FMMUs.
    L(Access),
    /// Auto-increment read, multiple write: the addressed SubDevice reads, all after it write.
    Armw,
    /// Configured-address read, multiple write.
    Frmw,
}

/// What a command does to memory.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Access {
    /// The frame takes the memory's contents (OR-ed, for broadcasts).
    Read,
    /// The memory takes the frame's contents.
    Write,
    /// Both: the old contents go back in the frame.
    ReadWrite,
}

impl Command {
    /// The command of a code, `None` for a reserved one.
    pub fn from_code(code: u8) -> Option<Self> {
        use Access::*;
        Some(match code {
            0 => Self::Nop,
            1 => Self::Ap(Read),
            2 => Self::Ap(Write),
            3 => Self::Ap(ReadWrite),
            4 => Self::Fp(Read),
            5 => Self::Fp(Write),
            6 => Self::Fp(ReadWrite),
            7 => Self::B(Read),
            8 => Self::B(Write),
            9 => Self::B(ReadWrite),
            10 => Self::L(Read),
            11 => Self::L(Write),
            12 => Self::L(ReadWrite),
            13 => Self::Armw,
            14 => Self::Frmw,
            _ => return None,
        })
    }
}

/// One datagram as a SubDevice sees it.
#[derive(Debug)]
pub struct Datagram<'a> {
    /// The command.
    pub command: Command,
    /// ADP (position or station address) for physical commands.
    pub adp: u16,
    /// ADO (the register or memory offset) for physical commands.
    pub ado: u16,
    /// The logical address for logical commands.
    pub logical: u32,
    /// The data, as it is at this SubDevice.
    pub data: &'a mut [u8],
    /// The working counter so far.
    pub wkc: u16,
    /// When the frame passes (ns of the host's monotonic clock): what the SubDevices' clocks
    /// latch.
    pub time_ns: u64,
}

/// What a SubDevice on the chain does with a datagram.
pub trait SubDevice {
    /// Handles `d` (its address fields as they arrive here); returns the working-counter
    /// increment. The chain applies the auto-increment afterwards.
    fn datagram(&mut self, d: &mut Datagram<'_>) -> u16;
}

/// Why a frame was not processed (a real chain would drop it too).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FrameError {
    /// Not an EtherCAT frame.
    #[error("not an EtherCAT frame (EtherType {0:#06x})")]
    EtherType(u16),
    /// Shorter than its headers say.
    #[error("truncated: {0}")]
    Truncated(&'static str),
    /// An EtherCAT header of a type other than datagrams.
    #[error("EtherCAT header type {0} (only 1, datagrams, is handled)")]
    Type(u8),
}

/// Runs `frame` through `chain` in bus order, in place: every datagram's data and working
/// counter as the master will receive them, the source MAC's locally administered bit set
/// (what a SubDevice does to a frame it passes on; ethercrab drops a frame with its own MAC).
pub fn process(
    frame: &mut [u8],
    chain: &mut [&mut dyn SubDevice],
    time_ns: u64,
) -> Result<(), FrameError> {
    if frame.len() < HEADERS {
        return Err(FrameError::Truncated("headers"));
    }
    let ethertype = u16::from_be_bytes([frame[12], frame[13]]);
    if ethertype != ETHERTYPE {
        return Err(FrameError::EtherType(ethertype));
    }
    let header = u16::from_le_bytes([frame[14], frame[15]]);
    let (len, kind) = (usize::from(header & 0x07FF), (header >> 12) as u8);
    if kind != 1 {
        return Err(FrameError::Type(kind));
    }
    if frame.len() < HEADERS + len {
        return Err(FrameError::Truncated("EtherCAT length"));
    }
    let mut at = HEADERS;
    let end = HEADERS + len;
    loop {
        if at + DATAGRAM_OVERHEAD > end {
            return Err(FrameError::Truncated("datagram header"));
        }
        let flags = u16::from_le_bytes([frame[at + 6], frame[at + 7]]);
        let n = usize::from(flags & 0x07FF);
        if at + DATAGRAM_OVERHEAD + n > end {
            return Err(FrameError::Truncated("datagram data"));
        }
        let code = frame[at];
        let raw: [u8; 4] = [frame[at + 2], frame[at + 3], frame[at + 4], frame[at + 5]];
        let wkc_at = at + 10 + n;
        let mut wkc = u16::from_le_bytes([frame[wkc_at], frame[wkc_at + 1]]);
        if let Some(command) = Command::from_code(code) {
            let mut adp = u16::from_le_bytes([raw[0], raw[1]]);
            let ado = u16::from_le_bytes([raw[2], raw[3]]);
            let data = &mut frame[at + 10..at + 10 + n];
            for sd in chain.iter_mut() {
                let mut d = Datagram {
                    command,
                    adp,
                    ado,
                    logical: u32::from_le_bytes(raw),
                    data: &mut *data,
                    wkc,
                    time_ns,
                };
                wkc = wkc.wrapping_add(sd.datagram(&mut d));
                // Every SubDevice increments the position of auto-increment commands.
                if matches!(command, Command::Ap(_) | Command::Armw) {
                    adp = adp.wrapping_add(1);
                }
            }
            if matches!(command, Command::Ap(_) | Command::Armw) {
                frame[at + 2..at + 4].copy_from_slice(&adp.to_le_bytes());
            }
        }
        frame[wkc_at..wkc_at + 2].copy_from_slice(&wkc.to_le_bytes());
        at = wkc_at + 2;
        if flags & 0x8000 == 0 {
            break;
        }
    }
    frame[6] |= 0x02;
    Ok(())
}
