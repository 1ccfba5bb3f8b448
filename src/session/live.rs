//! A live run as one library call: a source opened, the feed started on its first state, the
//! scenario built around the feed's plan, and the same supervised loop, recording and summary
//! as `sp120 run`, with what only a live run knows added to the report.

use std::cell::RefCell;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use serde::Serialize;

use super::{record_fed, run_fed, RecordOptions, Recorded, RunReport, RunRequest, SessionError};
use crate::backend::CycleTiming;
use crate::config::Config;
use crate::controller::ControllerKind;
use crate::cueing::perception::PerceptionMetrics;
use crate::cueing::GateCounts;
use crate::live::cues::{evaluate, perceive, workspace_use, CueThresholds};
use crate::live::feed::Silence;
use crate::live::{
    AircraftSource, CueTrace, DeliveredTrace, FeedCounts, FeedSetup, LiveFeed, PilotCues,
    SourceSpec,
};
use crate::mca::{Deadline, MpcReport};
use crate::plan::SharedPlan;
use crate::platform::{Platform, AXES};
use crate::pose::Pose;
use crate::recording::ServeOptions;
use crate::run::{FeedStep, ObserverError, Observers, Pacer, PlanFeed, RunObserver};
use crate::scenario::{BackendChoice, Scenario};
use crate::session::Supervision;

/// How to run live.
#[derive(Debug, Clone)]
pub struct LiveOptions {
    /// The controller (default: the config's).
    pub controller: Option<ControllerKind>,
    /// The backend.
    pub backend: BackendChoice,
    /// Pace the loop by the wall clock (the default for network sources; a log may run as
    /// fast as the machine can, which is the same run, sooner).
    pub realtime: bool,
}

/// What only a live run knows.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LiveFacts {
    /// The source.
    pub source: String,
    /// M, the look-ahead in periods ...
    pub lookahead_periods: usize,
    /// ... and the delay it adds, M T (s).
    pub lookahead_delay_s: f64,
    /// What the gate saw.
    pub gate: GateCounts,
    /// What the feed did.
    pub feed: FeedCounts,
    /// When the run stopped because the source fell silent.
    pub silence: Option<Silence>,
    /// What the washout asked the platform for against what it delivered (the cueing's own
    /// output, after its scale and limits).
    pub demanded_vs_delivered: PilotCues,
    /// What the pilot perceives of the aircraft against what the pilot perceives of the
    /// platform, through the vestibular model (`[perception]`); `None` for a run too short.
    pub perceived: Option<PerceptionMetrics>,
    /// The largest share of any slider's stroke the run swept.
    pub workspace_use: f64,
    /// What the model-predictive cueing did (solves, fallbacks and why, solve times); `None`
    /// for the classical washout.
    pub mpc: Option<MpcReport>,
    /// The loop's wall-clock timing, when paced.
    pub pacing: Option<CycleTiming>,
}

/// A live run's report: the run's, and the live facts.
#[derive(Debug, Clone, Serialize)]
pub struct LiveReport {
    /// The run's report, as `sp120 run --summary` writes it.
    #[serde(flatten)]
    pub run: RunReport,
    /// The live part.
    pub live: LiveFacts,
}

/// What a live run leaves: its report, the recording's outcome when there is one, and the
/// cycle-by-cycle demand and delivery the report's metrics came from.
pub struct LiveOutcome {
    /// The report, or why the run failed.
    pub report: Result<LiveReport, SessionError>,
    /// The recording, when one was asked for (its report taken out into the one above).
    pub recording: Option<Recorded<()>>,
    /// What the pilot was asked to feel, per cycle.
    pub trace: CueTrace,
    /// The cockpit's actual pose, per cycle.
    pub delivered: Vec<Pose>,
    /// When the supervisor tripped: the live facts over the cycles that ran, so that a
    /// comparison can show what the run delivered before it stopped.
    pub facts_until_trip: Option<LiveFacts>,
}

struct Feed<'a>(&'a RefCell<LiveFeed>);

impl PlanFeed for Feed<'_> {
    fn before_cycle(&mut self, k: usize, plan: &SharedPlan) -> Result<FeedStep, ObserverError> {
        self.0.borrow_mut().before_cycle(k, plan)
    }
}

/// Runs `source` live: opens it, waits for its first state, builds the scenario on
/// `config` around the feed's plan, and runs until the source ends, falls silent, or `stop`
/// is set. With `record`, the run is recorded as `session::record` records one, with the
/// cues added.
#[allow(clippy::too_many_arguments)]
pub fn live(
    config: Config,
    platform: Platform,
    source: &SourceSpec,
    options: &LiveOptions,
    record: Option<&RecordOptions>,
    observer: &mut dyn RunObserver,
    on_serving: &mut dyn FnMut(&ServeOptions),
    stop: &AtomicBool,
) -> Result<LiveOutcome, SessionError> {
    let source = source
        .open(&config.live)
        .map_err(crate::live::LiveFeedError::from)?;
    live_from(
        config, platform, source, options, record, observer, on_serving, stop,
    )
}

/// [`live`] on a source made by the caller (a synthetic one: the objective motion tests').
#[allow(clippy::too_many_arguments)]
pub fn live_from(
    config: Config,
    platform: Platform,
    source: Box<dyn AircraftSource>,
    options: &LiveOptions,
    record: Option<&RecordOptions>,
    observer: &mut dyn RunObserver,
    on_serving: &mut dyn FnMut(&ServeOptions),
    stop: &AtomicBool,
) -> Result<LiveOutcome, SessionError> {
    let platform = Arc::new(platform);
    let period_s = config.run.control_period_s;
    let setup = FeedSetup {
        platform: platform.clone(),
        cueing: &config.cueing,
        perception: &config.perception,
        live: &config.live,
        period_s,
        window_points: config.controller.window_points,
        max_slider_acceleration_m_s2: config.supervisor.max_acceleration_m_s2,
        deadline: if options.realtime {
            Deadline::Enforced
        } else {
            Deadline::Counted
        },
    };
    let (feed, plan) = LiveFeed::start(setup, source, stop)?;
    let feed = feed.until(config.run.duration_s, config.run.max_cycles);
    let live_settings = config.live.clone();
    let perception = config.perception.clone();
    let scenario = Scenario::with_plan(config, platform, plan)?;
    let strokes_m: [[f64; 2]; AXES] =
        std::array::from_fn(|i| scenario.platform.sliders[i].stroke_m);
    let request = RunRequest {
        controller: options.controller.unwrap_or(scenario.controller),
        backend: options.backend.clone(),
        supervision: Supervision::On,
    };
    let feed = RefCell::new(feed);
    let delivered = RefCell::new(DeliveredTrace::default());
    let mut pacer = options.realtime.then(Pacer::new);
    let facts = |pacer: &Option<Pacer>| {
        let feed = feed.borrow();
        let thresholds = CueThresholds {
            specific_force_m_s2: live_settings.false_cue_specific_force_m_s2,
            omega_rad_s: live_settings.false_cue_omega_rad_s,
            max_delay_s: live_settings.max_delay_s,
        };
        let delivered = delivered.borrow();
        let perceived = perceive(&feed.trace, &delivered.poses, period_s, &perception)?;
        Ok::<_, SessionError>(LiveFacts {
            source: feed.source_name(),
            lookahead_periods: live_settings.lookahead_periods,
            lookahead_delay_s: live_settings.lookahead_periods as f64 * period_s,
            gate: feed.gate_counts(),
            feed: feed.counts,
            silence: feed.silence.clone(),
            demanded_vs_delivered: evaluate(&feed.trace, &delivered.poses, period_s, &thresholds),
            perceived,
            workspace_use: workspace_use(&delivered.sliders_m, &strokes_m),
            mpc: feed.mpc_report(),
            pacing: pacer.as_ref().map(Pacer::timing),
        })
    };
    let mut watchers: Vec<&mut dyn RunObserver> = vec![observer];
    if let Some(p) = pacer.as_mut() {
        watchers.push(p);
    }
    let mut delivered_observer = super::trace::Shared(&delivered);
    watchers.push(&mut delivered_observer);
    let mut all = Observers(watchers);
    let mut fed = Feed(&feed);
    let (run, recording) = match record {
        None => (run_fed(&scenario, &request, &mut fed, &mut all, stop), None),
        Some(rec) => {
            let mut after = |stream: &rerun::RecordingStream| {
                let feed = feed.borrow();
                let counts = format!(
                    "live source {}: gate {}; feed {}",
                    feed.source_name(),
                    serde_json::to_string(&feed.gate_counts()).unwrap_or_default(),
                    serde_json::to_string(&feed.counts).unwrap_or_default()
                );
                crate::recording::cues::log(
                    stream,
                    &feed.trace,
                    &delivered.borrow().poses,
                    period_s,
                    &perception,
                    Some(&counts),
                )
            };
            let (run, recorded) = record_fed(
                &scenario, &request, &mut fed, rec, &mut all, on_serving, &mut after, stop,
            )?
            .split();
            (run, Some(recorded))
        }
    };
    drop(all);
    let facts_until_trip = match &run {
        Err(SessionError::Tripped { .. }) => facts(&pacer).ok(),
        _ => None,
    };
    let report = run.and_then(|run| {
        Ok(LiveReport {
            run,
            live: facts(&pacer)?,
        })
    });
    let trace = std::mem::take(&mut feed.borrow_mut().trace);
    let delivered = std::mem::take(&mut delivered.borrow_mut().poses);
    Ok(LiveOutcome {
        report,
        recording,
        trace,
        delivered,
        facts_until_trip,
    })
}
