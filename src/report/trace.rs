//! A per-cycle trace of a run, for plots: attitude error, time-index lag and master.

use crate::run::{CycleFrame, RunObserver};

/// One cycle of a trace.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TracePoint {
    /// Wall-clock time kT (s).
    pub t_s: f64,
    /// Actual minus planned roll, pitch, yaw at kT (rad).
    pub attitude_error_rad: [f64; 3],
    /// Wall-clock time of the setpoints minus their time index (s).
    pub lag_s: f64,
    /// The master axis (1-based), 0 when there is none.
    pub master: usize,
}

/// Collects a [`TracePoint`] every `every` cycles.
#[derive(Debug, Clone)]
pub struct Trace {
    every: usize,
    period_s: f64,
    /// The points.
    pub points: Vec<TracePoint>,
}

impl Trace {
    /// A trace keeping every `every`-th cycle (at least 1) of a run at `period_s`.
    pub fn new(every: usize, period_s: f64) -> Self {
        Self {
            every: every.max(1),
            period_s,
            points: Vec::new(),
        }
    }

    /// `(t, value)` pairs of one attitude-error component (0 roll, 1 pitch, 2 yaw).
    pub fn attitude_series(&self, component: usize) -> Vec<(f64, f64)> {
        self.points
            .iter()
            .map(|p| (p.t_s, p.attitude_error_rad[component.min(2)]))
            .collect()
    }
}

impl RunObserver for Trace {
    fn on_cycle(&mut self, f: &CycleFrame<'_>) -> Result<(), String> {
        if f.cycle % self.every == 0 {
            let a = f.actual.angles.to_array();
            let p = f.planned.angles.to_array();
            self.points.push(TracePoint {
                t_s: f.t_s,
                attitude_error_rad: [a[0] - p[0], a[1] - p[1], a[2] - p[2]],
                lag_s: ((f.cycle + 1) as f64 * self.period_s - f.report.time_index_s).max(0.0),
                master: f.report.master.map_or(0, |m| m + 1),
            });
        }
        Ok(())
    }
}
