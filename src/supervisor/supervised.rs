//! [`Supervised`]: any backend behind the supervisor's checks, ramps and watchdog.

use std::sync::atomic::{AtomicBool, Ordering};

use serde::Serialize;

use super::{Breach, Limits, ParkPosition, Ramp, SupervisorSettings, Trip, TripKind};
use crate::axis::{AxisCommand, AxisCommands, AxisStates};
use crate::backend::{BackendError, CycleHealth, CycleTiming, Lifecycle, PlantTruth, ServoBackend};
use crate::platform::{Platform, AXES};
use crate::settings::InvalidSetting;

/// Watchdog counts over a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct WatchdogCounts {
    /// Cycles whose feedback was stale.
    pub stale_feedback: u64,
    /// Cycles that missed their deadline.
    pub missed_deadlines: u64,
    /// The longest run of consecutive bad cycles.
    pub max_consecutive: usize,
    /// The current run of consecutive bad cycles.
    #[serde(skip)]
    pub consecutive: usize,
}

/// The largest value a supervised quantity reached, and where.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Peak {
    /// The largest magnitude seen.
    pub value: f64,
    /// The axis (1-based) it was seen on; 0 before any cycle.
    pub axis: usize,
    /// The supervised cycle it was seen in.
    pub cycle: u64,
}

impl Peak {
    fn update(&mut self, value: f64, axis: usize, cycle: u64) {
        if value.abs() > self.value {
            *self = Self {
                value: value.abs(),
                axis: axis + 1,
                cycle,
            };
        }
    }
}

/// The peaks of the checked quantities while the controller drove the axes (the supervisor's
/// own soft start, stop and park are within the limits by construction and left out): how close
/// the controller came to each limit.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct SupervisorPeaks {
    /// Setpoint velocity `(c - prev) / T` (m/s).
    pub setpoint_velocity_m_s: Peak,
    /// Setpoint acceleration `(c - 2 prev + prev2) / T^2` (m/s^2).
    pub setpoint_acceleration_m_s2: Peak,
    /// Following error, setpoint less measured position (m).
    pub following_error_m: Peak,
}

/// What the supervisor did during a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SupervisorReport {
    /// The breach that stopped the run, if any.
    pub trip: Option<Trip>,
    /// Cycles of soft start (ramp and settling).
    pub soft_start_cycles: u64,
    /// Cycles of the controlled stop at the end.
    pub stop_cycles: u64,
    /// Cycles of parking.
    pub park_cycles: u64,
    /// Watchdog counts.
    pub watchdog: WatchdogCounts,
    /// How close the accepted setpoints and the measured states came to the limits.
    pub peaks: SupervisorPeaks,
    /// The backend's real-time cycle timing, where it has one.
    pub timing: Option<CycleTiming>,
}

/// A backend wrapped by the supervisor; itself a [`ServoBackend`].
pub struct Supervised {
    inner: Box<dyn ServoBackend>,
    limits: Limits,
    settings: SupervisorSettings,
    park_m: [f64; AXES],
    /// The last two setpoints accepted (or measured at enable), newest first.
    prev: [f64; AXES],
    prev2: [f64; AXES],
    last: AxisCommands,
    cycle: u64,
    trip: Option<Trip>,
    watchdog: WatchdogCounts,
    peaks: SupervisorPeaks,
    /// Between the soft start and the controlled stop: the controller's setpoints.
    controlling: bool,
    soft_start_cycles: u64,
    stop_cycles: u64,
    park_cycles: u64,
}

impl Supervised {
    /// Wraps `inner` with the limits of `platform` under `settings`.
    pub fn new(
        inner: Box<dyn ServoBackend>,
        platform: &Platform,
        settings: SupervisorSettings,
    ) -> Result<Self, InvalidSetting> {
        settings.validate()?;
        let limits = Limits::new(platform, &settings, inner.period_s())?;
        let park_m = std::array::from_fn(|i| platform.sliders[i].home_m);
        Ok(Self {
            inner,
            limits,
            settings,
            park_m,
            prev: [0.0; AXES],
            prev2: [0.0; AXES],
            last: Default::default(),
            cycle: 0,
            trip: None,
            watchdog: WatchdogCounts::default(),
            peaks: SupervisorPeaks::default(),
            controlling: false,
            soft_start_cycles: 0,
            stop_cycles: 0,
            park_cycles: 0,
        })
    }

    /// The limits in force.
    pub fn limits(&self) -> &Limits {
        &self.limits
    }

    /// The breach that tripped the supervisor, if any.
    pub fn trip(&self) -> Option<&Trip> {
        self.trip.as_ref()
    }

    /// What the supervisor did so far.
    pub fn report(&self) -> SupervisorReport {
        SupervisorReport {
            trip: self.trip.clone(),
            soft_start_cycles: self.soft_start_cycles,
            stop_cycles: self.stop_cycles,
            park_cycles: self.park_cycles,
            watchdog: self.watchdog,
            peaks: self.peaks,
            timing: self.inner.timing(),
        }
    }

    /// The wrapped backend.
    pub fn inner(&self) -> &dyn ServoBackend {
        self.inner.as_ref()
    }

    fn tripped_error(&self) -> BackendError {
        let t = self.trip.as_ref();
        BackendError::Fault {
            backend: format!("{} (supervisor)", self.inner.name()),
            reason: t.map_or_else(String::new, describe),
        }
    }

    /// Records `b`, stops every axis at the last accepted setpoints and returns the fault.
    fn trip_on(&mut self, b: Breach) -> BackendError {
        let mut trip = Trip {
            kind: b.kind,
            axis: b.axis,
            cycle: self.cycle,
            reason: b.reason,
        };
        if self.inner.lifecycle() == Lifecycle::Active {
            let hold: AxisCommands = std::array::from_fn(|i| AxisCommand {
                position_m: self.prev[i],
                velocity_m_s: 0.0,
                force_n: self.last[i].force_n,
            });
            if let Err(e) = self.inner.quick_stop(&hold) {
                trip.reason = format!("{}; the quick stop failed too: {e}", trip.reason);
            }
        }
        self.trip = Some(trip);
        self.tripped_error()
    }

    fn watch(&mut self, h: CycleHealth) -> Result<(), BackendError> {
        let w = &mut self.watchdog;
        w.stale_feedback += u64::from(h.stale_feedback);
        w.missed_deadlines += u64::from(h.missed_deadline);
        if h.stale_feedback || h.missed_deadline {
            w.consecutive += 1;
            w.max_consecutive = w.max_consecutive.max(w.consecutive);
        } else {
            w.consecutive = 0;
        }
        if w.consecutive >= self.settings.watchdog_max_consecutive {
            let n = w.consecutive;
            return Err(self.trip_on(Breach {
                kind: TripKind::Watchdog,
                axis: None,
                reason: format!(
                    "{n} consecutive cycles late or with stale feedback (limit {})",
                    self.settings.watchdog_max_consecutive
                ),
            }));
        }
        Ok(())
    }

    fn hold_at(p: &[f64; AXES]) -> AxisCommands {
        std::array::from_fn(|i| AxisCommand {
            position_m: p[i],
            ..Default::default()
        })
    }

    /// Sends a ramp, one setpoint and one read per cycle; false when `stop` interrupted it.
    fn follow(&mut self, ramp: Ramp, stop: Option<&AtomicBool>) -> Result<u64, BackendError> {
        let mut n = 0;
        for p in ramp {
            if stop.is_some_and(|s| s.load(Ordering::Relaxed)) {
                break;
            }
            self.write(&Self::hold_at(&p))?;
            self.read()?;
            n += 1;
        }
        Ok(n)
    }

    /// Holds `target` until every axis is within the settle tolerance or the timeout passes.
    fn settle(&mut self, target: &[f64; AXES], what: &str) -> Result<u64, BackendError> {
        let max = (self.settings.settle_timeout_s / self.limits.period_s).ceil() as u64;
        let tol = self.settings.settle_tolerance_m;
        for n in 0..=max {
            let s = self.read()?;
            let worst = (0..AXES)
                .map(|i| (i, (s[i].position_m - target[i]).abs()))
                .fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
            if worst.1 <= tol {
                return Ok(n);
            }
            if n == max {
                return Err(self.trip_on(Breach {
                    kind: TripKind::SoftStart,
                    axis: Some(worst.0 + 1),
                    reason: format!(
                        "{what}: still {:.6} m from the target after {} s (tolerance {tol} m)",
                        worst.1, self.settings.settle_timeout_s
                    ),
                }));
            }
            self.write(&Self::hold_at(target))?;
        }
        Ok(max)
    }

    fn ramp_to(&self, to: [f64; AXES]) -> Ramp {
        let v = self
            .limits
            .velocity_m_s
            .iter()
            .fold(f64::INFINITY, |a, b| a.min(*b))
            * self.settings.soft_start_velocity_fraction;
        Ramp::line(
            self.prev,
            to,
            v,
            self.settings.soft_start_acceleration_m_s2,
            self.limits.period_s,
        )
    }
}

/// "kind on axis i at cycle k: reason".
fn describe(t: &Trip) -> String {
    let axis = t.axis.map_or_else(String::new, |a| format!(" on axis {a}"));
    format!(
        "safety stop ({:?}){axis} at supervised cycle {}: {}",
        t.kind, t.cycle, t.reason
    )
}

impl ServoBackend for Supervised {
    fn name(&self) -> &str {
        self.inner.name()
    }

    fn period_s(&self) -> f64 {
        self.inner.period_s()
    }

    fn lifecycle(&self) -> Lifecycle {
        if self.trip.is_some() {
            Lifecycle::Fault
        } else {
            self.inner.lifecycle()
        }
    }

    fn configure(&mut self) -> Result<(), BackendError> {
        self.inner.configure()
    }

    fn enable(&mut self) -> Result<(), BackendError> {
        if self.trip.is_some() {
            return Err(self.tripped_error());
        }
        self.inner.enable()?;
        // The drives hold where they are: that is the last setpoint, at rest.
        let s = self.inner.read()?;
        self.prev = std::array::from_fn(|i| s[i].position_m);
        self.prev2 = self.prev;
        self.last = Self::hold_at(&self.prev);
        self.watchdog.consecutive = 0;
        Ok(())
    }

    fn disable(&mut self) -> Result<(), BackendError> {
        self.inner.disable()
    }

    fn reset_fault(&mut self) -> Result<(), BackendError> {
        if self.trip.take().is_some() {
            return match self.inner.lifecycle() {
                Lifecycle::Active => self.inner.disable(),
                Lifecycle::Fault => self.inner.reset_fault(),
                _ => Ok(()),
            };
        }
        self.inner.reset_fault()
    }

    fn read(&mut self) -> Result<AxisStates, BackendError> {
        if self.trip.is_some() {
            return Err(self.tripped_error());
        }
        let s = self.inner.read()?;
        if self.inner.lifecycle() != Lifecycle::Active {
            return Ok(s);
        }
        if let Err(b) = self.limits.check_states(&s, Some(&self.prev)) {
            return Err(self.trip_on(b));
        }
        if self.controlling {
            for (i, a) in s.iter().enumerate() {
                let e = self.prev[i] - a.position_m;
                self.peaks.following_error_m.update(e, i, self.cycle);
            }
        }
        Ok(s)
    }

    fn write(&mut self, commands: &AxisCommands) -> Result<(), BackendError> {
        if self.trip.is_some() {
            return Err(self.tripped_error());
        }
        if self.inner.lifecycle() != Lifecycle::Active {
            // The backend refuses it with its own lifecycle error; nothing can move.
            return self.inner.write(commands);
        }
        if let Err(b) = self
            .limits
            .check_commands(commands, &self.prev, &self.prev2)
        {
            return Err(self.trip_on(b));
        }
        match self.inner.write(commands) {
            Ok(()) => {}
            Err(e @ BackendError::Fault { .. }) => {
                self.trip = Some(Trip {
                    kind: TripKind::DriveFault,
                    axis: None,
                    cycle: self.cycle,
                    reason: e.to_string(),
                });
                return Err(e);
            }
            Err(e) => return Err(e),
        }
        let t = self.limits.period_s;
        for (i, c) in commands.iter().enumerate().filter(|_| self.controlling) {
            let (p, p1, p2) = (c.position_m, self.prev[i], self.prev2[i]);
            let peaks = &mut self.peaks;
            peaks
                .setpoint_velocity_m_s
                .update((p - p1) / t, i, self.cycle);
            peaks
                .setpoint_acceleration_m_s2
                .update((p - 2.0 * p1 + p2) / (t * t), i, self.cycle);
        }
        self.prev2 = self.prev;
        self.prev = std::array::from_fn(|i| commands[i].position_m);
        self.last = *commands;
        self.cycle += 1;
        // The exchange happened in this write: count its health once.
        self.watch(self.inner.cycle_health().unwrap_or_default())
    }

    fn truth(&self) -> Option<PlantTruth> {
        self.inner.truth()
    }

    fn quick_stop(&mut self, hold: &AxisCommands) -> Result<(), BackendError> {
        self.inner.quick_stop(hold)
    }

    fn cycle_health(&self) -> Option<CycleHealth> {
        self.inner.cycle_health()
    }

    fn timing(&self) -> Option<CycleTiming> {
        self.inner.timing()
    }
}

/// The phases of a supervised run around its control cycles.
impl Supervised {
    /// The run's first phase, after `enable`: soft start, a ramp from the measured pose to
    /// `start` within the limits, then settling there. A set `stop` ends the ramp early.
    pub fn soft_start(
        &mut self,
        start: &AxisCommands,
        stop: &AtomicBool,
    ) -> Result<(), BackendError> {
        let target: [f64; AXES] = std::array::from_fn(|i| start[i].position_m);
        if let Err(b) = self.limits.check_positions(&target) {
            return Err(self.trip_on(b));
        }
        let s = self.read()?;
        self.prev = std::array::from_fn(|i| s[i].position_m);
        self.prev2 = self.prev;
        let ramp = self.ramp_to(target);
        self.soft_start_cycles += self.follow(ramp, Some(stop))?;
        if stop.load(Ordering::Relaxed) {
            return Ok(());
        }
        self.soft_start_cycles += self.settle(&target, "soft start")?;
        self.controlling = true;
        Ok(())
    }

    /// The run's last phase, after its last cycle (or a stop request): a controlled stop of
    /// all axes together within the acceleration limit, then parking.
    pub fn stop_and_park(&mut self) -> Result<(), BackendError> {
        self.controlling = false;
        if self.trip.is_some() || self.inner.lifecycle() != Lifecycle::Active {
            return Ok(());
        }
        let t = self.limits.period_s;
        let v: [f64; AXES] = std::array::from_fn(|i| (self.prev[i] - self.prev2[i]) / t);
        let stop = Ramp::stop(self.prev, v, self.settings.max_acceleration_m_s2, t);
        self.stop_cycles += self.follow(stop, None)?;
        // One more hold so the last step's velocity is zero before parking.
        let here = self.prev;
        self.write(&Self::hold_at(&here))?;
        self.read()?;
        self.stop_cycles += 1;
        if self.settings.park == ParkPosition::Home {
            let ramp = self.ramp_to(self.park_m);
            self.park_cycles += self.follow(ramp, None)?;
            let park = self.park_m;
            self.park_cycles += self.settle(&park, "park")?;
        }
        Ok(())
    }
}
