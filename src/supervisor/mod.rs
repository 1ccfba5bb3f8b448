//! The safety supervisor, between the controller and every backend.
//!
//! [`Supervised`] wraps any [`ServoBackend`](crate::backend::ServoBackend) and is itself one, so
//! the model plant, the rapier plant, the emulated drives and the EtherCAT drives all get the
//! same protection without the controller knowing:
//!
//! - every cycle, before a setpoint leaves, [`Limits::check_commands`] checks it: a finite value,
//!   inside the stroke less a margin (the limit switches), the slider gap of each guideway, the
//!   setpoint velocity and acceleration (first and second differences over the period), and the
//!   following error (the last setpoint minus the measured position). A breach sends *nothing*
//!   of the offending setpoint: all axes are stopped together (the backend's quick stop, CiA 402
//!   quick stop on hardware), the [`Trip`] is recorded and the run ends with a fault.
//! - measured states are checked too: finite values, limit switches, drive faults;
//! - a watchdog counts missed cycle deadlines and stale feedback frames; too many in a row trip;
//! - soft start: from the measured pose, a straight line in slider space (so stroke and gap,
//!   both convex, hold along it) under the soft-start velocity and acceleration, before the
//!   controller takes over; at the end (or on the run's stop flag) a controlled stop of all axes
//!   together, then the same kind of ramp to the park position.
//!
//! Limits come from the URDF where it has them (strokes, velocity ratings, the gap from the
//! platform settings) and from `[supervisor]` in assets/sp120.toml otherwise.

mod ramp;
mod supervised;

use serde::{Deserialize, Serialize};

pub use ramp::Ramp;
pub use supervised::{Peak, Supervised, SupervisorPeaks, SupervisorReport, WatchdogCounts};

use crate::axis::{AxisCommands, AxisStates};
use crate::platform::{Platform, AXES};
use crate::settings::{positive, InvalidSetting};

/// The `[supervisor]` section of the config.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SupervisorSettings {
    /// Setpoints must stay this far inside the URDF stroke, before the limit switches (m).
    pub stroke_margin_m: f64,
    /// The setpoint velocity limit as a fraction of each axis's URDF velocity rating.
    pub velocity_fraction: f64,
    /// The setpoint acceleration limit (m/s^2).
    pub max_acceleration_m_s2: f64,
    /// The largest allowed |last setpoint - measured position| (m).
    pub following_error_m: f64,
    /// Soft start and park speed as a fraction of the velocity limit.
    pub soft_start_velocity_fraction: f64,
    /// Soft start, controlled stop and park acceleration (m/s^2).
    pub soft_start_acceleration_m_s2: f64,
    /// Soft start ends when every axis is this close to its target (m).
    pub settle_tolerance_m: f64,
    /// ... and fails if that takes longer than this after the ramp (s).
    pub settle_timeout_s: f64,
    /// Park at the end of a run: "home" (the URDF's assembled pose) or "stay".
    pub park: ParkPosition,
    /// Trip after this many consecutive cycles with a missed deadline or stale feedback.
    pub watchdog_max_consecutive: usize,
}

/// Where the axes go at the end of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ParkPosition {
    /// The URDF's assembled (home) pose.
    Home,
    /// Where the controlled stop left them.
    Stay,
}

impl SupervisorSettings {
    /// Range checks, naming the key.
    pub fn validate(&self) -> Result<(), InvalidSetting> {
        positive("supervisor.stroke_margin_m", self.stroke_margin_m, true)?;
        positive(
            "supervisor.velocity_fraction",
            self.velocity_fraction,
            false,
        )?;
        if self.velocity_fraction > 1.0 {
            return Err(crate::settings::invalid(
                "supervisor.velocity_fraction",
                "must be at most 1: the supervisor may not allow more than each axis's URDF velocity rating",
            ));
        }
        positive(
            "supervisor.max_acceleration_m_s2",
            self.max_acceleration_m_s2,
            false,
        )?;
        positive(
            "supervisor.following_error_m",
            self.following_error_m,
            false,
        )?;
        positive(
            "supervisor.soft_start_velocity_fraction",
            self.soft_start_velocity_fraction,
            false,
        )?;
        if self.soft_start_velocity_fraction > 1.0 {
            return Err(crate::settings::invalid(
                "supervisor.soft_start_velocity_fraction",
                "must be at most 1 (the velocity limit)",
            ));
        }
        positive(
            "supervisor.soft_start_acceleration_m_s2",
            self.soft_start_acceleration_m_s2,
            false,
        )?;
        if self.soft_start_acceleration_m_s2 > self.max_acceleration_m_s2 {
            return Err(crate::settings::invalid(
                "supervisor.soft_start_acceleration_m_s2",
                "must not exceed supervisor.max_acceleration_m_s2",
            ));
        }
        positive(
            "supervisor.settle_tolerance_m",
            self.settle_tolerance_m,
            false,
        )?;
        positive("supervisor.settle_timeout_s", self.settle_timeout_s, false)?;
        if self.watchdog_max_consecutive == 0 {
            return Err(crate::settings::invalid(
                "supervisor.watchdog_max_consecutive",
                "must be at least 1",
            ));
        }
        Ok(())
    }
}

/// What tripped the supervisor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum TripKind {
    /// A non-finite setpoint or measurement.
    NonFinite,
    /// A setpoint outside the stroke less the margin.
    Stroke,
    /// A slider at a limit switch.
    LimitSwitch,
    /// Two sliders of one guideway closer than the minimum gap.
    Gap,
    /// A setpoint step faster than the velocity limit.
    Velocity,
    /// A setpoint step change above the acceleration limit.
    Acceleration,
    /// The measured position too far from the last setpoint.
    FollowingError,
    /// A drive reported a fault.
    DriveFault,
    /// Too many consecutive late or stale cycles.
    Watchdog,
    /// The soft start did not settle in time.
    SoftStart,
}

/// A recorded breach.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Trip {
    /// What was breached.
    pub kind: TripKind,
    /// The axis (1-based), where one axis is to blame.
    pub axis: Option<usize>,
    /// The supervised cycle (writes so far, soft start included).
    pub cycle: u64,
    /// A readable account with the numbers.
    pub reason: String,
}

/// The limits of every axis, derived from the platform and the settings.
#[derive(Debug, Clone, PartialEq)]
pub struct Limits {
    /// Allowed setpoint range `[lower, upper]` of each axis (m): stroke less margin.
    pub position_m: [[f64; 2]; AXES],
    /// Setpoint velocity limit of each axis (m/s).
    pub velocity_m_s: [f64; AXES],
    /// Setpoint acceleration limit (m/s^2).
    pub acceleration_m_s2: f64,
    /// Following-error window (m).
    pub following_error_m: f64,
    /// Slider pairs `(lower, upper)` of one guideway and their minimum gap (m).
    pub gap_pairs: Vec<(usize, usize)>,
    /// The minimum gap (m).
    pub min_gap_m: f64,
    /// The control period (s).
    pub period_s: f64,
}

/// A breach found by a check, before it becomes a [`Trip`].
#[derive(Debug, Clone, PartialEq)]
pub struct Breach {
    /// What.
    pub kind: TripKind,
    /// The axis (1-based), if one.
    pub axis: Option<usize>,
    /// Why, with numbers.
    pub reason: String,
}

impl Limits {
    /// The limits of `platform` under `settings` at control period `period_s`.
    pub fn new(
        platform: &Platform,
        settings: &SupervisorSettings,
        period_s: f64,
    ) -> Result<Self, InvalidSetting> {
        let m = settings.stroke_margin_m;
        let mut position_m = [[0.0; 2]; AXES];
        for (i, s) in platform.sliders.iter().enumerate() {
            let [lo, hi] = s.stroke_m;
            if hi - lo <= 2.0 * m {
                return Err(crate::settings::invalid(
                    "supervisor.stroke_margin_m",
                    &format!(
                        "{m} m leaves nothing of axis {}'s stroke [{lo}, {hi}] m",
                        i + 1
                    ),
                ));
            }
            position_m[i] = [lo + m, hi - m];
        }
        Ok(Self {
            position_m,
            velocity_m_s: std::array::from_fn(|i| {
                platform.sliders[i].velocity_rating_m_s * settings.velocity_fraction
            }),
            acceleration_m_s2: settings.max_acceleration_m_s2,
            following_error_m: settings.following_error_m,
            gap_pairs: platform.gap_pairs.clone(),
            min_gap_m: platform.min_slider_gap_m,
            period_s,
        })
    }

    /// Checks positions alone: finite, in range, gaps kept.
    pub fn check_positions(&self, p: &[f64; AXES]) -> Result<(), Breach> {
        for (i, x) in p.iter().enumerate() {
            if !x.is_finite() {
                return Err(breach(
                    TripKind::NonFinite,
                    i,
                    format!("setpoint {x} is not finite"),
                ));
            }
            let [lo, hi] = self.position_m[i];
            if *x < lo || *x > hi {
                return Err(breach(
                    TripKind::Stroke,
                    i,
                    format!("setpoint {x:.6} m outside [{lo:.6}, {hi:.6}] m (stroke less margin)"),
                ));
            }
        }
        for &(l, u) in &self.gap_pairs {
            let gap = p[u] - p[l];
            if gap < self.min_gap_m {
                return Err(breach(
                    TripKind::Gap,
                    u,
                    format!(
                        "setpoints of axes {} and {} are {gap:.6} m apart, below the minimum gap {} m",
                        l + 1,
                        u + 1,
                        self.min_gap_m
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Checks the next setpoints against the two sent before them (`prev`, `prev2`, oldest
    /// last): positions, then velocity `(c - prev) / T` and acceleration
    /// `(c - 2 prev + prev2) / T^2`. Every value, feed-forwards included, must be finite.
    pub fn check_commands(
        &self,
        c: &AxisCommands,
        prev: &[f64; AXES],
        prev2: &[f64; AXES],
    ) -> Result<(), Breach> {
        for (i, a) in c.iter().enumerate() {
            if !(a.position_m.is_finite() && a.velocity_m_s.is_finite() && a.force_n.is_finite()) {
                return Err(breach(
                    TripKind::NonFinite,
                    i,
                    format!("setpoint {a:?} is not finite"),
                ));
            }
        }
        let p: [f64; AXES] = std::array::from_fn(|i| c[i].position_m);
        self.check_positions(&p)?;
        let t = self.period_s;
        for i in 0..AXES {
            let v = (p[i] - prev[i]) / t;
            if v.abs() > self.velocity_m_s[i] * (1.0 + 1e-9) {
                return Err(breach(
                    TripKind::Velocity,
                    i,
                    format!(
                        "setpoint step {:.6} m in {t} s is {v:.4} m/s, above {:.4} m/s",
                        p[i] - prev[i],
                        self.velocity_m_s[i]
                    ),
                ));
            }
            let a = (p[i] - 2.0 * prev[i] + prev2[i]) / (t * t);
            if a.abs() > self.acceleration_m_s2 * (1.0 + 1e-9) {
                return Err(breach(
                    TripKind::Acceleration,
                    i,
                    format!(
                        "setpoint acceleration {a:.3} m/s^2 above {} m/s^2",
                        self.acceleration_m_s2
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Checks measured states: finite, no limit switch, no drive fault, and the following error
    /// against `last` (the setpoints sent for this cycle), when given.
    pub fn check_states(&self, s: &AxisStates, last: Option<&[f64; AXES]>) -> Result<(), Breach> {
        for (i, a) in s.iter().enumerate() {
            if !(a.position_m.is_finite() && a.velocity_m_s.is_finite() && a.force_n.is_finite()) {
                return Err(breach(
                    TripKind::NonFinite,
                    i,
                    format!("measured state {a:?} is not finite"),
                ));
            }
            if a.flags.fault {
                return Err(breach(
                    TripKind::DriveFault,
                    i,
                    "the drive reports a fault".into(),
                ));
            }
            if a.flags.at_limit {
                return Err(breach(
                    TripKind::LimitSwitch,
                    i,
                    format!("at a limit switch (position {:.6} m)", a.position_m),
                ));
            }
            if let Some(last) = last {
                let e = last[i] - a.position_m;
                if e.abs() > self.following_error_m {
                    return Err(breach(
                        TripKind::FollowingError,
                        i,
                        format!(
                            "following error {e:.6} m (setpoint {:.6}, measured {:.6}) outside +/- {} m",
                            last[i], a.position_m, self.following_error_m
                        ),
                    ));
                }
            }
        }
        Ok(())
    }
}

fn breach(kind: TripKind, axis: usize, reason: String) -> Breach {
    Breach {
        kind,
        axis: Some(axis + 1),
        reason,
    }
}
