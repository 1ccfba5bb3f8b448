//! `sp120 regress`: rerun a baseline's scenario and fail, naming the metric, when an RMS attitude
//! error rose past its tolerance.
//!
//! A baseline holds the metrics and everything needed to reproduce them: the scenario's exact
//! TOML text, the command-line overrides and the version of sp120 that produced it.

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

use anyhow::{bail, Context};
use clap::Args;
use serde::{Deserialize, Serialize};
use sp120::config::Config;
use sp120::controller::ControllerKind;
use sp120::run::NoObserver;
use sp120::scenario::Scenario;

use crate::common::{write_atomic, ModelArgs};
use crate::run::{run_scenario, DEFAULT_SCENARIO, DEFAULT_SCENARIO_NAME};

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
    /// (default: the baseline's, or switching,fixed:all,independent,governed).
    #[arg(long)]
    pub controllers: Option<String>,
    /// With --update: a run length in seconds, stored in the baseline.
    #[arg(long)]
    pub duration: Option<f64>,
    #[command(flatten)]
    pub model: ModelArgs,
}

/// One controller's metrics in a baseline.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BaselineRun {
    /// The controller label.
    pub controller: String,
    /// RMS roll, pitch, yaw error (rad).
    pub rms_attitude_error_rad: [f64; 3],
    /// Max roll, pitch, yaw error (rad).
    pub max_attitude_error_rad: [f64; 3],
    /// Share of saturated cycles.
    pub saturated_fraction: f64,
}

/// A baseline file.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Baseline {
    /// The sp120 version that wrote it.
    pub sp120_version: String,
    /// Where the scenario came from.
    pub scenario_source: String,
    /// The scenario's exact TOML overlay.
    pub scenario_toml: String,
    /// The run length override (s), if any.
    pub duration_s: Option<f64>,
    /// The metrics per controller.
    pub runs: Vec<BaselineRun>,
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

fn measure(
    args: &RegressArgs,
    scenario_source: &str,
    scenario_toml: &str,
    duration_s: Option<f64>,
    kinds: &[ControllerKind],
) -> anyhow::Result<Vec<BaselineRun>> {
    let mut texts: Vec<(String, String)> = Vec::new();
    if let Some(c) = &args.model.config {
        let t = std::fs::read_to_string(c).with_context(|| format!("reading {}", c.display()))?;
        texts.push((c.display().to_string(), t));
    }
    texts.push((
        format!("{scenario_source} (from the baseline)"),
        scenario_toml.to_string(),
    ));
    if let Some(d) = duration_s {
        texts.push((
            "the baseline's duration".into(),
            format!("[run]\nduration_s = {d:?}\n"),
        ));
    }
    let named: Vec<(&str, &str)> = texts
        .iter()
        .map(|(a, b)| (a.as_str(), b.as_str()))
        .collect();
    let config = Config::from_overlay_texts(&named)?;
    let platform = args.model.platform(&config)?;
    let scenario = Scenario::build(config, platform)?;
    let stop = AtomicBool::new(false);
    kinds
        .iter()
        .map(|&k| {
            let r = run_scenario(&scenario, k, &mut NoObserver, &stop)?;
            let (a, m) = (
                r.summary.rms_attitude_error_rad,
                r.summary.max_attitude_error_rad,
            );
            Ok(BaselineRun {
                controller: k.label(),
                rms_attitude_error_rad: [a.roll, a.pitch, a.yaw],
                max_attitude_error_rad: [m.roll, m.pitch, m.yaw],
                saturated_fraction: r.summary.saturated_fraction,
            })
        })
        .collect()
}

pub fn run(args: &RegressArgs) -> anyhow::Result<()> {
    let tolerance = parse_tolerance(&args.tolerance)?;
    let existing: Option<Baseline> = match std::fs::read_to_string(&args.baseline) {
        Ok(text) => Some(
            serde_json::from_str(&text)
                .with_context(|| format!("baseline {} is malformed", args.baseline.display()))?,
        ),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound && args.update => None,
        Err(e) => {
            return Err(e).with_context(|| format!("reading baseline {}", args.baseline.display()))
        }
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
                DEFAULT_SCENARIO.to_string(),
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
            (None, None) => "switching,fixed:all,independent,governed".into(),
        };
        let kinds = ControllerKind::parse_list(&labels, 1)?;
        let runs = measure(args, &source, &toml_text, duration_s, &kinds)?;
        let baseline = Baseline {
            sp120_version: env!("CARGO_PKG_VERSION").into(),
            scenario_source: source,
            scenario_toml: toml_text,
            duration_s,
            runs,
        };
        write_atomic(
            &args.baseline,
            serde_json::to_string_pretty(&baseline)?.as_bytes(),
        )?;
        println!("baseline written to {}", args.baseline.display());
        return Ok(());
    }
    let Some(baseline) = existing else {
        bail!("no baseline at {}", args.baseline.display());
    };
    let kinds = baseline
        .runs
        .iter()
        .map(|r| Ok(ControllerKind::parse(&r.controller, 1)?))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let now = measure(
        args,
        &baseline.scenario_source,
        &baseline.scenario_toml,
        baseline.duration_s,
        &kinds,
    )?;
    let mut failures = Vec::new();
    println!("| controller | metric | baseline (rad) | now (rad) | change |");
    println!("|---|---|---|---|---|");
    for (old, new) in baseline.runs.iter().zip(&now) {
        for (c, name) in ["roll", "pitch", "yaw"].iter().enumerate() {
            let (a, b) = (old.rms_attitude_error_rad[c], new.rms_attitude_error_rad[c]);
            let change = if a > 0.0 { b / a - 1.0 } else { 0.0 };
            println!(
                "| {} | RMS {name} | {a:.6e} | {b:.6e} | {:+.2} % |",
                old.controller,
                100.0 * change
            );
            // A relative tolerance, with a floor far below any physical error.
            if b > a * (1.0 + tolerance) + 1e-12 {
                failures.push(format!(
                    "{}: RMS {name} attitude error rose from {a:.6e} to {b:.6e} rad ({:+.2} %, tolerance {:.2} %)",
                    old.controller,
                    100.0 * change,
                    100.0 * tolerance
                ));
            }
        }
    }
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
