//! The closed loop: read -> controller -> write, once per control period, with the metrics of
//! the paper's Table 3 and the controller's telemetry.
//!
//! Attitude error is the cockpit's actual roll, pitch and yaw minus the planned ones *at the same
//! wall-clock time* (in a pure-translation test the planned attitude is zero, so the error is the
//! actual attitude). The actual pose is the simulator's ground truth where there is one, else
//! forward kinematics of the measured sliders.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use serde::Serialize;

use crate::backend::{AxisCommands, AxisStates, BackendError, PlantTruth, ServoBackend};
use crate::cam::SolveOutcome;
use crate::config::KinematicsSettings;
use crate::controller::{Controller, ControllerError, CycleReport, MasterSwitch};
use crate::kinematics::{forward, KinematicsError, Pose};
use crate::plan::Plan;
use crate::platform::{Platform, AXES};

/// Errors of a run.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The backend failed or refused a command.
    #[error("cycle {cycle} (t = {t_s:.3} s)")]
    Backend {
        /// The cycle.
        cycle: usize,
        /// Its time (s).
        t_s: f64,
        /// Why.
        source: BackendError,
    },
    /// The controller failed.
    #[error("cycle {cycle}")]
    Controller {
        /// The cycle.
        cycle: usize,
        /// Why.
        source: ControllerError,
    },
    /// Forward kinematics of the measured sliders failed.
    #[error("cycle {cycle}: estimating the cockpit pose")]
    Estimate {
        /// The cycle.
        cycle: usize,
        /// Why.
        source: KinematicsError,
    },
    /// An observer (recording, progress) failed.
    #[error("cycle {cycle}: {message}")]
    Observer {
        /// The cycle.
        cycle: usize,
        /// What it said.
        message: String,
    },
    /// The backend's period differs from the plan's.
    #[error("the backend runs at {backend_s} s but the plan at {plan_s} s")]
    Period {
        /// The backend's period.
        backend_s: f64,
        /// The plan's period.
        plan_s: f64,
    },
}

/// Everything known about one cycle, for observers.
#[derive(Debug, Clone, Copy)]
pub struct CycleFrame<'a> {
    /// The cycle k.
    pub cycle: usize,
    /// Its wall-clock time kT (s).
    pub t_s: f64,
    /// The axis states measured at kT.
    pub states: &'a AxisStates,
    /// The setpoints sent for (k+1)T.
    pub commands: &'a AxisCommands,
    /// The controller's telemetry.
    pub report: &'a CycleReport,
    /// The actual cockpit pose at kT.
    pub actual: &'a Pose,
    /// The planned cockpit pose at kT.
    pub planned: &'a Pose,
    /// The simulator's ground truth, if any.
    pub truth: Option<&'a PlantTruth>,
}

/// Sees every cycle (the recorder, a progress bar).
pub trait RunObserver {
    /// Called after each cycle's write.
    fn on_cycle(&mut self, frame: &CycleFrame<'_>) -> Result<(), String>;
}

/// An observer that does nothing.
pub struct NoObserver;

impl RunObserver for NoObserver {
    fn on_cycle(&mut self, _: &CycleFrame<'_>) -> Result<(), String> {
        Ok(())
    }
}

/// Several observers seeing every cycle, in order.
pub struct Observers<'a>(pub Vec<&'a mut dyn RunObserver>);

impl RunObserver for Observers<'_> {
    fn on_cycle(&mut self, frame: &CycleFrame<'_>) -> Result<(), String> {
        for o in self.0.iter_mut() {
            o.on_cycle(frame)?;
        }
        Ok(())
    }
}

/// Roll, pitch and yaw values (rad).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Rpy {
    /// Roll (rad).
    pub roll: f64,
    /// Pitch (rad).
    pub pitch: f64,
    /// Yaw (rad).
    pub yaw: f64,
}

/// Count of each time-index outcome.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct FallbackCounts {
    /// Several roots with the right slope sign; the earliest was taken.
    pub chosen_of_many: usize,
    /// No root with the right slope sign.
    pub no_root: usize,
    /// ... of which the master was ahead of the plan at the window's end (see
    /// [`SolveOutcome::NoRoot`]): benign, unlike a master past a reversal.
    pub no_root_master_ahead: usize,
    /// The master was nearly still.
    pub flat: usize,
}

/// Median and 99th percentile (ns).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Percentiles {
    /// Median (ns).
    pub median: f64,
    /// 99th percentile (ns).
    pub p99: f64,
}

/// The summary of a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunSummary {
    /// The controller.
    pub controller: String,
    /// The backend.
    pub backend: String,
    /// Control period (s).
    pub control_period_s: f64,
    /// Cycles run.
    pub cycles: usize,
    /// RMS of actual minus planned roll, pitch, yaw at the same time.
    pub rms_attitude_error_rad: Rpy,
    /// Largest absolute attitude error.
    pub max_attitude_error_rad: Rpy,
    /// RMS of the distance between actual and planned G at the same time (m).
    pub rms_translation_error_m: f64,
    /// The largest lag of the time index behind wall-clock time (s).
    pub max_time_index_lag_s: f64,
    /// Number of master switches.
    pub master_switches: usize,
    /// Share of cycles with any axis at its force limit.
    pub saturated_fraction: f64,
    /// The largest setpoint acceleration of any axis, the second difference of its setpoints
    /// over `T^2` (m/s^2): the plan's own acceleration plus the command jitter of the time index.
    /// This is what the supervisor's `max_acceleration_m_s2` is checked against.
    pub max_setpoint_acceleration_m_s2: f64,
    /// Time-index fallbacks.
    pub fallbacks: FallbackCounts,
    /// Wall time of one controller update (ns); varies with the machine, unlike the rest.
    pub controller_cycle_ns: Percentiles,
    /// The largest loop-closure separation seen (m), for plants that have one.
    pub max_closure_error_m: f64,
    /// The smallest link-to-link or link-to-cockpit clearance seen (m), for plants that check it.
    pub min_clearance_m: Option<f64>,
    /// The largest disagreement between forward kinematics of the measured sliders and the
    /// simulated cockpit (m): the largest distance between the two poses' placements of an upper
    /// ball joint, for plants with ground truth.
    pub fk_vs_body_pose_m: f64,
    /// Whether the run was stopped before the end of the plan (Ctrl-C, SIGTERM).
    pub stopped_early: bool,
}

/// The result of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunOutput {
    /// The summary.
    pub summary: RunSummary,
    /// Every master switch.
    pub switches: Vec<MasterSwitch>,
}

/// Runs `controller` against `backend` over the whole plan, or until `stop` is set (checked
/// once per cycle, so a signal handler can end a run cleanly).
pub fn run_closed_loop(
    platform: &Platform,
    kinematics: &KinematicsSettings,
    plan: &Plan,
    backend: &mut dyn ServoBackend,
    controller: &mut dyn Controller,
    observer: &mut dyn RunObserver,
    stop: &AtomicBool,
) -> Result<RunOutput, RunError> {
    let period = plan.period_s();
    if (backend.period_s() - period).abs() > 1e-12 {
        return Err(RunError::Period {
            backend_s: backend.period_s(),
            plan_s: period,
        });
    }
    let cycles = plan.len() - 1;
    let be = |cycle: usize| {
        move |source| RunError::Backend {
            cycle,
            t_s: cycle as f64 * period,
            source,
        }
    };
    backend.configure().map_err(be(0))?;
    backend.enable().map_err(be(0))?;
    let first = plan.sliders_at(0);
    let start: AxisCommands = std::array::from_fn(|i| crate::servo::AxisCommand {
        position_m: first[i],
        ..Default::default()
    });
    backend.approach(&start, stop).map_err(be(0))?;

    let mut acc = Accumulator::default();
    let mut switches = Vec::new();
    let mut commands: AxisCommands = Default::default();
    let mut seed = plan.motion(0).pose;
    let mut timings = Vec::with_capacity(cycles);
    let mut stopped_early = false;
    for k in 0..cycles {
        if stop.load(Ordering::Relaxed) {
            stopped_early = true;
            break;
        }
        let t_s = k as f64 * period;
        let states = backend.read().map_err(be(k))?;
        let started = Instant::now();
        let report = controller
            .update(k, &states, &mut commands)
            .map_err(|source| RunError::Controller { cycle: k, source })?;
        timings.push(started.elapsed().as_nanos() as f64);

        let truth = backend.truth();
        let actual = match &truth {
            Some(t) => {
                let positions =
                    crate::kinematics::SliderVector::from_fn(|i, _| states[i].position_m);
                let fk = forward(platform, &positions, &t.cockpit, kinematics)
                    .map_err(|source| RunError::Estimate { cycle: k, source })?;
                acc.fk_vs_body = acc
                    .fk_vs_body
                    .max(pose_distance(platform, &fk.pose, &t.cockpit));
                t.cockpit
            }
            None => {
                let positions =
                    crate::kinematics::SliderVector::from_fn(|i, _| states[i].position_m);
                forward(platform, &positions, &seed, kinematics)
                    .map_err(|source| RunError::Estimate { cycle: k, source })?
                    .pose
            }
        };
        seed = actual;
        let planned = plan.motion(k).pose;
        // The index is the setpoints' time; the wall clock for them is (k+1)T.
        let lag_s = (((k + 1) as f64 * period).min(plan.end_s()) - report.time_index_s).max(0.0);
        acc.add(&actual, &planned, &states, &report, lag_s, truth.as_ref());
        acc.add_setpoints(&commands, period);
        if let Some(s) = report.switch {
            switches.push(s);
        }
        observer
            .on_cycle(&CycleFrame {
                cycle: k,
                t_s,
                states: &states,
                commands: &commands,
                report: &report,
                actual: &actual,
                planned: &planned,
                truth: truth.as_ref(),
            })
            .map_err(|message| RunError::Observer { cycle: k, message })?;
        backend.write(&commands).map_err(be(k))?;
    }
    backend.conclude(stopped_early).map_err(be(acc.n))?;
    backend.disable().map_err(be(cycles))?;
    let mut summary = acc.finish(
        controller.name(),
        backend.name().to_string(),
        period,
        acc.n,
        switches.len(),
        &mut timings,
    );
    summary.stopped_early = stopped_early;
    Ok(RunOutput { summary, switches })
}

#[derive(Default)]
struct Accumulator {
    n: usize,
    sq: [f64; 3],
    max: [f64; 3],
    sq_trans: f64,
    max_lag: f64,
    saturated: usize,
    fallbacks: FallbackCounts,
    max_closure: f64,
    min_clearance: Option<f64>,
    fk_vs_body: f64,
    /// The last two setpoints, newest first, as they arrive.
    setpoints: [Option<[f64; AXES]>; 2],
    max_setpoint_accel: f64,
}

/// The largest distance between where two cockpit poses put an upper ball joint (m).
fn pose_distance(platform: &Platform, a: &Pose, b: &Pose) -> f64 {
    let (ia, ib) = (a.to_isometry(), b.to_isometry());
    platform
        .upper_joints_cockpit
        .iter()
        .map(|q| (ia * q - ib * q).norm())
        .fold(0.0, f64::max)
}

impl Accumulator {
    fn add_setpoints(&mut self, commands: &AxisCommands, period_s: f64) {
        let p: [f64; AXES] = std::array::from_fn(|i| commands[i].position_m);
        if let [Some(p1), Some(p2)] = self.setpoints {
            for i in 0..AXES {
                let a = (p[i] - 2.0 * p1[i] + p2[i]) / (period_s * period_s);
                self.max_setpoint_accel = self.max_setpoint_accel.max(a.abs());
            }
        }
        self.setpoints = [Some(p), self.setpoints[0]];
    }

    fn add(
        &mut self,
        actual: &Pose,
        planned: &Pose,
        states: &AxisStates,
        report: &CycleReport,
        lag_s: f64,
        truth: Option<&PlantTruth>,
    ) {
        let a = actual.angles.to_array();
        let p = planned.angles.to_array();
        for c in 0..3 {
            let e = a[c] - p[c];
            self.sq[c] += e * e;
            self.max[c] = self.max[c].max(e.abs());
        }
        self.sq_trans += (actual.position_base - planned.position_base).norm_squared();
        self.n += 1;
        self.max_lag = self.max_lag.max(lag_s);
        if (0..AXES).any(|i| states[i].flags.force_saturated) {
            self.saturated += 1;
        }
        match report.outcome {
            Some(SolveOutcome::Chosen { .. }) => self.fallbacks.chosen_of_many += 1,
            Some(SolveOutcome::NoRoot { master_ahead, .. }) => {
                self.fallbacks.no_root += 1;
                self.fallbacks.no_root_master_ahead += usize::from(master_ahead);
            }
            Some(SolveOutcome::Flat { .. }) => self.fallbacks.flat += 1,
            _ => {}
        }
        if let Some(t) = truth {
            self.max_closure = self.max_closure.max(t.max_closure_error_m);
            if let Some(c) = t.min_clearance_m {
                self.min_clearance = Some(self.min_clearance.map_or(c, |m: f64| m.min(c)));
            }
        }
    }

    fn finish(
        &self,
        controller: String,
        backend: String,
        period: f64,
        cycles: usize,
        master_switches: usize,
        timings: &mut [f64],
    ) -> RunSummary {
        let n = self.n.max(1) as f64;
        let rms = |c: usize| (self.sq[c] / n).sqrt();
        timings.sort_by(f64::total_cmp);
        let pick = |q: f64| {
            if timings.is_empty() {
                0.0
            } else {
                timings[((timings.len() - 1) as f64 * q).round() as usize]
            }
        };
        RunSummary {
            controller,
            backend,
            control_period_s: period,
            cycles,
            rms_attitude_error_rad: Rpy {
                roll: rms(0),
                pitch: rms(1),
                yaw: rms(2),
            },
            max_attitude_error_rad: Rpy {
                roll: self.max[0],
                pitch: self.max[1],
                yaw: self.max[2],
            },
            rms_translation_error_m: (self.sq_trans / n).sqrt(),
            max_time_index_lag_s: self.max_lag,
            master_switches,
            saturated_fraction: self.saturated as f64 / n,
            max_setpoint_acceleration_m_s2: self.max_setpoint_accel,
            fallbacks: self.fallbacks,
            controller_cycle_ns: Percentiles {
                median: pick(0.5),
                p99: pick(0.99),
            },
            max_closure_error_m: self.max_closure,
            min_clearance_m: self.min_clearance,
            fk_vs_body_pose_m: self.fk_vs_body,
            stopped_early: false,
        }
    }
}
