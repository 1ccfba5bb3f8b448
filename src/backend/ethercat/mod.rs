//! The EtherCAT backend: six CiA 402 drives on a real bus through the pure-Rust master
//! `ethercrab`, behind [`Cia402Drives`](super::cia402_drives::Cia402Drives) like the emulated
//! drives.
//!
//! - [`scan`] (`sp120 drives`): brings the bus to PRE-OP and lists the SubDevices, their
//!   identities and states, within a bounded time;
//! - [`EthercatBus`]: bring-up INIT -> PRE-OP (checks the bus against the drive description, maps
//!   the PDOs and sets CSP over CoE SDOs) -> SAFE-OP (with distributed clocks, SYNC0 at the
//!   control period, where the drives support them) -> OP, then a dedicated cycle thread that
//!   exchanges process data on an absolute-time schedule and measures its jitter.
//!
//! Opening the interface needs raw-socket rights (root or `CAP_NET_RAW`).

mod bus;
pub mod diagnose;
mod link;
mod rt;
pub mod sim;

use std::sync::{Arc, Mutex};
use std::time::Duration;

use ethercrab::{MainDevice, MainDeviceConfig, PduStorage, Timeouts};
use serde::Serialize;

pub use bus::EthercatBus;
pub use link::{Link, Wire};

/// How long a frame may take to come back during a run at `period_s`: two periods, at least
/// 5 ms and at most 100 ms. A lost frame then costs two cycles, not the drives' sync manager
/// watchdog (typically 100 ms), which would take them out of OP.
pub fn pdu_timeout(period_s: f64) -> Duration {
    Duration::from_secs_f64((2.0 * period_s).clamp(0.005, 0.1))
}

/// SubDevices a group can hold.
pub const MAX_SUBDEVICES: usize = 16;
/// Bytes of process data the group can hold (six CSP drives need 6 x 32).
pub const PDI_LEN: usize = 512;
const MAX_FRAMES: usize = 16;
const MAX_PDU_DATA: usize = PduStorage::element_size(1100);

/// Errors of the EtherCAT master.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum EthercatError {
    /// The interface could not be opened.
    #[error(
        "cannot open a raw socket on interface `{interface}`: {reason} (EtherCAT needs raw-socket \
         rights: run as root or give the binary CAP_NET_RAW, e.g. `sudo setcap cap_net_raw+ep \
         $(which sp120)`; and check the interface name with `ip link`)"
    )]
    Open {
        /// The interface.
        interface: String,
        /// What the OS said.
        reason: String,
    },
    /// No SubDevice answered.
    #[error(
        "no EtherCAT SubDevices on `{interface}`: {tried} (is the bus cabled to this port and \
         powered?)"
    )]
    NoDevices {
        /// The interface.
        interface: String,
        /// What was tried and what happened.
        tried: String,
    },
    /// The master or a SubDevice failed.
    #[error("EtherCAT on `{interface}`: {reason}")]
    Bus {
        /// The interface.
        interface: String,
        /// What failed.
        reason: String,
    },
}

/// One SubDevice as a scan finds it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct SubDeviceInfo {
    /// Position on the bus (0 = next to the master).
    pub position: usize,
    /// Configured station address.
    pub address: u16,
    /// EEPROM name.
    pub name: String,
    /// Vendor id.
    pub vendor_id: u32,
    /// Product id.
    pub product_id: u32,
    /// Revision.
    pub revision: u32,
    /// Serial number.
    pub serial: u32,
    /// EtherCAT state and AL status code.
    pub state: String,
    /// Whether it can take part in distributed clocks.
    pub dc: bool,
}

/// The timeouts the master uses, from the longest state transition allowed and how long a
/// frame may take to come back.
fn timeouts(transition: Duration, pdu: Duration) -> Timeouts {
    Timeouts {
        state_transition: transition,
        pdu,
        eeprom: Duration::from_millis(100),
        wait_loop_delay: Duration::from_millis(1),
        mailbox_echo: Duration::from_millis(100),
        mailbox_response: Duration::from_millis(1000),
    }
}

/// Opens `link` and starts the frame TX/RX thread, at real-time priority `priority` on
/// `cpus` (see [`rt`]); the master it returns lives for the process (its frame storage is
/// leaked, a few tens of kB per bring-up).
fn open(
    link: &Link,
    transition: Duration,
    pdu: Duration,
    priority: u8,
    cpus: &[usize],
) -> Result<Arc<MainDevice<'static>>, EthercatError> {
    let interface = link.name();
    let storage: &'static PduStorage<MAX_FRAMES, MAX_PDU_DATA> =
        Box::leak(Box::new(PduStorage::new()));
    let (tx, rx, pdu_loop) = storage.try_split().map_err(|()| EthercatError::Bus {
        interface: interface.into(),
        reason: "frame storage already in use".into(),
    })?;
    let task: std::pin::Pin<Box<dyn std::future::Future<Output = Result<(), String>> + Send>> =
        match link {
            Link::Interface(_) => {
                let wire =
                    link::RawWire::open(interface, pdu).map_err(|e| EthercatError::Open {
                        interface: interface.into(),
                        reason: e.to_string(),
                    })?;
                Box::pin(link::WireTask {
                    tx,
                    rx,
                    wire: Arc::new(Mutex::new(wire)),
                })
            }
            Link::InProcess { wire, .. } => Box::pin(link::WireTask {
                tx,
                rx,
                wire: wire.clone(),
            }),
        };
    let (sched_tx, sched_rx) = std::sync::mpsc::channel();
    let cpus = cpus.to_vec();
    std::thread::Builder::new()
        .name(format!("ethercat-txrx-{interface}"))
        .spawn(move || {
            let r = rt::apply_to_current_thread(priority, &cpus);
            let ok = r.is_ok();
            let _ = sched_tx.send(r);
            if ok {
                // Ends when the master is dropped or the socket fails; either way the cycle
                // loop sees timeouts and the watchdog stops the run.
                let _ = futures_lite::future::block_on(task);
            }
        })
        .map_err(|e| EthercatError::Bus {
            interface: interface.into(),
            reason: format!("cannot start the TX/RX thread: {e}"),
        })?;
    match sched_rx.recv() {
        Ok(Ok(())) => {}
        Ok(Err(reason)) => {
            return Err(EthercatError::Bus {
                interface: interface.into(),
                reason,
            })
        }
        Err(_) => {
            return Err(EthercatError::Bus {
                interface: interface.into(),
                reason: "the TX/RX thread ended before it started".into(),
            })
        }
    }
    Ok(Arc::new(MainDevice::new(
        pdu_loop,
        timeouts(transition, pdu),
        MainDeviceConfig {
            // Static DC drift compensation happens in bring-up when DC is used.
            dc_static_sync_iterations: 0,
            ..MainDeviceConfig::default()
        },
    )))
}

/// Scans the bus on `link`: every SubDevice in PRE-OP with its identity and state. Fails
/// within about `timeout` with [`EthercatError::NoDevices`] when nothing answers.
pub fn scan(link: &Link, timeout: Duration) -> Result<Vec<SubDeviceInfo>, EthercatError> {
    let interface = link.name();
    let md = open(link, timeout, Duration::from_millis(100), 0, &[])?;
    let iface = interface.to_string();
    let (send, recv) = std::sync::mpsc::channel();
    std::thread::Builder::new()
        .name("ethercat-scan".into())
        .spawn(move || {
            let r = futures_lite::future::block_on(async {
                let group = md
                    .init_single_group::<MAX_SUBDEVICES, PDI_LEN>(ethercrab::std::ethercat_now)
                    .await
                    .map_err(|e| e.to_string())?;
                let mut out = Vec::new();
                for (position, sd) in group.iter(&md).enumerate() {
                    let id = sd.identity();
                    let state = match sd.status().await {
                        Ok((s, al)) => format!("{s} ({al})"),
                        Err(e) => format!("unknown ({e})"),
                    };
                    out.push(SubDeviceInfo {
                        position,
                        address: sd.configured_address(),
                        name: sd.name().to_string(),
                        vendor_id: id.vendor_id,
                        product_id: id.product_id,
                        revision: id.revision,
                        serial: id.serial,
                        state,
                        dc: sd.dc_support().any(),
                    });
                }
                Ok::<_, String>(out)
            });
            let _ = send.send(r);
        })
        .map_err(|e| EthercatError::Bus {
            interface: iface.clone(),
            reason: format!("cannot start the scan thread: {e}"),
        })?;
    let tried = format!(
        "sent broadcast reads (BRD of the ESC type register) to count SubDevices and waited up \
         to {:.1} s",
        timeout.as_secs_f64()
    );
    match recv.recv_timeout(timeout + Duration::from_millis(500)) {
        Ok(Ok(list)) if !list.is_empty() => Ok(list),
        Ok(Ok(_)) => Err(EthercatError::NoDevices {
            interface: iface,
            tried: format!("{tried}; no SubDevice answered (working counter 0)"),
        }),
        Ok(Err(e)) => Err(EthercatError::NoDevices {
            interface: iface,
            tried: format!("{tried}; the master reported: {e}"),
        }),
        Err(_) => Err(EthercatError::NoDevices {
            interface: iface,
            tried: format!("{tried}; no answer in time"),
        }),
    }
}
