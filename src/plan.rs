//! The planner: a motion source sampled at the control period, turned into planned slider
//! positions, rates and accelerations by the inverse kinematics.
//!
//! Sample k is the plan for time `k T`. Every planned pose is checked against the stroke and gap
//! limits and for links that pass through each other before a run starts, so an infeasible scenario fails up front and names the time and
//! the axis.

use nalgebra::Vector3;

use crate::kinematics::interference::check_links;
use crate::kinematics::{inverse, slider_rates_and_accels, KinematicsError, Pose, SliderVector};
use crate::loads::CockpitMotion;
use crate::motion::MotionSource;
use crate::platform::{Platform, AXES};

/// Errors of planning.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    /// A planned pose is infeasible.
    #[error("planned pose at t = {t_s:.3} s")]
    Pose {
        /// The time (s).
        t_s: f64,
        /// Why.
        source: KinematicsError,
    },
    /// The period or duration is unusable.
    #[error("invalid plan: {0}")]
    Invalid(String),
}

/// The planned trajectory, sampled at the control period.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    period_s: f64,
    revision: u64,
    motions: Vec<CockpitMotion>,
    sliders_m: [Vec<f64>; AXES],
    rates_m_s: [Vec<f64>; AXES],
    accels_m_s2: [Vec<f64>; AXES],
}

impl Plan {
    /// Samples `source` over `[0, duration_s]` at `period_s`.
    pub fn build(
        platform: &Platform,
        source: &dyn MotionSource,
        period_s: f64,
        duration_s: f64,
    ) -> Result<Self, PlanError> {
        if !(period_s > 0.0 && period_s.is_finite()) {
            return Err(PlanError::Invalid(format!(
                "control period {period_s} s must be > 0"
            )));
        }
        if !(duration_s > 0.0 && duration_s.is_finite()) {
            return Err(PlanError::Invalid(format!(
                "duration {duration_s} s must be > 0"
            )));
        }
        let n = (duration_s / period_s + 1e-9).floor() as usize + 1;
        let mut plan = Self::empty(period_s, n);
        for k in 0..n {
            plan.push(platform, source.sample(k as f64 * period_s))?;
        }
        Ok(plan)
    }

    /// A plan of one sample, `first`, to be extended by [`Self::push`] as the motion arrives
    /// (a live run).
    pub fn starting_at(
        platform: &Platform,
        first: CockpitMotion,
        period_s: f64,
    ) -> Result<Self, PlanError> {
        if !(period_s > 0.0 && period_s.is_finite()) {
            return Err(PlanError::Invalid(format!(
                "control period {period_s} s must be > 0"
            )));
        }
        let mut plan = Self::empty(period_s, 1);
        plan.push(platform, first)?;
        Ok(plan)
    }

    fn empty(period_s: f64, capacity: usize) -> Self {
        let column = || Vec::with_capacity(capacity);
        Self {
            period_s,
            revision: 0,
            motions: Vec::with_capacity(capacity),
            sliders_m: std::array::from_fn(|_| column()),
            rates_m_s: std::array::from_fn(|_| column()),
            accels_m_s2: std::array::from_fn(|_| column()),
        }
    }

    /// Appends `m` as the sample after the last, checked as [`Self::build`] checks every
    /// sample; an infeasible pose leaves the plan as it was.
    pub fn push(&mut self, platform: &Platform, m: CockpitMotion) -> Result<(), PlanError> {
        let t_s = self.motions.len() as f64 * self.period_s;
        let ik = inverse(platform, &m.pose)
            .and_then(|ik| check_links(platform, &ik).map(|()| ik))
            .map_err(|source| PlanError::Pose { t_s, source })?;
        let (rates, accels) = slider_rates_and_accels(
            platform,
            &ik,
            &m.velocity_base,
            &m.omega_base,
            &m.accel_base,
            &m.alpha_base,
        );
        for i in 0..AXES {
            self.sliders_m[i].push(ik.sliders_m[i]);
            self.rates_m_s[i].push(rates[i]);
            self.accels_m_s2[i].push(accels[i]);
        }
        self.motions.push(m);
        self.revision += 1;
        Ok(())
    }

    /// Drops the samples from `len` on (keeping at least one): a live run replaces its
    /// extrapolated tail with what arrived.
    pub fn truncate(&mut self, len: usize) {
        let len = len.max(1);
        if len >= self.motions.len() {
            return;
        }
        self.motions.truncate(len);
        for i in 0..AXES {
            self.sliders_m[i].truncate(len);
            self.rates_m_s[i].truncate(len);
            self.accels_m_s2[i].truncate(len);
        }
        self.revision += 1;
    }

    /// Counts every change to the samples, so that what was fitted to them (the cam profiles)
    /// knows when to fit again.
    pub fn revision(&self) -> u64 {
        self.revision
    }

    /// The control period (s).
    pub fn period_s(&self) -> f64 {
        self.period_s
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.motions.len()
    }

    /// Whether the plan has no samples (never, once built).
    pub fn is_empty(&self) -> bool {
        self.motions.is_empty()
    }

    /// The time of the last sample (s).
    pub fn end_s(&self) -> f64 {
        (self.len() - 1) as f64 * self.period_s
    }

    /// The planned cockpit motion at sample k.
    pub fn motion(&self, k: usize) -> &CockpitMotion {
        &self.motions[k.min(self.len() - 1)]
    }

    /// The planned positions of axis `i` at every sample (m): the cam table.
    pub fn axis_positions_m(&self, i: usize) -> &[f64] {
        &self.sliders_m[i]
    }

    /// The planned accelerations of axis `i` at every sample (m/s^2).
    pub fn axis_accels_m_s2(&self, i: usize) -> &[f64] {
        &self.accels_m_s2[i]
    }

    /// The planned slider positions at sample k (m).
    pub fn sliders_at(&self, k: usize) -> SliderVector {
        let k = k.min(self.len() - 1);
        SliderVector::from_fn(|i, _| self.sliders_m[i][k])
    }

    /// Sample index and fraction for time `t_s`, clamped to the plan.
    fn locate(&self, t_s: f64) -> (usize, f64) {
        let x = (t_s / self.period_s).clamp(0.0, (self.len() - 1) as f64);
        let k = (x.floor() as usize).min(self.len().saturating_sub(2));
        (k, x - k as f64)
    }

    /// Axis `i`'s planned position, rate and acceleration at time `t_s`, interpolated linearly.
    pub fn axis_at(&self, i: usize, t_s: f64) -> (f64, f64, f64) {
        if self.len() == 1 {
            return (
                self.sliders_m[i][0],
                self.rates_m_s[i][0],
                self.accels_m_s2[i][0],
            );
        }
        let (k, f) = self.locate(t_s);
        let lerp = |v: &[f64]| v[k] + (v[k + 1] - v[k]) * f;
        (
            lerp(&self.sliders_m[i]),
            lerp(&self.rates_m_s[i]),
            lerp(&self.accels_m_s2[i]),
        )
    }

    /// The planned cockpit motion at time `t_s`, interpolated linearly between samples.
    pub fn motion_at(&self, t_s: f64) -> CockpitMotion {
        if self.len() == 1 {
            return self.motions[0];
        }
        let (k, f) = self.locate(t_s);
        let (a, b) = (&self.motions[k], &self.motions[k + 1]);
        let v = |x: &Vector3<f64>, y: &Vector3<f64>| x + (y - x) * f;
        let pa = a.pose.to_array();
        let pb = b.pose.to_array();
        CockpitMotion {
            pose: Pose::from_array(std::array::from_fn(|c| pa[c] + (pb[c] - pa[c]) * f)),
            velocity_base: v(&a.velocity_base, &b.velocity_base),
            omega_base: v(&a.omega_base, &b.omega_base),
            accel_base: v(&a.accel_base, &b.accel_base),
            alpha_base: v(&a.alpha_base, &b.alpha_base),
        }
    }
}

/// A plan shared by the loop that extends it and the controller that follows it: read by the
/// controller every cycle, written only between cycles (a live run's feed), so a lock is never
/// contended.
#[derive(Debug, Clone)]
pub struct SharedPlan(std::sync::Arc<std::sync::RwLock<Plan>>);

impl SharedPlan {
    /// Shares `plan`.
    pub fn new(plan: Plan) -> Self {
        Self(std::sync::Arc::new(std::sync::RwLock::new(plan)))
    }

    /// The plan, to read. A writer that panicked cannot have left a sample half-pushed (the
    /// columns are pushed after every check), so a poisoned lock is read as it is.
    pub fn read(&self) -> std::sync::RwLockReadGuard<'_, Plan> {
        self.0.read().unwrap_or_else(|e| e.into_inner())
    }

    /// The plan, to extend.
    pub fn write(&self) -> std::sync::RwLockWriteGuard<'_, Plan> {
        self.0.write().unwrap_or_else(|e| e.into_inner())
    }
}
