//! What a finished tuning writes beside its rows: `best.toml` (the best candidate's whole
//! `[cueing]` table, an overlay for `sp120 live --cueing` and `sp120 run --config`),
//! `scores.csv` and `scores.md` (the base and the best, per flight and channel, training and
//! held-out flights side by side, with feasibility) and `convergence.png`.

use std::path::Path;

use super::files::{write, Evaluation};
use super::score::{objective, FlightScore};
use super::spec::Tuning;
use super::TuneError;
use crate::cueing::perception::CHANNEL_NAMES;
use crate::report::plot::{write_png, LinePlot, Series};

/// One preset scored on every flight of the spec.
#[derive(Debug, Clone, PartialEq)]
pub struct PresetScores {
    /// `base` or `best`.
    pub preset: String,
    /// Per training flight, then per held-out flight.
    pub flights: Vec<FlightScore>,
    /// `J` over the training flights, when every one counted.
    pub training: Option<f64>,
    /// `J` over the held-out flights, when every one counted and there are some.
    pub held_out: Option<f64>,
}

impl PresetScores {
    /// `flights` (training, then held out) of `preset`.
    pub fn of(preset: &str, flights: Vec<FlightScore>, t: &Tuning) -> Self {
        let w = t.spec.weights.array();
        let n = t.training.len();
        let set = |s: &[FlightScore]| {
            let all: Vec<&FlightScore> = s.iter().collect();
            (!s.is_empty() && s.iter().all(|f| f.infeasible.is_none()))
                .then(|| objective(&all, &w, &t.thresholds))
                .flatten()
        };
        Self {
            preset: preset.into(),
            training: set(&flights[..n]),
            held_out: set(&flights[n..]),
            flights,
        }
    }
}

fn cell(v: Option<f64>, digits: usize) -> String {
    v.map_or_else(|| "-".into(), |v| format!("{v:.digits$}"))
}

/// `scores.csv` and `scores.md`.
pub(super) fn write_scores(
    out: &Path,
    t: &Tuning,
    presets: &[PresetScores],
    best: Option<&Evaluation>,
) -> Result<(), TuneError> {
    let w = t.spec.weights.array();
    let flights: Vec<(&str, &str)> = t
        .training
        .iter()
        .map(|f| (f.name.as_str(), "training"))
        .chain(t.held_out.iter().map(|f| (f.name.as_str(), "held_out")))
        .collect();
    let mut csv = String::from("preset,flight,set,feasible,why,objective");
    for c in CHANNEL_NAMES {
        csv.push_str(&format!(",{c}_rms_error,{c}_still_rms,{c}_ratio"));
    }
    csv.push('\n');
    let mut md = String::from("# Tuning scores\n\n");
    md.push_str(&format!(
        "`{}`: {} generations of {} candidates, seed {}. The objective is the weighted mean, over the \
         flights and channels, of the RMS perceived error over a still platform's, or over the \
         perception threshold where that is larger (0 perfect, 1 no better than a still platform); \
         `-` where a flight did not count.\n\n",
        t.path.display(),
        t.spec.generations,
        t.spec.population,
        t.spec.seed
    ));
    md.push_str("| preset | training objective | held-out objective |\n|---|---|---|\n");
    for p in presets {
        let label = match (p.preset.as_str(), best) {
            ("best", Some(b)) => {
                format!("best (generation {}, candidate {})", b.generation, b.index)
            }
            ("base", _) => format!("base ({})", t.spec.base),
            (other, _) => other.to_string(),
        };
        md.push_str(&format!(
            "| {label} | {} | {} |\n",
            cell(p.training, 4),
            cell(p.held_out, 4)
        ));
    }
    md.push_str(
        "\nPer flight and channel, the perceived RMS error over a still platform's (or the \
         threshold, where larger; such channels are marked *):\n\n",
    );
    md.push_str(
        "| flight | set | preset | feasible | fx | fy | fz | p | q | r | flight objective |\n",
    );
    md.push_str("|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (i, (name, set)) in flights.iter().enumerate() {
        for p in presets {
            let f = &p.flights[i];
            let ratios = f.ratios(&w, &t.thresholds);
            let j = objective(&[f], &w, &t.thresholds);
            let why = f
                .infeasible
                .as_ref()
                .map(ToString::to_string)
                .unwrap_or_default();
            csv.push_str(&format!(
                "{},{name},{set},{},{},{}",
                p.preset,
                f.infeasible.is_none(),
                crate::outdir::quote(&why),
                j.map_or_else(String::new, |v| v.to_string())
            ));
            for c in 0..6 {
                let get = |a: Option<[f64; 6]>| a.map_or_else(String::new, |a| a[c].to_string());
                let r = ratios[c].map_or_else(String::new, |v| v.to_string());
                csv.push_str(&format!(",{},{},{r}", get(f.rms_error), get(f.still_rms)));
            }
            csv.push('\n');
            let feasible = if f.infeasible.is_none() {
                "yes".into()
            } else {
                format!("no: {why}")
            };
            let unfelt = |c: usize| f.still_rms.is_some_and(|n| n[c] <= t.thresholds[c]);
            let r: Vec<String> = (0..6)
                .map(|c| format!("{}{}", cell(ratios[c], 3), if unfelt(c) { "*" } else { "" }))
                .collect();
            md.push_str(&format!(
                "| {name} | {} | {} | {feasible} | {} | {} |\n",
                set.replace('_', "-"),
                p.preset,
                r.join(" | "),
                cell(j, 4)
            ));
        }
    }
    write(&out.join("scores.csv"), csv.as_bytes())?;
    write(&out.join("scores.md"), md.as_bytes())
}

/// `best.toml`: the best candidate's whole `[cueing]` table, so that it stands alone whatever
/// the base was, with a header saying where it came from.
pub(super) fn write_best(
    out: &Path,
    t: &Tuning,
    best: &Evaluation,
    cueing: &toml::Table,
    scores: &PresetScores,
) -> Result<(), TuneError> {
    let text = super::spec::cueing_toml("best.toml", cueing).map_err(|e| TuneError::Manifest {
        path: out.join("best.toml"),
        reason: e.to_string(),
    })?;
    let mut head = format!(
        "# The best [cueing] of `sp120 tune {} --out {}` (seed {}): generation {}, candidate {}.\n\
         # Objective (perceived RMS error over a still platform's or the threshold): training {}, held out {}.\n\
         # Use: sp120 live --cueing best.toml, or sp120 run --config best.toml. Tuned keys:\n",
        t.path.display(),
        out.display(),
        t.spec.seed,
        best.generation,
        best.index,
        cell(scores.training, 4),
        cell(scores.held_out, 4)
    );
    for (p, v) in t.params.iter().zip(&best.values) {
        head.push_str(&format!(
            "#   {} = {v} (base {}, range [{}, {}])\n",
            p.key, p.start, p.lo, p.hi
        ));
    }
    write(&out.join("best.toml"), format!("{head}{text}").as_bytes())
}

/// `convergence.png`: per generation the best and the median objective of its feasible
/// candidates, the best so far, and the base preset's.
pub(super) fn write_convergence(out: &Path, rows: &[Evaluation]) -> Result<(), TuneError> {
    let last = rows.iter().map(|r| r.generation).max().unwrap_or(0);
    let (mut best, mut median, mut so_far) = (Vec::new(), Vec::new(), Vec::new());
    let mut running = f64::INFINITY;
    let mut infeasible = 0;
    for g in 0..=last {
        let mut j: Vec<f64> = rows
            .iter()
            .filter(|r| r.generation == g && r.feasible)
            .map(|r| r.objective)
            .collect();
        infeasible += rows
            .iter()
            .filter(|r| r.generation == g && !r.feasible)
            .count();
        j.sort_by(f64::total_cmp);
        let x = g as f64;
        if let Some(b) = j.first() {
            best.push((x, *b));
            median.push((x, (j[(j.len() - 1) / 2] + j[j.len() / 2]) / 2.0));
            running = running.min(*b);
        }
        if running.is_finite() {
            so_far.push((x, running));
        }
    }
    let path = out.join("convergence.png");
    if best.is_empty() {
        return Ok(());
    }
    let base = rows
        .iter()
        .find(|r| r.generation == 0 && r.feasible)
        .map(|r| r.objective);
    let mut plot = LinePlot::new(
        format!(
            "convergence ({infeasible} of {} candidates infeasible)",
            rows.len()
        ),
        "generation (0: the base preset)",
        "objective [perceived RMS error / max(still platform's, threshold)]",
    )
    .series(Series::line("best so far", so_far))
    .series(Series::points("generation's best", best))
    .series(Series::points("generation's median", median));
    if let Some(b) = base {
        plot = plot.series(Series::line(
            "base preset",
            vec![(0.0, b), (last as f64, b)],
        ));
    }
    write_png(&plot, &path).map_err(|source| TuneError::Plot { path, source })
}
