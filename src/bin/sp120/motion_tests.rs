//! `sp120 motion-tests`: the motion-system tests on the platform itself.

use std::path::PathBuf;

use anyhow::Context;
use clap::Args;
use sp120::controller::ControllerKind;
use sp120::motion_tests::baseline::MotionTestsBaseline;
use sp120::motion_tests::{self, MotionTestOptions, MotionTestsReport};

use crate::common::{write_atomic, ModelArgs};

/// Arguments of `sp120 motion-tests`.
#[derive(Debug, Args)]
pub struct MotionTestsArgs {
    #[arg(long, help = format!("The controller of every test but the turn-around bump: {}", ControllerKind::help("the config's")))]
    pub controller: Option<String>,
    /// The controllers of the turn-around bump (`fixed:all`: the six fixed masters).
    #[arg(long, default_value_t = ControllerKind::all_list())]
    pub controllers: String,
    /// The frequencies of the frequency response (Hz), comma-separated.
    #[arg(long, value_name = "HZ,HZ,...")]
    pub frequencies: Option<String>,
    /// What to drive: plant (default), emulated or ideal.
    #[arg(long, default_value = "plant", value_parser = clap::builder::PossibleValuesParser::new(sp120::backend::BackendKind::rerunnable_names()))]
    pub backend: String,
    /// Write the plots (PNG) into this directory.
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
    /// Print the results as JSON instead of tables.
    #[arg(long)]
    pub json: bool,
    /// Also write the results as JSON to this file.
    #[arg(long, value_name = "PATH.json")]
    pub summary: Option<PathBuf>,
    /// Threads (default: all cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Rerun this baseline's tests, configuration, controller and backend, and exit non-zero,
    /// naming the test, when a figure moved past its tolerance.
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

/// `sp120 motion-tests`.
pub fn run(args: &MotionTestsArgs) -> anyhow::Result<()> {
    let stop = crate::signal::stop_flag()?;
    anyhow::ensure!(
        !args.update || args.baseline.is_some(),
        "--update needs --baseline FILE.json"
    );
    let checking = match &args.baseline {
        Some(path) if !args.update => Some((path, MotionTestsBaseline::read(path)?)),
        _ => None,
    };
    let config = match &checking {
        Some((path, b)) => b.config(path)?,
        None => args.model.config()?,
    };
    let platform = args.model.platform(&config)?;
    let fixed = config.controller.fixed_master;
    let options = match &checking {
        Some((_, b)) => {
            if b.version != env!("CARGO_PKG_VERSION") {
                eprintln!(
                    "warning: the baseline was written by sp120 {}, this is {}",
                    b.version,
                    env!("CARGO_PKG_VERSION")
                );
            }
            MotionTestOptions {
                controller: Some(ControllerKind::parse(&b.report.controller, fixed)?),
                bump_controllers: b
                    .bump_controllers()
                    .iter()
                    .map(|c| ControllerKind::parse(c, fixed))
                    .collect::<Result<_, _>>()?,
                frequencies_hz: b.frequencies_hz(),
                backend: crate::omct::backend(&b.backend)?,
                jobs: jobs(args),
            }
        }
        None => options(args, fixed)?,
    };
    let session = args.record.open("sp120 motion-tests")?;
    let report = motion_tests::run_motion_tests(&config, &platform, &options, stop)?;
    if let Some(session) = session {
        motion_tests::record::log(session.stream(), &report)?;
        crate::record::finish_results(session)?;
    }
    let json = serde_json::to_string_pretty(&report)?;
    if let Some(path) = &args.summary {
        write_atomic(path, json.as_bytes())?;
    }
    if let Some(dir) = &args.plot {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("--plot: cannot create the directory {}", dir.display()))?;
        for (name, plot) in motion_tests::plots(&report) {
            let path = dir.join(name);
            sp120::report::plot::write_png(&plot, &path)
                .with_context(|| format!("--plot: writing {}", path.display()))?;
            eprintln!("wrote {}", path.display());
        }
    }
    if args.json {
        println!("{json}");
    } else {
        print!("{}", motion_tests::table::markdown(&report));
    }
    match (&checking, &args.baseline) {
        (Some((path, b)), _) => verdict(path, b, &report),
        (None, Some(path)) => {
            MotionTestsBaseline::new(&config, &args.backend, report)?.write(path)?;
            eprintln!("wrote the motion-tests baseline {}", path.display());
            Ok(())
        }
        (None, None) => Ok(()),
    }
}

fn jobs(args: &MotionTestsArgs) -> usize {
    args.jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
}

fn options(args: &MotionTestsArgs, fixed: usize) -> anyhow::Result<MotionTestOptions> {
    let controller = match &args.controller {
        Some(c) => Some(ControllerKind::parse(c, fixed)?),
        None => None,
    };
    let frequencies_hz = match &args.frequencies {
        None => motion_tests::FREQUENCIES_HZ.to_vec(),
        Some(list) => list
            .split(',')
            .map(|f| f.trim().parse::<f64>())
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| anyhow::anyhow!("--frequencies {list}: {e}"))?,
    };
    Ok(MotionTestOptions {
        controller,
        bump_controllers: ControllerKind::parse_list(&args.controllers, fixed)?,
        frequencies_hz,
        backend: crate::omct::backend(&args.backend)?,
        jobs: jobs(args),
    })
}

fn verdict(
    path: &std::path::Path,
    baseline: &MotionTestsBaseline,
    now: &MotionTestsReport,
) -> anyhow::Result<()> {
    let moved = baseline.compare(now);
    for m in &moved {
        eprintln!("moved: {m}");
    }
    anyhow::ensure!(
        moved.is_empty(),
        "{} motion-test figures moved past the baseline's tolerances ({})",
        moved.len(),
        path.display()
    );
    eprintln!(
        "motion-tests baseline {}: every figure within its tolerance",
        path.display()
    );
    Ok(())
}
