//! The regression baseline: the metrics of a set of runs with everything needed to reproduce
//! them (the scenario's exact TOML text, the run length, the version), measured again and
//! compared with a tolerance. What `sp120 regress` and the regression test use.

use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Mutex;

use serde::{Deserialize, Serialize};

use crate::config::{ConfigError, ConfigSources};
use crate::controller::ControllerKind;
use crate::run::NoObserver;
use crate::scenario::Scenario;
use crate::session::{self, RunReport, RunRequest, SessionError};

/// Errors of reading or checking a baseline.
#[derive(Debug, thiserror::Error)]
pub enum BaselineError {
    /// The file could not be read.
    #[error("reading baseline {path}")]
    Io {
        /// The file.
        path: String,
        /// Why.
        source: std::io::Error,
    },
    /// The file is not a baseline.
    #[error("baseline {path} is malformed: {message}")]
    Malformed {
        /// The file.
        path: String,
        /// What the JSON reader said.
        message: String,
    },
    /// A controller label of the baseline is not one the testbed knows.
    #[error("baseline {path}: {source}")]
    Controller {
        /// The file.
        path: String,
        /// Why.
        source: crate::settings::InvalidSetting,
    },
    /// Its scenario does not resolve.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// A run failed.
    #[error(transparent)]
    Session(#[from] SessionError),
}

/// One controller's metrics in a baseline.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BaselineRun {
    /// The controller label.
    pub controller: String,
    /// RMS roll, pitch, yaw error (rad).
    pub rms_attitude_error_rad: [f64; 3],
    /// Max roll, pitch, yaw error (rad).
    pub max_attitude_error_rad: [f64; 3],
    /// Share of saturated cycles.
    pub saturated_fraction: f64,
}

impl BaselineRun {
    /// The baseline metrics of a run of `kind`.
    pub fn of(kind: ControllerKind, report: &RunReport) -> Self {
        let (a, m) = (
            report.summary.rms_attitude_error_rad,
            report.summary.max_attitude_error_rad,
        );
        Self {
            controller: kind.label(),
            rms_attitude_error_rad: [a.roll, a.pitch, a.yaw],
            max_attitude_error_rad: [m.roll, m.pitch, m.yaw],
            saturated_fraction: report.summary.saturated_fraction,
        }
    }
}

/// A baseline file.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Baseline {
    /// The sp120 version that wrote it.
    pub sp120_version: String,
    /// Where the scenario came from.
    pub scenario_source: String,
    /// The scenario's exact TOML overlay.
    pub scenario_toml: String,
    /// The run length override (s), if any.
    pub duration_s: Option<f64>,
    /// The metrics per controller.
    pub runs: Vec<BaselineRun>,
}

/// One metric of one controller, then and now.
#[derive(Debug, Clone, PartialEq)]
pub struct MetricChange {
    /// The controller label.
    pub controller: String,
    /// `roll`, `pitch` or `yaw`.
    pub axis: &'static str,
    /// The baseline's RMS attitude error (rad).
    pub baseline_rad: f64,
    /// The RMS attitude error now (rad).
    pub now_rad: f64,
    /// Whether it rose past the tolerance.
    pub regressed: bool,
}

impl MetricChange {
    /// now / baseline - 1 (0 when the baseline is 0).
    pub fn change(&self) -> f64 {
        if self.baseline_rad > 0.0 {
            self.now_rad / self.baseline_rad - 1.0
        } else {
            0.0
        }
    }
}

impl Baseline {
    /// A baseline of this version for a scenario's exact text, with no runs yet.
    pub fn new(scenario_source: &str, scenario_toml: &str, duration_s: Option<f64>) -> Self {
        Self {
            sp120_version: env!("CARGO_PKG_VERSION").into(),
            scenario_source: scenario_source.into(),
            scenario_toml: scenario_toml.into(),
            duration_s,
            runs: Vec::new(),
        }
    }

    /// Writes the baseline as JSON, atomically.
    pub fn write(&self, path: &Path) -> Result<(), crate::atomic::AtomicWriteError> {
        crate::atomic::write_json(path, self)
    }

    /// Whether it was written by another version of sp120 (its numbers may differ for that
    /// reason alone).
    pub fn from_other_version(&self) -> bool {
        self.sp120_version != env!("CARGO_PKG_VERSION")
    }

    /// Reads a baseline file.
    pub fn read(path: &Path) -> Result<Self, BaselineError> {
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| BaselineError::Io {
            path: name.clone(),
            source,
        })?;
        let baseline: Self = serde_json::from_str(&text).map_err(|e| BaselineError::Malformed {
            path: name.clone(),
            message: e.to_string(),
        })?;
        if baseline.runs.is_empty() {
            return Err(BaselineError::Malformed {
                path: name,
                message: "it holds no runs, so it would pass whatever the code does".into(),
            });
        }
        Ok(baseline)
    }

    /// The baseline's controllers.
    pub fn controllers(&self, path: &Path) -> Result<Vec<ControllerKind>, BaselineError> {
        self.runs
            .iter()
            .map(|r| {
                ControllerKind::parse(&r.controller, 1).map_err(|source| {
                    BaselineError::Controller {
                        path: path.display().to_string(),
                        source,
                    }
                })
            })
            .collect()
    }

    /// `sources` with the baseline's scenario and run length: what reproduces its runs.
    pub fn sources(&self, sources: ConfigSources) -> Result<ConfigSources, ConfigError> {
        let mut sources = sources.scenario_text_at(
            &format!("{} (from the baseline)", self.scenario_source),
            &self.scenario_toml,
            &crate::scenario::scenario_base(&self.scenario_source),
        )?;
        if let Some(d) = self.duration_s {
            sources = sources.flag(
                "the baseline's duration",
                "run.duration_s",
                toml::Value::Float(d),
            );
        }
        Ok(sources)
    }

    /// Every metric of `now` against this baseline, run for run; a metric regresses when it
    /// rose by more than `tolerance` (a fraction).
    pub fn compare(&self, now: &[BaselineRun], tolerance: f64) -> Vec<MetricChange> {
        let mut changes = Vec::new();
        for (old, new) in self.runs.iter().zip(now) {
            for (c, axis) in ["roll", "pitch", "yaw"].into_iter().enumerate() {
                let (a, b) = (old.rms_attitude_error_rad[c], new.rms_attitude_error_rad[c]);
                changes.push(MetricChange {
                    controller: old.controller.clone(),
                    axis,
                    baseline_rad: a,
                    now_rad: b,
                    // A relative tolerance, with a floor far below any physical error.
                    regressed: b > a * (1.0 + tolerance) + 1e-12,
                });
            }
        }
        changes
    }
}

/// Runs every controller of `kinds` on `scenario`, supervised, on all cores (one run per
/// core at a time), and returns their reports in the order of `kinds`. Each run is
/// independent, so the numbers do not depend on the parallelism; only the controller's
/// wall-clock cycle time does.
pub fn measure(
    scenario: &Scenario,
    kinds: &[ControllerKind],
) -> Result<Vec<RunReport>, SessionError> {
    let jobs = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(kinds.len())
        .max(1);
    let next = AtomicUsize::new(0);
    let slots: Vec<Mutex<Option<Result<RunReport, SessionError>>>> =
        kinds.iter().map(|_| Mutex::new(None)).collect();
    std::thread::scope(|scope| {
        for _ in 0..jobs {
            scope.spawn(|| {
                let stop = AtomicBool::new(false);
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(&kind) = kinds.get(i) else {
                        break;
                    };
                    let request = RunRequest::new(scenario).controller(kind);
                    let report = session::run(scenario, &request, &mut NoObserver, &stop);
                    if let Ok(mut slot) = slots[i].lock() {
                        *slot = Some(report);
                    }
                }
            });
        }
    });
    slots
        .into_iter()
        .map(|slot| {
            slot.into_inner()
                .ok()
                .flatten()
                .expect("every run of the pool left its result")
        })
        .collect()
}
