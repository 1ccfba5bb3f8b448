//! `sp120 regress`: rerun a baseline's scenario and fail, naming the metric, when an RMS attitude
//! error rose past its tolerance.
//!
//! A baseline holds the metrics and everything needed to reproduce them: the scenario's exact
//! TOML text, the command-line overrides and the version of sp120 that produced it.

use std::path::PathBuf;

use anyhow::{bail, Context};
use clap::Args;
use sp120::baseline::{measure, Baseline, BaselineRun};
use sp120::controller::ControllerKind;
use sp120::scenario::{Scenario, DEFAULT_SCENARIO_NAME, DEFAULT_SCENARIO_TOML};

use crate::common::ModelArgs;

/// Arguments of `sp120 regress`.
#[derive(Debug, Args)]
pub struct RegressArgs {
    /// The baseline file.
    #[arg(long, value_name = "FILE.json")]
    pub baseline: PathBuf,
    /// How far a metric may rise: a fraction (0.05) or a percentage (5%).
    #[arg(long, default_value = "5%")]
    pub tolerance: String,
    /// Rewrite the baseline from a fresh run instead of checking it.
    #[arg(long)]
    pub update: bool,
    /// With --update: the scenario to record (default: the baseline's own, or the built-in one).
    #[arg(long, value_name = "FILE")]
    pub scenario: Option<PathBuf>,
    /// With --update: comma-separated controllers, `fixed:all` for the six fixed masters
    /// (default: the baseline's, or every controller).
    #[arg(long)]
    pub controllers: Option<String>,
    /// With --update: a run length in seconds, stored in the baseline.
    #[arg(long)]
    pub duration: Option<f64>,
    #[command(flatten)]
    pub model: ModelArgs,
}

fn parse_tolerance(text: &str) -> anyhow::Result<f64> {
    let t = text.trim();
    let value = match t.strip_suffix('%') {
        Some(p) => p.trim().parse::<f64>().map(|v| v / 100.0),
        None => t.parse::<f64>(),
    }
    .with_context(|| format!("--tolerance `{text}` is not a fraction or a percentage"))?;
    if !(value >= 0.0 && value.is_finite()) {
        bail!("--tolerance must be finite and >= 0, got {text}");
    }
    Ok(value)
}

/// Runs `kinds` on the baseline's scenario with this command's `--config` and `--set`.
fn remeasure(
    args: &RegressArgs,
    baseline: &Baseline,
    kinds: &[ControllerKind],
) -> anyhow::Result<Vec<BaselineRun>> {
    let scenario = crate::signal::interruptible(|| -> anyhow::Result<Scenario> {
        let sources = baseline.sources(args.model.sources(crate::common::Scenario::None)?)?;
        let config = sources.resolve()?;
        let platform = args.model.platform(&config)?;
        Ok(Scenario::build(config, platform)?)
    })?;
    let reports = measure(&scenario, kinds)?;
    Ok(kinds
        .iter()
        .zip(&reports)
        .map(|(&k, r)| BaselineRun::of(k, r))
        .collect())
}

pub fn run(args: &RegressArgs) -> anyhow::Result<()> {
    let tolerance = parse_tolerance(&args.tolerance)?;
    let existing = if args.update && !args.baseline.exists() {
        None
    } else {
        Some(Baseline::read(&args.baseline)?)
    };
    if args.update {
        let (source, toml_text) = match (&args.scenario, &existing) {
            (Some(p), _) => (
                p.display().to_string(),
                std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?,
            ),
            (None, Some(b)) => (b.scenario_source.clone(), b.scenario_toml.clone()),
            (None, None) => (
                DEFAULT_SCENARIO_NAME.to_string(),
                DEFAULT_SCENARIO_TOML.to_string(),
            ),
        };
        let duration_s = args
            .duration
            .or(existing.as_ref().and_then(|b| b.duration_s));
        let labels = match (&args.controllers, &existing) {
            (Some(c), _) => c.clone(),
            (None, Some(b)) => b
                .runs
                .iter()
                .map(|r| r.controller.clone())
                .collect::<Vec<_>>()
                .join(","),
            (None, None) => ControllerKind::all_list(),
        };
        let kinds = ControllerKind::parse_list(&labels, 1)?;
        let mut baseline = Baseline::new(&source, &toml_text, duration_s);
        baseline.runs = remeasure(args, &baseline, &kinds)?;
        baseline.write(&args.baseline)?;
        println!("baseline written to {}", args.baseline.display());
        return Ok(());
    }
    let Some(baseline) = existing else {
        bail!("no baseline at {}", args.baseline.display());
    };
    if baseline.from_other_version() {
        eprintln!(
            "warning: {} was written by sp120 {}, this is {}",
            args.baseline.display(),
            baseline.sp120_version,
            env!("CARGO_PKG_VERSION")
        );
    }
    let kinds = baseline.controllers(&args.baseline)?;
    let now = remeasure(args, &baseline, &kinds)?;
    let changes = baseline.compare(&now, tolerance);
    println!("| controller | metric | baseline (rad) | now (rad) | change |");
    println!("|---|---|---|---|---|");
    for c in &changes {
        println!(
            "| {} | RMS {} | {:.6e} | {:.6e} | {:+.2} % |",
            c.controller,
            c.axis,
            c.baseline_rad,
            c.now_rad,
            100.0 * c.change()
        );
    }
    let failures: Vec<String> = changes
        .iter()
        .filter(|c| c.regressed)
        .map(|c| {
            format!(
                "{}: RMS {} attitude error rose from {:.6e} to {:.6e} rad ({:+.2} %, tolerance {:.2} %)",
                c.controller,
                c.axis,
                c.baseline_rad,
                c.now_rad,
                100.0 * c.change(),
                100.0 * tolerance
            )
        })
        .collect();
    if !failures.is_empty() {
        bail!(
            "regression against {}:\n  {}",
            args.baseline.display(),
            failures.join("\n  ")
        );
    }
    println!("no regression (tolerance {:.2} %)", 100.0 * tolerance);
    Ok(())
}
