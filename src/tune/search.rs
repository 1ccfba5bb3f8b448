//! CMA-ES (the `cmaes` crate, [`CRATE`] [`VERSION`]) in ask/tell form over the unit cube.
//!
//! The crate evaluates a generation itself, calling the objective once per candidate in
//! sampling order; it has no ask/tell interface, and its own parallel mode runs on rayon's
//! pool, outside `--jobs` and [`crate::par::map_ordered`]. Its state is, however, a pure
//! function of its options, its seed and the values it was told, in order. So [`Search::ask`]
//! rebuilds the optimiser from the seed and *replays* every earlier generation's values into
//! it (the objective answering from the history), then samples one more generation, taking
//! each candidate down as the crate asks for its value and answering 0, and throws that
//! optimiser away. The caller evaluates the candidates however it likes and appends their
//! values to the history. A replay costs microseconds per generation beside seconds per
//! candidate, and it makes a resume exact by construction: the values read back from
//! `evaluations.csv` are the history.
//!
//! Boundaries: the crate samples in all of R^n. A candidate is evaluated at its point clamped
//! into [0, 1]^n, and the optimiser is told the value there plus the squared distance from the
//! point to the cube (Hansen's boundary handling by penalty, simplified), so the mean is drawn
//! back inside instead of drifting along a face where every clamped point is the same.
//!
//! The crate's own termination criteria (function-value and step tolerances, stagnation) are
//! not used to stop: a generation of equally penalised candidates would read as converged. Only
//! a covariance that is no longer positive definite, after which no generation can be sampled,
//! ends a search early ([`SearchError::Degenerate`]).

use cmaes::{CMAESOptions, DVector, TerminationReason};

/// The crate the search runs on.
pub const CRATE: &str = "cmaes";
/// Its version, pinned in Cargo.toml: a tuning's numbers are this algorithm's.
pub const VERSION: &str = "0.2.2";

/// Why a generation could not be sampled.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SearchError {
    /// The options do not make a search.
    #[error("CMA-ES options: {reason}")]
    Options {
        /// What the crate refused.
        reason: String,
    },
    /// A generation of the history does not hold one value per candidate.
    #[error("generation {generation} has {got} values for {population} candidates")]
    History {
        /// The generation (1-based).
        generation: usize,
        /// Values given.
        got: usize,
        /// Candidates per generation.
        population: usize,
    },
    /// The optimiser's state broke down after a generation.
    #[error("CMA-ES stopped after generation {generation}: {reason}")]
    Degenerate {
        /// The generation (1-based) after which it broke down.
        generation: usize,
        /// The crate's reason.
        reason: String,
    },
}

/// A seeded CMA-ES over `[0, 1]^n`.
#[derive(Debug, Clone, PartialEq)]
pub struct Search {
    /// The start, the initial mean, inside the cube.
    pub start: Vec<f64>,
    /// The initial step size, in units of the cube's side.
    pub sigma0: f64,
    /// Candidates per generation (lambda).
    pub population: usize,
    /// The seed of the crate's random numbers.
    pub seed: u64,
}

/// One candidate: the point the optimiser sampled, and the point evaluated.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    /// As sampled, anywhere in R^n.
    pub sampled: Vec<f64>,
    /// Clamped into [0, 1]^n: the point to evaluate.
    pub point: Vec<f64>,
}

impl Candidate {
    fn of(sampled: &DVector<f64>) -> Self {
        let sampled: Vec<f64> = sampled.iter().copied().collect();
        let point = sampled.iter().map(|x| x.clamp(0.0, 1.0)).collect();
        Self { sampled, point }
    }

    /// The squared distance from the sampled point to the cube: what [`Self::fitness`] adds.
    pub fn outside(&self) -> f64 {
        self.sampled
            .iter()
            .zip(&self.point)
            .map(|(s, p)| (s - p) * (s - p))
            .sum()
    }

    /// What the optimiser is told for a value `value` at the clamped point.
    pub fn fitness(&self, value: f64) -> f64 {
        value + self.outside()
    }
}

impl Search {
    /// The candidates of generation `history.len() + 1`, given what the optimiser was told for
    /// every candidate of every earlier generation (in candidate order).
    pub fn ask(&self, history: &[Vec<f64>]) -> Result<Vec<Candidate>, SearchError> {
        for (g, values) in history.iter().enumerate() {
            if values.len() != self.population {
                return Err(SearchError::History {
                    generation: g + 1,
                    got: values.len(),
                    population: self.population,
                });
            }
        }
        // The objective answers from the history, then takes the new generation down.
        let told: Vec<f64> = history.iter().flatten().copied().collect();
        let mut calls = 0usize;
        let mut asked: Vec<Candidate> = Vec::new();
        let objective = |x: &DVector<f64>| {
            let value = match told.get(calls) {
                Some(v) => *v,
                None => {
                    asked.push(Candidate::of(x));
                    0.0
                }
            };
            calls += 1;
            value
        };
        let mut cmaes = CMAESOptions::new(self.start.clone(), self.sigma0)
            .population_size(self.population)
            .seed(self.seed)
            .build(objective)
            .map_err(|e| SearchError::Options {
                reason: format!("{e:?}"),
            })?;
        for generation in 1..=history.len() + 1 {
            let stopped = cmaes.next();
            let broken = stopped.as_ref().and_then(|t| {
                t.reasons.iter().find(|r| {
                    matches!(
                        r,
                        TerminationReason::PosDefCov | TerminationReason::InvalidFunctionValue
                    )
                })
            });
            // A breakdown after the new generation was sampled does not take it back.
            if let (Some(reason), true) = (broken, generation <= history.len()) {
                return Err(SearchError::Degenerate {
                    generation,
                    reason: format!("{reason:?}"),
                });
            }
        }
        drop(cmaes);
        Ok(asked)
    }
}
