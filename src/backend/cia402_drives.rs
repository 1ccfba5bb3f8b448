//! Six CiA 402 drives in CSP behind the [`ServoBackend`] trait, over any [`ProcessBus`]: the
//! emulated drives and the EtherCAT bus share every line of this.
//!
//! One `write` is one bus cycle: the setpoints go out as target positions (with velocity and
//! torque offsets where mapped), and the inputs that come back are what `read` returns until the
//! next cycle. Lifecycle changes run the drives' state machines cycle by cycle until every drive
//! is there, each transition bounded by the description's `transition_timeout_s`.

use super::drives::DriveDescription;
use super::{
    check_commands, BackendError, CycleHealth, CycleTiming, Lifecycle, LifecycleMachine,
    ServoBackend,
};
use crate::axis::{AxisCommands, AxisFlags, AxisState, AxisStates};
use crate::cia402::{objects, AxisDriver, DriveState, Inputs, Outputs, PdoMapping, Target};
use crate::platform::{Platform, AXES};

/// Why a bus of drives failed to start or to exchange a cycle.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BusError {
    /// A drive refused a start-up SDO write.
    #[error("axis {axis}: start-up SDO write: {source}")]
    Sdo {
        /// The axis (1-based).
        axis: usize,
        /// The drive's abort.
        source: crate::cia402::SdoAbort,
    },
    /// A process-data image did not fit the mapping.
    #[error("axis {axis}: {source}")]
    Pdo {
        /// The axis (1-based).
        axis: usize,
        /// Why.
        source: crate::cia402::PdoError,
    },
    /// The EtherCAT MainDevice or its cycle thread reported a failure.
    #[error("{0}")]
    Master(String),
}

/// What a bus of six CiA 402 drives must do; drives are in slider order.
pub trait ProcessBus {
    /// A short name (`emulated`, `ethercat`).
    fn name(&self) -> &str;
    /// Brings the bus up (checks it against the description, maps the PDOs, CSP mode) and
    /// starts the cyclic exchange.
    fn start(&mut self, description: &DriveDescription, period_s: f64) -> Result<(), BusError>;
    /// One cycle: sends each drive its RxPDO image and returns with its TxPDO image.
    fn exchange(
        &mut self,
        outputs: &[Vec<u8>; AXES],
        inputs: &mut [Vec<u8>; AXES],
    ) -> Result<CycleHealth, BusError>;
    /// Cycle timing, for a bus with its own real-time thread.
    fn timing(&self) -> Option<CycleTiming> {
        None
    }
}

/// Six CiA 402 drives over a bus.
pub struct Cia402Drives<B: ProcessBus> {
    bus: B,
    description: DriveDescription,
    mapping: PdoMapping,
    period_s: f64,
    strokes: [[f64; 2]; AXES],
    gap_pairs: Vec<(usize, usize)>,
    min_gap_m: f64,
    lifecycle: LifecycleMachine,
    drivers: [AxisDriver; AXES],
    outputs: [Outputs; AXES],
    out_bytes: [Vec<u8>; AXES],
    in_bytes: [Vec<u8>; AXES],
    inputs: [Inputs; AXES],
    health: CycleHealth,
    /// Exchanges in a row whose feedback was stale.
    stale_run: u32,
}

impl<B: ProcessBus> Cia402Drives<B> {
    /// Drives described by `description` on `bus`, for `platform`'s strokes, at `period_s`.
    pub fn new(bus: B, description: DriveDescription, platform: &Platform, period_s: f64) -> Self {
        let timeout = (description.bus.transition_timeout_s / period_s).ceil() as u32;
        let mapping = description.pdo.clone();
        let name = bus.name().to_string();
        Self {
            out_bytes: std::array::from_fn(|_| vec![0; mapping.rx_len()]),
            in_bytes: std::array::from_fn(|_| vec![0; mapping.tx_len()]),
            mapping,
            bus,
            description,
            period_s,
            strokes: std::array::from_fn(|i| platform.sliders[i].stroke_m),
            gap_pairs: platform.gap_pairs.clone(),
            min_gap_m: platform.min_slider_gap_m,
            lifecycle: LifecycleMachine::new(&name),
            drivers: std::array::from_fn(|_| AxisDriver::new(timeout)),
            outputs: Default::default(),
            inputs: Default::default(),
            health: CycleHealth::default(),
            stale_run: 0,
        }
    }

    /// The bus (to inject faults into emulated drives).
    pub fn bus_mut(&mut self) -> &mut B {
        &mut self.bus
    }

    /// The CiA 402 state of each drive at the last exchange.
    pub fn drive_states(&self) -> [Option<DriveState>; AXES] {
        std::array::from_fn(|i| self.drivers[i].state())
    }

    fn err(&self, reason: String) -> BackendError {
        BackendError::Fault {
            backend: self.bus.name().to_string(),
            reason,
        }
    }

    /// Packs the outputs, exchanges one cycle and unpacks the inputs.
    fn cycle(&mut self) -> Result<(), BackendError> {
        for i in 0..AXES {
            self.mapping
                .pack_outputs(&self.outputs[i], &mut self.out_bytes[i])
                .map_err(|e| self.err(format!("axis {}: {e}", i + 1)))?;
        }
        self.health = self
            .bus
            .exchange(&self.out_bytes, &mut self.in_bytes)
            .map_err(|e| self.err(e.to_string()))?;
        self.stale_run = if self.health.stale_feedback {
            self.stale_run.saturating_add(1)
        } else {
            0
        };
        for i in 0..AXES {
            self.inputs[i] = self
                .mapping
                .unpack_inputs(&self.in_bytes[i])
                .map_err(|e| self.err(format!("axis {}: {e}", i + 1)))?;
        }
        Ok(())
    }

    /// Drives every axis to `target`, one cycle at a time, holding the measured positions.
    fn drive_all(&mut self, target: Target) -> Result<(), BackendError> {
        self.drive_each([Some(target); AXES])
    }

    /// Drives axis `i` to `targets[i]`, one cycle at a time, holding the measured positions;
    /// an axis without a target is sent disable voltage and not waited for.
    fn drive_each(&mut self, targets: [Option<Target>; AXES]) -> Result<(), BackendError> {
        for (d, t) in self.drivers.iter_mut().zip(targets) {
            if let Some(t) = t {
                d.set_target(t);
            }
        }
        loop {
            let mut all = true;
            for (i, target) in targets.iter().enumerate() {
                let cw = match target {
                    None => crate::cia402::words::control::DISABLE_VOLTAGE,
                    Some(_) => {
                        let cw = self.drivers[i]
                            .step(self.inputs[i].statusword)
                            .map_err(|e| {
                                self.err(format!(
                                    "axis {}: {e} (error code 0x603F = {:#06x})",
                                    i + 1,
                                    self.inputs[i].error_code
                                ))
                            })?;
                        all &= self.drivers[i].reached();
                        cw
                    }
                };
                let o = &mut self.outputs[i];
                o.controlword = cw;
                o.target_position = self.inputs[i].position;
                o.velocity_offset = 0;
                o.torque_offset = 0;
                o.mode = objects::MODE_CSP;
            }
            if all {
                return Ok(());
            }
            self.cycle()?;
        }
    }

    /// Quick-stops every axis not in fault (a faulted drive stops on its own fault reaction).
    /// A drive that does not honour the quick stop would go on following with torque on: it is
    /// taken down the normal way instead, braking on its disable-operation ramp and then
    /// switching off, while the drives that did stop stay where they are. The error says what
    /// failed and what was done instead.
    fn stop_all(&mut self) -> Result<(), String> {
        let faulted = |d: &AxisDriver| {
            matches!(
                d.state(),
                Some(DriveState::Fault | DriveState::FaultReactionActive)
            )
        };
        let targets: [Option<Target>; AXES] =
            std::array::from_fn(|i| (!faulted(&self.drivers[i])).then_some(Target::QuickStop));
        let e = match self.drive_each(targets) {
            Ok(()) => return Ok(()),
            Err(e) => reason(e),
        };
        let refused: Vec<usize> = (0..AXES)
            .filter(|&i| {
                let d = &self.drivers[i];
                targets[i].is_some() && !d.reached() && !faulted(d)
            })
            .collect();
        let fallback = std::array::from_fn(|i| {
            if refused.contains(&i) {
                Some(Target::Disabled)
            } else {
                targets[i].filter(|_| !faulted(&self.drivers[i]))
            }
        });
        let r = self.drive_each(fallback);
        if refused.is_empty() {
            // Another drive faulted on the way: the others were stopped without it.
            return Err(match r {
                Ok(()) => format!("{e}; the other axes quick-stopped"),
                Err(f) => format!("{e}; then {}", reason(f)),
            });
        }
        let axes = refused
            .iter()
            .map(|i| (i + 1).to_string())
            .collect::<Vec<_>>()
            .join(", ");
        let states = refused
            .iter()
            .map(|&i| match self.drivers[i].state() {
                Some(s) => format!("axis {} {s:?}", i + 1),
                None => format!("axis {} unknown", i + 1),
            })
            .collect::<Vec<_>>()
            .join(", ");
        Err(match r {
            Ok(()) => {
                format!(
                    "{e}; fell back on axis {axes}: disable operation, then switch off ({states})"
                )
            }
            Err(f) => format!(
                "{e}; the fallback on axis {axes} (disable operation, then switch off) failed \
                 too: {} ({states}); only the rig's safety chain can stop it now",
                reason(f)
            ),
        })
    }

    /// Faults the backend on a drive's failure mid-run (`what`), stopping the other axes first.
    fn fail_stopping(&mut self, what: String) -> BackendError {
        let stop = self.stop_all();
        self.lifecycle.fault();
        self.err(match stop {
            Ok(()) => format!("{what}; the other axes quick-stopped"),
            Err(s) => format!("{what}; stopping the other axes: {s}"),
        })
    }

    fn states(&self) -> AxisStates {
        std::array::from_fn(|i| {
            let d = self.description.axis(i);
            let x = &self.inputs[i];
            let state = crate::cia402::decode_state(x.statusword);
            AxisState {
                position_m: d.position_m(x.position),
                velocity_m_s: d.velocity_m_s(x.velocity),
                force_n: d.force_n(x.torque),
                flags: AxisFlags {
                    at_limit: x.statusword & crate::cia402::words::status::INTERNAL_LIMIT != 0
                        || x.digital_inputs & 0b11 != 0,
                    force_saturated: false,
                    command_saturated: false,
                    fault: matches!(state, DriveState::Fault | DriveState::FaultReactionActive),
                },
                age_cycles: self.stale_run,
            }
        })
    }

    /// Refuses, before any drive has torque, positions no assembled platform can be at: a
    /// slider outside its stroke or two sliders on a guideway closer than their minimum gap.
    /// That is what a miscalibrated description reads (a zero offset, a direction, a scale),
    /// and a run would otherwise start by holding it.
    fn check_measured(&self) -> Result<(), BackendError> {
        let p: [f64; AXES] =
            std::array::from_fn(|i| self.description.axis(i).position_m(self.inputs[i].position));
        let read = |i: usize| {
            format!(
                "slider {} reads {:.6} m ({} counts)",
                i + 1,
                p[i],
                self.inputs[i].position
            )
        };
        let why = (0..AXES)
            .find(|&i| !(self.strokes[i][0]..=self.strokes[i][1]).contains(&p[i]))
            .map(|i| {
                let [lo, hi] = self.strokes[i];
                format!("{}, outside its stroke [{lo:.6}, {hi:.6}] m", read(i))
            })
            .or_else(|| {
                self.gap_pairs
                    .iter()
                    .find(|&&(l, u)| p[u] - p[l] < self.min_gap_m)
                    .map(|&(l, u)| {
                        format!(
                            "{} and {}: {:.6} m apart on their guideway, closer than the \
                             minimum gap {} m",
                            read(l),
                            read(u),
                            p[u] - p[l],
                            self.min_gap_m
                        )
                    })
            });
        match why {
            None => Ok(()),
            Some(why) => Err(self.err(format!(
                "the drives report a position no assembled platform has: {why}; check the \
                 drive description's counts_per_m, direction and zero_offset_counts \
                 (p = direction * (counts - zero_offset_counts) / counts_per_m) for these sliders"
            ))),
        }
    }

    fn fail(&mut self, e: BackendError) -> BackendError {
        self.lifecycle.fault();
        e
    }
}

impl<B: ProcessBus> ServoBackend for Cia402Drives<B> {
    fn name(&self) -> &str {
        self.bus.name()
    }

    fn period_s(&self) -> f64 {
        self.period_s
    }

    fn lifecycle(&self) -> Lifecycle {
        self.lifecycle.state()
    }

    fn configure(&mut self) -> Result<(), BackendError> {
        if self.lifecycle.state() != Lifecycle::Unconfigured {
            return Err(self.lifecycle.refuse("configure"));
        }
        let (d, t) = (self.description.clone(), self.period_s);
        self.bus.start(&d, t).map_err(|e| self.err(e.to_string()))?;
        // Exchanges with the drives disabled, for their states and positions: the first whose
        // frame reached every drive, since the inputs of one that did not are not the drives'.
        for o in &mut self.outputs {
            o.controlword = crate::cia402::words::control::DISABLE_VOLTAGE;
            o.mode = objects::MODE_CSP;
        }
        let tries = self.drivers[0].timeout_cycles();
        self.cycle()?;
        let mut stale = 0;
        while self.health.stale_feedback {
            stale += 1;
            if stale > tries {
                return Err(self.err(format!(
                    "no exchange reached every drive in {tries} cycles \
                     (the working counter never matched): the inputs are not the drives'"
                )));
            }
            self.cycle()?;
        }
        self.check_measured()?;
        self.lifecycle.configure()?;
        // Drives left in fault by an earlier run are reset; the others are switched off.
        let faulted = (0..AXES).any(|i| {
            matches!(
                crate::cia402::decode_state(self.inputs[i].statusword),
                DriveState::Fault | DriveState::FaultReactionActive
            )
        });
        let target = if faulted {
            Target::ResetFault
        } else {
            Target::Disabled
        };
        self.drive_all(target).map_err(|e| self.fail(e))
    }

    fn enable(&mut self) -> Result<(), BackendError> {
        if self.lifecycle.state() != Lifecycle::Inactive {
            return Err(self.lifecycle.refuse("enable"));
        }
        self.drive_all(Target::Enabled).map_err(|e| self.fail(e))?;
        self.lifecycle.enable()
    }

    fn disable(&mut self) -> Result<(), BackendError> {
        if self.lifecycle.state() != Lifecycle::Active {
            return Err(self.lifecycle.refuse("disable"));
        }
        self.drive_all(Target::Disabled).map_err(|e| self.fail(e))?;
        self.lifecycle.disable()
    }

    fn reset_fault(&mut self) -> Result<(), BackendError> {
        if self.lifecycle.state() != Lifecycle::Fault {
            return Err(self.lifecycle.refuse("reset a fault"));
        }
        self.drive_all(Target::ResetFault)?;
        self.lifecycle.reset_fault()
    }

    fn read(&mut self) -> Result<AxisStates, BackendError> {
        self.lifecycle.check_read()?;
        Ok(self.states())
    }

    fn write(&mut self, commands: &AxisCommands) -> Result<(), BackendError> {
        self.lifecycle.check_write()?;
        check_commands(self.bus.name(), commands, &self.strokes)?;
        let mut counts = [0i32; AXES];
        for (i, c) in commands.iter().enumerate() {
            counts[i] = self
                .description
                .axis(i)
                .counts(c.position_m)
                .ok_or_else(|| BackendError::InvalidCommand {
                    backend: self.bus.name().to_string(),
                    axis: i + 1,
                    reason: format!("{} m does not fit the drive's counts", c.position_m),
                })?;
        }
        for (i, c) in commands.iter().enumerate() {
            let d = self.description.axis(i);
            let o = &mut self.outputs[i];
            o.target_position = counts[i];
            o.velocity_offset = d.velocity_counts_s(c.velocity_m_s);
            o.torque_offset = d.torque_per_mille(c.force_n);
        }
        self.cycle()?;
        for i in 0..AXES {
            let r = self.drivers[i].step(self.inputs[i].statusword);
            let left = !self.drivers[i].reached();
            if let Err(e) = r.as_ref() {
                let e = format!(
                    "axis {}: {e} (error code 0x603F = {:#06x})",
                    i + 1,
                    self.inputs[i].error_code
                );
                return Err(self.fail_stopping(e));
            }
            if left && !self.health.stale_feedback {
                let e = format!(
                    "axis {} left operation enabled: {:?} (error code 0x603F = {:#06x})",
                    i + 1,
                    self.drivers[i].state(),
                    self.inputs[i].error_code
                );
                return Err(self.fail_stopping(e));
            }
        }
        Ok(())
    }

    fn quick_stop(&mut self, _hold: &AxisCommands) -> Result<(), BackendError> {
        if self.lifecycle.state() != Lifecycle::Active {
            return Err(self.lifecycle.refuse("quick stop"));
        }
        let r = self.stop_all();
        self.lifecycle.fault();
        r.map_err(|e| self.err(e))
    }

    fn cycle_health(&self) -> Option<CycleHealth> {
        Some(self.health)
    }

    fn timing(&self) -> Option<CycleTiming> {
        self.bus.timing()
    }
}

/// The reason of a backend fault, without the backend's name (it is added once, outside).
fn reason(e: BackendError) -> String {
    match e {
        BackendError::Fault { reason, .. } => reason,
        e => e.to_string(),
    }
}
