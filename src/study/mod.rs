//! Studies: the product of records x controllers x configuration axes, each point one
//! supervised closed-loop run of [`crate::session::run`], run on all cores, appended to
//! `runs.csv` as it finishes, resumable and shardable.
//!
//! A point's numbers depend only on its cell (its record and axis values, every controller of
//! the study run on it): not on `jobs`, the order, the shard or a resume. A shard holds whole
//! cells.

mod merge;
mod report;
mod slurm;
mod spec;
mod table;

use std::collections::BTreeSet;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{mpsc, Mutex};

pub use merge::merge;
pub use report::{across, report, summary, RatioStat};
pub use slurm::{SlurmFiles, SlurmJob};
pub use spec::{Record, RecordsSpec, Scoring, SpecError, Study, StudySpec};
pub use table::{header, Row};

use crate::controller::ControllerKind;
use crate::platform::Platform;
use crate::recording::{ServeOptions, SinkOptions};
use crate::run::NoObserver;
use crate::scenario::Scenario;
use crate::session::{self, error_chain, RecordOptions, RunRequest, SessionError};

/// Errors of running a study.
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
}

/// One point of a study, in the study's fixed order.
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    /// Its index in the whole study (0-based), the key of its row.
    pub index: usize,
    /// The record, if the study has records.
    pub record: Option<Record>,
    /// The controller.
    pub controller: ControllerKind,
    /// The value of every axis.
    pub axes: Vec<(String, toml::Value)>,
}

/// `i/n`: the points whose index is `i - 1` modulo `n`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// 1-based.
    pub index: usize,
    /// How many shards.
    pub count: usize,
}

impl std::str::FromStr for Shard {
    type Err = StudyError;

    fn from_str(text: &str) -> Result<Self, StudyError> {
        let bad = || StudyError::Shard(text.to_string());
        let (i, n) = text.split_once('/').ok_or_else(bad)?;
        let (index, count): (usize, usize) = (
            i.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if index == 0 || index > count {
            return Err(bad());
        }
        Ok(Self { index, count })
    }
}

/// How to run a study.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// The output directory.
    pub out: PathBuf,
    /// Parallel runs.
    pub jobs: usize,
    /// Skip the points `runs.csv` already holds.
    pub resume: bool,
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
}

impl Study {
    /// Every point, in the study's order: records, then axis values (the last axis fastest),
    /// then controllers.
    pub fn points(&self) -> Vec<Point> {
        let records: Vec<Option<Record>> = if self.records.is_empty() {
            vec![None]
        } else {
            self.records.iter().cloned().map(Some).collect()
        };
        let mut cells: Vec<Vec<(String, toml::Value)>> = vec![Vec::new()];
        for (key, values) in &self.axes {
            cells = cells
                .iter()
                .flat_map(|c| {
                    values.iter().map(move |v| {
                        let mut c = c.clone();
                        c.push((key.clone(), v.clone()));
                        c
                    })
                })
                .collect();
        }
        let mut out = Vec::new();
        for record in &records {
            for cell in &cells {
                for &controller in &self.controllers {
                    out.push(Point {
                        index: out.len(),
                        record: record.clone(),
                        controller,
                        axes: cell.clone(),
                    });
                }
            }
        }
        out
    }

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

    /// Runs the study (or its shard) into `options.out`: `study.json`, then one `runs.csv` row
    /// per point as each finishes.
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
        let recordings = options.out.join("recordings");
        if options.record {
            std::fs::create_dir_all(&recordings).map_err(io("creating", &recordings))?;
        }
        let recordings = options.record.then_some(recordings.as_path());
        let csv = options.out.join("runs.csv");
        let header = header(&self.axes);
        let done = if options.resume && csv.exists() {
            table::completed(&csv, &header)?
        } else {
            BTreeSet::new()
        };
        // A shard holds whole cells: a cell's runs are judged against each other.
        let per_cell = self.controllers.len().max(1);
        let points: Vec<Point> = self
            .points()
            .into_iter()
            .filter(|p| {
                options
                    .shard
                    .is_none_or(|s| (p.index / per_cell) % s.count == s.index - 1)
            })
            .collect();
        let todo: BTreeSet<usize> = points
            .iter()
            .map(|p| p.index)
            .filter(|i| !done.contains(i))
            .collect();
        // Consecutive points of one record and one set of axis values share their scenario;
        // a cell runs when any of its points is still to do.
        let mut cells: Vec<Vec<&Point>> = Vec::new();
        for p in &points {
            match cells.last_mut() {
                Some(c) if c[0].record == p.record && c[0].axes == p.axes => c.push(p),
                _ => cells.push(vec![p]),
            }
        }
        cells.retain(|c| c.iter().any(|p| todo.contains(&p.index)));
        self.check_force_fractions(&cells)?;
        self.write_manifest(&options.out.join("study.json"))?;
        let mut file = std::fs::OpenOptions::new()
            .create(true)
            .append(options.resume)
            .write(true)
            .truncate(!options.resume)
            .open(&csv)
            .map_err(io("opening", &csv))?;
        if done.is_empty() && (!options.resume || file.metadata().map_or(0, |m| m.len()) == 0) {
            writeln!(file, "{header}").map_err(io("writing", &csv))?;
        }
        let next = AtomicUsize::new(0);
        let (tx, rx) = mpsc::channel::<Row>();
        let failed = Mutex::new(None);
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

    /// `study.json`: the spec, the resolved base configuration and the version.
    fn write_manifest(&self, path: &Path) -> Result<(), StudyError> {
        let base = self
            .sources(&[], None)
            .and_then(|s| s.resolve())
            .map_err(|source| SpecError::Config {
                path: self.path.display().to_string(),
                layer: format!("the base scenario {}", self.scenario.display()),
                source,
            })?;
        let manifest = serde_json::json!({
            "sp120_version": env!("CARGO_PKG_VERSION"),
            "spec_file": self.path.display().to_string(),
            "spec": self.spec,
            "records": self.records,
            "points": self.points_len(),
            "base_config": base,
        });
        let text = serde_json::to_string_pretty(&manifest).unwrap_or_default();
        crate::atomic::write(path, text.as_bytes()).map_err(|e| StudyError::Io {
            what: "writing",
            path: path.to_path_buf(),
            source: e.source,
        })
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
