//! Studies: the product of records x controllers x configuration axes, each point one
//! supervised closed-loop run of [`crate::session::run`], run on all cores, appended to
//! `runs.csv` as it finishes, resumable and shardable.
//!
//! A point's numbers depend only on its cell (its record and axis values, every controller of
//! the study run on it): not on `jobs`, the order, the shard or a resume. A shard holds whole
//! cells.

mod manifest;
mod merge;
mod outdir;
mod points;
mod report;
mod rows;
mod slurm;
mod spec;
mod table;

use std::collections::BTreeSet;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{mpsc, Mutex};

pub use merge::merge;
pub use points::{Point, Shard};
pub use report::{across, report, summary, RatioStat};
pub use rows::RowProblem;
pub use slurm::{SlurmError, SlurmFiles, SlurmJob};
pub use spec::{Record, RecordsSpec, Scoring, SpecError, Study, StudySpec};
pub use table::{header, Row};

use crate::platform::Platform;
use crate::recording::{ServeOptions, SinkOptions};
use crate::run::NoObserver;
use crate::scenario::Scenario;
use crate::session::{self, error_chain, RecordOptions, RunRequest, SessionError};

/// Errors of running a study, merging its parts or reading it back.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// The spec is not valid.
    #[error(transparent)]
    Spec(#[from] SpecError),
    /// `--shard i/n` is not a part of the study.
    #[error("shard {0}: expected i/n with 1 <= i <= n")]
    Shard(String),
    /// The output directory or its files could not be written or read back.
    #[error("{what} {}", path.display())]
    Io {
        /// What was being done.
        what: &'static str,
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// A `runs.csv` or a part does not belong to this study, or the parts do not hold every
    /// point once.
    #[error("{path}: {reason}")]
    Mismatch {
        /// The file.
        path: String,
        /// What differs.
        reason: String,
    },
    /// Another process is writing the directory.
    #[error("{} is held by another sp120 process{}: wait for it to finish or stop it", path.display(), pid.map_or_else(String::new, |p| format!(" (pid {p})")))]
    Locked {
        /// The lock file.
        path: PathBuf,
        /// The holder's pid, as it wrote it.
        pid: Option<u32>,
    },
    /// A run without `--resume` or `--force` into a directory that holds something.
    #[error("{} is not empty (it holds {}): --resume to continue the study in it, --force to replace it, or another --out", path.display(), entries.join(", "))]
    NotEmpty {
        /// The directory.
        path: PathBuf,
        /// What it holds (the first few names).
        entries: Vec<String>,
    },
    /// A resume or a merge of rows of another study.
    #[error("{} holds another study: {}; use another --out, or --force to replace it", path.display(), differences.join("; "))]
    OtherStudy {
        /// The directory.
        path: PathBuf,
        /// What differs, in words.
        differences: Vec<String>,
    },
    /// A directory with rows but no `study.json`.
    #[error("{}: no study.json, so there is no spec to check its rows against", path.display())]
    NotAStudy {
        /// The directory.
        path: PathBuf,
    },
    /// A `study.json` that does not parse or does not add up.
    #[error("{}: {reason}", path.display())]
    Manifest {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// A `runs.csv` whose header is not this study's.
    #[error("{}: the header is `{found}`, this study's is `{expected}`", path.display())]
    Header {
        /// The file.
        path: PathBuf,
        /// Its header.
        found: String,
        /// The study's.
        expected: String,
    },
    /// A row that does not belong to the study.
    #[error("{} line {line}{}", path.display(), if *more > 0 { format!(" (the first of {} bad rows)", more + 1) } else { String::new() })]
    Row {
        /// The file.
        path: PathBuf,
        /// Its 1-based line.
        line: usize,
        /// Why.
        #[source]
        problem: RowProblem,
        /// Further bad rows in the file.
        more: usize,
    },
    /// A directory that lacks some of its points.
    #[error("{}: {missing} of the {expected} points are missing (the first: {}); {remedy}", path.display(), first.iter().map(ToString::to_string).collect::<Vec<_>>().join(", "))]
    Incomplete {
        /// The file.
        path: PathBuf,
        /// How many points have no row.
        missing: usize,
        /// How many the directory should hold.
        expected: usize,
        /// The first missing ones.
        first: Vec<usize>,
        /// What to do about it.
        remedy: &'static str,
    },
}

impl From<crate::outdir::OutDirError> for StudyError {
    fn from(e: crate::outdir::OutDirError) -> Self {
        use crate::outdir::OutDirError;
        match e {
            OutDirError::Io { what, path, source } => Self::Io { what, path, source },
            OutDirError::Locked { path, pid } => Self::Locked { path, pid },
        }
    }
}

pub use crate::outdir::OutMode;

/// How to run a study.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// The output directory.
    pub out: PathBuf,
    /// Parallel runs.
    pub jobs: usize,
    /// What to do with a directory that holds something.
    pub mode: OutMode,
    /// Only this part of the study.
    pub shard: Option<Shard>,
    /// Also write each point's Rerun recording, `out/recordings/point-<index>.rrd`.
    pub record: bool,
}

/// What a study run did.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// Points of this shard.
    pub points: usize,
    /// Points already in `runs.csv` (with `resume`).
    pub skipped: usize,
    /// Points run now.
    pub ran: usize,
    /// Rows a resume dropped to run again: bad rows, and failed runs.
    pub dropped: Vec<(usize, String)>,
    /// Points of this run that failed (a trip is not a failure).
    pub failed: usize,
    /// The first of them and its error.
    pub first_failure: Option<(usize, String)>,
}

impl Study {
    /// Runs the points of one cell (one record and one set of axis values, several
    /// controllers): the scenario is built once and every controller runs on it, supervised.
    /// Then each run is judged over the cycles it ran and over every shorter run of the cell,
    /// so that any two can be compared up to the first trip of either. A cell that cannot be
    /// built, or a run that fails, is a row too. Only the rows of `emit_only` (all when `None`)
    /// are emitted: a resumed cell reruns whole, since its rows depend on each other's
    /// horizons. With `recordings`, each run is recorded to `recordings/point-<index>.rrd`.
    pub fn run_cell(
        &self,
        cell: &[&Point],
        emit_only: Option<&BTreeSet<usize>>,
        recordings: Option<&Path>,
        emit: &mut dyn FnMut(Row),
    ) {
        let Some(first) = cell.first() else {
            return;
        };
        let axes: Vec<(&str, toml::Value)> = first
            .axes
            .iter()
            .map(|(k, v)| (k.as_str(), v.clone()))
            .collect();
        let built = self
            .sources(&axes, first.record.as_ref())
            .and_then(|s| s.resolve())
            .map_err(|e| e.to_string())
            .and_then(|config| {
                let platform = Platform::shipped(&config.platform).map_err(|e| e.to_string())?;
                Scenario::build(config, platform).map_err(|e| error_chain(&e))
            });
        let stop = AtomicBool::new(false);
        let runs: Vec<(Result<PointRun, String>, f64)> = cell
            .iter()
            .map(|point| {
                let started = std::time::Instant::now();
                let result = built.as_ref().map_err(Clone::clone).map(|scenario| {
                    let request = RunRequest::new(scenario).controller(point.controller);
                    PointRun {
                        scale: scenario.ground_motion.as_ref().map(|g| g.scale_factor),
                        period_s: scenario.plan.read().period_s(),
                        force_limit_n: scenario.config.servo.force_limit_n,
                        run: run_point(scenario, &request, point.index, recordings, &stop),
                    }
                });
                (result, started.elapsed().as_secs_f64())
            })
            .collect();
        let fidelity = built.as_ref().ok().map(|s| s.config.fidelity);
        let lengths: Vec<Option<usize>> = runs
            .iter()
            .map(|(r, _)| r.as_ref().ok().and_then(PointRun::series).map(|s| s.len()))
            .collect();
        for (point, (result, wall_s)) in cell.iter().zip(&runs) {
            if emit_only.is_some_and(|only| !only.contains(&point.index)) {
                continue;
            }
            let run = result.as_ref().ok();
            let judged = match (run.and_then(PointRun::series), &fidelity) {
                (Some(series), Some(settings)) => {
                    let own = series.len();
                    let mut ends: Vec<usize> = lengths
                        .iter()
                        .flatten()
                        .copied()
                        .filter(|n| *n < own)
                        .collect();
                    ends.sort_unstable();
                    ends.dedup();
                    // A completed run's own fidelity is the session's: judge only the horizons.
                    let full = run.and_then(|r| r.run.as_ref().ok()).map(|r| r.fidelity);
                    if full.is_none() {
                        ends.push(own);
                    }
                    series
                        .fidelity_until(settings, &ends)
                        .ok()
                        .and_then(|mut all| {
                            let full = full.or_else(|| all.pop())?;
                            Some((full, all))
                        })
                }
                _ => None,
            };
            let judged = judged
                .as_ref()
                .map(|(full, shorter)| (full, shorter.as_slice()));
            emit(Row::of(point, result, judged, *wall_s));
        }
    }

    /// Runs the study (or its shard) into `options.out`, holding its lock: `study.json`, then
    /// one `runs.csv` row per point as each finishes.
    pub fn run(
        &self,
        options: &RunOptions,
        on_row: &(dyn Fn(&Row) + Sync),
    ) -> Result<Summary, StudyError> {
        let io = |what: &'static str, path: &Path| {
            let path = path.to_path_buf();
            move |source| StudyError::Io { what, path, source }
        };
        std::fs::create_dir_all(&options.out).map_err(io("creating", &options.out))?;
        let _writing = crate::outdir::DirLock::exclusive(&options.out)?;
        let points = self.shard_points(options.shard);
        // Consecutive points of one record and one set of axis values share their scenario;
        // a cell runs when any of its points is still to do.
        let mut cells: Vec<Vec<&Point>> = Vec::new();
        for p in &points {
            match cells.last_mut() {
                Some(c) if c[0].record == p.record && c[0].axes == p.axes => c.push(p),
                _ => cells.push(vec![p]),
            }
        }
        self.check_force_fractions(&cells)?;
        let prepared = outdir::prepare(self, &options.out, options.mode, options.shard)?;
        let todo: BTreeSet<usize> = points
            .iter()
            .map(|p| p.index)
            .filter(|i| !prepared.done.contains(i))
            .collect();
        cells.retain(|c| c.iter().any(|p| todo.contains(&p.index)));
        let recordings = options.out.join("recordings");
        if options.record {
            std::fs::create_dir_all(&recordings).map_err(io("creating", &recordings))?;
        }
        let recordings = options.record.then_some(recordings.as_path());
        let csv = options.out.join("runs.csv");
        let mut file = std::fs::OpenOptions::new()
            .append(true)
            .open(&csv)
            .map_err(io("opening", &csv))?;
        let next = AtomicUsize::new(0);
        let (tx, rx) = mpsc::channel::<Row>();
        let failed = Mutex::new(None);
        let mut failures = (0, None);
        std::thread::scope(|scope| {
            for _ in 0..options.jobs.max(1).min(cells.len().max(1)) {
                let tx = tx.clone();
                let (next, cells, todo) = (&next, &cells, &todo);
                scope.spawn(move || loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(cell) = cells.get(i) else {
                        break;
                    };
                    self.run_cell(cell, Some(todo), recordings, &mut |row| {
                        let _ = tx.send(row);
                    });
                });
            }
            drop(tx);
            // Rows are written here, one line at a time, as runs finish.
            for row in rx {
                on_row(&row);
                if let Some(e) = &row.error.as_ref().filter(|_| row.outcome == "failed") {
                    failures.0 += 1;
                    failures.1.get_or_insert((row.point, e.to_string()));
                }
                let line = row.csv_line();
                let write = writeln!(file, "{line}").and_then(|()| file.flush());
                if let Err(e) = write {
                    if let Ok(mut f) = failed.lock() {
                        f.get_or_insert(e);
                    }
                    next.store(usize::MAX / 2, Ordering::Relaxed);
                }
            }
        });
        if let Some(e) = failed.into_inner().ok().flatten() {
            return Err(StudyError::Io {
                what: "writing",
                path: csv,
                source: e,
            });
        }
        Ok(Summary {
            points: points.len(),
            skipped: points.len() - todo.len(),
            ran: todo.len(),
            dropped: prepared.dropped,
            failed: failures.0,
            first_failure: failures.1,
        })
    }

    /// Refuses, before any run, a `servo.force_limit_fraction` axis whose smallest value
    /// gives a limit the weights alone exceed: for every record to run, that value with the
    /// other axes at their values in the record's first cell.
    fn check_force_fractions(&self, cells: &[Vec<&Point>]) -> Result<(), StudyError> {
        const KEY: &str = "servo.force_limit_fraction";
        let Some((_, values)) = self.axes.iter().find(|(k, _)| k == KEY) else {
            return Ok(());
        };
        let smallest = values
            .iter()
            .filter_map(|v| v.as_float().or_else(|| v.as_integer().map(|i| i as f64)))
            .fold(f64::INFINITY, f64::min);
        if !smallest.is_finite() || smallest <= 0.0 {
            return Ok(());
        }
        let mut seen = BTreeSet::new();
        for cell in cells {
            let first = cell[0];
            let name = first.record.as_ref().map(|r| r.name.clone());
            if !seen.insert(name.clone()) {
                continue;
            }
            let axes: Vec<(&str, toml::Value)> = first
                .axes
                .iter()
                .map(|(k, v)| {
                    let v = if k == KEY {
                        toml::Value::Float(smallest)
                    } else {
                        v.clone()
                    };
                    (k.as_str(), v)
                })
                .collect();
            let layer = format!(
                "axis `{KEY}` = {smallest} on {}",
                name.as_deref().unwrap_or("the scenario")
            );
            let config = self
                .sources(&axes, first.record.as_ref())
                .and_then(|s| s.resolve())
                .map_err(|source| SpecError::Config {
                    path: self.path.display().to_string(),
                    layer: layer.clone(),
                    source,
                })?;
            let platform =
                Platform::shipped(&config.platform).map_err(|e| StudyError::Mismatch {
                    path: self.path.display().to_string(),
                    reason: format!("{layer}: {}", error_chain(&e)),
                })?;
            Scenario::build(config, platform).map_err(|e| StudyError::Mismatch {
                path: self.path.display().to_string(),
                reason: format!("{layer}: {}", error_chain(&e)),
            })?;
        }
        Ok(())
    }
}

/// What a point's run gave: its scale, its period, its force limit and the session's result.
pub(crate) struct PointRun {
    /// The record's scale factor.
    pub(crate) scale: Option<f64>,
    /// The control period (s).
    pub(crate) period_s: f64,
    /// F_max as resolved (N).
    pub(crate) force_limit_n: f64,
    /// The session's result.
    pub(crate) run: Result<session::RunReport, SessionError>,
}

impl PointRun {
    /// The run's per-cycle series, whether it completed or tripped.
    fn series(&self) -> Option<&crate::fidelity::Series> {
        match &self.run {
            Ok(r) => Some(&r.series),
            Err(SessionError::Tripped { series, .. }) => Some(series),
            Err(_) => None,
        }
    }
}

/// One supervised run of a point, recorded to `recordings/point-<index>.rrd` when asked.
fn run_point(
    scenario: &Scenario,
    request: &RunRequest,
    index: usize,
    recordings: Option<&Path>,
    stop: &AtomicBool,
) -> Result<session::RunReport, SessionError> {
    let Some(dir) = recordings else {
        return session::run(scenario, request, &mut NoObserver, stop);
    };
    let options = RecordOptions {
        sinks: SinkOptions {
            file: Some(dir.join(format!("point-{index}.rrd"))),
            ..SinkOptions::default()
        },
        ..RecordOptions::default()
    };
    let mut quiet = |_: &ServeOptions| {};
    session::record(
        scenario,
        request,
        &options,
        &mut NoObserver,
        &mut quiet,
        stop,
    )
    .and_then(|r| match r.file_error {
        Some(e) => Err(e.into()),
        None => r.report,
    })
}
