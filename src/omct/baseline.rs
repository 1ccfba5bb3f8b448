//! An OMCT baseline: the points of a run and everything that reproduces it (the resolved
//! configuration, the tests, frequencies, controller and backend), so that `sp120 omct
//! --baseline FILE` reruns it and fails, naming the test and frequency, when a gain or a phase
//! moved past its tolerance.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::{OmctPoint, OmctTest};
use crate::config::{Config, ConfigError};

use crate::backend::BackendKind;

/// Errors of a baseline file.
#[derive(Debug, thiserror::Error)]
pub enum OmctBaselineError {
    /// It could not be read.
    #[error("cannot read OMCT baseline {path}")]
    Io {
        /// The file.
        path: String,
        /// Why.
        source: std::io::Error,
    },
    /// It is not an OMCT baseline.
    #[error("OMCT baseline {path}: {message}")]
    Parse {
        /// The file.
        path: String,
        /// What serde or the check said.
        message: String,
    },
    /// It names a backend that is not one of [`BackendKind::rerunnable_names`]: rerun on another, it would check
    /// nothing it recorded.
    #[error("OMCT baseline {path}: field `{field}` is `{value}`, not a known backend ({known})", known = BackendKind::rerunnable_names().join(", "))]
    Backend {
        /// The file.
        path: String,
        /// The field (`backend`).
        field: &'static str,
        /// What it holds.
        value: String,
    },
    /// Its configuration no longer resolves.
    #[error("OMCT baseline {path}: its configuration")]
    Config {
        /// The file.
        path: String,
        /// Why.
        source: ConfigError,
    },
}

/// The file's contents.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OmctBaseline {
    /// `"omct"`: what kind of baseline this is.
    pub kind: String,
    /// The sp120 version that wrote it.
    pub version: String,
    /// The resolved configuration as TOML: as an overlay it reproduces the runs.
    pub config_toml: String,
    /// The controller (`switching`, `fixed:i`, ...).
    pub controller: String,
    /// The backend (one of [`BackendKind::rerunnable_names`]).
    pub backend: String,
    /// How far a gain may move, as a fraction of the baseline's.
    pub gain_tolerance: f64,
    /// How far a phase may move (deg).
    pub phase_tolerance_deg: f64,
    /// The points, in run order.
    pub points: Vec<OmctPoint>,
}

/// A point that moved past its tolerance.
#[derive(Debug, Clone, PartialEq)]
pub struct Moved {
    /// The test.
    pub test: OmctTest,
    /// The frequency (rad/s).
    pub omega_rad_s: f64,
    /// What moved and by how much.
    pub what: String,
}

impl OmctBaseline {
    /// A baseline of `points`, run on `config`.
    pub fn new(
        config: &Config,
        controller: &str,
        backend: &str,
        points: Vec<OmctPoint>,
    ) -> Result<Self, ConfigError> {
        Ok(Self {
            kind: "omct".into(),
            version: env!("CARGO_PKG_VERSION").into(),
            config_toml: config.to_toml()?,
            controller: controller.into(),
            backend: backend.into(),
            gain_tolerance: 0.02,
            phase_tolerance_deg: 2.0,
            points,
        })
    }

    /// Reads and checks `path`.
    pub fn read(path: &Path) -> Result<Self, OmctBaselineError> {
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| OmctBaselineError::Io {
            path: name.clone(),
            source,
        })?;
        let parse = |message: String| OmctBaselineError::Parse {
            path: name.clone(),
            message,
        };
        let b: Self = serde_json::from_str(&text).map_err(|e| parse(e.to_string()))?;
        if b.kind != "omct" {
            return Err(parse(format!("kind is `{}`, not `omct`", b.kind)));
        }
        if !BackendKind::parse(&b.backend).is_some_and(BackendKind::rerunnable) {
            return Err(OmctBaselineError::Backend {
                path: path.display().to_string(),
                field: "backend",
                value: b.backend,
            });
        }
        if b.points.is_empty() {
            return Err(parse("it holds no points: nothing would be checked".into()));
        }
        let finite = |x: f64| x.is_finite() && x >= 0.0;
        if !finite(b.gain_tolerance) || !finite(b.phase_tolerance_deg) {
            return Err(parse("the tolerances must be finite and >= 0".into()));
        }
        if let Some(p) = b
            .points
            .iter()
            .find(|p| !(p.gain.is_finite() && p.phase_deg.is_finite() && p.omega_rad_s > 0.0))
        {
            return Err(parse(format!(
                "point {} at {} rad/s is not finite",
                p.test.name(),
                p.omega_rad_s
            )));
        }
        Ok(b)
    }

    /// Writes it atomically.
    pub fn write(&self, path: &Path) -> Result<(), crate::atomic::AtomicWriteError> {
        crate::atomic::write_json(path, self)
    }

    /// The configuration it was run on.
    pub fn config(&self, path: &Path) -> Result<Config, OmctBaselineError> {
        let err = |source| OmctBaselineError::Config {
            path: path.display().to_string(),
            source,
        };
        let name = format!("{} (config_toml)", path.display());
        Config::from_overlay_texts(&[(&name, &self.config_toml)]).map_err(err)
    }

    /// The tests and frequencies it covers, in its order.
    pub fn cases(&self) -> (Vec<OmctTest>, Vec<f64>) {
        let mut tests: Vec<OmctTest> = Vec::new();
        let mut freqs: Vec<f64> = Vec::new();
        for p in &self.points {
            if !tests.contains(&p.test) {
                tests.push(p.test);
            }
            if !freqs.contains(&p.omega_rad_s) {
                freqs.push(p.omega_rad_s);
            }
        }
        (tests, freqs)
    }

    /// The points of `now` that moved past the tolerances, or are missing.
    pub fn compare(&self, now: &[OmctPoint]) -> Vec<Moved> {
        let mut moved = Vec::new();
        for b in &self.points {
            let Some(n) = now
                .iter()
                .find(|n| n.test == b.test && n.omega_rad_s == b.omega_rad_s)
            else {
                moved.push(Moved {
                    test: b.test,
                    omega_rad_s: b.omega_rad_s,
                    what: "missing from the rerun".into(),
                });
                continue;
            };
            let change = n.gain / b.gain - 1.0;
            if !(change.abs() <= self.gain_tolerance) {
                moved.push(Moved {
                    test: b.test,
                    omega_rad_s: b.omega_rad_s,
                    what: format!(
                        "gain {:.5} -> {:.5} ({:+.2} %, tolerance {:.1} %)",
                        b.gain,
                        n.gain,
                        100.0 * change,
                        100.0 * self.gain_tolerance
                    ),
                });
            }
            let mut d = n.phase_deg - b.phase_deg;
            d -= 360.0 * (d / 360.0).round();
            if !(d.abs() <= self.phase_tolerance_deg) {
                moved.push(Moved {
                    test: b.test,
                    omega_rad_s: b.omega_rad_s,
                    what: format!(
                        "phase {:.2} -> {:.2} deg ({d:+.2}, tolerance {})",
                        b.phase_deg, n.phase_deg, self.phase_tolerance_deg
                    ),
                });
            }
        }
        moved
    }
}
