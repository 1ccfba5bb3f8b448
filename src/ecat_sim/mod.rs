//! An EtherCAT SubDevice emulator: a chain of CiA 402 drives that answers an EtherCAT
//! MainDevice the way real ESCs and drives do, as a test fixture for the EtherCAT backend
//! (nothing in the `sp120` binary's default path uses it).
//!
//! It is an independent implementation of the SubDevice side of ETG.1000 (it shares no code
//! with the master; only the CiA 402 drive model and its process-data packing are the
//! project's own, [`crate::cia402`], so that its drives move like `--backend emulated`'s):
//!
//! - [`frame`]: the datagrams (APRD/APWR/APRW, FPRD/FPWR/FPRW, BRD/BWR/BRW, LRD/LWR/LRW,
//!   ARMW/FRMW) with the auto-increment address and the working-counter rules;
//! - [`esc`]: one SubDevice's registers (type and features, DL status, station address and
//!   alias, AL control/status/code with the state machine's checks, the SII interface, sync
//!   managers with mailbox full/empty semantics, FMMUs, distributed clocks with receive-time
//!   latch, offset, delay and SYNC0 configuration, the sync manager watchdog) and its drive;
//! - [`sii`]: the EEPROM image (identity, mailbox words; Strings, General, FMMU, SyncManager,
//!   TxPDO, RxPDO categories);
//! - [`coe`] and [`od`]: the CoE SDO server (expedited, normal and segmented, with CiA 301
//!   aborts) over a CiA 402 object dictionary;
//! - [`Chain`]: the SubDevices in bus order with the bus faults a test sets (lost, late and
//!   delayed frames, a link that is down);
//! - [`socket`] (Linux): the chain behind a raw socket on a network interface, e.g. one end of
//!   a veth pair in a network namespace.

pub mod coe;
pub mod esc;
pub mod frame;
pub mod od;
pub mod sii;
#[cfg(target_os = "linux")]
pub mod socket;

use std::time::Duration;

pub use esc::{Esc, EscConfig, EscFaults, InputLatch};
pub use od::Identity;

/// Faults of the bus itself.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct BusFaults {
    /// The link is down: every frame is lost.
    pub link_down: bool,
    /// Lose this many of the next frames.
    pub lose_next: u32,
    /// Hold every frame this long before it comes back (a slow or congested link).
    pub delay: Duration,
}

/// What the chain has seen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ChainCounts {
    /// Frames processed and returned.
    pub frames: u64,
    /// Frames lost to a fault.
    pub lost: u64,
    /// Frames that were not EtherCAT or were malformed (dropped, as a real chain does).
    pub malformed: u64,
}

/// SubDevices in bus order.
pub struct Chain {
    devices: Vec<Esc>,
    /// Bus faults to act out.
    pub faults: BusFaults,
    counts: ChainCounts,
}

impl Chain {
    /// A chain of SubDevices built from `configs`, in bus order.
    pub fn new(configs: Vec<EscConfig>) -> Self {
        let n = configs.len();
        Self {
            devices: configs
                .into_iter()
                .enumerate()
                .map(|(i, c)| Esc::new(c, i, n))
                .collect(),
            faults: BusFaults::default(),
            counts: ChainCounts::default(),
        }
    }

    /// The SubDevice at bus position `i`.
    pub fn device(&self, i: usize) -> Option<&Esc> {
        self.devices.get(i)
    }

    /// The SubDevice at bus position `i`, to set faults.
    pub fn device_mut(&mut self, i: usize) -> Option<&mut Esc> {
        self.devices.get_mut(i)
    }

    /// How many SubDevices.
    pub fn len(&self) -> usize {
        self.devices.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.devices.is_empty()
    }

    /// What it has seen.
    pub fn counts(&self) -> ChainCounts {
        self.counts
    }

    /// Passes `frame` along the chain and back, in place; false when it is lost (a fault) or
    /// dropped (not a well-formed EtherCAT frame).
    pub fn process(&mut self, frame: &mut [u8]) -> bool {
        if self.faults.link_down {
            self.counts.lost += 1;
            return false;
        }
        if self.faults.lose_next > 0 {
            self.faults.lose_next -= 1;
            self.counts.lost += 1;
            return false;
        }
        let mut chain: Vec<&mut dyn frame::SubDevice> = self
            .devices
            .iter_mut()
            .map(|d| d as &mut dyn frame::SubDevice)
            .collect();
        match frame::process(frame, &mut chain, monotonic_ns()) {
            Ok(()) => {
                self.counts.frames += 1;
                true
            }
            Err(_) => {
                self.counts.malformed += 1;
                false
            }
        }
    }
}

/// The host's monotonic clock (ns): what the ESCs' local clocks run on.
pub fn monotonic_ns() -> u64 {
    #[cfg(target_os = "linux")]
    {
        let mut ts = libc::timespec {
            tv_sec: 0,
            tv_nsec: 0,
        };
        // SAFETY: a valid out-pointer to a timespec on the stack.
        unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
        (ts.tv_sec as u64) * 1_000_000_000 + ts.tv_nsec as u64
    }
    #[cfg(not(target_os = "linux"))]
    {
        use std::sync::OnceLock;
        static START: OnceLock<std::time::Instant> = OnceLock::new();
        START
            .get_or_init(std::time::Instant::now)
            .elapsed()
            .as_nanos() as u64
    }
}
