//! Studies: the product of records x controllers x configuration axes, each point one
//! supervised closed-loop run of [`crate::session::run`], run on all cores, appended to
//! `runs.csv` as it finishes, resumable and shardable.
//!
//! A point's numbers depend only on the point: not on `jobs`, the order, the shard or a resume.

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
pub use report::{ratio_stat, report, RatioStat};
pub use slurm::{SlurmFiles, SlurmJob};
pub use spec::{Record, RecordsSpec, SpecError, Study, StudySpec};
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
    /// A cell that cannot be built, or a run that fails, is a row too. With `recordings`,
    /// each run is recorded to `recordings/point-<index>.rrd`.
    pub fn run_cell(&self, cell: &[&Point], recordings: Option<&Path>, emit: &mut dyn FnMut(Row)) {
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
        for point in cell {
            let started = std::time::Instant::now();
            let result = match &built {
                Err(e) => Err(e.clone()),
                Ok(scenario) => {
                    let request = RunRequest::new(scenario).controller(point.controller);
                    let report = match recordings {
                        None => session::run(scenario, &request, &mut NoObserver, &stop),
                        Some(dir) => {
                            let options = RecordOptions {
                                sinks: SinkOptions {
                                    file: Some(dir.join(format!("point-{}.rrd", point.index))),
                                    ..SinkOptions::default()
                                },
                                ..RecordOptions::default()
                            };
                            let mut quiet = |_: &ServeOptions| {};
                            session::record(
                                scenario,
                                &request,
                                &options,
                                &mut NoObserver,
                                &mut quiet,
                                &stop,
                            )
                            .and_then(|r| match r.file_error {
                                Some(e) => Err(e.into()),
                                None => r.report,
                            })
                        }
                    };
                    Ok((
                        scenario.ground_motion.as_ref().map(|g| g.scale_factor),
                        scenario.plan.read().period_s(),
                        report,
                    ))
                }
            };
            emit(Row::of(point, result, started.elapsed().as_secs_f64()));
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
        let points: Vec<Point> = self
            .points()
            .into_iter()
            .filter(|p| {
                options
                    .shard
                    .is_none_or(|s| p.index % s.count == s.index - 1)
            })
            .collect();
        let todo: Vec<&Point> = points.iter().filter(|p| !done.contains(&p.index)).collect();
        // Consecutive points of one record and one set of axis values share their scenario.
        let mut cells: Vec<Vec<&Point>> = Vec::new();
        for p in &todo {
            match cells.last_mut() {
                Some(c) if c[0].record == p.record && c[0].axes == p.axes => c.push(p),
                _ => cells.push(vec![p]),
            }
        }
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
                let (next, cells) = (&next, &cells);
                scope.spawn(move || loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(cell) = cells.get(i) else {
                        break;
                    };
                    self.run_cell(cell, recordings, &mut |row| {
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

/// What a point's run gave: its scale, its period and the session's result.
type PointResult = Result<(Option<f64>, f64, Result<session::RunReport, SessionError>), String>;
