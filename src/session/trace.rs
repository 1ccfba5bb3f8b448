//! The per-cycle series a run's fidelity is judged on, collected as the loop runs.

use crate::fidelity::Series;
use crate::run::{CycleFrame, ObserverError, RunObserver};

/// Collects a run's [`Series`], then hands the cycles on to the caller's observer.
pub(super) struct Trace<'a> {
    pub(super) series: Series,
    pub(super) inner: &'a mut dyn RunObserver,
}

impl<'a> Trace<'a> {
    pub(super) fn new(period_s: f64, inner: &'a mut dyn RunObserver) -> Self {
        Self {
            series: Series {
                period_s,
                ..Series::default()
            },
            inner,
        }
    }
}

impl RunObserver for Trace<'_> {
    fn on_cycle(&mut self, frame: &CycleFrame<'_>) -> Result<(), ObserverError> {
        let s = &mut self.series;
        s.actual_base_m.push(frame.actual.position_base.into());
        s.planned_base_m.push(frame.planned.position_base.into());
        s.attitude_error_rad.push(frame.errors.attitude_rad);
        s.time_index_lag_s.push(frame.errors.time_index_lag_s);
        self.inner.on_cycle(frame)
    }
}
