//! The closed loop: read -> controller -> write, once per control period, with the metrics of
//! the paper's Table 3 and the controller's telemetry.
//!
//! Attitude error is the cockpit's actual roll, pitch and yaw minus the planned ones *at the same
//! wall-clock time* (in a pure-translation test the planned attitude is zero, so the error is the
//! actual attitude). The actual pose is the simulator's ground truth where there is one, else
//! forward kinematics of the measured sliders.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

mod metrics;
mod pacer;

pub use pacer::Pacer;

use metrics::{pose_distance, Accumulator, SetpointHistory};

use crate::axis::{AxisCommands, AxisStates};
use crate::backend::{BackendError, PlantTruth, ServoBackend};
use crate::controller::{Controller, ControllerError, CycleReport, MasterSwitch};
use crate::kinematics::KinematicsSettings;
use crate::kinematics::{forward, KinematicsError, Pose};
use crate::plan::SharedPlan;
use crate::platform::{Platform, AXES};
use crate::settings::{positive, InvalidSetting};
use crate::supervisor::Supervised;

/// The `[run]` section: what a closed-loop run does.
#[derive(Debug, Clone, Deserialize, serde::Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RunSettings {
    /// A name for reports and recordings.
    pub name: String,
    /// Control period T (s).
    pub control_period_s: f64,
    /// Run length (s); 0 runs the whole motion.
    pub duration_s: f64,
    /// Most control cycles a plan may have: bounds the plan's memory.
    pub max_cycles: u64,
}

impl RunSettings {
    /// Range checks, naming the dotted key of the first bad value.
    pub fn validate(&self) -> Result<(), InvalidSetting> {
        positive("run.control_period_s", self.control_period_s, false)?;
        positive("run.duration_s", self.duration_s, true)?;
        if self.max_cycles == 0 {
            return Err(crate::settings::invalid(
                "run.max_cycles",
                "must be at least 1",
            ));
        }
        Ok(())
    }

    /// Refuses a plan of `duration_s` longer than `max_cycles` at the control period (see
    /// [`crate::settings::check_cycles`]).
    pub fn check_cycles(&self, duration_s: f64, what: &str) -> Result<(), InvalidSetting> {
        crate::settings::check_cycles(duration_s, self.control_period_s, self.max_cycles, what)
    }
}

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
    #[error("cycle {cycle}: an observer of the run failed")]
    Observer {
        /// The cycle.
        cycle: usize,
        /// Why.
        source: ObserverError,
    },
    /// The plan's feed failed (a live source).
    #[error("cycle {cycle}: feeding the plan")]
    Feed {
        /// The cycle.
        cycle: usize,
        /// Why.
        source: ObserverError,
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
    /// The setpoints written for (k+1)T.
    pub commands: &'a AxisCommands,
    /// What became of the write: `Err` when the backend refused or failed it (the run then
    /// ends with that error after the observers have seen the cycle).
    pub written: Result<(), &'a BackendError>,
    /// The controller's telemetry.
    pub report: &'a CycleReport,
    /// The actual cockpit pose at kT.
    pub actual: &'a Pose,
    /// The planned cockpit pose at kT.
    pub planned: &'a Pose,
    /// The planned slider positions at kT (m), from the plan.
    pub planned_sliders_m: &'a [f64; AXES],
    /// The cycle's errors and setpoint acceleration, computed once for the summary and every
    /// observer.
    pub errors: &'a CycleErrors,
    /// The simulator's ground truth, if any.
    pub truth: Option<&'a PlantTruth>,
}

/// What one cycle measured against the plan.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CycleErrors {
    /// Actual minus planned roll, pitch and yaw at kT (rad).
    pub attitude_rad: [f64; 3],
    /// Actual minus planned position of G at kT, in the base frame (m).
    pub translation_base_m: Vector3<f64>,
    /// How far the time index of the setpoints is behind their wall-clock time
    /// `min((k+1)T, plan end)` (s); 0 when ahead.
    pub time_index_lag_s: f64,
    /// The largest |second difference| of the setpoint positions over the axes, from this
    /// cycle's setpoints and the two before them (m/s^2); `None` for the first two cycles.
    pub setpoint_acceleration_m_s2: Option<f64>,
}

impl CycleErrors {
    /// Actual against planned at the same wall-clock time, and the lag of a time index behind
    /// the wall-clock time `wall_s` of its setpoints; no setpoint acceleration.
    fn between(actual: &Pose, planned: &Pose, wall_s: f64, time_index_s: f64) -> Self {
        let (a, p) = (actual.angles.to_array(), planned.angles.to_array());
        Self {
            attitude_rad: std::array::from_fn(|c| a[c] - p[c]),
            translation_base_m: actual.position_base - planned.position_base,
            time_index_lag_s: (wall_s - time_index_s).max(0.0),
            setpoint_acceleration_m_s2: None,
        }
    }
}

/// The cockpit pose a cycle is judged at, and how far forward kinematics of the measured
/// sliders lands from it.
struct ActualPose {
    pose: Pose,
    /// 0 without ground truth, where the pose is the forward kinematics itself (m).
    fk_vs_body_m: f64,
}

/// The simulator's ground truth where there is one (checked against forward kinematics of the
/// measured sliders), else forward kinematics from `seed`.
fn actual_pose(
    platform: &Platform,
    kinematics: &KinematicsSettings,
    states: &AxisStates,
    truth: Option<&PlantTruth>,
    seed: &Pose,
) -> Result<ActualPose, KinematicsError> {
    let positions = crate::kinematics::SliderVector::from_fn(|i, _| states[i].position_m);
    let fk = forward(
        platform,
        &positions,
        truth.map_or(seed, |t| &t.cockpit),
        kinematics,
    )?;
    Ok(match truth {
        Some(t) => ActualPose {
            pose: t.cockpit,
            fk_vs_body_m: pose_distance(platform, &fk.pose, &t.cockpit),
        },
        None => ActualPose {
            pose: fk.pose,
            fk_vs_body_m: 0.0,
        },
    })
}

/// Sees every cycle (the recorder, a progress bar).
pub trait RunObserver {
    /// Called after each cycle's write, with its outcome.
    fn on_cycle(&mut self, frame: &CycleFrame<'_>) -> Result<(), crate::run::ObserverError>;
}

/// Why an observer failed (a recording sink, a full disk); it ends the run.
#[derive(Debug, thiserror::Error)]
#[error(transparent)]
pub struct ObserverError(Box<dyn std::error::Error + Send + Sync>);

impl ObserverError {
    /// Wraps the observer's own error.
    pub fn new(e: impl Into<Box<dyn std::error::Error + Send + Sync>>) -> Self {
        Self(e.into())
    }
}

/// An observer that does nothing.
pub struct NoObserver;

impl RunObserver for NoObserver {
    fn on_cycle(&mut self, _: &CycleFrame<'_>) -> Result<(), crate::run::ObserverError> {
        Ok(())
    }
}

/// What the loop does next, as its plan's feed says.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FeedStep {
    /// Run this cycle.
    Run,
    /// The motion is over: stop and park as at the end of a plan.
    End,
    /// Stop early (a live source fell silent): the same controlled stop and park, and the
    /// summary says `stopped_early`.
    Stop,
}

/// Decides, before every cycle, whether it runs, and may extend the plan first: a fixed
/// plan ([`WholePlan`]) or one that grows as a live source delivers ([`crate::live`]).
pub trait PlanFeed {
    /// Before cycle k (time kT), with nothing else holding the plan.
    fn before_cycle(&mut self, k: usize, plan: &SharedPlan) -> Result<FeedStep, ObserverError>;
}

/// A plan known in full before the run: cycles 0 to its second-last sample.
pub struct WholePlan;

impl PlanFeed for WholePlan {
    fn before_cycle(&mut self, k: usize, plan: &SharedPlan) -> Result<FeedStep, ObserverError> {
        Ok(if k + 1 < plan.read().len() {
            FeedStep::Run
        } else {
            FeedStep::End
        })
    }
}

/// Several observers seeing every cycle, in order.
pub struct Observers<'a>(pub Vec<&'a mut dyn RunObserver>);

impl RunObserver for Observers<'_> {
    fn on_cycle(&mut self, frame: &CycleFrame<'_>) -> Result<(), crate::run::ObserverError> {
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
    /// [`crate::cam::SolveOutcome::NoRoot`]): benign, unlike a master past a reversal.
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
    /// The payload the controller's online estimate ended on (kg), when it estimates one.
    pub payload_estimate_kg: Option<f64>,
    /// How far the time index's advance per cycle strays from one period, at master switches
    /// and elsewhere.
    pub index_steps: IndexSteps,
}

/// The RMS deviation of the time index's advance per cycle from one period (s), over the
/// cycles of a master switch and over the others: a switch re-derives the index from the new
/// master's measured position, so a master deflected differently from the last moves it.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct IndexSteps {
    /// Over the cycles with a master switch (s).
    pub rms_at_switches_s: f64,
    /// Over the other cycles (s).
    pub rms_elsewhere_s: f64,
    /// Switch cycles counted.
    pub switches: usize,
}

/// The result of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunOutput {
    /// The summary.
    pub summary: RunSummary,
    /// Every master switch.
    pub switches: Vec<MasterSwitch>,
}

/// What a run drives: the backend behind the safety supervisor, whose soft start and park are
/// phases of the run, or the bare backend.
pub enum Drive<'a> {
    /// Soft start after `enable`, the limits every cycle, a controlled stop and park after the
    /// last cycle.
    Supervised(&'a mut Supervised),
    /// The controller writes to the backend directly (tests of the loop itself).
    Bare(&'a mut dyn ServoBackend),
}

impl Drive<'_> {
    fn backend(&mut self) -> &mut dyn ServoBackend {
        match self {
            Drive::Supervised(s) => &mut **s,
            Drive::Bare(b) => &mut **b,
        }
    }
}

/// Configure and enable the backend, then (supervised) the soft start to the plan's first
/// sliders.
fn bring_up(
    drive: &mut Drive<'_>,
    plan: &SharedPlan,
    stop: &AtomicBool,
) -> Result<(), BackendError> {
    let backend = drive.backend();
    backend.configure()?;
    backend.enable()?;
    if let Drive::Supervised(s) = drive {
        let first = plan.read().sliders_at(0);
        let start: AxisCommands = std::array::from_fn(|i| crate::axis::AxisCommand {
            position_m: first[i],
            ..Default::default()
        });
        s.soft_start(&start, stop)?;
    }
    Ok(())
}

/// Runs `controller` against `drive` over the whole plan, or until `stop` is set (checked
/// once per cycle, so a signal handler can end a run cleanly). The phases: configure, enable,
/// soft start (supervised), the control cycles, stop and park (supervised), disable.
pub fn run_closed_loop(
    platform: &Platform,
    kinematics: &KinematicsSettings,
    plan: &SharedPlan,
    drive: Drive<'_>,
    controller: &mut dyn Controller,
    observer: &mut dyn RunObserver,
    stop: &AtomicBool,
) -> Result<RunOutput, RunError> {
    run_fed_loop(
        platform,
        kinematics,
        plan,
        &mut WholePlan,
        drive,
        controller,
        observer,
        stop,
    )
}

/// [`run_closed_loop`] with the cycles decided, and the plan extended, by `feed`.
#[allow(clippy::too_many_arguments)]
pub fn run_fed_loop(
    platform: &Platform,
    kinematics: &KinematicsSettings,
    plan: &SharedPlan,
    feed: &mut dyn PlanFeed,
    mut drive: Drive<'_>,
    controller: &mut dyn Controller,
    observer: &mut dyn RunObserver,
    stop: &AtomicBool,
) -> Result<RunOutput, RunError> {
    let period = plan.read().period_s();
    let backend_s = drive.backend().period_s();
    if (backend_s - period).abs() > 1e-12 {
        return Err(RunError::Period {
            backend_s,
            plan_s: period,
        });
    }
    let be = |cycle: usize| {
        move |source| RunError::Backend {
            cycle,
            t_s: cycle as f64 * period,
            source,
        }
    };
    bring_up(&mut drive, plan, stop).map_err(be(0))?;
    let backend = drive.backend();

    let mut acc = Accumulator::default();
    let mut history = SetpointHistory::default();
    let mut switches = Vec::new();
    let mut commands: AxisCommands = Default::default();
    let mut seed = plan.read().motion(0).pose;
    let mut timings = Vec::new();
    let mut stopped_early = false;
    for k in 0.. {
        if stop.load(Ordering::Relaxed) {
            stopped_early = true;
            break;
        }
        match feed
            .before_cycle(k, plan)
            .map_err(|source| RunError::Feed { cycle: k, source })?
        {
            FeedStep::Run => {}
            FeedStep::End => break,
            FeedStep::Stop => {
                stopped_early = true;
                break;
            }
        }
        let t_s = k as f64 * period;
        let states = backend.read().map_err(be(k))?;
        let started = Instant::now();
        let report = controller
            .update(k, &states, &mut commands)
            .map_err(|source| RunError::Controller { cycle: k, source })?;
        timings.push(started.elapsed().as_nanos() as f64);

        let truth = backend.truth();
        let actual = actual_pose(platform, kinematics, &states, truth.as_ref(), &seed)
            .map_err(|source| RunError::Estimate { cycle: k, source })?;
        acc.fk_vs_body = acc.fk_vs_body.max(actual.fk_vs_body_m);
        let actual = actual.pose;
        seed = actual;
        let (planned, planned_sliders_m, plan_end_s) = {
            let plan = plan.read();
            let sliders: [f64; AXES] = plan.sliders_at(k).into();
            (plan.motion(k).pose, sliders, plan.end_s())
        };
        let setpoints: [f64; AXES] = std::array::from_fn(|i| commands[i].position_m);
        // The index is the setpoints' time; the wall clock for them is (k+1)T.
        let wall_s = ((k + 1) as f64 * period).min(plan_end_s);
        let errors = CycleErrors {
            setpoint_acceleration_m_s2: history.acceleration(&setpoints, period),
            ..CycleErrors::between(&actual, &planned, wall_s, report.time_index_s)
        };
        acc.add(&errors, &states, &report, truth.as_ref(), period);
        if let Some(s) = report.switch {
            switches.push(s);
        }
        let written = backend.write(&commands);
        observer
            .on_cycle(&CycleFrame {
                cycle: k,
                t_s,
                states: &states,
                commands: &commands,
                written: written.as_ref().map(|_| ()),
                report: &report,
                actual: &actual,
                planned: &planned,
                planned_sliders_m: &planned_sliders_m,
                errors: &errors,
                truth: truth.as_ref(),
            })
            .map_err(|source| RunError::Observer { cycle: k, source })?;
        written.map_err(be(k))?;
    }
    if let Drive::Supervised(s) = &mut drive {
        s.stop_and_park().map_err(be(acc.n))?;
    }
    let backend = drive.backend();
    backend.disable().map_err(be(acc.n))?;
    let mut summary = acc.finish(
        controller.name(),
        backend.name().to_string(),
        period,
        acc.n,
        switches.len(),
        &mut timings,
    );
    summary.stopped_early = stopped_early;
    summary.payload_estimate_kg = controller.payload_estimate_kg();
    Ok(RunOutput { summary, switches })
}
