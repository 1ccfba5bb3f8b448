//! `study report`: what `runs.csv` says, per cell (every axis value but record and
//! controller), for every controller that is not a fixed master against the fixed master a
//! user could pick in advance, the best fixed master chosen after the fact, and independent
//! tracking.
//!
//! Everything is paired per record. A pair is scored over the cycles both runs ran, up to the
//! first trip of either, on five metrics: the RMS attitude error, the RMS translation error
//! against the wall-clock plan (the time base), and the table acceleration's NRMSE, spectrum
//! share outside the band and PGA error. Per cell and metric: the median paired ratio with a
//! seeded bootstrap 95 % interval, the wins, losses and ties (both errors under the metric's
//! noise floor, `[scoring]` of the spec, listed in `ties.csv`), and the exact sign test. Trips
//! are their own paired table with McNemar's exact test, never a tie.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use super::{Scoring, StudyError};

mod figures;
mod paired;
mod regime;
mod runs;
mod summary;

pub use summary::{across, summary};

use figures::{CellRuns, Figures};
use paired::{Cell, PairStat, COMPARATORS};
use runs::SCORES;
pub(super) use runs::{Reader, Run};

/// A controller's attitude ratio to a comparator over a cell's records, for the figures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RatioStat {
    /// Median of the paired ratios.
    pub median: f64,
    /// Bootstrap 2.5 % and 97.5 % quantiles of the median.
    pub interval: [f64; 2],
    /// Records won (ratio below 1, outside the noise floor).
    pub won: usize,
    /// Records compared.
    pub records: usize,
}

/// The spec's `[scoring]`, from `study.json`; the defaults when the directory has none.
fn scoring(dir: &Path) -> Result<(Scoring, &'static str), StudyError> {
    let path = dir.join("study.json");
    let Ok(text) = std::fs::read_to_string(&path) else {
        return Ok((Scoring::default(), "the defaults (no study.json)"));
    };
    let bad = |reason: String| StudyError::Mismatch {
        path: path.display().to_string(),
        reason,
    };
    let manifest: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| bad(format!("not a study manifest: {e}")))?;
    match manifest.pointer("/spec/scoring") {
        None => Ok((Scoring::default(), "the defaults")),
        Some(v) => serde_json::from_value(v.clone())
            .map(|s| (s, "the spec's [scoring]"))
            .map_err(|e| bad(format!("spec.scoring: {e}"))),
    }
}

/// The report of `dir/runs.csv` as Markdown; also written to `dir/report.md`, with
/// `dir/ties.csv` and the figures.
pub fn report(dir: &Path) -> Result<String, StudyError> {
    let runs = runs::parse(dir)?;
    let (scoring, source) = scoring(dir)?;
    let floors = scoring.floors();
    let mut figures = Figures::default();
    let mut cells: BTreeMap<&str, Vec<&Run>> = BTreeMap::new();
    for r in &runs {
        cells.entry(r.cell.as_str()).or_default().push(r);
    }
    let mut md = intro(&floors, source);
    let mut ties = String::from("cell,controller,comparator,metric,record\n");
    // Cells in the order of their axis values, numbers as numbers (600 before 1000).
    let mut cells: Vec<(&str, Vec<&Run>)> = cells.into_iter().collect();
    cells.sort_by(|(_, a), (_, b)| {
        a[0].axes
            .iter()
            .zip(&b[0].axes)
            .map(|((_, x), (_, y))| regime::by_value(x, y))
            .find(|o| o.is_ne())
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    for (c, (name, runs)) in cells.iter().enumerate() {
        let cell = Cell::new(runs);
        let pareto = figures.pareto(c, &cell);
        let _ = writeln!(
            md,
            "\n## Cell {}: {name}\n\n{}",
            c + 1,
            cell_facts(&cell, &pareto)
        );
        trip_table(&mut md, &cell);
        let _ = writeln!(
            md,
            "\nScores over each pair's common horizon: median ratio controller / comparator \
             [95 % interval], wins/losses/ties, sign-test p.\n\n| controller | metric | {} |\n\
             |---|---|{}",
            COMPARATORS
                .iter()
                .map(|k| format!("vs {k}"))
                .collect::<Vec<_>>()
                .join(" | "),
            "---|".repeat(COMPARATORS.len())
        );
        for (k, ctl) in compared(&cell).iter().enumerate() {
            for (m, (metric, _)) in SCORES.iter().enumerate() {
                let entries: Vec<String> = COMPARATORS
                    .iter()
                    .enumerate()
                    .map(|(j, comp)| {
                        let seed = ((c * 1000 + k * 37 + j) * 8 + m) as u64;
                        let Some(s) = cell.score(ctl, comp, m, floors[m], seed) else {
                            return "-".to_string();
                        };
                        for rec in &s.tied_records {
                            let _ = writeln!(ties, "\"{name}\",{ctl},{comp},{metric},{rec}");
                        }
                        if m == 0 {
                            figures.stat(&runs[0].axes, ctl, comp, ratio_stat(&s));
                        }
                        entry(&s)
                    })
                    .collect();
                let _ = writeln!(md, "| {ctl} | {metric} | {} |", entries.join(" | "));
            }
        }
        figures.cell(cell_runs(&cell, &runs[0].axes));
    }
    for name in figures.write(dir)? {
        let _ = writeln!(md, "\n![{name}]({name})");
    }
    let write = |file: &str, text: &str| {
        crate::atomic::write(&dir.join(file), text.as_bytes()).map_err(|e| StudyError::Io {
            what: "writing",
            path: dir.join(file),
            source: e.source,
        })
    };
    write("ties.csv", &ties)?;
    write("report.md", &md)?;
    Ok(md)
}

fn intro(floors: &[f64; 5], source: &str) -> String {
    let floors: Vec<String> = SCORES
        .iter()
        .zip(floors)
        .map(|((m, unit), f)| format!("{m} {f:e} {unit}"))
        .collect();
    format!(
        "# Study report\n\nEvery controller that is not a fixed master, paired per record with \
         three comparators: `leave-one-out fixed`, the fixed master with the lowest median \
         attitude error on the cell's *other* records (the one a user could pick in advance); \
         `best fixed (oracle)`, the best fixed master of each record chosen after the fact (one \
         that did not trip first); and `independent` tracking. A pair is scored over the cycles \
         both runs ran, up to the first trip of either; trips are counted in their own paired \
         table with McNemar's exact test. Metrics: RMS attitude error (the magnitude over roll, \
         pitch and yaw), RMS translation error against the wall-clock plan (the time base), and \
         of the table's acceleration against the target, the worst axis's NRMSE, share of \
         5 %-damped spectral ordinates outside the tolerance band, and PGA error ratio. A ratio \
         below 1 is the controller's win. Both errors below the noise floor ({}; from {source}) \
         is a tie, counted as a ratio of 1 and listed in `ties.csv`. The sign test leaves ties \
         out.\n",
        floors.join(", ")
    )
}

/// The controllers compared: every one that is not a fixed master.
fn compared<'a>(cell: &Cell<'a>) -> Vec<&'a str> {
    cell.controllers
        .iter()
        .copied()
        .filter(|c| !c.starts_with("fixed"))
        .collect()
}

/// Records, amplified records, trips and saturation of a cell, and its Pareto figure.
fn cell_facts(cell: &Cell<'_>, pareto: &Option<String>) -> String {
    let runs: Vec<&Run> = cell
        .records
        .iter()
        .flat_map(|r| cell.controllers.iter().filter_map(|c| cell.run(r, c)))
        .collect();
    let mut amplified: Vec<&str> = runs
        .iter()
        .filter(|r| r.scale.is_some_and(|s| s > 1.0))
        .map(|r| r.record.as_str())
        .collect();
    amplified.dedup();
    let per = |f: &dyn Fn(&Run) -> Option<String>| -> Vec<String> {
        cell.controllers
            .iter()
            .filter_map(|c| {
                let of: Vec<&Run> = cell.records.iter().filter_map(|r| cell.run(r, c)).collect();
                let mut v: Vec<f64> = of
                    .iter()
                    .filter_map(|r| f(r).and_then(|t| t.parse().ok()))
                    .collect();
                (!v.is_empty()).then(|| format!("{c} {}", fmt(crate::stats::median(&mut v))))
            })
            .collect()
    };
    let trips: Vec<String> = count_runs(cell, |r| r.is_some_and(Run::tripped))
        .into_iter()
        .map(|(c, n)| format!("{c} {n}"))
        .collect();
    let failed = runs.iter().filter(|r| r.full.is_none()).count();
    format!(
        "{} records, {} of them amplified past their recorded amplitude (scale > 1); runs \
         that failed: {failed}.\n\nTrips per controller: {}.\n\nMedian share of saturated \
         cycles (completed runs): {}.{}",
        cell.records.len(),
        amplified.len(),
        trips.join(", "),
        per(&|r| r.saturated.map(|s| s.to_string())).join(", "),
        pareto
            .as_ref()
            .map_or_else(String::new, |f| format!("\n\nPareto figure: [{f}]({f})."))
    )
}

/// Per controller, the records whose run (`None`: no run) `counts`.
fn count_runs(cell: &Cell<'_>, counts: impl Fn(Option<&Run>) -> bool) -> Vec<(String, usize)> {
    cell.controllers
        .iter()
        .map(|c| {
            let n = cell
                .records
                .iter()
                .filter(|r| counts(cell.run(r, c)))
                .count();
            (c.to_string(), n)
        })
        .collect()
}

fn trip_table(md: &mut String, cell: &Cell<'_>) {
    let _ = writeln!(
        md,
        "\nTrips, paired (McNemar's exact test on the discordant pairs):\n\n| controller | \
         comparator | both | only controller | only comparator | neither | p |\n\
         |---|---|---|---|---|---|---|"
    );
    for ctl in compared(cell) {
        for comp in COMPARATORS {
            if let Some(t) = cell.trips(ctl, comp) {
                let _ = writeln!(
                    md,
                    "| {ctl} | {comp} | {} | {} | {} | {} | {} |",
                    t.both,
                    t.only_controller,
                    t.only_comparator,
                    t.neither,
                    fmt_p(t.p())
                );
            }
        }
    }
}

fn entry(s: &PairStat) -> String {
    format!(
        "{} [{}, {}] {}/{}/{} p={}",
        fmt(s.median),
        fmt(s.interval[0]),
        fmt(s.interval[1]),
        s.wins,
        s.losses,
        s.ties,
        fmt_p(s.p)
    )
}

fn ratio_stat(s: &PairStat) -> RatioStat {
    RatioStat {
        median: s.median,
        interval: s.interval,
        won: s.wins,
        records: s.wins + s.losses + s.ties,
    }
}

/// What the figures beyond the medians need of a cell.
fn cell_runs(cell: &Cell<'_>, axes: &[(String, String)]) -> CellRuns {
    let attitude = |r: Option<&Run>| {
        r.filter(|r| r.outcome == "completed")
            .and_then(|r| r.full.and_then(|(_, s)| s[0]))
    };
    let stopped = count_runs(cell, |r| attitude(r).is_none())
        .into_iter()
        .collect();
    let scores = cell
        .controllers
        .iter()
        .flat_map(|c| {
            cell.records.iter().map(move |r| {
                let oracle = cell.comparator("best fixed (oracle)", r);
                (c.to_string(), attitude(cell.run(r, c)), attitude(oracle))
            })
        })
        .collect();
    CellRuns {
        axes: axes.to_vec(),
        records: cell.records.len(),
        stopped,
        scores,
    }
}

fn fmt(v: f64) -> String {
    if v.is_nan() {
        "-".into()
    } else if v.is_infinite() {
        "inf".into()
    } else if v != 0.0 && (v.abs() < 1e-2 || v.abs() >= 1e4) {
        format!("{v:.2e}")
    } else {
        format!("{v:.3}")
    }
}

fn fmt_p(p: f64) -> String {
    if p < 1e-3 {
        format!("{p:.1e}")
    } else {
        format!("{p:.3}")
    }
}
