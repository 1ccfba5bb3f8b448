//! A run as one library call: a built [`Scenario`], a controller and a backend choice in, the
//! report that `sp120 run --summary` writes out.
//!
//! Every closed-loop run of the binary, the tests and the benches goes through [`run`] (or
//! [`record`], which is `run` with a Rerun recording around it), so they are wired once. A run
//! is supervised unless the request says otherwise: a test that needs the bare loop asks for
//! [`Supervision::Off`] by name.

mod flight;
mod live;
mod lookahead;
mod record;
mod trace;

use std::sync::atomic::AtomicBool;

use serde::Serialize;

pub use flight::{demand_at_cycles, FlightFacts};
pub use live::{live, live_from, LiveFacts, LiveOptions, LiveOutcome, LiveReport};
pub use lookahead::{lookahead_study, LookaheadRow, LOOKAHEAD_HEADER};
pub use record::{record, record_fed, RecordOptions, Recorded};

use crate::backend::ServoBackend;
use crate::config::Config;
use crate::controller::{Controller, ControllerKind, MasterSwitch};
use crate::run::{
    run_fed_loop, Drive, PlanFeed, RunError, RunObserver, RunOutput, RunSummary, WholePlan,
};
use crate::scenario::{BackendChoice, CamReport, Scenario, ScenarioError};
use crate::supervisor::SupervisorReport;

/// Errors of a session.
#[derive(Debug, thiserror::Error)]
pub enum SessionError {
    /// The controller, backend or supervisor could not be built.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The closed loop failed.
    #[error(transparent)]
    Run(#[from] RunError),
    /// The safety supervisor stopped the run: a result for a comparison, not a crash.
    #[error("{source}")]
    Tripped {
        /// What was breached, where and when.
        trip: Box<crate::supervisor::Trip>,
        /// The run's error, which carries the trip's account.
        source: RunError,
        /// The run's per-cycle series up to the trip, to judge it over the cycles it ran.
        series: Box<crate::fidelity::Series>,
    },
    /// The recording failed.
    #[error(transparent)]
    Recording(#[from] crate::recording::RecordingError),
    /// A live source could not be opened or gave nothing to start from.
    #[error(transparent)]
    Live(#[from] crate::live::LiveFeedError),
    /// The run's fidelity could not be judged (`[fidelity]` settings the run cannot meet).
    #[error("judging the run's fidelity")]
    Fidelity {
        /// Why.
        source: crate::signal::SignalError,
    },
    /// What the pilot perceives could not be computed.
    #[error("perceived motion")]
    Perception {
        /// Why.
        #[from]
        source: crate::cueing::perception::PerceptionError,
    },
}

/// Whether the safety supervisor sits between the controller and the backend.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Supervision {
    /// Soft start, limits, watchdog, controlled stop and park: every run of the binary.
    #[default]
    On,
    /// The bare loop: the controller writes to the backend directly. For tests of the loop
    /// itself, which say so.
    Off,
}

/// What to run on a scenario.
#[derive(Debug, Clone)]
pub struct RunRequest {
    /// The controller.
    pub controller: ControllerKind,
    /// The backend.
    pub backend: BackendChoice,
    /// With or without the supervisor.
    pub supervision: Supervision,
}

impl RunRequest {
    /// The scenario's own controller on its simulated plant, supervised.
    pub fn new(scenario: &Scenario) -> Self {
        Self {
            controller: scenario.controller,
            backend: BackendChoice::Plant,
            supervision: Supervision::On,
        }
    }

    /// The same request with another controller.
    pub fn controller(mut self, controller: ControllerKind) -> Self {
        self.controller = controller;
        self
    }

    /// The same request with another backend.
    pub fn backend(mut self, backend: BackendChoice) -> Self {
        self.backend = backend;
        self
    }

    /// The same request with or without the supervisor.
    pub fn supervision(mut self, supervision: Supervision) -> Self {
        self.supervision = supervision;
        self
    }
}

/// A run's summary with the scenario facts around it: the schema of `--summary`.
#[derive(Debug, Clone, Serialize)]
pub struct RunReport {
    /// The scenario name.
    pub scenario: String,
    /// The cam method.
    pub cam: CamReport,
    /// The metrics.
    #[serde(flatten)]
    pub summary: RunSummary,
    /// Attitude, time base and table acceleration against the target (`[fidelity]`).
    pub fidelity: crate::fidelity::Fidelity,
    /// What the safety supervisor did; `None` for an unsupervised run.
    pub supervisor: Option<SupervisorReport>,
    /// For a flight (`motion.source = "flight_csv"`): the pilot's cues, demanded against
    /// delivered and as perceived, and the workspace the run used.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub flight: Option<FlightFacts>,
    /// The resolved configuration the run was built from: as a TOML overlay (or alone) it
    /// reproduces the run.
    pub config: Config,
    /// The master switches, in order (in the recording, not the summary).
    #[serde(skip)]
    pub switches: Vec<MasterSwitch>,
    /// The per-cycle series the fidelity was judged on (not in the summary).
    #[serde(skip)]
    pub series: crate::fidelity::Series,
}

/// An error with its causes, as one line (what a recording's last event and a study's row say).
pub fn error_chain(e: &dyn std::error::Error) -> String {
    let mut text = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        text.push_str(": ");
        text.push_str(&c.to_string());
        cause = c.source();
    }
    text
}

/// Runs `request` on `scenario`, calling `observer` every cycle, until the plan ends or `stop`
/// is set.
pub fn run(
    scenario: &Scenario,
    request: &RunRequest,
    observer: &mut dyn RunObserver,
    stop: &AtomicBool,
) -> Result<RunReport, SessionError> {
    run_fed(scenario, request, &mut WholePlan, observer, stop)
}

/// [`run`] with the cycles decided, and the plan extended, by `feed` (a live run).
pub fn run_fed(
    scenario: &Scenario,
    request: &RunRequest,
    feed: &mut dyn PlanFeed,
    observer: &mut dyn RunObserver,
    stop: &AtomicBool,
) -> Result<RunReport, SessionError> {
    let backend = scenario.backend_of(&request.backend)?;
    run_on_fed(
        scenario,
        request.controller,
        backend,
        request.supervision,
        feed,
        observer,
        stop,
    )
}

/// [`run`] on a backend built by the caller: a test double, or a backend wrapped to watch it.
pub fn run_on(
    scenario: &Scenario,
    controller: ControllerKind,
    backend: Box<dyn ServoBackend>,
    supervision: Supervision,
    observer: &mut dyn RunObserver,
    stop: &AtomicBool,
) -> Result<RunReport, SessionError> {
    run_on_fed(
        scenario,
        controller,
        backend,
        supervision,
        &mut WholePlan,
        observer,
        stop,
    )
}

fn run_on_fed(
    scenario: &Scenario,
    controller: ControllerKind,
    backend: Box<dyn ServoBackend>,
    supervision: Supervision,
    feed: &mut dyn PlanFeed,
    observer: &mut dyn RunObserver,
    stop: &AtomicBool,
) -> Result<RunReport, SessionError> {
    let mut controller = scenario.controller(controller)?;
    let mut trace = trace::Trace::new(scenario.config.run.control_period_s, observer);
    if scenario.flight.is_some() {
        trace.delivered = Some(crate::live::DeliveredTrace::default());
    }
    let (out, supervisor) = match supervision {
        Supervision::On => {
            let mut supervised = scenario.supervised(backend)?;
            let drive = Drive::Supervised(&mut supervised);
            let run = closed_loop(scenario, feed, drive, controller.as_mut(), &mut trace, stop);
            let out = match run {
                Ok(out) => out,
                Err(source) => {
                    return Err(match supervised.trip() {
                        Some(trip) => SessionError::Tripped {
                            trip: Box::new(trip.clone()),
                            source,
                            series: Box::new(trace.series),
                        },
                        None => SessionError::Run(source),
                    })
                }
            };
            (out, Some(supervised.report()))
        }
        Supervision::Off => {
            let mut bare = backend;
            let drive = Drive::Bare(bare.as_mut());
            let out = closed_loop(scenario, feed, drive, controller.as_mut(), &mut trace, stop)?;
            (out, None)
        }
    };
    let flight = match (&scenario.flight, &trace.delivered) {
        (Some(log), Some(delivered)) => Some(flight::facts(scenario, log, delivered)?),
        _ => None,
    };
    let series = trace.series;
    let fidelity = series
        .fidelity(&scenario.config.fidelity)
        .map_err(|source| SessionError::Fidelity { source })?;
    Ok(RunReport {
        scenario: scenario.config.run.name.clone(),
        cam: scenario.cam_report(),
        summary: out.summary,
        fidelity,
        supervisor,
        flight,
        config: scenario.config.clone(),
        switches: out.switches,
        series,
    })
}

fn closed_loop(
    scenario: &Scenario,
    feed: &mut dyn PlanFeed,
    drive: Drive<'_>,
    controller: &mut dyn Controller,
    observer: &mut dyn RunObserver,
    stop: &AtomicBool,
) -> Result<RunOutput, RunError> {
    run_fed_loop(
        &scenario.platform,
        &scenario.config.kinematics,
        &scenario.plan,
        feed,
        drive,
        controller,
        observer,
        stop,
    )
}
