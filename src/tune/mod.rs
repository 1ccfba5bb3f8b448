//! Tuning a cueing preset by search (`sp120 tune SPEC.toml --out DIR`): CMA-ES over the ranges
//! of any numeric `[cueing]` keys, each candidate run live on the training flights and scored
//! by what the pilot perceives ([`score`] defines the objective and feasibility), a generation's
//! runs on all cores in a fixed order, so the same spec and seed give the same numbers at any
//! `--jobs` and across a `--resume`.
//!
//! Generation 0 is the base preset alone (the search's start); generations 1 to `generations`
//! are the search's. The best is the feasible row of least objective, the base included, so a
//! tuning never hands back worse than it was given. At the end the base and the best are run on
//! every flight, training and held out, and the best's training objective must come out as its
//! row says ([`TuneError::NotReproduced`] otherwise).

mod files;
mod params;
mod report;
pub mod score;
pub mod search;
mod spec;
mod spec_error;

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};

pub use files::Evaluation;
pub use params::{KeyProblem, Param};
pub use report::PresetScores;
pub use score::{CandidateScore, FlightScore, Infeasible};
pub use spec::{Flight, SpecError, TuneSpec, Tuning, Weights};

pub use crate::outdir::OutMode;
use search::{Search, SearchError};

/// Why a tuning could not run or finish.
#[derive(Debug, thiserror::Error)]
pub enum TuneError {
    /// The spec is refused.
    #[error(transparent)]
    Spec(#[from] SpecError),
    /// A file of the directory could not be written or read.
    #[error("{what} {}", path.display())]
    Io {
        /// What was being done.
        what: &'static str,
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The directory is locked, or could not be listed or cleared.
    #[error(transparent)]
    OutDir(#[from] crate::outdir::OutDirError),
    /// A run without `--resume` or `--force` into a directory that holds something.
    #[error("{} is not empty (it holds {}): --resume to continue the tuning in it, --force to replace it, or another --out", path.display(), entries.join(", "))]
    NotEmpty {
        /// The directory.
        path: PathBuf,
        /// What it holds (the first few names).
        entries: Vec<String>,
    },
    /// A resume into a directory of another tuning.
    #[error("{} holds another tuning: {}; use another --out, or --force to replace it", path.display(), differences.join("; "))]
    OtherTuning {
        /// The directory.
        path: PathBuf,
        /// What differs.
        differences: Vec<String>,
    },
    /// A resume into a directory with files but no `tune.json`.
    #[error("{}: no tune.json, so there is no spec to resume against", path.display())]
    NotATuning {
        /// The directory.
        path: PathBuf,
    },
    /// `tune.json` does not parse, or a file could not be put together.
    #[error("{}: {reason}", path.display())]
    Manifest {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// `evaluations.csv` of another header.
    #[error("{}: the header is `{found}`, this tuning's is `{expected}`", path.display())]
    Header {
        /// The file.
        path: PathBuf,
        /// Its header.
        found: String,
        /// The spec's.
        expected: String,
    },
    /// A row whose parameters are not the candidate the optimiser asks for there.
    #[error("{} generation {generation} candidate {index}: `{key}` is {found}, the search's candidate there is {expected}", path.display())]
    Replay {
        /// The file.
        path: PathBuf,
        /// The row's generation.
        generation: usize,
        /// Its index.
        index: usize,
        /// The parameter.
        key: String,
        /// In the row.
        found: f64,
        /// Asked for.
        expected: f64,
    },
    /// The best candidate, run again, did not score as its row says.
    #[error("generation {generation} candidate {index} scored {recorded} and {again} when run again: the runs are not deterministic")]
    NotReproduced {
        /// The row's generation.
        generation: usize,
        /// Its index.
        index: usize,
        /// Its objective in the row.
        recorded: f64,
        /// Run again.
        again: f64,
    },
    /// The convergence plot could not be drawn.
    #[error("drawing {}", path.display())]
    Plot {
        /// The file.
        path: PathBuf,
        /// Why.
        source: crate::report::plot::PlotError,
    },
}

/// How to run a tuning.
#[derive(Debug, Clone)]
pub struct TuneOptions {
    /// The output directory.
    pub out: PathBuf,
    /// Parallel runs.
    pub jobs: usize,
    /// What to do with a directory that holds something.
    pub mode: OutMode,
}

/// What the caller is told as the tuning goes.
#[derive(Debug, Clone, PartialEq)]
pub enum Progress {
    /// One flight's run finished.
    Run,
    /// A generation is in `evaluations.csv` (run now, or replayed from it on a resume).
    Generation {
        /// Its number (0: the base).
        generation: usize,
        /// Its feasible candidates' least objective.
        best: Option<f64>,
        /// The least so far.
        best_so_far: Option<f64>,
        /// Its infeasible candidates.
        infeasible: usize,
        /// Read back rather than run.
        replayed: bool,
    },
}

/// What a tuning did.
#[derive(Debug, Clone, PartialEq)]
pub struct TuneSummary {
    /// Generations of the search in `evaluations.csv` (the base not counted).
    pub generations: usize,
    /// Rows replayed from a previous run.
    pub replayed: usize,
    /// Rows evaluated now.
    pub evaluated: usize,
    /// Rows a resume dropped to evaluate again (an unfinished generation).
    pub dropped: usize,
    /// Infeasible rows.
    pub infeasible: usize,
    /// The best row.
    pub best: Option<Evaluation>,
    /// The base and the best on every flight (none when stopped early).
    pub scores: Vec<PresetScores>,
    /// Stopped on request before the last generation.
    pub stopped: bool,
    /// Why the search ended before its last generation, if its state broke down.
    pub degenerate: Option<SearchError>,
}

impl Tuning {
    /// Flight runs of a whole tuning, for a progress bar.
    pub fn total_runs(&self) -> usize {
        let train = self.training.len();
        train * (1 + self.spec.generations * self.spec.population)
            + 2 * (train + self.held_out.len())
    }

    /// The search over the spec's parameters.
    pub fn search(&self) -> Search {
        Search {
            start: self.params.iter().map(|p| p.unit_of(p.start)).collect(),
            sigma0: self.spec.sigma0,
            population: self.spec.population,
            seed: self.spec.seed,
        }
    }

    /// The `[cueing]` table with the parameters at `values`.
    pub fn cueing_at(&self, values: &[f64]) -> toml::Table {
        let mut cueing = self.base_cueing.clone();
        for (p, v) in self.params.iter().zip(values) {
            p.set(&mut cueing, *v);
        }
        cueing
    }

    /// Runs every `(label, values)` on every flight of `flights`, on `jobs` threads, in order.
    pub fn evaluate(
        &self,
        candidates: &[(String, Vec<f64>)],
        flights: &[&Flight],
        jobs: usize,
        on_run: &(dyn Fn() + Sync),
    ) -> Vec<Vec<FlightScore>> {
        let tables: Vec<(String, toml::Table)> = candidates
            .iter()
            .map(|(label, values)| (label.clone(), self.cueing_at(values)))
            .collect();
        let work: Vec<(usize, usize)> = (0..tables.len())
            .flat_map(|c| (0..flights.len()).map(move |f| (c, f)))
            .collect();
        let runs = crate::par::map_ordered(&work, jobs, |&(c, f)| {
            let (label, table) = &tables[c];
            let score = score::run_flight(
                self,
                &format!("{label} on {}", flights[f].name),
                table,
                flights[f],
            );
            on_run();
            score
        });
        let mut runs = runs.into_iter();
        (0..tables.len())
            .map(|_| runs.by_ref().take(flights.len()).collect())
            .collect()
    }

    fn training_names(&self) -> Vec<&str> {
        self.training.iter().map(|f| f.name.as_str()).collect()
    }

    /// Generation `generation`'s candidates: their values, and how far outside the cube the
    /// search sampled them (squared). Generation 0 is the base, at its own values.
    fn proposals(
        &self,
        generation: usize,
        search: &Search,
        history: &[Vec<f64>],
    ) -> Result<Vec<(Vec<f64>, f64)>, SearchError> {
        if generation == 0 {
            return Ok(vec![(self.params.iter().map(|p| p.start).collect(), 0.0)]);
        }
        Ok(search
            .ask(history)?
            .iter()
            .map(|c| {
                let v = self
                    .params
                    .iter()
                    .zip(&c.point)
                    .map(|(p, u)| p.value_at(*u));
                (v.collect(), c.outside())
            })
            .collect())
    }

    /// One generation's rows: each candidate scored on the training flights.
    fn generation_rows(
        &self,
        generation: usize,
        proposals: &[(Vec<f64>, f64)],
        jobs: usize,
        on: &(dyn Fn(Progress) + Sync),
    ) -> Vec<Evaluation> {
        let values: Vec<(String, Vec<f64>)> = proposals
            .iter()
            .enumerate()
            .map(|(i, (v, _))| {
                let label = format!("{}: candidate {generation}.{i}", self.path.display());
                (label, v.clone())
            })
            .collect();
        let flights: Vec<&Flight> = self.training.iter().collect();
        let scores = self.evaluate(&values, &flights, jobs, &|| on(Progress::Run));
        let names = self.training_names();
        values
            .into_iter()
            .zip(scores)
            .enumerate()
            .map(|(i, ((_, values), flights))| {
                let s = CandidateScore::of(flights, &names, self);
                let outside = proposals.get(i).map_or(0.0, |p| p.1);
                let fitness = if s.feasible {
                    (s.objective + outside).min(score::FEASIBLE_CAP)
                } else {
                    s.objective + outside.min(score::FEASIBLE_CAP)
                };
                Evaluation {
                    generation,
                    index: i,
                    values,
                    objective: s.objective,
                    fitness,
                    feasible: s.feasible,
                    why: s.why,
                    rms: s.flights.iter().map(|f| f.rms_error).collect(),
                }
            })
            .collect()
    }

    /// Checks that the rows of a generation read back are the candidates the search asks for.
    fn check_replay(
        &self,
        out: &std::path::Path,
        rows: &[Evaluation],
        proposals: &[(Vec<f64>, f64)],
    ) -> Result<(), TuneError> {
        for (row, (values, _)) in rows.iter().zip(proposals) {
            for ((p, found), expected) in self.params.iter().zip(&row.values).zip(values) {
                if expected.to_bits() != found.to_bits() {
                    return Err(TuneError::Replay {
                        path: out.join("evaluations.csv"),
                        generation: row.generation,
                        index: row.index,
                        key: p.key.clone(),
                        found: *found,
                        expected: *expected,
                    });
                }
            }
        }
        Ok(())
    }

    /// Runs the tuning into `options.out`, holding its lock; stops between generations when
    /// `stop` is set. See the module's documentation.
    pub fn run(
        &self,
        options: &TuneOptions,
        stop: &AtomicBool,
        on: &(dyn Fn(Progress) + Sync),
    ) -> Result<TuneSummary, TuneError> {
        let out = &options.out;
        std::fs::create_dir_all(out).map_err(|source| TuneError::Io {
            what: "creating",
            path: out.clone(),
            source,
        })?;
        let _writing = crate::outdir::DirLock::exclusive(out)?;
        let (kept, dropped) = files::prepare(self, out, options.mode)?;
        let mut summary = TuneSummary {
            generations: 0,
            replayed: kept.len(),
            evaluated: 0,
            dropped,
            infeasible: 0,
            best: None,
            scores: Vec::new(),
            stopped: false,
            degenerate: None,
        };
        let mut rows: Vec<Evaluation> = Vec::new();
        let search = self.search();
        let mut history: Vec<Vec<f64>> = Vec::new();
        for generation in 0..=self.spec.generations {
            let old: Vec<Evaluation> = kept
                .iter()
                .filter(|r| r.generation == generation)
                .cloned()
                .collect();
            if old.is_empty() && stop.load(Ordering::SeqCst) {
                summary.stopped = true;
                break;
            }
            let proposals = match self.proposals(generation, &search, &history) {
                Ok(p) => p,
                Err(e) => {
                    summary.degenerate = Some(e);
                    break;
                }
            };
            let replayed = !old.is_empty();
            let new = if replayed {
                self.check_replay(out, &old, &proposals)?;
                old
            } else {
                self.generation_rows(generation, &proposals, options.jobs, on)
            };
            if generation > 0 {
                history.push(new.iter().map(|r| r.fitness).collect());
                summary.generations = generation;
            }
            if !replayed {
                summary.evaluated += new.len();
            }
            rows.extend(new);
            if !replayed {
                files::write_rows(out, self, &rows)?;
            }
            on(generation_progress(&rows, generation, replayed));
        }
        summary.infeasible = rows.iter().filter(|r| !r.feasible).count();
        summary.best = best_row(&rows).cloned();
        report::write_convergence(out, &rows)?;
        if summary.stopped {
            return Ok(summary);
        }
        self.finish(out, options.jobs, on, &mut summary)?;
        Ok(summary)
    }

    /// The base and the best on every flight: `scores.*`, `best.toml`.
    fn finish(
        &self,
        out: &std::path::Path,
        jobs: usize,
        on: &(dyn Fn(Progress) + Sync),
        summary: &mut TuneSummary,
    ) -> Result<(), TuneError> {
        let base: Vec<f64> = self.params.iter().map(|p| p.start).collect();
        let mut presets = vec![("base".to_string(), base)];
        if let Some(b) = &summary.best {
            presets.push(("best".into(), b.values.clone()));
        }
        let flights: Vec<&Flight> = self.training.iter().chain(&self.held_out).collect();
        let labelled: Vec<(String, Vec<f64>)> = presets
            .iter()
            .map(|(n, v)| {
                (
                    format!("{}: the {n} preset", self.path.display()),
                    v.clone(),
                )
            })
            .collect();
        let runs = self.evaluate(&labelled, &flights, jobs, &|| on(Progress::Run));
        let scores: Vec<PresetScores> = presets
            .iter()
            .zip(runs)
            .map(|((name, _), f)| PresetScores::of(name, f, self))
            .collect();
        if let (Some(b), Some(s)) = (&summary.best, scores.get(1)) {
            let names = self.training_names();
            let again = CandidateScore::of(s.flights[..self.training.len()].to_vec(), &names, self)
                .objective;
            if again.to_bits() != b.objective.to_bits() {
                return Err(TuneError::NotReproduced {
                    generation: b.generation,
                    index: b.index,
                    recorded: b.objective,
                    again,
                });
            }
            report::write_best(out, self, b, &self.cueing_at(&b.values), s)?;
        }
        report::write_scores(out, self, &scores, summary.best.as_ref())?;
        summary.scores = scores;
        Ok(())
    }
}

/// The feasible row of least objective, the earliest of equals.
fn best_row(rows: &[Evaluation]) -> Option<&Evaluation> {
    rows.iter()
        .filter(|r| r.feasible)
        .fold(None, |best: Option<&Evaluation>, r| match best {
            Some(b) if b.objective <= r.objective => Some(b),
            _ => Some(r),
        })
}

fn generation_progress(rows: &[Evaluation], generation: usize, replayed: bool) -> Progress {
    let least = |it: &mut dyn Iterator<Item = &Evaluation>| {
        it.filter(|r| r.feasible)
            .map(|r| r.objective)
            .fold(None, |m: Option<f64>, j| Some(m.map_or(j, |m| m.min(j))))
    };
    Progress::Generation {
        generation,
        best: least(&mut rows.iter().filter(|r| r.generation == generation)),
        best_so_far: least(&mut rows.iter()),
        infeasible: rows
            .iter()
            .filter(|r| r.generation == generation && !r.feasible)
            .count(),
        replayed,
    }
}
