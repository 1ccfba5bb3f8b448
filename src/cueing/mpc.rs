//! The settings of model-predictive cueing (`cueing.kind = "mpc"`, the `[cueing.mpc]` table).
//! The algorithm itself needs the platform's kinematics, so it lives above them, in
//! [`crate::mca`]; these are its parameters, checked here with the rest of `[cueing]`.

use serde::{Deserialize, Serialize};

use crate::settings::{invalid, positive, InvalidSetting};

/// Which algorithm turns aircraft motion into platform poses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum CueingKind {
    /// The classical washout (Reid and Nahon 1985): filters, tilt coordination, soft limits.
    #[default]
    Classical,
    /// Model-predictive cueing: each period, the platform motion over a horizon that
    /// minimises the perceived error, inside the slider strokes, velocities, gaps and link
    /// clearance.
    Mpc,
}

/// The largest horizon accepted: the condensed problem grows with the square of it.
pub const MAX_HORIZON_STEPS: usize = 40;

/// The `[cueing.mpc]` table (see `assets/sp120.toml` for why each default).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct MpcSettings {
    /// N: the prediction steps of the horizon.
    pub horizon_steps: usize,
    /// Length of every prediction step after the first (s); the first is one control period,
    /// the one whose motion is sent.
    pub step_s: f64,
    /// Weight on the perceived error per channel fx, fy, fz (1/(m/s^2)^2 per second of
    /// horizon) and p, q, r (1/(rad/s)^2 per second).
    pub perceived_weight: [f64; 6],
    /// Return to home: weight on the pose offset x, y, z (1/m^2 s) and roll, pitch, yaw
    /// (1/rad^2 s).
    pub position_weight: [f64; 6],
    /// Weight on the pose rates (1/(m/s)^2 s, 1/(rad/s)^2 s).
    pub velocity_weight: [f64; 6],
    /// Weight on the pose accelerations, the decision variables (1/(m/s^2)^2 s,
    /// 1/(rad/s^2)^2 s).
    pub acceleration_weight: [f64; 6],
    /// The share of each slider's velocity rating (URDF `velocity`) the plan may use.
    pub slider_velocity_share: f64,
    /// The share of the supervisor's setpoint acceleration limit the plan may use.
    pub slider_acceleration_share: f64,
    /// Most rate of change of a slider's planned acceleration from one period to the next
    /// (m/s^3): the ECAM fits cams to the plan, and a step in its acceleration is a step it
    /// cannot follow.
    pub slider_jerk_m_s3: f64,
    /// Penalty on the slack that keeps the problem feasible when the current state already
    /// violates a linearised bound: per metre (or m/s) of slack, linear and squared.
    pub slack_weight: f64,
    /// The deterministic budget of one solve: interior-point iterations.
    pub max_iterations: u32,
    /// The wall-clock budget of one solve (s); a solve past it falls back for that period.
    pub time_budget_s: f64,
    /// Natural frequency of the fallback's critically damped pull towards the classical
    /// washout's pose (rad/s).
    pub fallback_rad_s: f64,
}

impl Default for MpcSettings {
    /// The shipped values, those of `assets/sp120.toml` (a test keeps the two equal).
    fn default() -> Self {
        Self {
            horizon_steps: 10,
            step_s: 0.1,
            perceived_weight: [0.1, 0.1, 0.1, 10.0, 10.0, 10.0],
            position_weight: [20.0, 20.0, 20.0, 5.0, 5.0, 5.0],
            velocity_weight: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0],
            acceleration_weight: [0.01, 0.01, 0.01, 0.01, 0.01, 0.01],
            slider_velocity_share: 0.8,
            slider_acceleration_share: 0.5,
            slider_jerk_m_s3: 200.0,
            slack_weight: 1.0e4,
            max_iterations: 50,
            time_budget_s: 0.005,
            fallback_rad_s: 3.0,
        }
    }
}

impl MpcSettings {
    /// Range checks, naming the dotted key of the first bad value.
    pub fn validate(&self) -> Result<(), InvalidSetting> {
        if !(1..=MAX_HORIZON_STEPS).contains(&self.horizon_steps) {
            return Err(invalid(
                "cueing.mpc.horizon_steps",
                &format!("{} is not in 1..={MAX_HORIZON_STEPS}", self.horizon_steps),
            ));
        }
        if !(self.step_s.is_finite() && self.step_s > 0.0 && self.step_s <= 1.0) {
            return Err(invalid(
                "cueing.mpc.step_s",
                &format!("{} is not in (0, 1] s", self.step_s),
            ));
        }
        let weights = [
            ("perceived_weight", &self.perceived_weight),
            ("position_weight", &self.position_weight),
            ("velocity_weight", &self.velocity_weight),
            ("acceleration_weight", &self.acceleration_weight),
        ];
        for (key, w) in weights {
            for (i, x) in w.iter().enumerate() {
                positive(&format!("cueing.mpc.{key}[{i}]"), *x, true)?;
                if *x > 1e9 {
                    return Err(invalid(
                        &format!("cueing.mpc.{key}[{i}]"),
                        &format!("{x} is past 1e9, where the problem loses its conditioning"),
                    ));
                }
            }
        }
        // Without any weight on the accelerations the problem's Hessian can be singular.
        if self.acceleration_weight.iter().any(|w| *w <= 0.0) {
            return Err(invalid(
                "cueing.mpc.acceleration_weight",
                "every entry must be > 0 (it keeps the problem strictly convex)",
            ));
        }
        if !(self.slider_velocity_share > 0.0 && self.slider_velocity_share <= 1.0) {
            return Err(invalid(
                "cueing.mpc.slider_velocity_share",
                &format!("{} is not in (0, 1]", self.slider_velocity_share),
            ));
        }
        if !(self.slider_acceleration_share > 0.0 && self.slider_acceleration_share <= 1.0) {
            return Err(invalid(
                "cueing.mpc.slider_acceleration_share",
                &format!("{} is not in (0, 1]", self.slider_acceleration_share),
            ));
        }
        if !(self.slider_jerk_m_s3 > 0.0 && self.slider_jerk_m_s3 <= 1e5) {
            return Err(invalid(
                "cueing.mpc.slider_jerk_m_s3",
                &format!("{} is not in (0, 1e5] m/s^3", self.slider_jerk_m_s3),
            ));
        }
        positive("cueing.mpc.slack_weight", self.slack_weight, false)?;
        if !(1..=1000).contains(&self.max_iterations) {
            return Err(invalid(
                "cueing.mpc.max_iterations",
                &format!("{} is not in 1..=1000", self.max_iterations),
            ));
        }
        if !(self.time_budget_s.is_finite()
            && self.time_budget_s > 0.0
            && self.time_budget_s <= 1.0)
        {
            return Err(invalid(
                "cueing.mpc.time_budget_s",
                &format!("{} is not in (0, 1] s", self.time_budget_s),
            ));
        }
        positive("cueing.mpc.fallback_rad_s", self.fallback_rad_s, false)
    }
}
