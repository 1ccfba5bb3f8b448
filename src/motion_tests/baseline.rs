//! A motion-tests baseline: a report and everything that reproduces it (the resolved
//! configuration, the controller, the backend; the frequencies and the turn-around's
//! controllers are the report's own), so that `sp120 motion-tests --baseline FILE` reruns it and
//! fails, naming the test, when a figure moved past its tolerance.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::MotionTestsReport;
use crate::backend::BackendKind;
use crate::config::{Config, ConfigError};

/// Errors of a baseline file.
#[derive(Debug, thiserror::Error)]
pub enum MotionBaselineError {
    /// It could not be read.
    #[error("cannot read motion-tests baseline {path}")]
    Io {
        /// The file.
        path: String,
        /// Why.
        source: std::io::Error,
    },
    /// It is not a motion-tests baseline.
    #[error("motion-tests baseline {path}: {message}")]
    Parse {
        /// The file.
        path: String,
        /// What serde or the check said.
        message: String,
    },
    /// It names a backend that is not one of [`BackendKind::rerunnable_names`]: rerun on another, it would check
    /// nothing it recorded.
    #[error("motion-tests baseline {path}: field `{field}` is `{value}`, not a known backend ({known})", known = BackendKind::rerunnable_names().join(", "))]
    Backend {
        /// The file.
        path: String,
        /// The field (`backend`).
        field: &'static str,
        /// What it holds.
        value: String,
    },
    /// Its configuration no longer resolves.
    #[error("motion-tests baseline {path}: its configuration")]
    Config {
        /// The file.
        path: String,
        /// Why.
        source: ConfigError,
    },
}

/// How far each figure may move. Absolute where the figure is near zero by design (a bump, a
/// spread, a delay), relative where it is near one (an amplitude ratio).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tolerances {
    /// Amplitude ratio, as a fraction of the baseline's.
    pub amplitude_ratio: f64,
    /// Phase (deg).
    pub phase_deg: f64,
    /// Turn-around bump (m/s^2).
    pub bump_m_s2: f64,
    /// Leg balance amplitude spread (percentage points).
    pub amplitude_spread_percent: f64,
    /// Leg balance phase spread (deg).
    pub phase_spread_deg: f64,
    /// Repeatability (g).
    pub repeatability_g: f64,
    /// Transport delay (s).
    pub transport_delay_s: f64,
}

impl Default for Tolerances {
    /// 2 % and 2 deg as the OMCT's; a bump of 5 mm/s^2 (a tenth of the 0.05 g of
    /// repeatability's limit would be 49 mm/s^2: this is finer); spreads of 0.5 % and 0.5 deg;
    /// 0.005 g; 2 ms, a fifth of a 100 Hz cycle.
    fn default() -> Self {
        Self {
            amplitude_ratio: 0.02,
            phase_deg: 2.0,
            bump_m_s2: 0.005,
            amplitude_spread_percent: 0.5,
            phase_spread_deg: 0.5,
            repeatability_g: 0.005,
            transport_delay_s: 0.002,
        }
    }
}

/// The file's contents.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotionTestsBaseline {
    /// `"motion-tests"`: what kind of baseline this is.
    pub kind: String,
    /// The sp120 version that wrote it.
    pub version: String,
    /// The resolved configuration as TOML: as an overlay it reproduces the runs.
    pub config_toml: String,
    /// The backend (one of [`BackendKind::rerunnable_names`]).
    pub backend: String,
    /// How far the figures may move.
    pub tolerances: Tolerances,
    /// What was measured.
    pub report: MotionTestsReport,
}

impl MotionTestsBaseline {
    /// A baseline of `report`, run on `config` and `backend`, with the default tolerances.
    pub fn new(
        config: &Config,
        backend: &str,
        report: MotionTestsReport,
    ) -> Result<Self, ConfigError> {
        Ok(Self {
            kind: "motion-tests".into(),
            version: env!("CARGO_PKG_VERSION").into(),
            config_toml: config.to_toml()?,
            backend: backend.into(),
            tolerances: Tolerances::default(),
            report,
        })
    }

    /// Reads and checks `path`.
    pub fn read(path: &Path) -> Result<Self, MotionBaselineError> {
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| MotionBaselineError::Io {
            path: name.clone(),
            source,
        })?;
        let parse = |message: String| MotionBaselineError::Parse {
            path: name.clone(),
            message,
        };
        let b: Self = serde_json::from_str(&text).map_err(|e| parse(e.to_string()))?;
        if b.kind != "motion-tests" {
            return Err(parse(format!("kind is `{}`, not `motion-tests`", b.kind)));
        }
        if !BackendKind::parse(&b.backend).is_some_and(BackendKind::rerunnable) {
            return Err(MotionBaselineError::Backend {
                path: path.display().to_string(),
                field: "backend",
                value: b.backend,
            });
        }
        let r = &b.report;
        if r.frequency_response.is_empty() || r.turn_around.is_empty() {
            return Err(parse(
                "its report has no frequency response or no turn-around: nothing would be checked"
                    .into(),
            ));
        }
        let t = &b.tolerances;
        let tolerances = [
            t.amplitude_ratio,
            t.phase_deg,
            t.bump_m_s2,
            t.amplitude_spread_percent,
            t.phase_spread_deg,
            t.repeatability_g,
            t.transport_delay_s,
        ];
        if tolerances.iter().any(|x| !(x.is_finite() && *x >= 0.0)) {
            return Err(parse("the tolerances must be finite and >= 0".into()));
        }
        let mut figures: Vec<f64> = r
            .frequency_response
            .iter()
            .flat_map(|d| [d.frequency_hz, d.amplitude_ratio, d.phase_deg])
            .collect();
        figures.extend(r.turn_around.iter().map(|t| t.bump_m_s2));
        figures.extend([
            r.leg_balance.amplitude_spread_percent,
            r.leg_balance.phase_spread_deg,
            r.repeatability_g.value,
            r.transport_delay_s.value,
        ]);
        if figures.iter().any(|x| !x.is_finite()) {
            return Err(parse("a figure of its report is not finite".into()));
        }
        Ok(b)
    }

    /// Writes it atomically.
    pub fn write(&self, path: &Path) -> Result<(), crate::atomic::AtomicWriteError> {
        crate::atomic::write_json(path, self)
    }

    /// The configuration it was run on.
    pub fn config(&self, path: &Path) -> Result<Config, MotionBaselineError> {
        let err = |source| MotionBaselineError::Config {
            path: path.display().to_string(),
            source,
        };
        let name = format!("{} (config_toml)", path.display());
        Config::from_overlay_texts(&[(&name, &self.config_toml)]).map_err(err)
    }

    /// The frequencies of its frequency response (Hz), in order.
    pub fn frequencies_hz(&self) -> Vec<f64> {
        let mut f: Vec<f64> = Vec::new();
        for d in &self.report.frequency_response {
            if !f.contains(&d.frequency_hz) {
                f.push(d.frequency_hz);
            }
        }
        f
    }

    /// The controllers of its turn-around, in order (their labels).
    pub fn bump_controllers(&self) -> Vec<String> {
        self.report
            .turn_around
            .iter()
            .map(|t| t.controller.clone())
            .collect()
    }

    /// What in `now` moved past the tolerances or is missing, each naming its test.
    pub fn compare(&self, now: &MotionTestsReport) -> Vec<String> {
        let t = &self.tolerances;
        let b = &self.report;
        let mut moved = Vec::new();
        let check = |what: String, was: f64, is: f64, tolerance: f64, unit: &str| {
            (!((is - was).abs() <= tolerance)).then(|| {
                format!("{what}: {was:.5} -> {is:.5} {unit} (tolerance {tolerance} {unit})")
            })
        };
        for d in &b.frequency_response {
            let what = format!("frequency response {} at {} Hz", d.dof, d.frequency_hz);
            match now
                .frequency_response
                .iter()
                .find(|n| n.dof == d.dof && n.frequency_hz == d.frequency_hz)
            {
                None => moved.push(format!("{what}: missing from the rerun")),
                Some(n) => {
                    let change = n.amplitude_ratio / d.amplitude_ratio - 1.0;
                    moved.extend(check(
                        format!("{what}, amplitude ratio change"),
                        0.0,
                        change,
                        t.amplitude_ratio,
                        "",
                    ));
                    let mut dp = n.phase_deg - d.phase_deg;
                    dp -= 360.0 * (dp / 360.0).round();
                    moved.extend(check(format!("{what}, phase"), 0.0, dp, t.phase_deg, "deg"));
                }
            }
        }
        for ta in &b.turn_around {
            let what = format!("turn-around ({})", ta.controller);
            match now
                .turn_around
                .iter()
                .find(|n| n.controller == ta.controller)
            {
                None => moved.push(format!("{what}: missing from the rerun")),
                Some(n) => {
                    moved.extend(check(what, ta.bump_m_s2, n.bump_m_s2, t.bump_m_s2, "m/s^2"))
                }
            }
        }
        let (lb, ln) = (&b.leg_balance, &now.leg_balance);
        moved.extend(check(
            "leg balance, amplitude spread".into(),
            lb.amplitude_spread_percent,
            ln.amplitude_spread_percent,
            t.amplitude_spread_percent,
            "%",
        ));
        moved.extend(check(
            "leg balance, phase spread".into(),
            lb.phase_spread_deg,
            ln.phase_spread_deg,
            t.phase_spread_deg,
            "deg",
        ));
        moved.extend(check(
            "repeatability".into(),
            b.repeatability_g.value,
            now.repeatability_g.value,
            t.repeatability_g,
            "g",
        ));
        moved.extend(check(
            "transport delay".into(),
            b.transport_delay_s.value,
            now.transport_delay_s.value,
            t.transport_delay_s,
            "s",
        ));
        moved
    }
}
