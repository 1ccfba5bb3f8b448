//! Paired comparisons within a cell: each controller against a comparator on the same record,
//! scored over the cycles both ran (up to the first trip of either), with the trips as their
//! own paired table.

use std::collections::BTreeMap;

use super::runs::{Run, SCORES};
use crate::stats::{bootstrap_median_interval, mcnemar_exact_p, median, sign_test_p};

/// The comparators a controller is paired with, by name.
pub(super) const COMPARATORS: [&str; 3] =
    ["leave-one-out fixed", "best fixed (oracle)", "independent"];

/// One cell's runs by record and controller.
pub(super) struct Cell<'a> {
    pub records: Vec<&'a str>,
    pub controllers: Vec<&'a str>,
    by: BTreeMap<(&'a str, &'a str), &'a Run>,
}

/// A controller against a comparator on one metric over the cell's records.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct PairStat {
    /// Median of the paired ratios (ties count as 1).
    pub median: f64,
    /// Its bootstrap 95 % interval.
    pub interval: [f64; 2],
    pub wins: usize,
    pub losses: usize,
    /// Pairs whose errors are both below the metric's noise floor, or equal.
    pub ties: usize,
    /// The records of the ties below the floor.
    pub tied_records: Vec<String>,
    /// Two-sided exact sign test of wins against losses.
    pub p: f64,
}

/// The paired trip table of a controller against a comparator.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct Trips {
    pub both: usize,
    pub only_controller: usize,
    pub only_comparator: usize,
    pub neither: usize,
}

impl Trips {
    /// The trips of `pairs` (controller, comparator).
    pub fn of(pairs: &[(&Run, &Run)]) -> Self {
        let mut t = Trips {
            both: 0,
            only_controller: 0,
            only_comparator: 0,
            neither: 0,
        };
        for (a, b) in pairs {
            match (a.tripped(), b.tripped()) {
                (true, true) => t.both += 1,
                (true, false) => t.only_controller += 1,
                (false, true) => t.only_comparator += 1,
                (false, false) => t.neither += 1,
            }
        }
        t
    }

    /// McNemar's exact p.
    pub fn p(&self) -> f64 {
        mcnemar_exact_p(self.only_controller, self.only_comparator)
    }
}

/// Metric `m` of `pairs` (controller, comparator) over the cycles both ran: the median ratio
/// with its interval, the wins, losses and ties, and the sign test; `None` when no pair has
/// the metric.
pub(super) fn pair_stat(
    pairs: &[(&Run, &Run)],
    m: usize,
    floor: f64,
    seed: u64,
) -> Option<PairStat> {
    let mut ratios = Vec::new();
    let (mut wins, mut losses, mut ties) = (0, 0, 0);
    let mut tied_records = Vec::new();
    for (a, b) in pairs {
        let (Some(na), Some(nb)) = (a.cycles(), b.cycles()) else {
            continue;
        };
        let h = na.min(nb);
        let (Some(Some(x)), Some(Some(y))) = (a.at(h).map(|s| s[m]), b.at(h).map(|s| s[m])) else {
            continue;
        };
        if x <= floor && y <= floor {
            ties += 1;
            tied_records.push(a.record.clone());
            ratios.push(1.0);
        } else if x == y {
            ties += 1;
            ratios.push(1.0);
        } else {
            let r = if y > 0.0 { x / y } else { f64::INFINITY };
            if r < 1.0 {
                wins += 1;
            } else {
                losses += 1;
            }
            ratios.push(r);
        }
    }
    if ratios.is_empty() {
        return None;
    }
    Some(PairStat {
        median: median(&mut ratios.clone()),
        interval: bootstrap_median_interval(&ratios, seed),
        wins,
        losses,
        ties,
        tied_records,
        p: sign_test_p(wins, losses),
    })
}

/// Whether a run counts as worse than any run that completed: a trip.
fn trip_key(r: &Run) -> (bool, f64) {
    let attitude = r.full.and_then(|(_, s)| s[0]).unwrap_or(f64::INFINITY);
    (r.tripped(), attitude)
}

impl<'a> Cell<'a> {
    pub fn new(runs: &[&'a Run]) -> Self {
        let mut by = BTreeMap::new();
        for r in runs {
            by.insert((r.record.as_str(), r.controller.as_str()), *r);
        }
        let mut records: Vec<&str> = runs.iter().map(|r| r.record.as_str()).collect();
        records.sort_unstable();
        records.dedup();
        let mut controllers: Vec<&str> = runs.iter().map(|r| r.controller.as_str()).collect();
        controllers.sort_unstable();
        controllers.dedup();
        Self {
            records,
            controllers,
            by,
        }
    }

    pub fn run(&self, record: &str, controller: &str) -> Option<&'a Run> {
        self.by.get(&(record, controller)).copied()
    }

    fn fixed(&self) -> Vec<&'a str> {
        self.controllers
            .iter()
            .copied()
            .filter(|c| c.starts_with("fixed"))
            .collect()
    }

    /// The comparator's run on `record`: the fixed master a user could pick in advance (the
    /// lowest median attitude error on the cell's other records, trips worst), the best fixed
    /// master of the record chosen after the fact, or independent tracking.
    pub fn comparator(&self, name: &str, record: &str) -> Option<&'a Run> {
        let fixed = self.fixed();
        let key = |r: Option<&Run>| r.map_or((true, f64::INFINITY), trip_key);
        let pick = match name {
            "independent" => Some("independent"),
            "best fixed (oracle)" => fixed.iter().copied().min_by(|a, b| {
                let (ka, kb) = (key(self.run(record, a)), key(self.run(record, b)));
                ka.0.cmp(&kb.0).then(ka.1.total_cmp(&kb.1))
            }),
            "leave-one-out fixed" => {
                let med = |f: &str| {
                    let mut v: Vec<f64> = self
                        .records
                        .iter()
                        .filter(|r| **r != record)
                        .map(|r| {
                            let k = key(self.run(r, f));
                            if k.0 {
                                f64::INFINITY
                            } else {
                                k.1
                            }
                        })
                        .collect();
                    median(&mut v)
                };
                fixed
                    .iter()
                    .copied()
                    .min_by(|a, b| med(a).total_cmp(&med(b)))
            }
            controller => Some(controller),
        };
        pick.and_then(|c| self.run(record, c))
    }

    /// The runs of `controller` and of the comparator, record by record, where both exist
    /// and neither failed.
    fn pairs(&self, controller: &str, comparator: &str) -> Vec<(&'a Run, &'a Run)> {
        self.records
            .iter()
            .filter_map(|rec| {
                let a = self.run(rec, controller)?;
                let b = self.comparator(comparator, rec)?;
                (a.full.is_some() && b.full.is_some() && !std::ptr::eq(a, b)).then_some((a, b))
            })
            .collect()
    }

    pub fn trips(&self, controller: &str, comparator: &str) -> Option<Trips> {
        let pairs = self.pairs(controller, comparator);
        (!pairs.is_empty()).then(|| Trips::of(&pairs))
    }

    /// Metric `m` of every pair over the cycles both ran; `None` when no pair has it.
    pub fn score(
        &self,
        controller: &str,
        comparator: &str,
        m: usize,
        floor: f64,
        seed: u64,
    ) -> Option<PairStat> {
        pair_stat(&self.pairs(controller, comparator), m, floor, seed)
    }

    /// Per controller, the median over records of each metric over the run's own cycles, of
    /// the runs that completed, and its trip count: a Pareto figure's points.
    pub fn medians(&self) -> Vec<(&'a str, [Option<f64>; SCORES.len()], usize)> {
        self.controllers
            .iter()
            .map(|c| {
                let runs: Vec<&Run> = self.records.iter().filter_map(|r| self.run(r, c)).collect();
                let trips = runs.iter().filter(|r| r.tripped()).count();
                let med = |m: usize| {
                    let mut v: Vec<f64> = runs
                        .iter()
                        .filter(|r| r.outcome == "completed")
                        .filter_map(|r| r.full.and_then(|(_, s)| s[m]))
                        .collect();
                    (!v.is_empty()).then(|| median(&mut v))
                };
                (*c, std::array::from_fn(med), trips)
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(record: &str, controller: &str, outcome: &str, cycles: usize, att: f64) -> Run {
        Run {
            record: record.into(),
            controller: controller.into(),
            cell: String::new(),
            axes: Vec::new(),
            outcome: outcome.into(),
            scale: None,
            saturated: None,
            full: Some((cycles, [Some(att), Some(0.0), None, None, None])),
            horizons: Vec::new(),
        }
    }

    #[test]
    fn a_pair_is_scored_up_to_the_first_trip_and_both_tripping_is_no_tie() {
        // R1: both trip, the comparator earlier; the controller's score over the comparator's
        // 100 cycles is in its horizons. R2: neither trips.
        let mut a1 = run("R1", "switching", "tripped", 300, 9.0);
        a1.horizons
            .push((100, [Some(1.0), Some(0.0), None, None, None]));
        let b1 = run("R1", "independent", "tripped", 100, 2.0);
        let a2 = run("R2", "switching", "completed", 500, 3.0);
        let b2 = run("R2", "independent", "completed", 500, 6.0);
        let runs = [&a1, &b1, &a2, &b2];
        let cell = Cell::new(&runs);
        let s = cell.score("switching", "independent", 0, 0.0, 1).unwrap();
        assert_eq!((s.wins, s.losses, s.ties), (2, 0, 0));
        assert_eq!(s.median, 0.5);
        assert_eq!(s.p, 0.5);
        let t = cell.trips("switching", "independent").unwrap();
        assert_eq!(
            (t.both, t.only_controller, t.only_comparator, t.neither),
            (1, 0, 0, 1)
        );
        assert_eq!(t.p(), 1.0);
    }

    #[test]
    fn errors_below_the_floor_tie_and_are_listed() {
        let runs = [
            run("R1", "switching", "completed", 10, 1e-7),
            run("R1", "independent", "completed", 10, 3e-7),
            run("R2", "switching", "completed", 10, 1e-3),
            run("R2", "independent", "completed", 10, 5e-4),
        ];
        let refs: Vec<&Run> = runs.iter().collect();
        let s = Cell::new(&refs)
            .score("switching", "independent", 0, 1e-5, 1)
            .unwrap();
        assert_eq!((s.wins, s.losses, s.ties), (0, 1, 1));
        assert_eq!(s.tied_records, ["R1"]);
        assert_eq!(s.median, 1.5);
    }

    #[test]
    fn the_oracle_prefers_a_master_that_did_not_trip() {
        let runs = [
            run("R1", "fixed:1", "tripped", 10, 1e-9),
            run("R1", "fixed:2", "completed", 50, 1e-3),
            run("R2", "fixed:1", "completed", 50, 1e-4),
            run("R2", "fixed:2", "completed", 50, 2e-4),
        ];
        let refs: Vec<&Run> = runs.iter().collect();
        let cell = Cell::new(&refs);
        let pick = cell.comparator("best fixed (oracle)", "R1").unwrap();
        assert_eq!(pick.controller, "fixed:2");
        // Leave-one-out on R1 judges by R2 alone, where fixed:1 is best.
        let pick = cell.comparator("leave-one-out fixed", "R1").unwrap();
        assert_eq!(pick.controller, "fixed:1");
    }
}
