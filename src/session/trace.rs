//! The per-cycle series a run's fidelity is judged on, collected as the loop runs.

use crate::fidelity::Series;
use crate::live::DeliveredTrace;
use crate::run::{CycleFrame, ObserverError, RunObserver};

/// Collects a run's [`Series`], then hands the cycles on to the caller's observer.
pub(super) struct Trace<'a> {
    pub(super) series: Series,
    /// The cockpit's poses and sliders, kept when the run's cues are to be judged.
    pub(super) delivered: Option<DeliveredTrace>,
    pub(super) inner: &'a mut dyn RunObserver,
}

impl<'a> Trace<'a> {
    pub(super) fn new(period_s: f64, inner: &'a mut dyn RunObserver) -> Self {
        Self {
            series: Series {
                period_s,
                ..Series::default()
            },
            delivered: None,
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
        if let Some(d) = self.delivered.as_mut() {
            d.on_cycle(frame)?;
        }
        self.inner.on_cycle(frame)
    }
}

/// An observer shared with the code that reads it after the run.
pub(super) struct Shared<'a, T>(pub(super) &'a std::cell::RefCell<T>);

impl<T: RunObserver> RunObserver for Shared<'_, T> {
    fn on_cycle(&mut self, frame: &CycleFrame<'_>) -> Result<(), ObserverError> {
        self.0.borrow_mut().on_cycle(frame)
    }
}
