//! `sp120 omct`: the Objective Motion Cueing Test on the whole chain.

use std::path::PathBuf;

use anyhow::Context;
use clap::Args;
use sp120::omct::{self, OmctOptions, OmctTest};

use crate::common::{write_atomic, ModelArgs};

/// Arguments of `sp120 omct`.
#[derive(Debug, Args)]
pub struct OmctArgs {
    /// The tests: all, direct (the six direct ones), or names (roll, pitch, yaw, surge, sway,
    /// heave, pitch-surge, roll-sway, surge-pitch, sway-roll), comma-separated.
    #[arg(long, default_value = "all")]
    pub tests: String,
    /// The frequencies (rad/s), comma-separated (default: the standard's twelve, 0.1 to 15.85).
    #[arg(long, value_name = "W,W,...")]
    pub frequencies: Option<String>,
    /// A [cueing] preset (classical, gentle, mpc) or a TOML overlay file holding a [cueing] table.
    #[arg(long, value_name = "PRESET|FILE")]
    pub cueing: Option<String>,
    #[arg(long, help = sp120::controller::ControllerKind::help("the config's"))]
    pub controller: Option<String>,
    /// What to drive: plant (default), emulated, or ideal (sliders exactly where commanded: the
    /// cueing and the controller alone).
    #[arg(long, default_value = "plant", value_parser = clap::builder::PossibleValuesParser::new(sp120::backend::BackendKind::rerunnable_names()))]
    pub backend: String,
    /// M: the live look-ahead in periods (default: [live] lookahead_periods).
    #[arg(long, value_name = "M")]
    pub lookahead: Option<usize>,
    /// Write Bode plots (PNG) of each test into this directory.
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
    /// Print the results as JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Also write the results as JSON to this file.
    #[arg(long, value_name = "PATH.json")]
    pub summary: Option<PathBuf>,
    /// Threads (default: all cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Rerun this baseline's tests, frequencies, configuration, controller and backend, and
    /// exit non-zero, naming the test and frequency, when a gain or phase moved past its
    /// tolerance.
    #[arg(long, value_name = "FILE.json")]
    pub baseline: Option<PathBuf>,
    /// With --baseline: (re)write it from this command's run instead of checking it.
    #[arg(long)]
    pub update: bool,
    #[command(flatten)]
    pub record: crate::record::ResultsRecordArgs,
    #[command(flatten)]
    pub model: ModelArgs,
}

/// `sp120 omct`.
pub fn run(args: &OmctArgs) -> anyhow::Result<()> {
    let stop = crate::signal::stop_flag()?;
    if let (Some(path), false) = (&args.baseline, args.update) {
        return check_baseline(args, path, stop);
    }
    if args.update && args.baseline.is_none() {
        anyhow::bail!("--update needs --baseline FILE.json");
    }
    run_fresh(args, stop)
}

fn check_baseline(
    args: &OmctArgs,
    path: &std::path::Path,
    stop: &std::sync::atomic::AtomicBool,
) -> anyhow::Result<()> {
    let baseline = omct::baseline::OmctBaseline::read(path)?;
    let config = baseline.config(path)?;
    let platform = args.model.platform(&config)?;
    let (tests, frequencies_rad_s) = baseline.cases();
    let options = OmctOptions {
        tests,
        frequencies_rad_s,
        controller: Some(sp120::controller::ControllerKind::parse(
            &baseline.controller,
            config.controller.fixed_master,
        )?),
        backend: backend(&baseline.backend)?,
        jobs: jobs(args),
    };
    let points = omct::run_omct(&config, &platform, &options, &|_| {}, stop)?;
    print!("{}", omct::table::markdown(&config, &points));
    let moved = baseline.compare(&points);
    for m in &moved {
        eprintln!(
            "moved: {} at {} rad/s: {}",
            m.test.name(),
            m.omega_rad_s,
            m.what
        );
    }
    if !moved.is_empty() {
        anyhow::bail!(
            "{} of {} OMCT points moved past the baseline's tolerances ({})",
            moved.len(),
            baseline.points.len(),
            path.display()
        );
    }
    eprintln!(
        "OMCT baseline {}: all {} points within {:.1} % of gain and {} deg of phase",
        path.display(),
        baseline.points.len(),
        100.0 * baseline.gain_tolerance,
        baseline.phase_tolerance_deg
    );
    Ok(())
}

/// The backend `--backend` (or a baseline) names: a rerunnable one
/// ([`sp120::backend::BackendKind::rerunnable`]).
pub fn backend(name: &str) -> anyhow::Result<sp120::scenario::BackendChoice> {
    use sp120::backend::BackendKind;
    match BackendKind::parse(name) {
        Some(k) if k.rerunnable() => crate::run::backend_choice(name, &None, &None),
        _ => anyhow::bail!(
            "backend `{name}` is not one of {}",
            BackendKind::rerunnable_names().join(", ")
        ),
    }
}

fn jobs(args: &OmctArgs) -> usize {
    args.jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
}

fn run_fresh(args: &OmctArgs, stop: &std::sync::atomic::AtomicBool) -> anyhow::Result<()> {
    use toml::Value::String as Text;
    let tests = OmctTest::parse_list(&args.tests).map_err(anyhow::Error::msg)?;
    let frequencies = match &args.frequencies {
        None => omct::FREQUENCIES_RAD_S.to_vec(),
        Some(list) => list
            .split(',')
            .map(|w| w.trim().parse::<f64>())
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| anyhow::anyhow!("--frequencies {list}: {e}"))?,
    };
    let mut o = args.model.sources(crate::common::Scenario::None)?;
    o = o.flag("omct", "run.name", Text("omct".into()));
    o = crate::common::cueing_flags(o, &args.controller, args.lookahead, &args.cueing, true)?;
    let config = o.resolve()?;
    let platform = args.model.platform(&config)?;
    let backend = backend(&args.backend)?;
    let controller = match &args.controller {
        Some(c) => Some(sp120::controller::ControllerKind::parse(
            c,
            config.controller.fixed_master,
        )?),
        None => None,
    };
    let jobs = jobs(args);
    let options = OmctOptions {
        tests,
        frequencies_rad_s: frequencies,
        controller,
        backend,
        jobs,
    };
    let session = args.record.open("sp120 omct")?;
    let windows = std::sync::Mutex::new(Vec::new());
    let runs = options.tests.len() * options.frequencies_rad_s.len();
    let bar = crate::common::progress_bar(runs, "omct", " runs");
    let done = |run: omct::OmctRun<'_>| {
        if let Some(b) = &bar {
            b.inc(1);
        }
        if session.is_some() {
            let window = omct::record::RunWindow {
                test: run.point.test,
                omega_rad_s: run.point.omega_rad_s,
                samples: run.samples.to_vec(),
            };
            if let Ok(mut w) = windows.lock() {
                w.push((run.index, window));
            }
        }
    };
    let points = omct::run_omct(&config, &platform, &options, &done, stop)?;
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    if let Some(session) = session {
        let mut windows = windows.into_inner().unwrap_or_default();
        windows.sort_by_key(|(i, _)| *i);
        let windows: Vec<_> = windows.into_iter().map(|(_, w)| w).collect();
        omct::record::log(session.stream(), &config, &points, &windows)?;
        crate::record::finish_results(session)?;
    }
    let json = serde_json::to_string_pretty(&points)?;
    if let Some(path) = &args.summary {
        write_atomic(path, json.as_bytes())?;
    }
    if let Some(dir) = &args.plot {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("--plot: cannot create the directory {}", dir.display()))?;
        let written = omct::bode::write_all(&config, &points, dir)
            .with_context(|| format!("--plot: writing the Bode plots into {}", dir.display()))?;
        for f in written {
            eprintln!("wrote {}", f.display());
        }
    }
    if let Some(path) = &args.baseline {
        let controller = args
            .controller
            .clone()
            .unwrap_or(config.controller.kind.clone());
        omct::baseline::OmctBaseline::new(&config, &controller, &args.backend, points.clone())?
            .write(path)?;
        eprintln!("wrote the OMCT baseline {}", path.display());
    }
    if args.json {
        println!("{json}");
    } else {
        print!("{}", omct::table::markdown(&config, &points));
    }
    Ok(())
}
