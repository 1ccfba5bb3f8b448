//! The load-governed ECAM: the time index itself is the master, slowed ahead of time so that no
//! axis needs more than its force limit.
//!
//! Master switching reacts to saturation: the most heavily loaded axis lags, and the time index
//! follows it so the slaves stay coordinated. This controller predicts it instead. Following the
//! plan at `r` times its speed needs `tau(r) = g + r^2 d` (g the weights held still, d the motion
//! part: every acceleration of a time-scaled path scales with r^2), so the largest rate that
//! keeps `|tau_i| <= margin F_max,i` on every axis over a short look-ahead is known in closed
//! form. The index advances at that rate, every axis is commanded its cam profile at the index,
//! and no axis saturates unless the weights alone exceed the margin. The price is lag, which is
//! recovered (rate above 1) whenever the loads leave room. Not in the paper.

use serde::Deserialize;

use super::cams::CamSet;
use super::predict::LoadPredictor;
use super::{Controller, ControllerError, CycleReport};
use crate::axis::{AxisCommands, AxisStates};
use crate::cam::CamMethod;
use crate::kinematics::SliderVector;
use crate::platform::AXES;
use crate::settings::{positive, InvalidSetting};

/// The `[controller.governor]` section.
#[derive(Debug, Clone, Copy, Deserialize, serde::Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GovernorSettings {
    /// Loads are kept within this share of each axis's force limit.
    pub load_margin: f64,
    /// The slowest the index may run, as a share of real time.
    pub min_rate: f64,
    /// The fastest, when it catches up a lag.
    pub max_rate: f64,
    /// How far ahead the loads are checked (s).
    pub lookahead_s: f64,
    /// The rate may rise at most this much per second (it may fall at once).
    pub rate_rise_per_s: f64,
    /// The rate above 1 used to recover a lag, per second of lag.
    pub catch_up_gain_per_s: f64,
    /// The largest lag of the index behind the wall clock (s; 0 = no bound).
    pub max_lag_s: f64,
}

impl GovernorSettings {
    /// Range checks.
    pub fn validate(&self) -> Result<(), InvalidSetting> {
        let bad = |key: &str, reason: &str| InvalidSetting {
            key: format!("controller.governor.{key}"),
            reason: reason.into(),
        };
        if !(self.load_margin > 0.0 && self.load_margin <= 1.0) {
            return Err(bad("load_margin", "must be in (0, 1]"));
        }
        if !(self.min_rate > 0.0 && self.min_rate <= 1.0) {
            return Err(bad("min_rate", "must be in (0, 1]"));
        }
        if !(self.max_rate >= 1.0 && self.max_rate.is_finite()) {
            return Err(bad("max_rate", "must be finite and >= 1"));
        }
        positive("controller.governor.lookahead_s", self.lookahead_s, true)?;
        positive(
            "controller.governor.rate_rise_per_s",
            self.rate_rise_per_s,
            false,
        )?;
        positive(
            "controller.governor.catch_up_gain_per_s",
            self.catch_up_gain_per_s,
            true,
        )?;
        positive("controller.governor.max_lag_s", self.max_lag_s, true)
    }
}

/// The largest `r` with `|g_i + r^2 d_i| <= limit_i` on every axis (`None` when even `r = 0`
/// breaks a limit, i.e. the weights alone are too heavy).
pub fn max_rate_for_loads(
    g: &SliderVector,
    d: &SliderVector,
    limits_n: &[f64; AXES],
) -> Option<f64> {
    let mut r2 = f64::INFINITY;
    for i in 0..AXES {
        let (g, d, f) = (g[i], d[i], limits_n[i]);
        if g.abs() > f {
            return None;
        }
        // g + r^2 d stays inside [-f, f]: only the side d pushes towards binds.
        if d > 0.0 {
            r2 = r2.min((f - g) / d);
        } else if d < 0.0 {
            r2 = r2.min((f + g) / -d);
        }
    }
    Some(r2.sqrt())
}

/// The load-governed controller.
#[derive(Debug, Clone)]
pub struct GovernedController {
    predictor: LoadPredictor,
    settings: GovernorSettings,
    limits_n: [f64; AXES],
    cams: CamSet,
    time_index_s: f64,
    rate: f64,
}

impl GovernedController {
    /// A governed controller on the predictor's plan.
    pub fn new(
        predictor: LoadPredictor,
        settings: GovernorSettings,
        method: CamMethod,
        window_points: usize,
        force_limits_n: [f64; AXES],
    ) -> Result<Self, ControllerError> {
        let cams = CamSet::new(&predictor.plan(), method, window_points)?;
        Ok(Self {
            predictor,
            settings,
            limits_n: force_limits_n.map(|f| f * settings.load_margin),
            cams,
            time_index_s: 0.0,
            rate: 1.0,
        })
    }

    /// The rate the loads allow over the look-ahead from `t_s`.
    fn allowed_rate(&self, t_s: f64) -> Result<f64, ControllerError> {
        let (step, end_s) = {
            let plan = self.predictor.plan();
            (plan.period_s(), plan.end_s())
        };
        let n = (self.settings.lookahead_s / step).ceil() as usize;
        let mut allowed = self.settings.max_rate;
        for j in 1..=n.max(1) {
            let t = (t_s + j as f64 * step).min(end_s);
            let (g, d) = self.predictor.static_and_motion_loads_at(t)?;
            let r = max_rate_for_loads(&g, &d, &self.limits_n).unwrap_or(self.settings.min_rate);
            allowed = allowed.min(r);
        }
        Ok(allowed.max(self.settings.min_rate))
    }
}

impl Controller for GovernedController {
    fn payload_estimate_kg(&self) -> Option<f64> {
        self.predictor.online_payload_kg()
    }

    fn name(&self) -> String {
        "governed".into()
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
        let t_lo = self.time_index_s;
        self.predictor.observe(t_lo, states)?;
        let wall_next = (k + 1) as f64 * plan_t;
        let lag = (k as f64 * plan_t - t_lo).max(0.0);
        let wanted = (1.0 + self.settings.catch_up_gain_per_s * lag).min(self.settings.max_rate);
        let target = wanted.min(self.allowed_rate(t_lo)?);
        // Falling at once keeps the loads inside the limits; rising slowly keeps the r' term of
        // the time-scaled acceleration (p' r') small.
        let rise = self.settings.rate_rise_per_s * plan_t;
        self.rate = if target < self.rate {
            target
        } else {
            (self.rate + rise).min(target)
        };
        let mut t_hat = t_lo + self.rate * plan_t;
        let floor = wall_next - self.settings.max_lag_s;
        if self.settings.max_lag_s > 0.0 && t_hat < floor {
            // The bound on the lag wins over the loads: the time base is what a replay keeps.
            t_hat = floor;
            self.rate = (t_hat - t_lo) / plan_t;
        }
        let t_hat = t_hat.min(wall_next).min(plan_end);
        let rate = (t_hat - t_lo) / plan_t;

        let (g, d) = self.predictor.static_and_motion_loads_at(t_hat)?;
        let loads = g + d * (rate * rate);
        let plan = self.predictor.plan();
        self.cams.follow(&plan, t_hat)?;
        self.cams.commands(&plan, t_hat, rate, &loads, commands);
        self.time_index_s = t_hat;
        Ok(CycleReport {
            time_index_s: t_hat,
            master: None,
            switch: None,
            outcome: None,
            predicted_loads_n: loads,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rate_bound_is_exact_on_the_binding_axis() {
        let g = SliderVector::from([260.0, -260.0, 260.0, -260.0, 260.0, -260.0]);
        let d = SliderVector::from([900.0, -100.0, 50.0, 0.0, -300.0, 200.0]);
        let limits = [800.0; AXES];
        let r = max_rate_for_loads(&g, &d, &limits).unwrap();
        // Axis 1 binds: 260 + r^2 900 = 800.
        assert!((r * r - 540.0 / 900.0).abs() < 1e-12);
        for i in 0..AXES {
            assert!((g[i] + r * r * d[i]).abs() <= 800.0 + 1e-9);
        }
        let heavy = SliderVector::repeat(900.0);
        assert_eq!(max_rate_for_loads(&heavy, &d, &limits), None);
    }
}
