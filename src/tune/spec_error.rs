//! Why a tuning spec was refused: each error names the spec file and the key.

use std::path::PathBuf;

use super::params::KeyProblem;
use crate::backend::drives::DriveFileError;
use crate::config::ConfigError;
use crate::cueing::PRESETS;
use crate::motion::MotionError;

/// Why a spec was refused; each names the spec file and the key.
#[derive(Debug, thiserror::Error)]
pub enum SpecError {
    /// The spec could not be read.
    #[error("cannot read the tuning spec {}", path.display())]
    Io {
        /// The spec.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// Not TOML of the spec's form (an unknown key, a wrong type).
    #[error("{}: {message}", path.display())]
    Parse {
        /// The spec.
        path: PathBuf,
        /// What the parser said, with the key and line.
        message: String,
    },
    /// A value outside what the key admits.
    #[error("{}: `{key}` = {value}: must be {allowed}", path.display())]
    Range {
        /// The spec.
        path: PathBuf,
        /// The key.
        key: String,
        /// The value given.
        value: String,
        /// What is admitted.
        allowed: &'static str,
    },
    /// `base` is neither a preset nor a `.toml` file.
    #[error("{}: `base` = {value:?}: not one of the presets {} or a .toml file", path.display(), PRESETS.join(", "))]
    Base {
        /// The spec.
        path: PathBuf,
        /// The value.
        value: String,
    },
    /// The base file holds more than a `[cueing]` table.
    #[error("{}: `base` file {}: holds `{key}`; a base holds only a [cueing] table", path.display(), file.display())]
    BaseNotCueing {
        /// The spec.
        path: PathBuf,
        /// The base file.
        file: PathBuf,
        /// The first other top-level key.
        key: String,
    },
    /// The base configuration (config overlay, base, controller, plant, duration) is refused.
    #[error("{}: {layer}", path.display())]
    Config {
        /// The spec.
        path: PathBuf,
        /// Which keys of the spec made it.
        layer: String,
        /// Why.
        #[source]
        source: Box<ConfigError>,
    },
    /// A parameter's key is not a number of the `[cueing]` section.
    #[error("{}: `parameters.\"{key}\"`: {problem}", path.display())]
    ParameterKey {
        /// The spec.
        path: PathBuf,
        /// The key.
        key: String,
        /// What is wrong with it.
        problem: KeyProblem,
    },
    /// `lo >= hi`, or a bound that is not finite.
    #[error("{}: `parameters.\"{key}\"` = [{lo}, {hi}]: needs finite lo < hi", path.display())]
    Bounds {
        /// The spec.
        path: PathBuf,
        /// The key.
        key: String,
        /// Lower bound.
        lo: f64,
        /// Upper bound.
        hi: f64,
    },
    /// A bound the configuration's range check refuses.
    #[error("{}: `parameters.\"{key}\"`: {bound} = {value} is refused by the configuration", path.display())]
    Refused {
        /// The spec.
        path: PathBuf,
        /// The key.
        key: String,
        /// `lo` or `hi`.
        bound: &'static str,
        /// Its value.
        value: f64,
        /// The range check's error.
        #[source]
        source: Box<ConfigError>,
    },
    /// The start (the base's value) lies outside the range.
    #[error("{}: `parameters.\"{key}\"` = [{lo}, {hi}]: the base's value {start} is outside it", path.display())]
    StartOutside {
        /// The spec.
        path: PathBuf,
        /// The key.
        key: String,
        /// The base's value.
        start: f64,
        /// Lower bound.
        lo: f64,
        /// Upper bound.
        hi: f64,
    },
    /// A flight that cannot be read.
    #[error("{}: `{key}` = {file:?}", path.display())]
    Flight {
        /// The spec.
        path: PathBuf,
        /// `training[i]` or `held_out[i]`.
        key: String,
        /// The flight as given.
        file: String,
        /// Why.
        #[source]
        source: Box<MotionError>,
    },
    /// A flight given twice (in one list, or in both), or two flights of one name.
    #[error("{}: `{second}` ({name}) is the same flight as `{first}`: a flight is in one list, once, and flight names (file stems) differ", path.display())]
    FlightTwice {
        /// The spec.
        path: PathBuf,
        /// The flight's name.
        name: String,
        /// The first key naming it.
        first: String,
        /// The second.
        second: String,
    },
    /// The shipped drive description (for `backend = "emulated"`) could not be read.
    #[error("{}: `backend` = \"emulated\"", path.display())]
    Drives {
        /// The spec.
        path: PathBuf,
        /// Why.
        #[source]
        source: Box<DriveFileError>,
    },
}
