//! Motion sources: where planned cockpit poses come from.
//!
//! A [`MotionSource`] gives the planned cockpit motion (pose, twist and its derivative, all in
//! the base frame) at any time in `[0, duration]`. The planner samples it at the control period.
//!
//! - [`sinusoid`]: a sum of sinusoids per pose component around the home pose.
//! - [`pose_csv`]: a CSV of timed poses, interpolated by a natural cubic spline.
//! - [`ground`]: ground-motion records turned into a shake-table trajectory, and
//!   [`earthquake`]: that trajectory replayed as pure translation (the paper's experiment).

pub mod earthquake;
pub mod flight;
pub mod ground;
pub mod pose_csv;
pub mod sinusoid;

use serde::Deserialize;

use crate::loads::CockpitMotion;

pub use earthquake::{Earthquake, GroundMotionSettings};
pub use flight::{FlightCsvSettings, FlightLog, FlightMotion};
pub use pose_csv::PoseCsv;
pub use sinusoid::{Sinusoid, SinusoidComponent, SinusoidSettings};

/// A source of planned cockpit motion.
pub trait MotionSource {
    /// How long the motion lasts (s).
    fn duration_s(&self) -> f64;

    /// The planned motion at `t_s` in `[0, duration]`.
    fn sample(&self, t_s: f64) -> CockpitMotion;
}

/// Which source a scenario uses (`[motion] source`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SourceKind {
    /// `[motion.sinusoid]`.
    Sinusoid,
    /// `[motion.pose_csv]`.
    PoseCsv,
    /// `[motion.ground_motion]`.
    GroundMotion,
    /// `[motion.flight_csv]` through `[cueing]`.
    FlightCsv,
}

pub use crate::kinematics::within_margins;

/// The text of the motion file at `path`, an I/O error naming it.
pub(crate) fn read_text(path: &str) -> Result<String, MotionError> {
    crate::input::read_regular_to_string(std::path::Path::new(path)).map_err(|source| {
        MotionError::Io {
            path: path.into(),
            source,
        }
    })
}

/// The data rows of a CSV with `#` comments, blank lines, an optional UTF-8 byte-order mark
/// and the header `header` (spaces ignored): each row's numbers, `columns` of them, with its
/// 1-based line. Errors name `path` and the line.
pub(crate) fn numeric_rows(
    text: &str,
    path: &str,
    header: &str,
    columns: usize,
) -> Result<Vec<(usize, Vec<f64>)>, MotionError> {
    // A UTF-8 byte-order mark (as spreadsheets write) is not part of the header.
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let err = |line: usize, message: String| MotionError::Line {
        path: path.into(),
        line,
        message,
    };
    let mut rows = Vec::new();
    let mut header_seen = false;
    for (n, raw) in text.lines().enumerate() {
        let line = n + 1;
        let l = raw.trim();
        if l.is_empty() || l.starts_with('#') {
            continue;
        }
        if !header_seen {
            if l.replace(' ', "") != header {
                return Err(err(line, format!("expected the header `{header}`")));
            }
            header_seen = true;
            continue;
        }
        let values: Vec<f64> = l
            .split(',')
            .map(|s| s.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|e| err(line, format!("not a number: {e}")))?;
        if values.len() != columns {
            return Err(err(
                line,
                format!("expected {columns} values, found {}", values.len()),
            ));
        }
        rows.push((line, values));
    }
    Ok(rows)
}

/// The `[motion.pose_csv]` section.
#[derive(Debug, Clone, Deserialize, serde::Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PoseCsvSettings {
    /// The CSV file, relative to the working directory.
    pub file: String,
}

/// The `[motion]` section.
#[derive(Debug, Clone, Deserialize, serde::Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MotionSettings {
    /// The source to use.
    pub source: SourceKind,
    /// Sinusoid settings.
    pub sinusoid: SinusoidSettings,
    /// Pose-CSV settings.
    pub pose_csv: PoseCsvSettings,
    /// Ground-motion settings.
    pub ground_motion: GroundMotionSettings,
    /// Flight-log settings.
    pub flight_csv: FlightCsvSettings,
}

/// Errors of motion sources.
#[derive(Debug, thiserror::Error)]
pub enum MotionError {
    /// A file could not be read.
    #[error("cannot read motion file {path}")]
    Io {
        /// The file.
        path: String,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A line of a file is bad.
    #[error("{path}:{line}: {message}")]
    Line {
        /// The file.
        path: String,
        /// The 1-based line number.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A setting is bad.
    #[error("invalid motion setting `{key}`: {reason}")]
    Setting {
        /// The dotted key.
        key: String,
        /// Why.
        reason: String,
    },
}
