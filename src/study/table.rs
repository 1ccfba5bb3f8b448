//! `runs.csv`: one row per point, in the order cells finish, keyed by the point's index.
//!
//! A row's metric cells are filled by name ([`Metrics`]), so the header and every row come
//! from the one list [`METRICS`]; a name that is not in it is a bug that the tests catch.

use std::collections::BTreeMap;

use super::{error_chain, Point, PointRun};
use crate::fidelity::Fidelity;
use crate::outdir::quote;
pub(super) use crate::outdir::split;
use crate::session::SessionError;

/// The metric columns after the point's own (`point`, `record`, `controller`, the axes).
pub(super) const METRICS: [&str; 29] = [
    "scale",
    "force_limit_n",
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
    "rms_translation_wallclock_m",
    "max_time_index_lag_s",
    "rms_time_index_lag_s",
    "accel_nrmse",
    "spectrum_outside_share",
    "pga_error_ratio",
    "saturated_fraction",
    "master_switches",
    "fallbacks_no_root",
    "fallbacks_flat",
    "peak_setpoint_velocity_m_s",
    "peak_setpoint_acceleration_m_s2",
    "peak_following_error_m",
    "horizons",
    "wall_s",
];

/// The values of one horizon entry of the `horizons` cell, in order after its cycle count.
pub(super) const HORIZON_FIELDS: [&str; 9] = [
    "rms_roll_rad",
    "rms_pitch_rad",
    "rms_yaw_rad",
    "rms_translation_wallclock_m",
    "max_time_index_lag_s",
    "rms_time_index_lag_s",
    "accel_nrmse",
    "spectrum_outside_share",
    "pga_error_ratio",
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
    /// Why the run failed or tripped.
    pub error: Option<String>,
    /// Every cell, in the header's order.
    pub cells: Vec<String>,
}

/// A row's metric cells by column name.
#[derive(Default)]
struct Metrics(BTreeMap<&'static str, String>);

impl Metrics {
    fn set(&mut self, name: &'static str, value: String) {
        debug_assert!(METRICS.contains(&name), "{name} is not a runs.csv column");
        self.0.insert(name, value);
    }

    fn num(&mut self, name: &'static str, value: f64) {
        self.set(name, num(value));
    }

    fn opt(&mut self, name: &'static str, value: Option<f64>) {
        if let Some(v) = value {
            self.num(name, v);
        }
    }

    /// The metric cells in the header's order, empty where nothing was set.
    fn cells(mut self) -> impl Iterator<Item = String> {
        METRICS
            .iter()
            .map(move |m| self.0.remove(m).unwrap_or_default())
    }

    /// Attitude, time base and table acceleration over the cycles judged.
    fn fidelity(&mut self, f: &Fidelity) {
        self.set("cycles", f.cycles.to_string());
        for (c, name) in ["rms_roll_rad", "rms_pitch_rad", "rms_yaw_rad"]
            .into_iter()
            .enumerate()
        {
            self.num(name, f.rms_attitude_rad[c]);
        }
        for (c, name) in ["max_roll_rad", "max_pitch_rad", "max_yaw_rad"]
            .into_iter()
            .enumerate()
        {
            self.num(name, f.max_attitude_rad[c]);
        }
        self.num("rms_translation_wallclock_m", f.rms_translation_wallclock_m);
        self.num("max_time_index_lag_s", f.max_time_index_lag_s);
        self.num("rms_time_index_lag_s", f.rms_time_index_lag_s);
        let [nrmse, share, pga] = f.worst_accel();
        self.opt("accel_nrmse", nrmse);
        self.opt("spectrum_outside_share", share);
        self.opt("pga_error_ratio", pga);
    }
}

fn num(v: f64) -> String {
    format!("{v:e}")
}

/// The `horizons` cell: the run's metrics over the first `cycles` of each horizon, entries
/// separated by `;`, each its cycle count and [`HORIZON_FIELDS`] separated by spaces (`-` for a
/// metric not judged).
pub(super) fn horizons_cell(horizons: &[Fidelity]) -> String {
    horizons
        .iter()
        .map(|f| {
            let [nrmse, share, pga] = f.worst_accel();
            let o = |v: Option<f64>| v.map_or_else(|| "-".into(), num);
            let r = f.rms_attitude_rad;
            [
                f.cycles.to_string(),
                num(r[0]),
                num(r[1]),
                num(r[2]),
                num(f.rms_translation_wallclock_m),
                num(f.max_time_index_lag_s),
                num(f.rms_time_index_lag_s),
                o(nrmse),
                o(share),
                o(pga),
            ]
            .join(" ")
        })
        .collect::<Vec<_>>()
        .join(";")
}

impl Row {
    /// The row of `point` from its result: `full` is its fidelity over every cycle it ran and
    /// `horizons` over the shorter runs of its cell.
    pub(super) fn of(
        point: &Point,
        result: &Result<PointRun, String>,
        judged: Option<(&Fidelity, &[Fidelity])>,
        wall_s: f64,
    ) -> Self {
        let mut cells = vec![
            point.index.to_string(),
            point
                .record
                .as_ref()
                .map_or_else(|| "scenario".into(), |r| r.name.clone()),
            point.controller.label(),
        ];
        cells.extend(point.axes.iter().map(|(_, v)| value_cell(v)));
        let mut m = Metrics::default();
        let mut error = None;
        if let Some((full, horizons)) = judged {
            m.fidelity(full);
            m.set("horizons", horizons_cell(horizons));
        }
        let outcome = match result {
            Err(e) => {
                error = Some(e.clone());
                "failed"
            }
            Ok(run) => {
                m.opt("scale", run.scale);
                m.num("force_limit_n", run.force_limit_n);
                match &run.run {
                    Ok(r) => {
                        let s = &r.summary;
                        m.num("saturated_fraction", s.saturated_fraction);
                        m.set("master_switches", s.master_switches.to_string());
                        m.set("fallbacks_no_root", s.fallbacks.no_root.to_string());
                        m.set("fallbacks_flat", s.fallbacks.flat.to_string());
                        if let Some(p) = r.supervisor.as_ref().map(|v| v.peaks) {
                            m.num("peak_setpoint_velocity_m_s", p.setpoint_velocity_m_s.value);
                            m.num(
                                "peak_setpoint_acceleration_m_s2",
                                p.setpoint_acceleration_m_s2.value,
                            );
                            m.num("peak_following_error_m", p.following_error_m.value);
                        }
                        "completed"
                    }
                    Err(SessionError::Tripped { trip, source, .. }) => {
                        m.set("trip_kind", quote(&format!("{:?}", trip.kind)));
                        m.set(
                            "trip_axis",
                            trip.axis.map_or_else(String::new, |a| a.to_string()),
                        );
                        m.num("trip_time_s", trip.cycle as f64 * run.period_s);
                        error = Some(error_chain(source));
                        "tripped"
                    }
                    Err(e) => {
                        error = Some(error_chain(e));
                        "failed"
                    }
                }
            }
        };
        if let Some(e) = &error {
            m.set("error", quote(e));
        }
        m.set("outcome", outcome.into());
        m.set("wall_s", format!("{wall_s:.3}"));
        cells.extend(m.cells());
        Self {
            point: point.index,
            outcome,
            error,
            cells,
        }
    }

    /// The row as one CSV line (no newline).
    pub fn csv_line(&self) -> String {
        self.cells.join(",")
    }
}

/// A configuration value as a cell: numbers and words as they are, anything else quoted.
pub(super) fn value_cell(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => quote(s),
        other => quote(&other.to_string()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quoted_cells_split_as_written() {
        assert_eq!(
            split("1,\"a, b\",\"say \"\"x\"\"\",c"),
            ["1", "a, b", "say \"x\"", "c"]
        );
        let cell = quote("say \"x\", then\nstop");
        assert_eq!(split(&format!("1,{cell}")), ["1", "say \"x\", then stop"]);
    }

    #[test]
    fn every_horizon_field_is_a_column_and_the_list_has_no_repeats() {
        for f in HORIZON_FIELDS {
            assert!(METRICS.contains(&f), "{f}");
        }
        let mut names = METRICS.to_vec();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), METRICS.len());
    }

    #[test]
    fn a_horizon_entry_holds_its_cycles_then_its_fields() {
        let f = Fidelity {
            cycles: 12,
            rms_attitude_rad: [1.0, 2.0, 3.0],
            ..Fidelity::default()
        };
        let cell = horizons_cell(&[f, f]);
        let entries: Vec<&str> = cell.split(';').collect();
        assert_eq!(entries.len(), 2);
        let fields: Vec<&str> = entries[0].split(' ').collect();
        assert_eq!(fields.len(), 1 + HORIZON_FIELDS.len());
        assert_eq!(fields[..4], ["12", "1e0", "2e0", "3e0"]);
        assert_eq!(fields[7..], ["-", "-", "-"]);
    }
}
