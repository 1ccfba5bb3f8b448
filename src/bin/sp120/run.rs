//! `sp120 run`: one closed-loop run of a scenario, headless.

use sp120::backend::BackendKind;
use std::path::PathBuf;

use clap::Args;
use indicatif::ProgressBar;
use sp120::backend::drives::DriveDescription;
use sp120::config::ConfigSources;
use sp120::run::{CycleFrame, RunObserver};
use sp120::scenario::{BackendChoice, Scenario};
use sp120::session::{self, RecordOptions, RunReport, RunRequest};

use crate::common::{write_atomic, ModelArgs};

/// Arguments of `sp120 run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// The scenario: a TOML overlay on assets/sp120.toml (default: the built-in
    /// assets/scenarios/chichi.toml, which reads its records from assets/ground_motions/).
    #[arg(long, value_name = "FILE")]
    pub scenario: Option<PathBuf>,
    #[arg(long, help = sp120::controller::ControllerKind::help("the scenario's"))]
    pub controller: Option<String>,
    /// The plant: rapier or model (default: the scenario's).
    #[arg(long)]
    pub plant: Option<String>,
    /// Run length in seconds (default: the scenario's).
    #[arg(long)]
    pub duration: Option<f64>,
    /// Replay ground-motion records instead of the scenario's motion: one to three files (CSV
    /// `time_s,accel_g` or PEER `.AT2`) for the platform's X, Y and Z axes, comma-separated.
    #[arg(long, value_name = "FILE[,FILE[,FILE]]")]
    pub ground_motion: Option<String>,
    /// Control rate in Hz (default: the scenario's, 100 Hz).
    #[arg(long)]
    pub rate: Option<f64>,
    /// What to drive: plant (the simulated plant, default), emulated (in-process CiA 402
    /// drives), ideal (sliders exactly where commanded) or ethercat (the drives on the bus at
    /// --interface).
    #[arg(long, default_value = "plant", value_parser = clap::builder::PossibleValuesParser::new(BackendKind::names()))]
    pub backend: String,
    /// The EtherCAT network interface (with --backend ethercat), e.g. eth1.
    #[arg(long, value_name = "IFACE")]
    pub interface: Option<String>,
    /// The drive description (default: the built-in assets/drives/sp120-drives.toml).
    #[arg(long, value_name = "FILE")]
    pub drives: Option<PathBuf>,
    /// Also write the summary as JSON to this file.
    #[arg(long, value_name = "PATH.json")]
    pub summary: Option<PathBuf>,
    /// Pace the loop by the wall clock (a 90 s scenario takes 90 s), to watch it live with
    /// --serve, --connect or --spawn; real drives pace themselves.
    #[arg(long)]
    pub realtime: bool,
    #[command(flatten)]
    pub model: ModelArgs,
    #[command(flatten)]
    pub record: crate::record::RecordArgs,
}

/// The configuration of `run`: the scenario, `--config`, `--set`, then the options.
pub fn sources(args: &RunArgs) -> anyhow::Result<ConfigSources> {
    use toml::Value::String as Text;
    let mut o = args.model.sources(crate::common::Scenario::or_default(
        args.scenario.as_deref(),
    ))?;
    if let Some(c) = &args.controller {
        o = o.flag("--controller", "controller.kind", Text(c.clone()));
    }
    if let Some(p) = &args.plant {
        o = o.flag("--plant", "plant.kind", Text(p.clone()));
    }
    o = crate::common::timing_flags(o, args.duration, args.rate)?;
    if let Some(files) = &args.ground_motion {
        let files: Vec<&str> = files.split(',').map(str::trim).collect();
        anyhow::ensure!(
            (1..=3).contains(&files.len()) && files.iter().all(|f| !f.is_empty()),
            "--ground-motion takes one to three comma-separated files (X, Y, Z)"
        );
        let flag = "--ground-motion";
        o = o.flag(flag, "motion.source", Text("ground_motion".into()));
        o = o.flag(flag, "run.name", Text("ground motion".into()));
        let keys = [
            "motion.ground_motion.x",
            "motion.ground_motion.y",
            "motion.ground_motion.z",
        ];
        for (axis, key) in keys.into_iter().enumerate() {
            let file = files.get(axis).map_or(String::new(), |f| f.to_string());
            o = o.flag(flag, key, Text(file));
        }
    }
    Ok(o)
}

/// A progress bar on a terminal, nothing otherwise.
pub struct Progress {
    bar: Option<ProgressBar>,
}

impl Progress {
    /// A bar over `cycles` cycles, shown only when stderr is a terminal.
    pub fn new(cycles: usize, label: &str) -> Self {
        Self {
            bar: crate::common::progress_bar(cycles, label, " cycles"),
        }
    }

    /// A spinner counting cycles, for a run of unknown length (a live one).
    pub fn spinner(label: &str) -> Self {
        let bar = crate::common::progress_bar(0, label, " cycles").inspect(|b| {
            if let Ok(style) = indicatif::ProgressStyle::with_template(
                "{prefix:>12} {spinner} {pos} cycles ({elapsed})",
            ) {
                b.set_style(style);
            }
        });
        Self { bar }
    }

    /// Finishes and clears the bar.
    pub fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

impl RunObserver for Progress {
    fn on_cycle(&mut self, frame: &CycleFrame<'_>) -> Result<(), sp120::run::ObserverError> {
        if let Some(b) = &self.bar {
            if frame.cycle.is_multiple_of(64) {
                b.set_position(frame.cycle as u64);
            }
        }
        Ok(())
    }
}

/// `sp120 run`: the run, its recording, and the summary.
pub fn run(args: &RunArgs) -> anyhow::Result<()> {
    // First, so a signal at any time after start-up ends the run cleanly.
    let stop = crate::signal::stop_flag()?;
    let scenario = crate::signal::interruptible(|| -> anyhow::Result<Scenario> {
        let config = sources(args)?.resolve()?;
        let platform = args.model.platform(&config)?;
        Ok(Scenario::build(config, platform)?)
    })?;
    for note in &scenario.notes {
        eprintln!("note: {note}");
    }
    let sinks = args.record.sinks()?;
    let mut progress = Progress::new(scenario.plan.read().len() - 1, &scenario.controller.label());
    let mut pacer = sp120::run::Pacer::new();
    let mut paced = if args.realtime {
        sp120::run::Observers(vec![&mut progress, &mut pacer])
    } else {
        sp120::run::Observers(vec![&mut progress])
    };
    let request = RunRequest::new(&scenario).backend(backend_choice(
        &args.backend,
        &args.interface,
        &args.drives,
    )?);
    let report = if sinks.any() {
        let options = RecordOptions {
            sinks,
            recorder: sp120::recording::RecorderOptions {
                batch_cycles: args.record.batch_cycles,
                ..Default::default()
            },
        };
        let recorded = session::record(
            &scenario,
            &request,
            &options,
            &mut paced,
            &mut crate::record::print_serving,
            stop,
        );
        drop(paced);
        progress.finish();
        crate::record::finish(recorded?)?
    } else {
        let report = session::run(&scenario, &request, &mut paced, stop);
        drop(paced);
        progress.finish();
        (report?, None, None)
    };
    let (report, live, lost) = report;
    if let Some(path) = &args.summary {
        write_atomic(path, serde_json::to_string_pretty(&report)?.as_bytes())?;
    }
    print_summary(&report);
    let stopped_by = report
        .summary
        .stopped_early
        .then(crate::signal::exit_status)
        .flatten();
    if report.summary.stopped_early {
        eprintln!(
            "stopped early on request after {} cycles",
            report.summary.cycles
        );
    }
    if let Some(code) = stopped_by {
        return Err(crate::common::StoppedBySignal(code).into());
    }
    if let Some(reason) = lost {
        // The user asked for a file, a viewer or a server and did not get the run: a failure,
        // reported after the summary.
        anyhow::bail!("{reason}");
    }
    if let Some(live) = live {
        // The summary is out; the hosted server stays up for the viewers until Ctrl-C.
        eprintln!("run finished; still serving (addresses above), press Ctrl-C to stop");
        crate::signal::wait_for_stop(stop);
        drop(live);
    }
    Ok(())
}

/// The backend named by `--backend`, `--interface` and `--drives`.
pub fn backend_choice(
    backend: &str,
    interface: &Option<String>,
    drives: &Option<PathBuf>,
) -> anyhow::Result<BackendChoice> {
    let drives = || -> anyhow::Result<DriveDescription> {
        Ok(match drives {
            Some(p) => DriveDescription::from_file(p)?,
            None => DriveDescription::shipped()?,
        })
    };
    let Some(kind) = BackendKind::parse(backend) else {
        anyhow::bail!(
            "--backend {backend}: not one of {}",
            BackendKind::names().join(", ")
        );
    };
    if interface.is_some() && kind != BackendKind::Ethercat {
        anyhow::bail!("--interface is only used with --backend ethercat");
    }
    Ok(match kind {
        BackendKind::Emulated => BackendChoice::Emulated(drives()?),
        BackendKind::Ideal => BackendChoice::Ideal,
        BackendKind::Ethercat => {
            let Some(interface) = interface.clone() else {
                anyhow::bail!("--backend ethercat needs --interface IFACE (see `sp120 drives`)");
            };
            #[cfg(feature = "ethercat")]
            {
                BackendChoice::Ethercat {
                    link: sp120::backend::ethercat::Link::Interface(interface),
                    drives: drives()?,
                }
            }
            #[cfg(not(feature = "ethercat"))]
            {
                let _ = interface;
                anyhow::bail!("this sp120 was built without the `ethercat` feature");
            }
        }
        BackendKind::Plant => BackendChoice::Plant,
    })
}

/// Prints a run's pilot cues: demanded against delivered, and as perceived.
pub fn print_cues(
    demanded: &sp120::live::PilotCues,
    perceived: Option<&sp120::cueing::perception::PerceptionMetrics>,
    workspace_use: f64,
) {
    println!(
        "transport delay {:.1} ms ({} channel, correlation {:.3})",
        1e3 * demanded.transport_delay_s,
        demanded.delay_channel,
        demanded.delay_correlation
    );
    println!("demanded by the washout against delivered by the platform:");
    println!("cue     RMS error   demanded RMS  delivered RMS  correlation  false cues");
    for (name, c) in sp120::live::cues::CHANNELS.iter().zip(&demanded.channels) {
        println!(
            "{name:<4} {:>12.4e} {:>13.4e} {:>14.4e} {:>12.3} {:>10.2} %",
            c.rms_error,
            c.demanded_rms,
            c.delivered_rms,
            c.correlation,
            100.0 * c.false_cue_fraction
        );
    }
    println!(
        "workspace use: {:.1} % of the stroke of the slider that swept the most",
        100.0 * workspace_use
    );
    if let Some(p) = perceived {
        println!("perceived in the aircraft against perceived on the platform (vestibular model):");
        println!("cue     RMS error  correlation  false cues");
        for (c, name) in sp120::live::cues::CHANNELS.iter().enumerate() {
            let corr = p.correlation[c].map_or_else(|| "-".to_string(), |r| format!("{r:.3}"));
            println!(
                "{name:<4} {:>12.4e} {corr:>12} {:>10.2} %",
                p.rms_error[c],
                100.0 * p.false_cue_share[c]
            );
        }
    }
}

/// Prints a run's summary as a readable table.
pub fn print_summary(r: &RunReport) {
    let s = &r.summary;
    println!(
        "scenario {} | controller {} | plant {} | {} cycles at {} Hz | cam {:?} (content {:.2} Hz, threshold {:.2} Hz)",
        r.scenario,
        s.controller,
        s.backend,
        s.cycles,
        (1.0 / s.control_period_s).round(),
        r.cam.method,
        r.cam.content_hz,
        r.cam.threshold_hz
    );
    println!("                      roll          pitch         yaw");
    let a = &s.rms_attitude_error_rad;
    let m = &s.max_attitude_error_rad;
    println!(
        "RMS error (rad)  {:>12.4e}  {:>12.4e}  {:>12.4e}",
        a.roll, a.pitch, a.yaw
    );
    println!(
        "max error (rad)  {:>12.4e}  {:>12.4e}  {:>12.4e}",
        m.roll, m.pitch, m.yaw
    );
    println!(
        "RMS translation error {:.4e} m | max time-index lag {:.4} s | master switches {} | saturated {:.2} % | max setpoint acceleration {:.2} m/s^2",
        s.rms_translation_error_m,
        s.max_time_index_lag_s,
        s.master_switches,
        100.0 * s.saturated_fraction,
        s.max_setpoint_acceleration_m_s2
    );
    let st = &s.index_steps;
    if st.switches > 0 {
        println!(
            "time index: its advance strays from one period by {:.3e} s RMS at the {} master switches, {:.3e} s elsewhere",
            st.rms_at_switches_s, st.switches, st.rms_elsewhere_s
        );
    }
    if let Some(fl) = &r.flight {
        print_cues(
            &fl.demanded_vs_delivered,
            fl.perceived.as_ref(),
            fl.workspace_use,
        );
    }
    if let Some(kg) = s.payload_estimate_kg {
        println!("payload estimated online: {kg:.1} kg at the end of the run");
    }
    let f = &r.fidelity;
    println!(
        "time base: RMS time-index lag {:.4} s | RMS translation error against the wall-clock plan {:.4e} m",
        f.rms_time_index_lag_s, f.rms_translation_wallclock_m
    );
    for (axis, a) in ["x", "y", "z"].iter().zip(&f.accel) {
        if let Some(a) = a {
            println!(
                "table acceleration {axis}: NRMSE {:.4} | spectrum outside the band {:.1} % | PGA error {:.2} % (target PGA {:.3} m/s^2)",
                a.accel_nrmse,
                100.0 * a.spectrum_outside_share,
                100.0 * a.pga_error_ratio,
                a.target_pga_m_s2
            );
        }
    }
    println!(
        "fallbacks: no root {} ({} with the master ahead of the plan), still master {}, several roots {} | controller cycle median {:.0} ns, p99 {:.0} ns",
        s.fallbacks.no_root,
        s.fallbacks.no_root_master_ahead,
        s.fallbacks.flat,
        s.fallbacks.chosen_of_many,
        s.controller_cycle_ns.median,
        s.controller_cycle_ns.p99
    );
    if let Some(c) = s.min_clearance_m {
        println!(
            "max closure error {:.3e} m | min clearance {:.4} m | FK vs body pose {:.3e} m",
            s.max_closure_error_m, c, s.fk_vs_body_pose_m
        );
    }
    let Some(v) = &r.supervisor else {
        println!("supervisor: none (an unsupervised run)");
        return;
    };
    println!(
        "supervisor: soft start {} cycles, stop {} cycles, park {} cycles | watchdog: {} stale, {} late, max {} in a row",
        v.soft_start_cycles,
        v.stop_cycles,
        v.park_cycles,
        v.watchdog.stale_feedback,
        v.watchdog.missed_deadlines,
        v.watchdog.max_consecutive
    );
    let k = &v.peaks;
    println!(
        "peaks: setpoint velocity {:.3} m/s (axis {}), acceleration {:.2} m/s^2 (axis {}), following error {:.2e} m (axis {})",
        k.setpoint_velocity_m_s.value,
        k.setpoint_velocity_m_s.axis,
        k.setpoint_acceleration_m_s2.value,
        k.setpoint_acceleration_m_s2.axis,
        k.following_error_m.value,
        k.following_error_m.axis
    );
    if let Some(t) = &v.timing {
        println!(
            "cycle timing: {} cycles, {} missed deadlines ({} frames with the previous cycle's outputs), {} working-counter errors, {} | jitter median {:.0} ns, p99 {:.0} ns, max {:.0} ns | round trip median {:.0} ns, p99 {:.0} ns, max {:.0} ns",
            t.cycles,
            t.missed_deadlines,
            t.late_outputs,
            t.working_counter_errors,
            if t.distributed_clocks { "locked to SYNC0" } else { "host clock" },
            t.jitter_median_ns,
            t.jitter_p99_ns,
            t.jitter_max_ns,
            t.round_trip_median_ns,
            t.round_trip_p99_ns,
            t.round_trip_max_ns
        );
    }
}
