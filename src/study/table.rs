//! `runs.csv`: one row per point, in the order runs finish, keyed by the point's index.

use std::collections::BTreeSet;
use std::path::Path;

use super::{error_chain, Point, PointResult, StudyError};
use crate::session::SessionError;

/// The metric columns after the point's own (`point`, `record`, `controller`, the axes).
const METRICS: [&str; 23] = [
    "scale",
    "outcome",
    "trip_kind",
    "trip_axis",
    "trip_time_s",
    "error",
    "cycles",
    "rms_roll_rad",
    "rms_pitch_rad",
    "rms_yaw_rad",
    "max_roll_rad",
    "max_pitch_rad",
    "max_yaw_rad",
    "rms_translation_m",
    "max_time_index_lag_s",
    "saturated_fraction",
    "master_switches",
    "fallbacks_no_root",
    "fallbacks_flat",
    "peak_setpoint_velocity_m_s",
    "peak_setpoint_acceleration_m_s2",
    "peak_following_error_m",
    "wall_s",
];

/// The header line for a study with these axes.
pub fn header(axes: &[(String, Vec<toml::Value>)]) -> String {
    let mut cols = vec!["point".to_string(), "record".into(), "controller".into()];
    cols.extend(axes.iter().map(|(k, _)| k.clone()));
    cols.extend(METRICS.iter().map(|m| m.to_string()));
    cols.join(",")
}

/// One finished point.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// The point's index.
    pub point: usize,
    /// `completed`, `tripped` or `failed`.
    pub outcome: &'static str,
    /// Every cell, in the header's order.
    pub cells: Vec<String>,
}

impl Row {
    /// The row of `point` from its result.
    pub(super) fn of(point: &Point, result: PointResult, wall_s: f64) -> Self {
        let mut cells = vec![
            point.index.to_string(),
            point
                .record
                .as_ref()
                .map_or_else(|| "scenario".into(), |r| r.name.clone()),
            point.controller.label(),
        ];
        cells.extend(point.axes.iter().map(|(_, v)| value_cell(v)));
        let empty = |n: usize| std::iter::repeat_n(String::new(), n);
        let num = |v: f64| format!("{v:e}");
        let outcome;
        match result {
            Err(e) => {
                outcome = "failed";
                cells.extend([String::new(), outcome.into()]);
                cells.extend(empty(3));
                cells.push(quote(&e));
                cells.extend(empty(16));
            }
            Ok((scale, period, run)) => {
                let scale = scale.map_or_else(String::new, num);
                match run {
                    Ok(r) => {
                        outcome = "completed";
                        let s = &r.summary;
                        let (a, m) = (s.rms_attitude_error_rad, s.max_attitude_error_rad);
                        let peaks = r.supervisor.as_ref().map(|v| v.peaks);
                        let peak = |f: fn(&crate::supervisor::SupervisorPeaks) -> f64| {
                            peaks.as_ref().map_or_else(String::new, |p| num(f(p)))
                        };
                        cells.extend([scale, outcome.into()]);
                        cells.extend(empty(4));
                        cells.extend([
                            s.cycles.to_string(),
                            num(a.roll),
                            num(a.pitch),
                            num(a.yaw),
                            num(m.roll),
                            num(m.pitch),
                            num(m.yaw),
                            num(s.rms_translation_error_m),
                            num(s.max_time_index_lag_s),
                            num(s.saturated_fraction),
                            s.master_switches.to_string(),
                            s.fallbacks.no_root.to_string(),
                            s.fallbacks.flat.to_string(),
                            peak(|p| p.setpoint_velocity_m_s.value),
                            peak(|p| p.setpoint_acceleration_m_s2.value),
                            peak(|p| p.following_error_m.value),
                        ]);
                    }
                    Err(SessionError::Tripped { trip, source }) => {
                        outcome = "tripped";
                        cells.extend([scale, outcome.into()]);
                        cells.push(quote(&format!("{:?}", trip.kind)));
                        cells.push(trip.axis.map_or_else(String::new, |a| a.to_string()));
                        cells.push(num(trip.cycle as f64 * period));
                        cells.push(quote(&error_chain(&source)));
                        cells.extend(empty(16));
                    }
                    Err(e) => {
                        outcome = "failed";
                        cells.extend([scale, outcome.into()]);
                        cells.extend(empty(3));
                        cells.push(quote(&error_chain(&e)));
                        cells.extend(empty(16));
                    }
                }
            }
        }
        cells.push(format!("{wall_s:.3}"));
        Self {
            point: point.index,
            outcome,
            cells,
        }
    }

    /// The row as one CSV line (no newline).
    pub fn csv_line(&self) -> String {
        self.cells.join(",")
    }
}

/// A configuration value as a cell: numbers and words as they are, anything else quoted.
fn value_cell(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => quote(s),
        other => quote(&other.to_string()),
    }
}

/// A CSV cell, quoted when it holds a comma, a quote or a line break.
fn quote(text: &str) -> String {
    let one_line = text.replace(['\n', '\r'], " ");
    if one_line.contains([',', '"']) {
        format!("\"{}\"", one_line.replace('"', "\"\""))
    } else {
        one_line
    }
}

/// The points `csv` already holds, after checking its header against this study's; a last
/// line cut short by a kill is dropped from the file.
pub(super) fn completed(csv: &Path, header: &str) -> Result<BTreeSet<usize>, StudyError> {
    let io = |what: &'static str| {
        let path = csv.to_path_buf();
        move |source| StudyError::Io { what, path, source }
    };
    let text = std::fs::read_to_string(csv).map_err(io("reading"))?;
    let whole = match text.rfind('\n') {
        Some(end) => &text[..=end],
        None => "",
    };
    if whole.len() != text.len() {
        std::fs::write(csv, whole).map_err(io("truncating the cut row of"))?;
    }
    let mut lines = whole.lines();
    match lines.next() {
        None => return Ok(BTreeSet::new()),
        Some(h) if h == header => {}
        Some(h) => {
            return Err(StudyError::Mismatch {
                path: csv.display().to_string(),
                reason: format!(
                    "holds rows of another study (its header is `{h}`): use another --out, or --resume with the same spec"
                ),
            })
        }
    }
    lines
        .map(|l| {
            l.split(',')
                .next()
                .and_then(|c| c.parse::<usize>().ok())
                .ok_or_else(|| StudyError::Mismatch {
                    path: csv.display().to_string(),
                    reason: format!("row `{l}` has no point index"),
                })
        })
        .collect()
}
