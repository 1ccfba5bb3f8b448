//! `sp120 run`: one closed-loop run of a scenario, headless.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;
use sp120::backend::drives::DriveDescription;
use sp120::config::Config;
use sp120::recording;
use sp120::run::{run_closed_loop, CycleFrame, RunObserver, RunSummary};
use sp120::scenario::{BackendChoice, CamReport, Scenario};
use sp120::supervisor::SupervisorReport;

use crate::common::{write_atomic, ModelArgs};

/// The scenario `sp120 run` uses when none is given: the paper's experiment.
pub const DEFAULT_SCENARIO: &str = include_str!("../../../assets/scenarios/chichi.toml");
/// Its name in messages.
pub const DEFAULT_SCENARIO_NAME: &str = "assets/scenarios/chichi.toml (built in)";

/// Arguments of `sp120 run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// The scenario: a TOML overlay on assets/sp120.toml (default: the built-in
    /// assets/scenarios/chichi.toml, which reads its records from assets/ground_motions/).
    #[arg(long, value_name = "FILE")]
    pub scenario: Option<PathBuf>,
    /// switching, fixed, fixed:i (i = 1..6) or independent (default: the scenario's).
    #[arg(long)]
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
    /// drives) or ethercat (the drives on the bus at --interface).
    #[arg(long, default_value = "plant", value_parser = ["plant", "emulated", "ethercat"])]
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
    #[command(flatten)]
    pub model: ModelArgs,
    #[command(flatten)]
    pub record: crate::record::RecordArgs,
}

/// A run's summary with the scenario facts around it.
#[derive(Debug, Serialize)]
pub struct RunReport {
    /// The scenario name.
    pub scenario: String,
    /// The cam method.
    pub cam: CamReport,
    /// The metrics.
    #[serde(flatten)]
    pub summary: RunSummary,
    /// What the safety supervisor did.
    pub supervisor: SupervisorReport,
}

/// Loads the config for a run: shipped defaults, `--config`, the scenario, then the options.
pub fn load_config(
    model: &ModelArgs,
    scenario: Option<&Path>,
    overrides: &[(&str, toml::Value)],
) -> anyhow::Result<Config> {
    let mut texts: Vec<(String, String)> = Vec::new();
    if let Some(c) = &model.config {
        texts.push((c.display().to_string(), read(c)?));
    }
    match scenario {
        Some(s) => texts.push((s.display().to_string(), read(s)?)),
        None => texts.push((DEFAULT_SCENARIO_NAME.into(), DEFAULT_SCENARIO.into())),
    }
    let mut cli = toml::Table::new();
    for (key, value) in overrides {
        insert_dotted(&mut cli, key, value.clone());
    }
    if !cli.is_empty() {
        texts.push(("the command line".into(), toml::to_string(&cli)?));
    }
    let named: Vec<(&str, &str)> = texts
        .iter()
        .map(|(n, t)| (n.as_str(), t.as_str()))
        .collect();
    Ok(Config::from_overlay_texts(&named)?)
}

fn read(path: &Path) -> anyhow::Result<String> {
    std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))
}

fn insert_dotted(table: &mut toml::Table, key: &str, value: toml::Value) {
    match key.split_once('.') {
        Some((head, rest)) => {
            let sub = table
                .entry(head.to_string())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()));
            if let toml::Value::Table(t) = sub {
                insert_dotted(t, rest, value);
            }
        }
        None => {
            table.insert(key.to_string(), value);
        }
    }
}

/// The options of `run` as config keys.
pub fn overrides(args: &RunArgs) -> anyhow::Result<Vec<(&'static str, toml::Value)>> {
    use toml::Value::{Float, String as Text};
    let mut o = Vec::new();
    if let Some(c) = &args.controller {
        o.push(("controller.kind", Text(c.clone())));
    }
    if let Some(p) = &args.plant {
        o.push(("plant.kind", Text(p.clone())));
    }
    if let Some(d) = args.duration {
        anyhow::ensure!(
            d.is_finite() && d > 0.0,
            "--duration must be a positive number of seconds"
        );
        o.push(("run.duration_s", Float(d)));
    }
    if let Some(r) = args.rate {
        anyhow::ensure!(
            r.is_finite() && r > 0.0,
            "--rate must be a positive number of Hz"
        );
        o.push(("run.control_period_s", Float(1.0 / r)));
    }
    if let Some(files) = &args.ground_motion {
        let files: Vec<&str> = files.split(',').map(str::trim).collect();
        anyhow::ensure!(
            (1..=3).contains(&files.len()) && files.iter().all(|f| !f.is_empty()),
            "--ground-motion takes one to three comma-separated files (X, Y, Z)"
        );
        o.push(("motion.source", Text("ground_motion".into())));
        o.push(("run.name", Text("ground motion".into())));
        let keys = [
            "motion.ground_motion.x",
            "motion.ground_motion.y",
            "motion.ground_motion.z",
        ];
        for (axis, key) in keys.into_iter().enumerate() {
            let file = files.get(axis).map_or(String::new(), |f| f.to_string());
            o.push((key, Text(file)));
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
        let bar = std::io::stderr().is_terminal().then(|| {
            let bar = ProgressBar::new(cycles as u64);
            if let Ok(style) =
                ProgressStyle::with_template("{prefix:>12} [{bar:30}] {pos}/{len} cycles ({eta})")
            {
                bar.set_style(style.progress_chars("=> "));
            }
            bar.set_prefix(label.to_string());
            bar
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
    fn on_cycle(&mut self, frame: &CycleFrame<'_>) -> Result<(), String> {
        if let Some(b) = &self.bar {
            if frame.cycle % 64 == 0 {
                b.set_position(frame.cycle as u64);
            }
        }
        Ok(())
    }
}

/// Runs one controller on a built scenario.
#[allow(dead_code)] // the plant-only entry point other subcommands call
pub fn run_scenario(
    scenario: &Scenario,
    controller: sp120::controller::ControllerKind,
    observer: &mut dyn RunObserver,
    stop: &std::sync::atomic::AtomicBool,
) -> anyhow::Result<RunReport> {
    run_scenario_on(scenario, controller, &BackendChoice::Plant, observer, stop)
}

/// Runs one controller on a built scenario against the backend chosen, behind the supervisor.
pub fn run_scenario_on(
    scenario: &Scenario,
    controller: sp120::controller::ControllerKind,
    choice: &BackendChoice,
    observer: &mut dyn RunObserver,
    stop: &std::sync::atomic::AtomicBool,
) -> anyhow::Result<RunReport> {
    let mut ctrl = scenario.controller(controller)?;
    let mut backend = scenario.supervised(scenario.backend_of(choice)?)?;
    let out = run_closed_loop(
        &scenario.platform,
        &scenario.config.kinematics,
        &scenario.plan,
        &mut backend,
        ctrl.as_mut(),
        observer,
        stop,
    )?;
    Ok(RunReport {
        scenario: scenario.config.run.name.clone(),
        cam: scenario.cam_report(),
        summary: out.summary,
        supervisor: backend.report(),
    })
}

/// `sp120 run`: the run, its recording, and the summary.
pub fn run(args: &RunArgs) -> anyhow::Result<()> {
    // First, so a signal at any time after start-up ends the run cleanly.
    let stop = crate::signal::stop_flag()?;
    let config = load_config(&args.model, args.scenario.as_deref(), &overrides(args)?)?;
    let platform = args.model.platform(&config)?;
    let scenario = Scenario::build(config, platform)?;
    let sinks = args.record.sinks()?;
    let mut progress = Progress::new(scenario.plan.len() - 1, &scenario.controller.label());
    let choice = backend_choice(args)?;
    let report = if sinks.any() {
        record_run(args, &scenario, &choice, &sinks, &mut progress, stop)?
    } else {
        let report = run_scenario_on(&scenario, scenario.controller, &choice, &mut progress, stop);
        progress.finish();
        report?
    };
    print_summary(&report);
    if report.summary.stopped_early {
        eprintln!(
            "stopped early on request after {} cycles",
            report.summary.cycles
        );
    }
    if let Some(path) = &args.summary {
        write_atomic(path, serde_json::to_string_pretty(&report)?.as_bytes())?;
    }
    Ok(())
}

/// The backend named by `--backend`, `--interface` and `--drives`.
fn backend_choice(args: &RunArgs) -> anyhow::Result<BackendChoice> {
    let drives = || -> anyhow::Result<DriveDescription> {
        Ok(match &args.drives {
            Some(p) => DriveDescription::from_file(p)?,
            None => DriveDescription::shipped()?,
        })
    };
    if args.interface.is_some() && args.backend != "ethercat" {
        anyhow::bail!("--interface is only used with --backend ethercat");
    }
    Ok(match args.backend.as_str() {
        "emulated" => BackendChoice::Emulated(drives()?),
        "ethercat" => {
            let Some(interface) = args.interface.clone() else {
                anyhow::bail!("--backend ethercat needs --interface IFACE (see `sp120 drives`)");
            };
            #[cfg(feature = "ethercat")]
            {
                BackendChoice::Ethercat {
                    interface,
                    drives: drives()?,
                }
            }
            #[cfg(not(feature = "ethercat"))]
            {
                let _ = interface;
                anyhow::bail!("this sp120 was built without the `ethercat` feature");
            }
        }
        _ => BackendChoice::Plant,
    })
}

/// A run with its recording: the file is completed (and a failed run's recording kept, with
/// the failure as its last event) before the run's error is returned.
fn record_run(
    args: &RunArgs,
    scenario: &Scenario,
    choice: &BackendChoice,
    sinks: &recording::SinkOptions,
    progress: &mut Progress,
    stop: &'static std::sync::atomic::AtomicBool,
) -> anyhow::Result<RunReport> {
    let (urdf, urdf_name) = crate::record::urdf_text(&args.model)?;
    let name = format!(
        "{} / {}",
        scenario.config.run.name,
        scenario.controller.label()
    );
    let scene = recording::Scene::from_urdf(&scenario.platform, &urdf, &urdf_name)?;
    for s in &scene.skipped {
        eprintln!("warning: recording: {s}");
    }
    let session = recording::Session::open(sinks, &name)?;
    if let Some(s) = session.serving() {
        crate::record::print_serving(s);
    }
    recording::blueprint::send(session.stream())?;
    let limits = scenario.force_limits_n();
    scene.log(
        session.stream(),
        &scenario.platform,
        &platform_info(scenario, &urdf_name),
    )?;
    let mut recorder = recording::Recorder::new(
        session.stream().clone(),
        &scenario.platform,
        scene,
        limits,
        scenario.plan.period_s(),
        scenario.plan.end_s(),
        recording::RecorderOptions {
            batch_cycles: args.record.batch_cycles,
            ..Default::default()
        },
    )?;
    let report = {
        let mut tee = crate::record::Tee(progress, &mut recorder);
        run_scenario_on(scenario, scenario.controller, choice, &mut tee, stop)
    };
    progress.finish();
    let end = match &report {
        Ok(r) if r.summary.stopped_early => recording::RunEnd::Stopped,
        Ok(_) => recording::RunEnd::Completed,
        Err(e) => recording::RunEnd::Failed(format!("{e:#}")),
    };
    recorder.finish(&end)?;
    let (cycles, switches, _) = recorder.counts();
    drop(recorder);
    let finished = session.finish()?;
    for w in &finished.warnings {
        eprintln!("warning: {w}");
    }
    if let Some((path, messages)) = &finished.file {
        eprintln!(
            "recording: {} ({cycles} cycles, {switches} master switches, {messages} messages)",
            path.display(),
        );
    }
    let report = report?;
    if let Some(live) = finished.live {
        if let Some(s) = &sinks.serve {
            crate::record::print_serving(s);
        }
        eprintln!("run finished; still serving, press Ctrl-C to stop");
        crate::signal::wait_for_stop(stop);
        drop(live);
    }
    Ok(report)
}

/// The static platform table of a recording (Markdown).
fn platform_info(scenario: &Scenario, urdf: &str) -> String {
    let p = &scenario.platform;
    let limits = scenario.force_limits_n();
    let mut s = format!(
        "# SP-120: {} ({})\n\nURDF `{urdf}`, control period {} s, {} cycles planned.\n\n\
         | axis | guideway | stroke (m) | force limit F_max (N) | effort rating (N) | velocity rating (m/s) |\n\
         |---|---|---|---|---|---|\n",
        scenario.config.run.name,
        scenario.controller.label(),
        scenario.plan.period_s(),
        scenario.plan.len() - 1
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
    let v = &r.supervisor;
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
            "cycle timing: {} cycles, {} missed deadlines, {} working-counter errors, {} | jitter median {:.0} ns, p99 {:.0} ns, max {:.0} ns",
            t.cycles,
            t.missed_deadlines,
            t.working_counter_errors,
            if t.distributed_clocks { "locked to SYNC0" } else { "host clock" },
            t.jitter_median_ns,
            t.jitter_p99_ns,
            t.jitter_max_ns
        );
    }
}
