//! Pacing a run by the wall clock.

use super::{CycleFrame, RunObserver};

/// Paces a run by the wall clock: after cycle k it waits until kT has passed since the first
/// cycle, so that a simulated plant runs in real time (to watch it live, or to meet a live
/// source) instead of as fast as it can. A cycle that is already late is not waited for, and
/// the lateness is not made up; it is counted, and the wake-ups' lateness is kept for
/// [`Pacer::timing`].
#[derive(Debug, Default)]
pub struct Pacer {
    start: Option<(std::time::Instant, f64)>,
    period_s: f64,
    cycles: u64,
    missed: u64,
    lateness_ns: Vec<f32>,
}

/// Most wake-up latenesses kept for the percentiles (a day at 100 Hz is 8.6 million).
const MAX_LATENESS_SAMPLES: usize = 1 << 20;

impl Pacer {
    /// A pacer that starts its clock at the first cycle it sees.
    pub fn new() -> Self {
        Self::default()
    }

    /// The loop's timing as a real-time backend reports its own: cycles, missed deadlines
    /// (a cycle whose work ended more than a period after it was due), and the wake-ups'
    /// lateness (median, 99th percentile, largest).
    pub fn timing(&self) -> crate::backend::CycleTiming {
        let mut j = self.lateness_ns.clone();
        j.sort_by(f32::total_cmp);
        let pick = |q: f64| {
            j.get(((j.len() as f64 - 1.0) * q).round() as usize)
                .map_or(0.0, |v| f64::from(*v))
        };
        crate::backend::CycleTiming {
            cycles: self.cycles,
            missed_deadlines: self.missed,
            working_counter_errors: 0,
            late_outputs: 0,
            distributed_clocks: false,
            jitter_median_ns: pick(0.5),
            jitter_p99_ns: pick(0.99),
            jitter_max_ns: j.last().map_or(0.0, |v| f64::from(*v)),
            round_trip_median_ns: 0.0,
            round_trip_p99_ns: 0.0,
            round_trip_max_ns: 0.0,
        }
    }
}

impl RunObserver for Pacer {
    fn on_cycle(&mut self, frame: &CycleFrame<'_>) -> Result<(), super::ObserverError> {
        let (start, t0) = *self
            .start
            .get_or_insert_with(|| (std::time::Instant::now(), frame.t_s));
        if frame.cycle > 0 && self.period_s == 0.0 {
            self.period_s = frame.t_s / frame.cycle as f64;
        }
        self.cycles += 1;
        let due = (frame.t_s - t0).max(0.0);
        let done = start.elapsed().as_secs_f64();
        if self.period_s > 0.0 && done > due + self.period_s {
            self.missed += 1;
        }
        if let Some(wait) = std::time::Duration::from_secs_f64(due).checked_sub(start.elapsed()) {
            std::thread::sleep(wait);
        }
        if self.lateness_ns.len() < MAX_LATENESS_SAMPLES {
            let late = (start.elapsed().as_secs_f64() - due).max(0.0);
            self.lateness_ns.push((late * 1e9) as f32);
        }
        Ok(())
    }
}
