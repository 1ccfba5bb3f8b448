//! `sp120 live`: a flight model (or a flight log against the clock) drives the platform through
//! the washout, with the same supervisor, recording and summary as `sp120 run`.

use std::path::PathBuf;

use clap::Args;
use sp120::config::ConfigSources;
use sp120::live::SourceSpec;
use sp120::session::{self, LiveOptions, LiveReport, RecordOptions};

use crate::common::{write_atomic, ModelArgs};

/// Arguments of `sp120 live`.
#[derive(Debug, Args)]
pub struct LiveArgs {
    /// Where aircraft states come from: `fgnetfdm://HOST:PORT` (FlightGear's native FDM, as
    /// FlightGear and JSBSim send it), `xplane://HOST:PORT` (X-Plane's UDP DATA), both bound
    /// on this machine, or `csv:FILE` (a flight log replayed against the clock;
    /// `csv:builtin:assets/flights/NAME.csv` for a shipped one).
    #[arg(long, value_name = "SOURCE")]
    pub source: String,
    /// A scenario overlay on assets/sp120.toml (controller, plant, [cueing], [live]).
    #[arg(long, value_name = "FILE")]
    pub scenario: Option<PathBuf>,
    #[arg(long, help = sp120::controller::ControllerKind::help("the config's"))]
    pub controller: Option<String>,
    /// M: plan each cue M control periods late, so the ECAM sees M periods ahead (default:
    /// [live] lookahead_periods).
    #[arg(long, value_name = "M")]
    pub lookahead: Option<usize>,
    /// A [cueing] preset (classical, gentle, mpc) or a TOML overlay file holding a [cueing] table
    /// (default: the config's [cueing]).
    #[arg(long, value_name = "PRESET|FILE")]
    pub cueing: Option<String>,
    /// Stop after this many seconds (default: when the source ends or falls silent).
    #[arg(long)]
    pub duration: Option<f64>,
    /// Pace a csv: source by the wall clock; network sources are always paced.
    #[arg(long)]
    pub realtime: bool,
    /// What to drive: plant (default), emulated, ideal or ethercat, as for `sp120 run`.
    #[arg(long, default_value = "plant", value_parser = clap::builder::PossibleValuesParser::new(sp120::backend::BackendKind::names()))]
    pub backend: String,
    /// The EtherCAT network interface (with --backend ethercat).
    #[arg(long, value_name = "IFACE")]
    pub interface: Option<String>,
    /// The drive description (default: the built-in assets/drives/sp120-drives.toml).
    #[arg(long, value_name = "FILE")]
    pub drives: Option<PathBuf>,
    /// Also write the summary as JSON to this file.
    #[arg(long, value_name = "PATH.json")]
    pub summary: Option<PathBuf>,
    /// The look-ahead trade-off instead of one run: a csv: source run for each M of this list
    /// and each controller of --controllers, as a table (the README's), on all cores.
    #[arg(long, value_name = "M,M,...")]
    pub lookaheads: Option<String>,
    /// The controllers of --lookaheads.
    #[arg(long, default_value_t = sp120::controller::ControllerKind::one_of_each_list())]
    pub controllers: String,
    #[command(flatten)]
    pub model: ModelArgs,
    #[command(flatten)]
    pub record: crate::record::RecordArgs,
}

fn sources(args: &LiveArgs) -> anyhow::Result<ConfigSources> {
    use toml::Value::String as Text;
    let scenario = match &args.scenario {
        Some(p) => crate::common::Scenario::File(p),
        None => crate::common::Scenario::None,
    };
    let mut o = args.model.sources(scenario)?;
    o = o.flag("live", "run.name", Text("live".into()));
    o = crate::common::cueing_flags(o, &args.controller, args.lookahead, &args.cueing, true)?;
    crate::common::timing_flags(o, args.duration, None)
}

/// `sp120 live`.
pub fn run(args: &LiveArgs) -> anyhow::Result<()> {
    let stop = crate::signal::stop_flag()?;
    let source = SourceSpec::parse(&args.source)?;
    let config = sources(args)?.resolve()?;
    let platform = args.model.platform(&config)?;
    if let Some(list) = &args.lookaheads {
        let SourceSpec::Csv(file) = &source else {
            anyhow::bail!("--lookaheads needs a csv: source (the same flight for every run)");
        };
        let ms = list
            .split(',')
            .map(|m| m.trim().parse::<usize>())
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| anyhow::anyhow!("--lookaheads {list}: {e}"))?;
        let kinds = sp120::controller::ControllerKind::parse_list(
            &args.controllers,
            config.controller.fixed_master,
        )?;
        let jobs = std::thread::available_parallelism().map_or(1, |n| n.get());
        eprintln!(
            "{} live runs of {file} on {jobs} threads ...",
            ms.len() * kinds.len()
        );
        let rows = session::lookahead_study(&config, &platform, file, &ms, &kinds, jobs, stop)?;
        println!("{}", session::LOOKAHEAD_HEADER);
        for r in &rows {
            println!("{}", r.markdown(config.run.control_period_s));
        }
        if let Some(path) = &args.summary {
            write_atomic(path, serde_json::to_string_pretty(&rows)?.as_bytes())?;
        }
        return Ok(());
    }
    let backend = crate::run::backend_choice(&args.backend, &args.interface, &args.drives)?;
    let controller = match &args.controller {
        Some(c) => Some(sp120::controller::ControllerKind::parse(
            c,
            config.controller.fixed_master,
        )?),
        None => None,
    };
    let realtime = args.realtime || !matches!(source, SourceSpec::Csv(_));
    if matches!(source, SourceSpec::Udp { .. }) {
        eprintln!("waiting for {} ...", args.source);
    }
    let options = LiveOptions {
        controller,
        backend,
        realtime,
    };
    let sinks = args.record.sinks()?;
    let record = sinks.any().then(|| RecordOptions {
        sinks,
        recorder: sp120::recording::RecorderOptions {
            batch_cycles: args.record.batch_cycles,
            ..Default::default()
        },
    });
    let mut progress = crate::run::Progress::spinner("live");
    let outcome = session::live(
        config,
        platform,
        &source,
        &options,
        record.as_ref(),
        &mut progress,
        &mut crate::record::print_serving,
        stop,
    );
    progress.finish();
    let outcome = match outcome {
        // A signal while waiting for the first state: nothing ran, so nothing to report.
        Err(e @ session::SessionError::Live(sp120::live::LiveFeedError::Stopped { .. })) => {
            return Err(match crate::signal::exit_status() {
                Some(code) => crate::common::StoppedBySignal(code).into(),
                None => e.into(),
            });
        }
        other => other?,
    };
    let (report, live, lost) = match outcome.recording {
        Some(rec) => crate::record::finish(rec.with_report(outcome.report))?,
        None => (outcome.report?, None, None),
    };
    if let Some(path) = &args.summary {
        write_atomic(path, serde_json::to_string_pretty(&report)?.as_bytes())?;
    }
    crate::run::print_summary(&report.run);
    print_live(&report);
    if let Some(s) = &report.live.silence {
        eprintln!(
            "stopped: no accepted state since t = {:.3} s (noticed at {:.3} s; live.stale_after_s); stopped and parked",
            s.last_accepted_s, s.noticed_s
        );
    } else if report.run.summary.stopped_early {
        eprintln!(
            "stopped early on request after {} cycles",
            report.run.summary.cycles
        );
        if let Some(code) = crate::signal::exit_status() {
            return Err(crate::common::StoppedBySignal(code).into());
        }
    }
    if let Some(reason) = lost {
        anyhow::bail!("{reason}");
    }
    if let Some(live) = live {
        eprintln!("run finished; still serving (addresses above), press Ctrl-C to stop");
        crate::signal::wait_for_stop(stop);
        drop(live);
    }
    if report.live.silence.is_some() {
        anyhow::bail!("the source fell silent");
    }
    Ok(())
}

fn print_live(r: &LiveReport) {
    let l = &r.live;
    let g = &l.gate;
    println!(
        "live: {} | look-ahead M = {} ({:.0} ms) | gate: {} accepted, {} malformed, {} non-finite, {} implausible, {} duplicate, {} late, {} spike-limited",
        l.source,
        l.lookahead_periods,
        1e3 * l.lookahead_delay_s,
        g.accepted,
        g.malformed,
        g.non_finite,
        g.implausible,
        g.duplicate,
        g.late,
        g.spike_limited
    );
    println!(
        "feed: {} cycles without new data, workspace-limited {} (scale down to {:.3}, cut at once {}), {} cues refused, {} extrapolated samples held",
        l.feed.cycles_without_data,
        l.feed.workspace_limited,
        l.feed.min_workspace_scale,
        l.feed.workspace_cut,
        l.feed.cues_refused,
        l.feed.extrapolation_held
    );
    super::run::print_cues(
        &l.demanded_vs_delivered,
        l.perceived.as_ref(),
        l.workspace_use,
    );
    if let Some(m) = &l.mpc {
        let us = |t: Option<f64>| t.map_or_else(|| "-".to_string(), |t| format!("{:.0}", t * 1e6));
        println!(
            "mpc: {} periods, {} unconstrained, {} interior-point solves, {} fallbacks to the washout ({} kinematics, {} iterations, {} time, {} numerical), {} with slack, {} over the time budget | solve median {} us, p99 {} us, max {} us",
            m.solves,
            m.unconstrained,
            m.interior_point_solves,
            m.fallbacks,
            m.fallback_setup,
            m.fallback_iterations,
            m.fallback_time,
            m.fallback_numerical,
            m.slack_used,
            m.over_budget,
            us(m.solve_time_median_s),
            us(m.solve_time_p99_s),
            us(m.solve_time_max_s)
        );
    }
    if let Some(t) = &l.pacing {
        println!(
            "paced loop: {} cycles, {} missed deadlines | wake-up lateness median {:.0} us, p99 {:.0} us, max {:.0} us",
            t.cycles,
            t.missed_deadlines,
            t.jitter_median_ns / 1e3,
            t.jitter_p99_ns / 1e3,
            t.jitter_max_ns / 1e3
        );
    }
}
