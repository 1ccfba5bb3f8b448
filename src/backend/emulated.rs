//! `--backend emulated`: six in-process CiA 402 drives ([`EmulatedDrive`]) behind the same
//! [`Cia402Drives`] code the EtherCAT backend runs, exchanging packed process data every cycle.
//! It proves the state machine, the PDO packing and the unit conversions without a bus; its
//! axes carry only their slider's moving mass (no cockpit, no gravity), so it says nothing about
//! the mechanism's dynamics.

use super::cia402_drives::{BusError, Cia402Drives, ProcessBus};
use super::drives::DriveDescription;
use super::{BackendError, CycleHealth};
use crate::cia402::{EmulatedDrive, EmulatedDriveParams, InjectedFault, PdoMapping};
use crate::kinematics::{inverse, Pose};
use crate::platform::{Platform, AXES};

/// Position-loop bandwidth of the emulated drives (Hz): a typical CSP drive's.
pub const EMULATED_BANDWIDTH_HZ: f64 = 40.0;
/// Peak over rated torque of the emulated drives.
pub const EMULATED_PEAK_TO_RATED: f64 = 3.0;
/// Quick-stop deceleration of the emulated drives (m/s^2).
pub const EMULATED_QUICK_STOP_M_S2: f64 = 10.0;

/// Emulated drives as a backend.
pub type EmulatedDrives = Cia402Drives<EmulatedBus>;

/// The in-process "bus": six emulated drives.
pub struct EmulatedBus {
    drives: Vec<EmulatedDrive>,
    mapping: PdoMapping,
    period_s: f64,
}

impl EmulatedBus {
    /// Injects a fault into the drive of slider `axis` (1-based).
    pub fn inject(&mut self, axis: usize, fault: InjectedFault) {
        if let Some(d) = self.drives.get_mut(axis.wrapping_sub(1)) {
            d.inject(fault);
        }
    }

    /// The drive of slider `axis` (1-based).
    pub fn drive(&self, axis: usize) -> Option<&EmulatedDrive> {
        self.drives.get(axis.wrapping_sub(1))
    }
}

impl ProcessBus for EmulatedBus {
    fn name(&self) -> &str {
        "emulated"
    }

    fn start(&mut self, description: &DriveDescription, period_s: f64) -> Result<(), BusError> {
        self.period_s = period_s;
        self.mapping = description.pdo.clone();
        for (i, d) in self.drives.iter_mut().enumerate() {
            for w in description.startup_sdos(i, period_s) {
                d.sdo_write(w.index, w.sub, &w.value)
                    .map_err(|source| BusError::Sdo {
                        axis: i + 1,
                        source,
                    })?;
            }
        }
        Ok(())
    }

    fn exchange(
        &mut self,
        outputs: &[Vec<u8>; AXES],
        inputs: &mut [Vec<u8>; AXES],
    ) -> Result<CycleHealth, BusError> {
        let mut health = CycleHealth::default();
        for (i, d) in self.drives.iter_mut().enumerate() {
            let fresh = d
                .exchange(&self.mapping, &outputs[i], &mut inputs[i], self.period_s)
                .map_err(|source| BusError::Pdo {
                    axis: i + 1,
                    source,
                })?;
            health.stale_feedback |= !fresh;
        }
        Ok(health)
    }
}

/// Six emulated drives described by `description`, at rest at `start`.
pub fn emulated_drives(
    platform: &Platform,
    description: DriveDescription,
    period_s: f64,
    start: &Pose,
) -> Result<EmulatedDrives, BackendError> {
    let drives = drive_models(platform, &description, start, "emulated")?;
    let bus = EmulatedBus {
        drives,
        mapping: description.pdo.clone(),
        period_s,
    };
    Ok(Cia402Drives::new(bus, description, platform, period_s))
}

/// The six drive models of `description` for `platform`, at rest at `start`, in slider order:
/// the same drives behind `--backend emulated` and behind the EtherCAT SubDevice emulator
/// ([`crate::ecat_sim`]), so that the two compare. `backend` names the errors.
pub fn drive_models(
    platform: &Platform,
    description: &DriveDescription,
    start: &Pose,
    backend: &str,
) -> Result<Vec<EmulatedDrive>, BackendError> {
    let fault = |reason: String| BackendError::Fault {
        backend: backend.into(),
        reason,
    };
    let ik = inverse(platform, start).map_err(|e| fault(format!("start pose: {e}")))?;
    let mut drives = Vec::with_capacity(AXES);
    for i in 0..AXES {
        let d = description.axis(i);
        let s = &platform.sliders[i];
        let cpm = d.counts_per_m;
        let start = d
            .counts(ik.sliders_m[i])
            .ok_or_else(|| fault(format!("axis {}: start outside the counts", i + 1)))?;
        // Limit switches at the stroke ends, in counts (direction flips their order).
        let ends = [s.stroke_m[0], s.stroke_m[1]]
            .map(|p| d.zero_offset_counts as f64 + f64::from(d.direction) * p * cpm);
        let limits = [ends[0].min(ends[1]), ends[0].max(ends[1])];
        let mass = s.moving_mass_kg.max(1e-3);
        drives.push(EmulatedDrive::new(
            EmulatedDriveParams {
                bandwidth_hz: EMULATED_BANDWIDTH_HZ,
                max_accel_counts_s2: EMULATED_PEAK_TO_RATED * d.rated_force_n / mass * cpm,
                quick_stop_decel_counts_s2: EMULATED_QUICK_STOP_M_S2 * cpm,
                rated_torque_per_accel: mass / cpm / d.rated_force_n,
                limits_counts: limits,
                substeps: 10,
            },
            start,
        ));
    }
    Ok(drives)
}
