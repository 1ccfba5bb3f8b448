//! `sp120 cueing-compare`: cueing presets side by side on the same flights and in the OMCT.

use std::path::PathBuf;
use std::sync::OnceLock;

use anyhow::Context;
use clap::Args;
use sp120::cueing_compare::{self, CompareRequest, Progress};
use sp120::omct::OmctTest;

use crate::common::LayerArgs;

/// Arguments of `sp120 cueing-compare`.
#[derive(Debug, Args)]
pub struct CueingCompareArgs {
    /// The presets, comma-separated: names (classical, gentle, mpc, ...) or .toml files holding
    /// only a [cueing] table (labelled by their stem); the first is the one the others are
    /// paired against (default: those of classical, classical-tuned, mpc, mpc-tuned there are,
    /// by name or as assets/cueing/NAME.toml from the working directory).
    #[arg(long, value_name = "P,P,...")]
    pub presets: Option<String>,
    /// The flights, comma-separated: builtin:assets/flights/NAME.csv or paths (default: the six
    /// shipped ones, training first).
    #[arg(long, value_name = "F,F,...")]
    pub flights: Option<String>,
    /// Cut every flight to this many seconds (default: whole).
    #[arg(long, value_name = "S")]
    pub duration: Option<f64>,
    /// The OMCT tests: direct, all, or names as for `sp120 omct --tests`.
    #[arg(long, default_value = "direct")]
    pub omct_tests: String,
    /// The OMCT frequencies (rad/s), comma-separated (default: every other standard one,
    /// 0.158, 0.398, 1, 2.512, 6.31, 15.85).
    #[arg(long, value_name = "W,W,...")]
    pub omct_frequencies: Option<String>,
    #[arg(long, help = sp120::controller::ControllerKind::help("the config's"))]
    pub controller: Option<String>,
    /// What to drive: plant (the config's [plant], rapier by default), emulated or ideal.
    #[arg(long, default_value = "plant", value_parser = clap::builder::PossibleValuesParser::new(sp120::backend::BackendKind::rerunnable_names()))]
    pub backend: String,
    /// Threads (default: all cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// The directory to write into; it must be empty or absent.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Replace what an earlier comparison wrote into --out.
    #[arg(long)]
    pub force: bool,
    /// Run nothing: write comparison.md and the figures in --out again from its
    /// comparison.csv and omct.csv.
    #[arg(long)]
    pub regenerate: bool,
    #[command(flatten)]
    pub layers: LayerArgs,
}

fn list(text: &Option<String>) -> Option<Vec<String>> {
    text.as_ref()
        .map(|t| t.split(',').map(|s| s.trim().to_string()).collect())
}

fn frequencies(text: &Option<String>) -> anyhow::Result<Vec<f64>> {
    match text {
        None => Ok(cueing_compare::DEFAULT_OMCT_FREQUENCIES_RAD_S.to_vec()),
        Some(t) => t
            .split(',')
            .map(|w| {
                w.trim()
                    .parse::<f64>()
                    .with_context(|| format!("--omct-frequencies: `{}` is not a number", w.trim()))
            })
            .collect(),
    }
}

/// `sp120 cueing-compare`.
pub fn run(args: &CueingCompareArgs) -> anyhow::Result<()> {
    if args.regenerate {
        let written = cueing_compare::regenerate(&args.out)?;
        for f in &written.files {
            eprintln!("wrote {}", f.display());
        }
        print!("{}", written.markdown);
        return Ok(());
    }
    let stop = crate::signal::stop_flag()?;
    let request = CompareRequest {
        base: args.layers.sources(crate::common::Scenario::None)?,
        presets: list(&args.presets).unwrap_or_else(cueing_compare::default_presets),
        flights: list(&args.flights).unwrap_or_else(cueing_compare::default_flights),
        duration_s: args.duration,
        omct_tests: OmctTest::parse_list(&args.omct_tests)
            .map_err(|e| anyhow::anyhow!("--omct-tests: {e}"))?,
        omct_frequencies_rad_s: frequencies(&args.omct_frequencies)?,
        controller: args.controller.clone(),
        backend: args.backend.clone(),
        jobs: args
            .jobs
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())),
        out: args.out.clone(),
        force: args.force,
    };
    let bar: OnceLock<Option<indicatif::ProgressBar>> = OnceLock::new();
    let progress = |p: Progress<'_>| {
        let b = bar.get_or_init(|| crate::common::progress_bar(p.total, "compare", " runs"));
        if let Some(b) = b {
            b.set_position(p.done as u64);
        }
    };
    let started = std::time::Instant::now();
    let outcome = cueing_compare::compare(&request, &progress, stop);
    if let Some(Some(b)) = bar.get() {
        b.finish_and_clear();
    }
    let written = match outcome {
        Err(cueing_compare::CompareError::Stopped) => {
            return Err(match crate::signal::exit_status() {
                Some(code) => crate::common::StoppedBySignal(code).into(),
                None => cueing_compare::CompareError::Stopped.into(),
            })
        }
        other => other?,
    };
    for (label, source) in &written.presets {
        eprintln!("preset {label}: {source}");
    }
    for f in &written.files {
        eprintln!("wrote {}", f.display());
    }
    eprintln!(
        "{} presets in {:.0} s",
        written.presets.len(),
        started.elapsed().as_secs_f64()
    );
    print!("{}", written.markdown);
    Ok(())
}
