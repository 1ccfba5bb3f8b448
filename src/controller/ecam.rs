//! The ECAM controller (Section 2 of the paper), with a switched or a fixed master.
//!
//! Each cycle: predict the loads at the upcoming time index and choose the master; estimate the
//! master's next position `x_hat = x_k + v_hat T` (Eq. 3) from its measured position and its
//! planned velocity; solve the master's cam profile for the time index `t_hat` in
//! `(t_hat_k, (k+1)T]` with the slope sign of `v_hat` (Eq. 4-6, 10-11); command every axis its
//! profile at `t_hat` (Eq. 7, 12). The time index is a virtual clock that can lag wall-clock
//! time, never lead it, and never runs backwards, so a master switch is bumpless.

use super::cams::CamSet;
use super::master::MasterSelector;
use super::predict::{normalised, LoadPredictor};
use super::{Controller, ControllerError, ControllerKind, CycleReport, VelocityEstimate};
use crate::axis::{AxisCommands, AxisStates};
use crate::cam::{
    predict_master_position_m, solve_time_index, CamMethod, SolveOptions, TimeIndexQuery,
};
use crate::platform::AXES;

/// How the master is chosen.
#[derive(Debug, Clone, PartialEq)]
enum Master {
    Switching(MasterSelector),
    Fixed(usize),
}

/// Tunables of the ECAM controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EcamOptions {
    /// N, points per cam window.
    pub window_points: usize,
    /// The profile kind.
    pub method: CamMethod,
    /// The time-index solver's fallbacks.
    pub solve: SolveOptions,
    /// How v_hat is estimated.
    pub master_velocity: VelocityEstimate,
    /// Catch-up gain on the time-index lag (1/s).
    pub catch_up_gain_per_s: f64,
    /// Largest catch-up, as a fraction of the planned velocity.
    pub max_catch_up: f64,
    /// Master-switch hysteresis on |tau|/F_max.
    pub switch_hysteresis: f64,
    /// Minimum time between master switches (s).
    pub min_dwell_s: f64,
    /// Largest rate of change of the index rate r (advance per period over T), 1/s: r may
    /// change by this times T from one cycle to the next, so the setpoint acceleration it adds
    /// (about v dr/dt) is the same at every control rate; 0 for none (the paper's rule).
    pub max_index_rate_change_per_s: f64,
    /// Control periods by which the measured positions are older than the cycle they arrive
    /// in (0 when a backend returns the state after the last setpoints applied; 1 for drives
    /// that latch their inputs before a frame's outputs apply).
    pub feedback_delay_cycles: u32,
    /// Time constant (s) of each axis's estimated quasi-static deflection (measured minus
    /// profile at the index), which the master's measured position is corrected by before the
    /// index is solved; 0 for none (the paper's rule).
    pub deflection_time_s: f64,
}

/// The paper's ECAM controller.
#[derive(Debug, Clone)]
pub struct EcamController {
    kind: ControllerKind,
    predictor: LoadPredictor,
    master: Master,
    options: EcamOptions,
    force_limits_n: [f64; AXES],
    cams: CamSet,
    time_index_s: f64,
    /// The last cycle's index rate.
    rate: f64,
    /// Each axis's estimated quasi-static deflection (m).
    deflection_m: [f64; AXES],
}

/// Which master an ECAM follows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EcamMaster {
    /// The paper's: switched each cycle to the most heavily loaded axis.
    Switching,
    /// One axis throughout (0-based).
    Fixed(usize),
}

impl EcamController {
    /// An ECAM controller following `master`.
    pub fn new(
        master: EcamMaster,
        predictor: LoadPredictor,
        options: EcamOptions,
        force_limits_n: [f64; AXES],
    ) -> Result<Self, ControllerError> {
        let (kind, master) = match master {
            EcamMaster::Fixed(i) => (ControllerKind::Fixed(i), Master::Fixed(i)),
            EcamMaster::Switching => (
                ControllerKind::Switching,
                Master::Switching(MasterSelector::new(
                    options.switch_hysteresis,
                    options.min_dwell_s,
                )),
            ),
        };
        let cams = CamSet::new(&predictor.plan(), options.method, options.window_points)?;
        Ok(Self {
            kind,
            predictor,
            master,
            options,
            force_limits_n,
            cams,
            time_index_s: 0.0,
            rate: 1.0,
            deflection_m: [0.0; AXES],
        })
    }
}

impl Controller for EcamController {
    fn payload_estimate_kg(&self) -> Option<f64> {
        self.predictor.online_payload_kg()
    }

    fn name(&self) -> String {
        self.kind.label()
    }

    fn update(
        &mut self,
        k: usize,
        states: &AxisStates,
        commands: &mut AxisCommands,
    ) -> Result<CycleReport, ControllerError> {
        let (plan_t, plan_end) = {
            let plan = self.predictor.plan();
            (plan.period_s(), plan.end_s())
        };
        let wall_next = (k + 1) as f64 * plan_t;
        let t_lo = self.time_index_s;
        // The forces measured now are those of the motion commanded at the last index.
        self.predictor.observe(t_lo, states)?;

        // Loads at the upcoming index decide the master.
        let t_up = (t_lo + plan_t).min(plan_end);
        let loads = self.predictor.loads_at(t_up)?;
        let norm = normalised(&loads, &self.force_limits_n);
        let (master, switch) = match &mut self.master {
            Master::Fixed(i) => (*i, None),
            Master::Switching(sel) => sel.update(k as f64 * plan_t, &norm, &loads),
        };

        let plan = self.predictor.plan();
        self.cams.follow(&plan, t_lo)?;
        if self.options.deflection_time_s > 0.0 {
            // The positions measured now answer the setpoints of index t_lo. A switch then
            // re-derives the index from a master deflected like the others, not by its own
            // amount (an unmodelled payload deflects every axis differently).
            let alpha = 1.0 - (-plan_t / self.options.deflection_time_s).exp();
            for (i, d) in self.deflection_m.iter_mut().enumerate() {
                *d += alpha * (states[i].position_m - self.cams.eval(i, t_lo) - *d);
            }
        }
        let window_end = self.cams.window_end_s(&plan);
        let t_hi = wall_next.min(window_end).min(plan_end);

        let (t_hat, outcome) = if t_hi > t_lo {
            let v_plan = match self.options.master_velocity {
                VelocityEstimate::PlannedMean => {
                    let ahead = (t_lo + plan_t).min(plan_end);
                    (self.cams.eval(master, ahead) - self.cams.eval(master, t_lo)) / plan_t
                }
                VelocityEstimate::PlannedInstant => plan.axis_at(master, t_lo).1,
            };
            let lag = (k as f64 * plan_t - t_lo).max(0.0);
            let boost = (self.options.catch_up_gain_per_s * lag).min(self.options.max_catch_up);
            let v_hat = v_plan * (1.0 + boost);
            // The measured position is `feedback_delay_cycles` older than this cycle's start,
            // and older still after exchanges that did not reach the drive: predict over
            // those periods too, to where the master will be at the next cycle.
            let age = self.options.feedback_delay_cycles + states[master].age_cycles;
            let horizon = 1.0 + f64::from(age);
            let query = TimeIndexQuery {
                x_hat_m: predict_master_position_m(
                    states[master].position_m - self.deflection_m[master],
                    v_hat,
                    horizon * plan_t,
                ),
                v_hat_m_s: v_hat,
                t_lo_s: t_lo,
                t_hi_s: t_hi,
            };
            let ti = solve_time_index(self.cams.profile(master), &query, &self.options.solve)
                .map_err(|source| ControllerError::Cam { t_s: t_lo, source })?;
            (ti.t_s.clamp(t_lo, t_hi), Some(ti.outcome))
        } else {
            // The plan is over: hold its last point.
            (t_lo, None)
        };

        // The solved index jumps where the master is slow or just switched; its slaves' setpoints
        // jump with it. A bound on how fast the index rate may change smooths them (the index
        // still never passes wall-clock time, so there the bound can give way).
        let a = self.options.max_index_rate_change_per_s;
        let t_hat = if a > 0.0 && outcome.is_some() {
            let step = a * plan_t;
            let r = ((t_hat - t_lo) / plan_t).clamp(self.rate - step, self.rate + step);
            // An index catching up (r > 1) must be back at r = 1 when it meets wall-clock time,
            // or it stops there in one cycle, which at a high control rate is a large jump of
            // r: brake at the same bound. With the lag L left after a step at r = 1, the excess
            // e = r - 1 may be at most what closes L while braking: L - e T >= e^2 / (2 a).
            let lag_s = (wall_next - t_lo - plan_t).max(0.0);
            let excess = -a * plan_t + (a * a * plan_t * plan_t + 2.0 * a * lag_s).sqrt();
            let r = r.min(1.0 + excess).max(r.min(1.0));
            (t_lo + r * plan_t).clamp(t_lo, t_hi.max(t_lo))
        } else {
            t_hat
        };
        // The bound acts on the rate the index really moved at; the feed-forward's is clamped.
        self.rate = (t_hat - t_lo) / plan_t;
        let rate = self.rate.clamp(0.0, 2.0);
        self.cams.commands(&plan, t_hat, rate, &loads, commands);
        self.time_index_s = t_hat;
        Ok(CycleReport {
            time_index_s: t_hat,
            master: Some(master),
            switch,
            outcome,
            predicted_loads_n: loads,
        })
    }
}
