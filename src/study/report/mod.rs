//! `study report`: what `runs.csv` says, per cell (every axis value but record and
//! controller), for every controller against the fixed masters and independent tracking.
//!
//! A run's score is the magnitude of its RMS attitude error, `sqrt(roll^2 + pitch^2 +
//! yaw^2)`. On each record a controller's ratio is its score over a comparator's; a run that
//! tripped or failed loses to one that completed (ratio +inf, or 0 when only the comparator
//! did not complete), and counts in the report. Over the records of a cell the report gives
//! the median ratio with a seeded bootstrap 95 % interval and the share of records won.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use super::StudyError;

mod figures;
mod regime;

use figures::{CellRuns, Figures};

/// Bootstrap resamples per interval.
const RESAMPLES: usize = 2000;

/// One run as the report reads it.
#[derive(Debug, Clone, PartialEq)]
struct Run {
    record: String,
    controller: String,
    cell: String,
    axes: Vec<(String, String)>,
    /// `None` when the run did not complete.
    score: Option<f64>,
}

/// The median ratio with its interval and the records won.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RatioStat {
    /// Median over the records.
    pub median: f64,
    /// Bootstrap 2.5 % and 97.5 % quantiles of the median.
    pub interval: [f64; 2],
    /// Records where the ratio is below 1.
    pub won: usize,
    /// Records compared.
    pub records: usize,
}

fn parse(csv: &Path) -> Result<Vec<Run>, StudyError> {
    let text = std::fs::read_to_string(csv).map_err(|source| StudyError::Io {
        what: "reading",
        path: csv.to_path_buf(),
        source,
    })?;
    let bad = |reason: String| StudyError::Mismatch {
        path: csv.display().to_string(),
        reason,
    };
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .ok_or_else(|| bad(format!("no `{name}` column")))
    };
    let (record, controller, scale, outcome) = (
        col("record")?,
        col("controller")?,
        col("scale")?,
        col("outcome")?,
    );
    let rms = [
        col("rms_roll_rad")?,
        col("rms_pitch_rad")?,
        col("rms_yaw_rad")?,
    ];
    let axes = controller + 1..scale;
    let mut runs = Vec::new();
    for line in lines.filter(|l| !l.trim().is_empty()) {
        let cells = split(line);
        if cells.len() != header.len() {
            return Err(bad(format!(
                "row `{line}` has {} cells, the header {}",
                cells.len(),
                header.len()
            )));
        }
        let values: Vec<(String, String)> = axes
            .clone()
            .map(|i| (header[i].to_string(), cells[i].clone()))
            .collect();
        let cell = values
            .iter()
            .map(|(k, v)| format!("{k} = {v}"))
            .collect::<Vec<_>>()
            .join(", ");
        let score = (cells[outcome] == "completed")
            .then(|| {
                rms.iter()
                    .map(|&i| cells[i].parse::<f64>().map(|v| v * v))
                    .sum::<Result<f64, _>>()
                    .map(f64::sqrt)
            })
            .transpose()
            .map_err(|_| bad(format!("row `{line}`: an RMS error is not a number")))?;
        runs.push(Run {
            record: cells[record].clone(),
            controller: cells[controller].clone(),
            cell,
            axes: values,
            score,
        });
    }
    Ok(runs)
}

/// CSV cells, with the quoting `runs.csv` uses.
fn split(line: &str) -> Vec<String> {
    let mut cells = vec![String::new()];
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                chars.next();
                if let Some(s) = cells.last_mut() {
                    s.push('"');
                }
            }
            ('"', _) => quoted = !quoted,
            (',', false) => cells.push(String::new()),
            (c, _) => {
                if let Some(s) = cells.last_mut() {
                    s.push(c);
                }
            }
        }
    }
    cells
}

/// `a / b`, with a run that did not complete losing to one that did.
fn ratio(a: Option<f64>, b: Option<f64>) -> f64 {
    match (a, b) {
        (Some(a), Some(b)) if b > 0.0 => a / b,
        (Some(_), Some(_)) => 1.0,
        (Some(_), None) => 0.0,
        (None, Some(_)) => f64::INFINITY,
        (None, None) => 1.0,
    }
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        v[n / 2]
    } else {
        let (a, b) = (v[n / 2 - 1], v[n / 2]);
        if a.is_infinite() || b.is_infinite() {
            b
        } else {
            0.5 * (a + b)
        }
    }
}

/// The median of `ratios` with a bootstrap interval from a fixed seed.
pub fn ratio_stat(ratios: &[f64], seed: u64) -> RatioStat {
    let mut state = seed ^ 0x9E37_79B9_7F4A_7C15;
    let mut next = || {
        // splitmix64
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    };
    let n = ratios.len();
    let mut medians: Vec<f64> = (0..if n > 1 { RESAMPLES } else { 0 })
        .map(|_| {
            let mut s: Vec<f64> = (0..n)
                .map(|_| ratios[(next() % n as u64) as usize])
                .collect();
            median(&mut s)
        })
        .collect();
    medians.sort_by(f64::total_cmp);
    let q = |p: f64| {
        if medians.is_empty() {
            f64::NAN
        } else {
            medians[((medians.len() - 1) as f64 * p).round() as usize]
        }
    };
    RatioStat {
        median: median(&mut ratios.to_vec()),
        interval: [q(0.025), q(0.975)],
        won: ratios.iter().filter(|r| **r < 1.0).count(),
        records: n,
    }
}

/// The report of `dir/runs.csv` as Markdown; also written to `dir/report.md`.
pub fn report(dir: &Path) -> Result<String, StudyError> {
    let runs = parse(&dir.join("runs.csv"))?;
    let mut figures = Figures::default();
    let mut cells: BTreeMap<&str, Vec<&Run>> = BTreeMap::new();
    for r in &runs {
        cells.entry(r.cell.as_str()).or_default().push(r);
    }
    let mut md = String::from(
        "# Study report\n\nScore: the magnitude of the RMS attitude error, sqrt(roll^2 + pitch^2 + \
         yaw^2). Each entry is the median over the cell's records of the controller's score over \
         the comparator's, with a seeded bootstrap 95 % interval, and the records won (ratio < 1). \
         A run that tripped or failed loses to one that completed. `best fixed (oracle)` is the \
         best fixed master of each record chosen after the fact; `leave-one-out fixed` is the \
         fixed master with the lowest median score on the cell's *other* records, the one a user \
         could pick in advance.\n",
    );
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
    for (c, (cell, runs)) in cells.iter().enumerate() {
        let mut by: BTreeMap<&str, BTreeMap<&str, Option<f64>>> = BTreeMap::new();
        for r in runs {
            by.entry(r.record.as_str())
                .or_default()
                .insert(r.controller.as_str(), r.score);
        }
        let records: Vec<&str> = by.keys().copied().collect();
        let mut controllers: Vec<&str> = runs.iter().map(|r| r.controller.as_str()).collect();
        controllers.sort();
        controllers.dedup();
        let fixed: Vec<&str> = controllers
            .iter()
            .copied()
            .filter(|c| c.starts_with("fixed"))
            .collect();
        let score = |rec: &str, ctl: &str| by[rec].get(ctl).copied().flatten();
        let key = |s: Option<f64>| s.unwrap_or(f64::INFINITY);
        // Per record: each comparator's score.
        let mut comparators: Vec<(String, Vec<Option<f64>>)> = Vec::new();
        if !fixed.is_empty() {
            let per = |f: &dyn Fn(&str) -> Option<f64>| records.iter().map(|r| f(r)).collect();
            comparators.push((
                "best fixed (oracle)".into(),
                per(&|rec| {
                    fixed
                        .iter()
                        .map(|f| score(rec, f))
                        .min_by(|a, b| key(*a).total_cmp(&key(*b)))
                        .flatten()
                }),
            ));
            comparators.push((
                "median fixed".into(),
                per(&|rec| {
                    let mut s: Vec<f64> = fixed.iter().map(|f| key(score(rec, f))).collect();
                    let m = median(&mut s);
                    m.is_finite().then_some(m)
                }),
            ));
            comparators.push((
                "leave-one-out fixed".into(),
                per(&|rec| {
                    let pick = fixed.iter().min_by(|a, b| {
                        let med = |f: &str| {
                            let mut s: Vec<f64> = records
                                .iter()
                                .filter(|r| **r != rec)
                                .map(|r| key(score(r, f)))
                                .collect();
                            median(&mut s)
                        };
                        med(a).total_cmp(&med(b))
                    });
                    pick.and_then(|f| score(rec, f))
                }),
            ));
        }
        if controllers.contains(&"independent") {
            comparators.push((
                "independent".into(),
                records.iter().map(|r| score(r, "independent")).collect(),
            ));
        }
        for f in &fixed {
            comparators.push((
                (*f).to_string(),
                records.iter().map(|r| score(r, f)).collect(),
            ));
        }
        let _ = writeln!(
            md,
            "\n## {cell}\n\n{} records; runs that did not complete:",
            records.len()
        );
        // Per controller, the records on which it did not complete: listed here, and framed in
        // the regime map.
        let stopped_counts: BTreeMap<String, usize> = controllers
            .iter()
            .map(|ctl| {
                let n = records.iter().filter(|r| score(r, ctl).is_none()).count();
                (ctl.to_string(), n)
            })
            .collect();
        let stopped: Vec<String> = controllers
            .iter()
            .map(|ctl| (ctl, stopped_counts[*ctl]))
            .filter(|(_, n)| *n > 0)
            .map(|(ctl, n)| format!("{ctl} {n}"))
            .collect();
        let _ = writeln!(
            md,
            "{}.\n",
            if stopped.is_empty() {
                "none".to_string()
            } else {
                stopped.join(", ")
            }
        );
        let _ = writeln!(
            md,
            "| controller | {} |\n|---|{}",
            comparators
                .iter()
                .map(|(n, _)| n.as_str())
                .collect::<Vec<_>>()
                .join(" | "),
            "---|".repeat(comparators.len())
        );
        for (k, ctl) in controllers.iter().enumerate() {
            let mine: Vec<Option<f64>> = records.iter().map(|r| score(r, ctl)).collect();
            let entries: Vec<String> = comparators
                .iter()
                .enumerate()
                .map(|(j, (_, theirs))| {
                    let ratios: Vec<f64> = mine
                        .iter()
                        .zip(theirs)
                        .map(|(a, b)| ratio(*a, *b))
                        .collect();
                    let s = ratio_stat(&ratios, (c * 1000 + k * 37 + j) as u64);
                    figures.stat(&runs[0].axes, ctl, &comparators[j].0, s);
                    format!(
                        "{} [{}, {}] ({}/{})",
                        fmt(s.median),
                        fmt(s.interval[0]),
                        fmt(s.interval[1]),
                        s.won,
                        s.records
                    )
                })
                .collect();
            let _ = writeln!(md, "| {ctl} | {} |", entries.join(" | "));
        }
        let oracle = comparators
            .iter()
            .find(|(n, _)| n == "best fixed (oracle)")
            .map(|(_, v)| v.clone());
        figures.cell(CellRuns {
            axes: runs[0].axes.clone(),
            records: records.len(),
            stopped: stopped_counts,
            scores: oracle.map_or_else(Vec::new, |oracle| {
                controllers
                    .iter()
                    .flat_map(|ctl| {
                        records
                            .iter()
                            .zip(&oracle)
                            .map(|(r, o)| (ctl.to_string(), score(r, ctl), *o))
                            .collect::<Vec<_>>()
                    })
                    .collect()
            }),
        });
    }
    for name in figures.write(dir)? {
        let _ = writeln!(md, "\n![{name}]({name})");
    }
    crate::atomic::write(&dir.join("report.md"), md.as_bytes()).map_err(|e| StudyError::Io {
        what: "writing",
        path: dir.join("report.md"),
        source: e.source,
    })?;
    Ok(md)
}

fn fmt(v: f64) -> String {
    if v.is_nan() {
        "-".into()
    } else if v.is_infinite() {
        "inf".into()
    } else {
        format!("{v:.3}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bootstrap_interval_holds_the_median_and_is_seeded() {
        let ratios = [0.5, 0.7, 0.9, 1.1, 0.6, 0.8, 1.3];
        let s = ratio_stat(&ratios, 7);
        assert_eq!(s.median, 0.8);
        assert!(s.interval[0] <= 0.8 && 0.8 <= s.interval[1], "{s:?}");
        assert!(s.interval[0] >= 0.5 && s.interval[1] <= 1.3);
        assert_eq!(s.won, 5);
        assert_eq!(ratio_stat(&ratios, 7), s);
    }

    #[test]
    fn a_run_that_did_not_complete_loses() {
        assert_eq!(ratio(None, Some(1.0)), f64::INFINITY);
        assert_eq!(ratio(Some(1.0), None), 0.0);
        let mut v = [1.0, f64::INFINITY, f64::INFINITY];
        assert_eq!(median(&mut v), f64::INFINITY);
    }

    #[test]
    fn quoted_cells_split_as_written() {
        assert_eq!(
            split("1,\"a, b\",\"say \"\"x\"\"\",c"),
            ["1", "a, b", "say \"x\"", "c"]
        );
    }
}
