//! The tuning spec, read and checked whole before anything runs or is written: every key
//! known, every value in range, every parameter a number of the `[cueing]` section whose
//! bounds the configuration's own range checks accept and whose start (the base preset's
//! value) lies between them, every flight readable and in one list only.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::backend::drives::DriveDescription;
use crate::config::{ConfigError, ConfigSources};
use crate::controller::ControllerKind;
use crate::cueing::perception::CHANNEL_NAMES;
use crate::cueing::CueingSettings;
use crate::motion::flight::FlightLog;
use crate::scenario::BackendChoice;

use super::params::Param;
pub use super::spec_error::SpecError;

/// The spec file as written (`assets/tune/classical.toml` is one).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct TuneSpec {
    /// The `[cueing]` to start from: a preset (`classical`, `gentle`) or a `.toml` file holding
    /// only a `[cueing]` table (relative to the spec).
    pub base: String,
    /// A configuration overlay applied before the base (relative to the spec).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub config: Option<String>,
    /// The controller (default: the configuration's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub controller: Option<String>,
    /// `plant` (default), `emulated` or `ideal`.
    #[serde(default = "plant")]
    pub backend: String,
    /// `[plant] kind`, `rapier` or `model` (default: the configuration's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plant: Option<String>,
    /// Flight logs the search scores candidates on (`builtin:` names allowed).
    pub training: Vec<String>,
    /// Flight logs only the base and the best are scored on, beside the training ones.
    #[serde(default)]
    pub held_out: Vec<String>,
    /// Each flight is run for at most this long (s).
    pub duration_s: f64,
    /// The seed of the search.
    pub seed: u64,
    /// Candidates per generation (CMA-ES lambda).
    pub population: usize,
    /// Generations of the search.
    pub generations: usize,
    /// The initial step size as a share of each parameter's range, in (0, 1].
    pub sigma0: f64,
    /// Dotted `cueing.` keys (`cueing.translation_scale[0]` for an element) -> `[lo, hi]`.
    pub parameters: BTreeMap<String, [f64; 2]>,
    /// Channel weights of the objective (default 1 each).
    #[serde(default)]
    pub weights: Weights,
}

fn plant() -> String {
    "plant".into()
}

/// The objective's weight of each perceived channel.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
#[allow(missing_docs)]
pub struct Weights {
    pub fx: f64,
    pub fy: f64,
    pub fz: f64,
    pub p: f64,
    pub q: f64,
    pub r: f64,
}

impl Default for Weights {
    fn default() -> Self {
        Self {
            fx: 1.0,
            fy: 1.0,
            fz: 1.0,
            p: 1.0,
            q: 1.0,
            r: 1.0,
        }
    }
}

impl Weights {
    /// In [`CHANNEL_NAMES`] order.
    pub fn array(&self) -> [f64; 6] {
        [self.fx, self.fy, self.fz, self.p, self.q, self.r]
    }
}

/// One flight log of the spec.
#[derive(Debug, Clone, PartialEq)]
pub struct Flight {
    /// Its name: the file stem, a column prefix of `evaluations.csv`.
    pub name: String,
    /// Where it came from: a `builtin:` name or the path resolved against the spec.
    pub source: String,
    /// The log.
    pub log: FlightLog,
    /// FNV-1a of its samples, so that a log edited in place is another flight on a resume.
    pub digest: String,
}

/// A spec read, resolved and checked.
#[derive(Debug, Clone)]
pub struct Tuning {
    /// The spec file.
    pub path: PathBuf,
    /// The spec as written, with defaults filled in.
    pub spec: TuneSpec,
    /// The parameters, in the spec's (sorted) key order.
    pub params: Vec<Param>,
    /// The training flights.
    pub training: Vec<Flight>,
    /// The held-out flights.
    pub held_out: Vec<Flight>,
    /// The base preset's `[cueing]` table, as composed (every key).
    pub base_cueing: toml::Table,
    /// The controller, when the spec names one.
    pub controller: Option<ControllerKind>,
    /// The backend.
    pub backend: BackendChoice,
    /// The perception thresholds of the composed configuration, per channel.
    pub thresholds: [f64; 6],
    /// The spec's config overlay and base file, resolved against the spec.
    config_file: Option<PathBuf>,
    base_file: Option<PathBuf>,
}

fn relative(spec: &Path, file: &str) -> PathBuf {
    let p = Path::new(file);
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        spec.parent().unwrap_or(Path::new("")).join(p)
    }
}

impl Tuning {
    /// Reads and checks the spec at `path`.
    pub fn read(path: &Path) -> Result<Self, SpecError> {
        let text = crate::input::read_regular_to_string(path).map_err(|source| SpecError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::parse(path, &text)
    }

    /// Checks `text`, the spec at `path` (relative paths are relative to its directory).
    pub fn parse(path: &Path, text: &str) -> Result<Self, SpecError> {
        let spec: TuneSpec = toml::from_str(text).map_err(|e| SpecError::Parse {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        check_numbers(path, &spec)?;
        let base_file = match CueingSettings::preset(&spec.base) {
            Some(_) => None,
            None if spec.base.ends_with(".toml") => Some(relative(path, &spec.base)),
            None => {
                return Err(SpecError::Base {
                    path: path.to_path_buf(),
                    value: spec.base.clone(),
                })
            }
        };
        let mut tuning = Self {
            path: path.to_path_buf(),
            config_file: spec.config.as_deref().map(|c| relative(path, c)),
            base_file,
            params: Vec::new(),
            training: Vec::new(),
            held_out: Vec::new(),
            base_cueing: toml::Table::new(),
            controller: None,
            backend: BackendChoice::Plant,
            thresholds: [0.0; 6],
            spec,
        };
        tuning.check_base_file()?;
        let config = tuning
            .sources(None)
            .and_then(|s| s.resolve())
            .map_err(|source| tuning.config_error("the base configuration (`config`, `base`, `controller`, `plant`, `duration_s`)", source))?;
        tuning.thresholds = config.perception.thresholds();
        tuning.controller = match &tuning.spec.controller {
            Some(c) => Some(
                ControllerKind::parse(c, config.controller.fixed_master)
                    .map_err(|e| tuning.config_error("`controller`", ConfigError::Invalid(e)))?,
            ),
            None => None,
        };
        tuning.backend = match tuning.spec.backend.as_str() {
            "plant" => BackendChoice::Plant,
            "ideal" => BackendChoice::Ideal,
            "emulated" => {
                BackendChoice::Emulated(DriveDescription::shipped().map_err(|source| {
                    SpecError::Drives {
                        path: path.to_path_buf(),
                        source: Box::new(source),
                    }
                })?)
            }
            other => {
                return Err(SpecError::Range {
                    path: path.to_path_buf(),
                    key: "backend".into(),
                    value: format!("{other:?}"),
                    allowed: "\"plant\", \"emulated\" or \"ideal\"",
                })
            }
        };
        tuning.base_cueing = match toml::Value::try_from(&config.cueing) {
            Ok(toml::Value::Table(t)) => t,
            _ => toml::Table::new(),
        };
        tuning.params = tuning.check_params()?;
        tuning.read_flights()?;
        Ok(tuning)
    }

    fn config_error(&self, layer: &str, source: ConfigError) -> SpecError {
        SpecError::Config {
            path: self.path.clone(),
            layer: layer.to_string(),
            source: Box::new(source),
        }
    }

    /// The configuration layers of a run: the shipped defaults, the spec's `config`, its
    /// `base`, the candidate's `[cueing]` (named `name` in errors), then the spec's controller,
    /// plant and duration as flags.
    pub fn sources(
        &self,
        candidate: Option<(&str, &toml::Table)>,
    ) -> Result<ConfigSources, ConfigError> {
        use toml::Value::{Float, String as Text};
        let mut s = ConfigSources::new();
        if let Some(c) = &self.config_file {
            s = s.overlay_file(c)?;
        }
        // The base and the candidate are overlays, in that order, after the spec's config.
        s = match (&self.base_file, CueingSettings::preset(&self.spec.base)) {
            (Some(file), _) => s.overlay_file(file)?,
            (None, Some(preset)) => {
                let name = format!("the preset {}", self.spec.base);
                s.overlay_text(&name, &cueing_toml(&name, &preset)?)?
            }
            (None, None) => s,
        };
        if let Some((name, cueing)) = candidate {
            s = s.overlay_text(name, &cueing_toml(name, cueing)?)?;
        }
        if let Some(c) = &self.spec.controller {
            s = s.flag("the spec's controller", "controller.kind", Text(c.clone()));
        }
        if let Some(p) = &self.spec.plant {
            s = s.flag("the spec's plant", "plant.kind", Text(p.clone()));
        }
        s = s.flag(
            "the spec's duration_s",
            "run.duration_s",
            Float(self.spec.duration_s),
        );
        Ok(s.flag("sp120 tune", "run.name", Text("tune".into())))
    }

    /// Refuses a base file that holds more than `[cueing]`.
    fn check_base_file(&self) -> Result<(), SpecError> {
        let Some(file) = &self.base_file else {
            return Ok(());
        };
        let text = crate::input::read_regular_to_string(file).map_err(|source| {
            self.config_error(
                "`base`",
                ConfigError::Io {
                    path: file.clone(),
                    source,
                },
            )
        })?;
        let table: toml::Table = text.parse().map_err(|e: toml::de::Error| {
            self.config_error(
                "`base`",
                ConfigError::Parse {
                    path: file.display().to_string(),
                    message: e.to_string(),
                },
            )
        })?;
        match table.keys().find(|k| *k != "cueing") {
            Some(key) => Err(SpecError::BaseNotCueing {
                path: self.path.clone(),
                file: file.clone(),
                key: key.clone(),
            }),
            None => Ok(()),
        }
    }

    /// Each parameter: a number of `[cueing]`, finite lo < hi, both accepted by the range
    /// checks with every other key at the base's value, the base's value between them.
    fn check_params(&self) -> Result<Vec<Param>, SpecError> {
        let mut params = Vec::new();
        for (key, &[lo, hi]) in &self.spec.parameters {
            let problem = |problem| SpecError::ParameterKey {
                path: self.path.clone(),
                key: key.clone(),
                problem,
            };
            let param = Param::parse(key, lo, hi, &self.base_cueing).map_err(problem)?;
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(SpecError::Bounds {
                    path: self.path.clone(),
                    key: key.clone(),
                    lo,
                    hi,
                });
            }
            for (bound, value) in [("lo", lo), ("hi", hi)] {
                let mut cueing = self.base_cueing.clone();
                param.set(&mut cueing, value);
                let name = format!("{}: parameters.\"{key}\" at {bound}", self.path.display());
                self.sources(Some((&name, &cueing)))
                    .and_then(|s| s.resolve())
                    .map_err(|source| SpecError::Refused {
                        path: self.path.clone(),
                        key: key.clone(),
                        bound,
                        value,
                        source: Box::new(source),
                    })?;
            }
            if !(lo..=hi).contains(&param.start) {
                return Err(SpecError::StartOutside {
                    path: self.path.clone(),
                    key: key.clone(),
                    start: param.start,
                    lo,
                    hi,
                });
            }
            params.push(param);
        }
        Ok(params)
    }

    /// Reads every flight; refuses one given twice or two of one name.
    fn read_flights(&mut self) -> Result<(), SpecError> {
        let mut seen: BTreeMap<String, String> = BTreeMap::new();
        let lists = [
            ("training", self.spec.training.clone()),
            ("held_out", self.spec.held_out.clone()),
        ];
        for (list, files) in lists {
            for (i, file) in files.iter().enumerate() {
                let key = format!("{list}[{i}]");
                let source = if file.starts_with("builtin:") {
                    file.clone()
                } else {
                    relative(&self.path, file).display().to_string()
                };
                let log = FlightLog::from_file(&source).map_err(|e| SpecError::Flight {
                    path: self.path.clone(),
                    key: key.clone(),
                    file: file.clone(),
                    source: Box::new(e),
                })?;
                let name = Path::new(file.trim_start_matches("builtin:"))
                    .file_stem()
                    .map_or_else(|| file.clone(), |s| s.to_string_lossy().into_owned());
                if let Some(first) = seen.insert(name.clone(), key.clone()) {
                    return Err(SpecError::FlightTwice {
                        path: self.path.clone(),
                        name,
                        first,
                        second: key,
                    });
                }
                let flight = Flight {
                    digest: digest(&log),
                    name,
                    source,
                    log,
                };
                match list {
                    "training" => self.training.push(flight),
                    _ => self.held_out.push(flight),
                }
            }
        }
        Ok(())
    }
}

/// `value` as the TOML text of a `[cueing]` table.
pub(crate) fn cueing_toml(name: &str, value: &impl Serialize) -> Result<String, ConfigError> {
    let schema = |e: &dyn std::fmt::Display| ConfigError::Schema {
        sources: name.to_string(),
        message: e.to_string(),
    };
    let table = toml::Value::try_from(value).map_err(|e| schema(&e))?;
    let mut whole = toml::Table::new();
    whole.insert("cueing".into(), table);
    toml::to_string(&whole).map_err(|e| schema(&e))
}

/// FNV-1a of a log's samples, bit for bit.
fn digest(log: &FlightLog) -> String {
    let mut hash = crate::outdir::FNV1A_BASIS;
    for s in &log.samples {
        let values = std::iter::once(s.t_s)
            .chain(s.specific_force_frd_m_s2)
            .chain(s.omega_frd_rad_s)
            .chain(s.attitude_rad);
        for v in values {
            hash = crate::outdir::fnv1a(v.to_le_bytes(), hash);
        }
    }
    format!("{hash:016x}")
}

/// The plain numbers of the spec, each in its range.
fn check_numbers(path: &Path, spec: &TuneSpec) -> Result<(), SpecError> {
    let range = |key: &str, value: String, allowed| SpecError::Range {
        path: path.to_path_buf(),
        key: key.to_string(),
        value,
        allowed,
    };
    if !(spec.duration_s.is_finite() && spec.duration_s > 0.0 && spec.duration_s <= 3600.0) {
        return Err(range(
            "duration_s",
            spec.duration_s.to_string(),
            "in (0, 3600] s",
        ));
    }
    if !(2..=1000).contains(&spec.population) {
        return Err(range(
            "population",
            spec.population.to_string(),
            "in 2..=1000",
        ));
    }
    if !(1..=10_000).contains(&spec.generations) {
        return Err(range(
            "generations",
            spec.generations.to_string(),
            "in 1..=10000",
        ));
    }
    if !(spec.sigma0.is_finite() && spec.sigma0 > 0.0 && spec.sigma0 <= 1.0) {
        return Err(range(
            "sigma0",
            spec.sigma0.to_string(),
            "in (0, 1], a share of each range",
        ));
    }
    if spec.parameters.is_empty() {
        return Err(range(
            "parameters",
            "{}".into(),
            "at least one `\"cueing.KEY\" = [lo, hi]`",
        ));
    }
    if spec.training.is_empty() {
        return Err(range("training", "[]".into(), "at least one flight"));
    }
    let weights = spec.weights.array();
    for (name, w) in CHANNEL_NAMES.iter().zip(weights) {
        if !(w.is_finite() && w >= 0.0) {
            return Err(range(
                &format!("weights.{name}"),
                w.to_string(),
                "finite and >= 0",
            ));
        }
    }
    if weights.iter().all(|w| *w == 0.0) {
        return Err(range(
            "weights",
            "all 0".into(),
            "> 0 for at least one channel",
        ));
    }
    Ok(())
}
