//! A run with its Rerun recording: the scene from the platform's URDF, the blueprint, the
//! per-cycle recorder, and the file completed (a failed run's recording kept, with the failure
//! as its last event) before the run's error is returned.

use std::cell::RefCell;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

use super::trace::Shared;
use super::{demand_at_cycles, error_chain, run_fed, RunReport, RunRequest, SessionError};
use crate::live::DeliveredTrace;
use crate::recording::{self, RecorderOptions, RunEnd, ServeOptions, SinkOptions};
use crate::run::{Observers, PlanFeed, RunObserver, WholePlan};
use crate::scenario::Scenario;

/// Where and how to record.
#[derive(Debug, Clone, Default)]
pub struct RecordOptions {
    /// The sinks.
    pub sinks: SinkOptions,
    /// The recorder's batching.
    pub recorder: RecorderOptions,
}

/// What a recorded run leaves: its report (or error) and what became of the recording.
pub struct Recorded<R = RunReport> {
    /// The run's report, or why it failed (the recording is complete either way).
    pub report: Result<R, SessionError>,
    /// The .rrd written, with its number of messages.
    pub file: Option<(PathBuf, usize)>,
    /// Cycles and master switches recorded.
    pub cycles: usize,
    /// Master switches recorded.
    pub switches: usize,
    /// Problems of the scene (URDF visuals skipped) and of the network sinks.
    pub warnings: Vec<String>,
    /// Why the network sinks may not have received the whole recording, if they may not.
    pub undelivered: Option<String>,
    /// Why the file could not be written, if it could not (nothing is left at its name).
    pub file_error: Option<crate::recording::RecordingError>,
    /// The server, when one is hosted: the stream stays open while this lives.
    pub live: Option<rerun::RecordingStream>,
    /// The hosted server's addresses.
    pub serving: Option<ServeOptions>,
}

impl Recorded<()> {
    /// The recording's outcome with `report` put in (the inverse of [`Recorded::split`]).
    pub fn with_report<S>(self, report: Result<S, SessionError>) -> Recorded<S> {
        Recorded {
            report,
            file: self.file,
            cycles: self.cycles,
            switches: self.switches,
            warnings: self.warnings,
            undelivered: self.undelivered,
            file_error: self.file_error,
            live: self.live,
            serving: self.serving,
        }
    }
}

impl<R> Recorded<R> {
    /// The report taken out, and the recording's outcome left with `Ok(())` in its place.
    pub fn split(self) -> (Result<R, SessionError>, Recorded<()>) {
        let Recorded {
            report,
            file,
            cycles,
            switches,
            warnings,
            undelivered,
            file_error,
            live,
            serving,
        } = self;
        let rest = Recorded {
            report: Ok(()),
            file,
            cycles,
            switches,
            warnings,
            undelivered,
            file_error,
            live,
            serving,
        };
        (report, rest)
    }
}

/// Runs `request` on `scenario` with a recording to `options.sinks`; `observer` sees every
/// cycle too (a progress bar). `on_serving` is called once the hosted server is up, before the
/// run starts, so a user can open the viewer and watch.
pub fn record(
    scenario: &Scenario,
    request: &RunRequest,
    options: &RecordOptions,
    observer: &mut dyn RunObserver,
    on_serving: &mut dyn FnMut(&ServeOptions),
    stop: &AtomicBool,
) -> Result<Recorded, SessionError> {
    let Some(flight) = scenario.flight.clone() else {
        return record_fed(
            scenario,
            request,
            &mut WholePlan,
            options,
            observer,
            on_serving,
            &mut |_| Ok(()),
            stop,
        );
    };
    // A flight's cues are logged as a live run's are, from the cockpit's poses of every cycle.
    let delivered = RefCell::new(DeliveredTrace::default());
    let mut keep = Shared(&delivered);
    let mut both = Observers(vec![observer, &mut keep]);
    let mut after = |stream: &rerun::RecordingStream| {
        let poses = &delivered.borrow().poses;
        recording::cues::log(
            stream,
            &demand_at_cycles(scenario, &flight, poses.len()),
            poses,
            scenario.config.run.control_period_s,
            &scenario.config.perception,
            None,
        )
    };
    record_fed(
        scenario,
        request,
        &mut WholePlan,
        options,
        &mut both,
        on_serving,
        &mut after,
        stop,
    )
}

/// [`record`] with the plan fed by `feed` (a live run); `after` logs what the run alone
/// knows once it is over (a live run's cues) before the recording is completed.
#[allow(clippy::too_many_arguments)]
pub fn record_fed(
    scenario: &Scenario,
    request: &RunRequest,
    feed: &mut dyn PlanFeed,
    options: &RecordOptions,
    observer: &mut dyn RunObserver,
    on_serving: &mut dyn FnMut(&ServeOptions),
    after: &mut dyn FnMut(&rerun::RecordingStream) -> Result<(), crate::recording::RecordingError>,
    stop: &AtomicBool,
) -> Result<Recorded, SessionError> {
    let platform = &scenario.platform;
    let name = format!(
        "{} / {}",
        scenario.config.run.name,
        request.controller.label()
    );
    let scene = recording::Scene::from_platform(platform)?;
    let mut warnings: Vec<String> = scene
        .skipped
        .iter()
        .map(|s| format!("recording: {s}"))
        .collect();
    let session = recording::Session::open(&options.sinks, &name)?;
    if let Some(s) = session.serving() {
        on_serving(s);
    }
    recording::blueprint::send(session.stream())?;
    scene.log(
        session.stream(),
        platform,
        &platform_info(scenario, request),
    )?;
    let mut recorder = recording::Recorder::new(
        session.stream().clone(),
        platform,
        scene,
        scenario.force_limits_n(),
        options.recorder,
    )?;
    let report = {
        let mut both = Observers(vec![observer, &mut recorder]);
        run_fed(scenario, request, feed, &mut both, stop)
    };
    let end = match &report {
        Ok(r) if r.summary.stopped_early => RunEnd::Stopped,
        Ok(_) => RunEnd::Completed,
        Err(e) => RunEnd::Failed(error_chain(e)),
    };
    after(session.stream())?;
    recorder.finish(&end)?;
    let (cycles, switches, _) = recorder.counts();
    drop(recorder);
    let serving = session.serving().cloned();
    let finished = session.finish()?;
    warnings.extend(finished.warnings);
    let undelivered = finished.undelivered;
    let file_error = finished.file_error;
    Ok(Recorded {
        report,
        file: finished.file,
        cycles,
        switches,
        warnings,
        undelivered,
        file_error,
        live: finished.live,
        serving,
    })
}

/// The static platform table of a recording (Markdown).
fn platform_info(scenario: &Scenario, request: &RunRequest) -> String {
    let p = &scenario.platform;
    let limits = scenario.force_limits_n();
    let mut s = format!(
        "# SP-120: {} ({})\n\nURDF `{}`, control period {} s, {} cycles planned.\n\n\
         | axis | guideway | stroke (m) | force limit F_max (N) | effort rating (N) | velocity rating (m/s) |\n\
         |---|---|---|---|---|---|\n",
        scenario.config.run.name,
        request.controller.label(),
        p.urdf.source,
        scenario.plan.read().period_s(),
        scenario.plan.read().len() - 1
    );
    for (i, sl) in p.sliders.iter().enumerate() {
        s.push_str(&format!(
            "| {} | {} | [{:.4}, {:.4}] | {:.0} | {:.0} | {:.2} |\n",
            i + 1,
            sl.guideway + 1,
            sl.stroke_m[0],
            sl.stroke_m[1],
            limits[i],
            sl.effort_rating_n,
            sl.velocity_rating_m_s
        ));
    }
    s
}
