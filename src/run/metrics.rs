//! The run summary's accumulators: what every cycle adds to the metrics of [`RunSummary`].

use super::{CycleErrors, FallbackCounts, IndexSteps, Percentiles, Rpy, RunSummary};
use crate::axis::AxisStates;
use crate::backend::PlantTruth;
use crate::cam::SolveOutcome;
use crate::controller::CycleReport;
use crate::kinematics::Pose;
use crate::platform::{Platform, AXES};

#[derive(Default)]
pub(super) struct Accumulator {
    pub(super) n: usize,
    sq: [f64; 3],
    max: [f64; 3],
    sq_trans: f64,
    max_lag: f64,
    saturated: usize,
    fallbacks: FallbackCounts,
    max_closure: f64,
    min_clearance: Option<f64>,
    pub(super) fk_vs_body: f64,
    max_setpoint_accel: f64,
    /// The last cycle's time index, and the squared step deviations at and between switches.
    last_index_s: Option<f64>,
    steps: [(f64, usize); 2],
}

/// The last two setpoint positions, newest first, for their second difference.
#[derive(Default)]
pub(super) struct SetpointHistory {
    prev: Option<[f64; AXES]>,
    prev2: Option<[f64; AXES]>,
}

impl SetpointHistory {
    /// The largest |p - 2 p1 + p2| / T^2 over the axes, once two setpoints came before `p`;
    /// then remembers `p`.
    pub(super) fn acceleration(&mut self, p: &[f64; AXES], period_s: f64) -> Option<f64> {
        let a = match (self.prev, self.prev2) {
            (Some(p1), Some(p2)) => Some(
                (0..AXES)
                    .map(|i| ((p[i] - 2.0 * p1[i] + p2[i]) / (period_s * period_s)).abs())
                    .fold(0.0, f64::max),
            ),
            _ => None,
        };
        self.prev2 = self.prev;
        self.prev = Some(*p);
        a
    }
}

/// The largest distance between where two cockpit poses put an upper ball joint (m).
pub(super) fn pose_distance(platform: &Platform, a: &Pose, b: &Pose) -> f64 {
    let (ia, ib) = (a.to_isometry(), b.to_isometry());
    platform
        .upper_joints_cockpit
        .iter()
        .map(|q| (ia * q - ib * q).norm())
        .fold(0.0, f64::max)
}

impl Accumulator {
    pub(super) fn add(
        &mut self,
        errors: &CycleErrors,
        states: &AxisStates,
        report: &CycleReport,
        truth: Option<&PlantTruth>,
        period_s: f64,
    ) {
        for (c, e) in errors.attitude_rad.iter().enumerate() {
            self.sq[c] += e * e;
            self.max[c] = self.max[c].max(e.abs());
        }
        self.sq_trans += errors.translation_base_m.norm_squared();
        self.n += 1;
        self.max_lag = self.max_lag.max(errors.time_index_lag_s);
        if let Some(a) = errors.setpoint_acceleration_m_s2 {
            self.max_setpoint_accel = self.max_setpoint_accel.max(a);
        }
        if (0..AXES).any(|i| states[i].flags.force_saturated) {
            self.saturated += 1;
        }
        // How far each cycle's index advance is from one period, at master switches and
        // elsewhere: a switch re-derives the index from a new master's measured position.
        if let Some(last) = self.last_index_s {
            let step = report.time_index_s - last;
            let slot = &mut self.steps[usize::from(report.switch.is_none())];
            slot.0 += (step - period_s).powi(2);
            slot.1 += 1;
        }
        self.last_index_s = Some(report.time_index_s);
        match report.outcome {
            Some(SolveOutcome::Chosen { .. }) => self.fallbacks.chosen_of_many += 1,
            Some(SolveOutcome::NoRoot { master_ahead, .. }) => {
                self.fallbacks.no_root += 1;
                self.fallbacks.no_root_master_ahead += usize::from(master_ahead);
            }
            Some(SolveOutcome::Flat { .. }) => self.fallbacks.flat += 1,
            _ => {}
        }
        if let Some(t) = truth {
            self.max_closure = self.max_closure.max(t.max_closure_error_m);
            if let Some(c) = t.min_clearance_m {
                self.min_clearance = Some(self.min_clearance.map_or(c, |m: f64| m.min(c)));
            }
        }
    }

    pub(super) fn finish(
        &self,
        controller: String,
        backend: String,
        period: f64,
        cycles: usize,
        master_switches: usize,
        timings: &mut [f64],
    ) -> RunSummary {
        let n = self.n.max(1) as f64;
        let rms = |c: usize| (self.sq[c] / n).sqrt();
        timings.sort_by(f64::total_cmp);
        let pick = |q: f64| {
            if timings.is_empty() {
                0.0
            } else {
                timings[((timings.len() - 1) as f64 * q).round() as usize]
            }
        };
        RunSummary {
            controller,
            backend,
            control_period_s: period,
            cycles,
            rms_attitude_error_rad: Rpy {
                roll: rms(0),
                pitch: rms(1),
                yaw: rms(2),
            },
            max_attitude_error_rad: Rpy {
                roll: self.max[0],
                pitch: self.max[1],
                yaw: self.max[2],
            },
            rms_translation_error_m: (self.sq_trans / n).sqrt(),
            max_time_index_lag_s: self.max_lag,
            master_switches,
            saturated_fraction: self.saturated as f64 / n,
            max_setpoint_acceleration_m_s2: self.max_setpoint_accel,
            fallbacks: self.fallbacks,
            controller_cycle_ns: Percentiles {
                median: pick(0.5),
                p99: pick(0.99),
            },
            max_closure_error_m: self.max_closure,
            min_clearance_m: self.min_clearance,
            fk_vs_body_pose_m: self.fk_vs_body,
            index_steps: IndexSteps {
                rms_at_switches_s: rms_of(self.steps[0]),
                rms_elsewhere_s: rms_of(self.steps[1]),
                switches: self.steps[0].1,
            },
            stopped_early: false,
            payload_estimate_kg: None,
        }
    }
}

fn rms_of((sum_sq, n): (f64, usize)) -> f64 {
    if n == 0 {
        0.0
    } else {
        (sum_sq / n as f64).sqrt()
    }
}
