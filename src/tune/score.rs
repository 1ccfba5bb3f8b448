//! A candidate's score: each flight run live as `sp120 live --source csv:FILE --no-record`
//! runs it (unpaced, supervised, on the spec's backend and controller), judged by what the
//! pilot perceives.
//!
//! **The objective.** For flight f and channel c (`fx fy fz p q r`), `e_fc` is the RMS error
//! between the aircraft's perceived motion and the platform's (`live.perceived.rms_error`).
//! Its normaliser is the same error for a platform that never moves, `n_fc`: the aircraft's
//! samples of the run against a still, level platform, through the same vestibular model
//! ([`crate::live::cues::perceive`] on a constant pose). That is the RMS of the aircraft's own
//! percept for fx, fy, p, q, r, and of its percept's departure from the 1 g a still seat gives
//! for fz; it depends on the flight alone, so it is the same for every candidate. Where the
//! aircraft's motion in a channel is not felt (`n_fc` below the channel's perception threshold
//! `t_c` of `[perception]`), dividing by it would make noise of nothing, yet a platform that
//! moves there makes a false cue: so the error is taken in units of the larger of the two,
//! `d_fc = max(n_fc, t_c)`. The objective is the weighted mean over every flight and every
//! channel of positive weight:
//!
//! `J = sum w_c e_fc / d_fc / sum w_c`
//!
//! dimensionless: 0 is a perfect cue; 1 is, in a felt channel, no better than a still
//! platform, and in an unfelt one a false cue of the size of the threshold.
//!
//! **Feasibility.** A candidate is infeasible when, on any training flight, its configuration
//! is refused by the range checks, the run fails, the supervisor trips, the plan refused a cue
//! (`feed.cues_refused > 0`), the workspace limiter had to cut at once (`feed.workspace_cut >
//! 0`), the source fell silent, or the run is too short to judge. Its objective is the penalty
//! `1000 (1 + the share of training flights infeasible)`, in [1000, 2000]; a feasible
//! objective is told to the optimiser capped at [`FEASIBLE_CAP`] (999), so every infeasible
//! candidate ranks behind every feasible one.

use std::sync::atomic::AtomicBool;

use crate::cueing::perception::PerceptionMetrics;
use crate::live::cues::perceive;
use crate::live::source::LogReplay;
use crate::platform::Platform;
use crate::pose::Pose;
use crate::run::NoObserver;
use crate::session::{self, error_chain, LiveOptions, SessionError};

use super::spec::{Flight, Tuning};

/// The most a feasible candidate's objective counts for in the search.
pub const FEASIBLE_CAP: f64 = 999.0;
/// The penalty's unit: an infeasible candidate's objective is this times (1 + its share of
/// infeasible training flights).
pub const PENALTY: f64 = 1000.0;

/// Why a run does not count.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Infeasible {
    /// The composed configuration was refused.
    #[error("configuration refused: {0}")]
    Refused(String),
    /// The run could not be built or failed.
    #[error("failed: {0}")]
    Failed(String),
    /// The supervisor stopped it.
    #[error("tripped: {0}")]
    Tripped(String),
    /// The plan refused cues.
    #[error("{0} cues refused by the plan")]
    CuesRefused(u64),
    /// The workspace limiter cut at once.
    #[error("workspace limiter cut at once in {0} cycles")]
    WorkspaceCut(u64),
    /// The source fell silent.
    #[error("the flight log fell silent")]
    Silent,
    /// Too short to perceive.
    #[error("too short to judge")]
    TooShort,
}

/// One flight's run.
#[derive(Debug, Clone, PartialEq)]
pub struct FlightScore {
    /// Why it does not count, if it does not.
    pub infeasible: Option<Infeasible>,
    /// RMS perceived error per channel, when the run got that far.
    pub rms_error: Option<[f64; 6]>,
    /// A still platform's RMS perceived error per channel (the normaliser).
    pub still_rms: Option<[f64; 6]>,
}

impl FlightScore {
    fn refused(why: Infeasible) -> Self {
        Self {
            infeasible: Some(why),
            rms_error: None,
            still_rms: None,
        }
    }

    /// `e / max(n, threshold)` per channel of positive weight.
    pub fn ratios(&self, weights: &[f64; 6], thresholds: &[f64; 6]) -> [Option<f64>; 6] {
        let (Some(e), Some(n)) = (self.rms_error, self.still_rms) else {
            return [None; 6];
        };
        std::array::from_fn(|c| (weights[c] > 0.0).then(|| e[c] / n[c].max(thresholds[c])))
    }
}

/// The weighted mean of `e / max(n, threshold)` over the flights and the channels of positive
/// weight; `None` when there is none.
pub fn objective(
    flights: &[&FlightScore],
    weights: &[f64; 6],
    thresholds: &[f64; 6],
) -> Option<f64> {
    let (mut sum, mut total) = (0.0, 0.0);
    for f in flights {
        for (c, r) in f.ratios(weights, thresholds).iter().enumerate() {
            if let Some(r) = r {
                sum += weights[c] * r;
                total += weights[c];
            }
        }
    }
    (total > 0.0).then(|| sum / total)
}

/// A candidate over a set of flights.
#[derive(Debug, Clone, PartialEq)]
pub struct CandidateScore {
    /// Per flight, in the set's order.
    pub flights: Vec<FlightScore>,
    /// `J` when feasible, else the penalty.
    pub objective: f64,
    /// Every flight counted.
    pub feasible: bool,
    /// The first flight's reason when not: `name: why`.
    pub why: String,
}

impl CandidateScore {
    /// Scores `flights` (named by `names`).
    pub fn of(flights: Vec<FlightScore>, names: &[&str], tuning: &Tuning) -> Self {
        let weights = tuning.spec.weights.array();
        let bad = flights.iter().filter(|f| f.infeasible.is_some()).count();
        let first = flights
            .iter()
            .zip(names)
            .find_map(|(f, n)| f.infeasible.as_ref().map(|w| format!("{n}: {w}")));
        let all: Vec<&FlightScore> = flights.iter().collect();
        let j = objective(&all, &weights, &tuning.thresholds);
        let (objective, feasible, why) = match (first, j) {
            (None, Some(j)) => (j, true, String::new()),
            (None, None) => (PENALTY * 2.0, false, "no flight was judged".into()),
            (Some(why), _) => (
                PENALTY * (1.0 + bad as f64 / flights.len().max(1) as f64),
                false,
                why,
            ),
        };
        Self {
            flights,
            objective,
            feasible,
            why,
        }
    }

    /// What the search ranks by: the objective, a feasible one capped below every penalty.
    pub fn rank_value(&self) -> f64 {
        if self.feasible {
            self.objective.min(FEASIBLE_CAP)
        } else {
            self.objective
        }
    }
}

/// Runs `flight` with `cueing` as the candidate's `[cueing]` table (`name` in errors).
pub fn run_flight(
    tuning: &Tuning,
    name: &str,
    cueing: &toml::Table,
    flight: &Flight,
) -> FlightScore {
    let config = match tuning
        .sources(Some((name, cueing)))
        .and_then(|s| s.resolve())
    {
        Ok(c) => c,
        Err(e) => return FlightScore::refused(Infeasible::Refused(error_chain(&e))),
    };
    let platform = match Platform::shipped(&config.platform) {
        Ok(p) => p,
        Err(e) => return FlightScore::refused(Infeasible::Failed(error_chain(&e))),
    };
    let (period_s, perception) = (config.run.control_period_s, config.perception.clone());
    let options = LiveOptions {
        controller: tuning.controller,
        backend: tuning.backend.clone(),
        realtime: false,
    };
    // Each run has its own stop flag: a Ctrl-C ends the tuning between generations, never a
    // run half-way, whose score would be another flight's.
    let stop = AtomicBool::new(false);
    let outcome = session::live_from(
        config,
        platform,
        Box::new(LogReplay::new(flight.log.clone())),
        &options,
        None,
        &mut NoObserver,
        &mut |_| {},
        &stop,
    );
    let outcome = match outcome {
        Ok(o) => o,
        Err(e) => return FlightScore::refused(Infeasible::Failed(error_chain(&e))),
    };
    let report = match outcome.report {
        Ok(r) => r,
        Err(SessionError::Tripped { trip, .. }) => {
            return FlightScore::refused(Infeasible::Tripped(format!(
                "{:?}: {}",
                trip.kind, trip.reason
            )))
        }
        Err(e) => return FlightScore::refused(Infeasible::Failed(error_chain(&e))),
    };
    let still = report.live.perceived.as_ref().and_then(|_| {
        let at = outcome.delivered.first()?.position_base;
        let level = Pose::from_array([at.x, at.y, at.z, 0.0, 0.0, 0.0]);
        let poses = vec![level; outcome.delivered.len()];
        perceive(&outcome.trace, &poses, period_s, &perception)
            .ok()
            .flatten()
    });
    let feed = &report.live.feed;
    let infeasible = if feed.cues_refused > 0 {
        Some(Infeasible::CuesRefused(feed.cues_refused))
    } else if feed.workspace_cut > 0 {
        Some(Infeasible::WorkspaceCut(feed.workspace_cut))
    } else if report.live.silence.is_some() {
        Some(Infeasible::Silent)
    } else if report.live.perceived.is_none() || still.is_none() {
        Some(Infeasible::TooShort)
    } else {
        None
    };
    let rms = |m: &Option<PerceptionMetrics>| m.as_ref().map(|m| m.rms_error);
    FlightScore {
        infeasible,
        rms_error: rms(&report.live.perceived),
        still_rms: rms(&still),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn flight(e: [f64; 6], n: [f64; 6]) -> FlightScore {
        FlightScore {
            infeasible: None,
            rms_error: Some(e),
            still_rms: Some(n),
        }
    }

    #[test]
    fn the_objective_divides_by_the_still_platform_or_the_threshold_where_larger() {
        let t = [0.2; 6];
        let w = [1.0, 1.0, 0.0, 0.0, 0.0, 2.0];
        // fx felt (n 1.0 > 0.2), fy unfelt (n 0.1 < 0.2: divided by 0.2), r felt, twice the weight.
        let f = flight(
            [0.5, 0.1, 9.0, 9.0, 9.0, 0.4],
            [1.0, 0.1, 1.0, 1.0, 1.0, 0.8],
        );
        assert_eq!(
            f.ratios(&w, &t),
            [Some(0.5), Some(0.5), None, None, None, Some(0.5)]
        );
        let j = objective(&[&f], &w, &t).unwrap();
        assert!((j - 0.5).abs() < 1e-12, "{j}");
        assert_eq!(objective(&[&f], &[0.0; 6], &t), None);
    }

    #[test]
    fn an_infeasible_candidate_ranks_behind_every_feasible_one() {
        let worst_feasible = CandidateScore {
            flights: Vec::new(),
            objective: 1e9,
            feasible: true,
            why: String::new(),
        };
        let least_penalty = PENALTY;
        assert!(worst_feasible.rank_value() < least_penalty);
    }
}
