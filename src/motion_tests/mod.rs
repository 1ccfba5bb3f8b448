//! Motion-system tests in the style of FAA 14 CFR Part 60 (Appendices A and C) and AGARD-AR-144,
//! on the platform itself (the cueing bypassed): planned poses in, the actual cockpit and
//! sliders out, through the planner, the controller, the supervisor and a backend.
//!
//! - **Frequency response** of each degree of freedom: amplitude ratio and phase of the actual
//!   pose against the planned one, by the least-squares fit of [`crate::signal::sine_fit`]. The
//!   amplitude keeps the planned acceleration under 5 m/s^2 (1 cm, 1 deg at low frequency).
//! - **Turn-around bump**: a slow surge sinusoid (0.1 Hz, 5 cm); the largest |actual - planned|
//!   acceleration of G within 0.25 s of each reversal, where an ECAM's time index is at its
//!   weakest (the master's velocity crosses zero), for every controller.
//! - **Leg balance**: a pure heave (0.5 Hz, 2 cm); the spread of the six sliders' amplitude
//!   (per cent of their mean) and phase (deg) from each one's fit.
//! - **Repeatability**: the same 1 Hz surge twice; the largest difference of G's actual
//!   acceleration between the runs, against the +/-0.05 g of Part 60. A deterministic simulator
//!   repeats exactly; the test is for hardware.
//! - **Transport delay**: an acceleration step (0.5 m/s^2 of heave for 0.2 s, then braked); the
//!   time from the plan leaving its start by 0.1 mm to the platform doing so, against the
//!   100 ms of a Level C/D helicopter device (Part 60 Appendix C, Table C2A).

use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use nalgebra::Vector6;
use serde::{Deserialize, Serialize};

pub mod baseline;
pub mod plots;
mod procedures;
pub mod record;
pub mod table;

pub use plots::plots;

use crate::config::Config;
use crate::controller::ControllerKind;
use crate::loads::CockpitMotion;
use crate::motion::sinusoid::{
    euler_motion, PoseAxis, Sinusoid, SinusoidComponent, SinusoidSettings,
};
use crate::motion::MotionSource;
use crate::plan::Plan;
use crate::platform::{Platform, AXES};
use crate::run::{CycleFrame, ObserverError, RunObserver};
use crate::scenario::{BackendChoice, Scenario};
use crate::session::{self, RunRequest, SessionError, Supervision};
use crate::settings::{check_frequency, FrequencyError, FrequencyUnit, InvalidSetting};
use crate::signal::sine_fit::fit;

/// Errors of the motion tests.
#[derive(Debug, thiserror::Error)]
pub enum MotionTestError {
    /// A run failed (a trip is an error here: a qualification input must run).
    #[error("motion test {test}")]
    Run {
        /// Which test.
        test: String,
        /// Why.
        source: Box<SessionError>,
    },
    /// A run gave too little to evaluate.
    #[error("motion test {0}: the run gave too few cycles")]
    Short(String),
    /// A frequency the control loop cannot carry.
    #[error(transparent)]
    Frequency(#[from] FrequencyError),
    /// A run that would take more cycles than `run.max_cycles`.
    #[error("motion test {test}")]
    Cycles {
        /// Which test.
        test: String,
        /// The bound it passes.
        #[source]
        source: InvalidSetting,
    },
}

/// What to run.
#[derive(Debug, Clone)]
pub struct MotionTestOptions {
    /// The controller of every test but the turn-around bump (default: the config's).
    pub controller: Option<ControllerKind>,
    /// The controllers of the turn-around bump.
    pub bump_controllers: Vec<ControllerKind>,
    /// The frequencies of the frequency response (Hz).
    pub frequencies_hz: Vec<f64>,
    /// The backend.
    pub backend: BackendChoice,
    /// Threads.
    pub jobs: usize,
}

/// The default frequencies of the frequency response (Hz).
pub const FREQUENCIES_HZ: [f64; 6] = [0.2, 0.5, 1.0, 2.0, 4.0, 8.0];

/// One degree of freedom at one frequency.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DofResponse {
    /// x, y, z, roll, pitch or yaw.
    pub dof: String,
    /// Frequency (Hz).
    pub frequency_hz: f64,
    /// The planned amplitude (m or rad).
    pub amplitude: f64,
    /// Actual over planned amplitude.
    pub amplitude_ratio: f64,
    /// Actual minus planned phase (deg).
    pub phase_deg: f64,
    /// The fit's residual on the actual pose.
    pub residual: f64,
}

/// The turn-around bump of one controller.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TurnAround {
    /// The controller.
    pub controller: String,
    /// The largest |actual - planned| acceleration of G near a reversal (m/s^2).
    pub bump_m_s2: f64,
    /// The same away from the reversals, for contrast (m/s^2).
    pub elsewhere_m_s2: f64,
    /// Time (s) and planned and actual x acceleration (m/s^2) around the worst reversal, for
    /// the plot.
    #[serde(skip)]
    pub trace: Vec<(f64, f64, f64)>,
}

/// Leg balance on a pure heave: each slider's response against its own plan (the sliders on
/// one guideway move in opposite senses, so their raw phases differ by 180 deg by design).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LegBalance {
    /// Largest - smallest of the sliders' measured over planned amplitude (% of 1).
    pub amplitude_spread_percent: f64,
    /// Largest - smallest of the sliders' measured minus planned phase (deg).
    pub phase_spread_deg: f64,
}

/// A measured figure against its limit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Limited {
    /// The figure.
    pub value: f64,
    /// Its limit, from the standard named in the module docs.
    pub limit: f64,
    /// Whether it is within the limit.
    pub pass: bool,
}

impl Limited {
    fn new(value: f64, limit: f64) -> Self {
        Self {
            value,
            limit,
            pass: value <= limit,
        }
    }
}

/// Everything the motion tests measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotionTestsReport {
    /// The controller (all but the turn-around).
    pub controller: String,
    /// Each degree of freedom at each frequency.
    pub frequency_response: Vec<DofResponse>,
    /// Each controller's turn-around bump.
    pub turn_around: Vec<TurnAround>,
    /// Leg balance.
    pub leg_balance: LegBalance,
    /// Repeatability: the largest acceleration difference between two runs (g), limit 0.05 g.
    pub repeatability_g: Limited,
    /// Transport delay (s), limit 0.1 s.
    pub transport_delay_s: Limited,
    /// Time (s), planned and actual heave offset (m) of the step, for the plot.
    #[serde(skip)]
    pub step_trace: Vec<(f64, f64, f64)>,
}

/// Per cycle: planned and actual pose, and the planned and measured sliders.
#[derive(Default)]
struct Trace {
    planned: Vec<[f64; 6]>,
    actual: Vec<[f64; 6]>,
    sliders: Vec<[f64; AXES]>,
    planned_sliders: Vec<[f64; AXES]>,
}

impl RunObserver for Trace {
    fn on_cycle(&mut self, f: &CycleFrame<'_>) -> Result<(), ObserverError> {
        self.planned.push(f.planned.to_array());
        self.actual.push(f.actual.to_array());
        self.sliders
            .push(std::array::from_fn(|i| f.states[i].position_m));
        self.planned_sliders.push(*f.planned_sliders_m);
        Ok(())
    }
}

/// A planned motion run through the chain.
fn run(
    config: &Config,
    platform: &Arc<Platform>,
    source: &dyn MotionSource,
    controller: ControllerKind,
    backend: &BackendChoice,
    test: &str,
    stop: &AtomicBool,
) -> Result<Trace, MotionTestError> {
    let err = |e: SessionError| MotionTestError::Run {
        test: test.into(),
        source: Box::new(e),
    };
    let t = config.run.control_period_s;
    config
        .run
        .check_cycles(source.duration_s(), "the planned motion")
        .map_err(|source| MotionTestError::Cycles {
            test: test.into(),
            source,
        })?;
    let plan = Plan::build(platform, source, t, source.duration_s())
        .map_err(|e| err(SessionError::Scenario(e.into())))?;
    let scenario =
        Scenario::with_plan(config.clone(), platform.clone(), plan).map_err(|e| err(e.into()))?;
    let request = RunRequest {
        controller,
        backend: backend.clone(),
        supervision: Supervision::On,
    };
    let mut trace = Trace::default();
    session::run(&scenario, &request, &mut trace, stop).map_err(err)?;
    if trace.actual.len() < 10 {
        return Err(MotionTestError::Short(test.into()));
    }
    Ok(trace)
}

fn sinusoid(
    platform: &Platform,
    axis: PoseAxis,
    amplitude: f64,
    hz: f64,
    seconds: f64,
) -> Sinusoid {
    let settings = SinusoidSettings {
        duration_s: seconds,
        ramp_s: 1.0,
        components: vec![SinusoidComponent {
            axis,
            amplitude,
            frequency_hz: hz,
            phase_rad: 0.0,
        }],
    };
    Sinusoid::new(platform.cockpit.home, settings)
        .unwrap_or_else(|_| unreachable!("finite, positive settings"))
}

/// An acceleration step on heave: `a` for `tau`, then `-a` for `tau` (a move of `a tau^2`),
/// starting at `t0`.
struct Step {
    home: [f64; 6],
    a: f64,
    t0: f64,
    tau: f64,
    end: f64,
}

impl MotionSource for Step {
    fn duration_s(&self) -> f64 {
        self.end
    }

    fn sample(&self, t: f64) -> CockpitMotion {
        let s = (t - self.t0).max(0.0);
        let (z, v, acc) = if s <= 0.0 {
            (0.0, 0.0, 0.0)
        } else if s < self.tau {
            (0.5 * self.a * s * s, self.a * s, self.a)
        } else if s < 2.0 * self.tau {
            let r = s - self.tau;
            let v0 = self.a * self.tau;
            (
                0.5 * self.a * self.tau * self.tau + v0 * r - 0.5 * self.a * r * r,
                v0 - self.a * r,
                -self.a,
            )
        } else {
            (self.a * self.tau * self.tau, 0.0, 0.0)
        };
        let mut x = Vector6::from(self.home);
        x[2] += z;
        let mut xd = Vector6::zeros();
        xd[2] = v;
        let mut xdd = Vector6::zeros();
        xdd[2] = acc;
        euler_motion(&x, &xd, &xdd)
    }
}

/// The degrees of freedom and their names.
pub(crate) const DOFS: [(PoseAxis, &str); 6] = [
    (PoseAxis::X, "x"),
    (PoseAxis::Y, "y"),
    (PoseAxis::Z, "z"),
    (PoseAxis::Roll, "roll"),
    (PoseAxis::Pitch, "pitch"),
    (PoseAxis::Yaw, "yaw"),
];

/// The second difference of column `c` of `rows` over `t^2`, at each inner row.
fn accel(rows: &[[f64; 6]], c: usize, t: f64) -> Vec<f64> {
    (1..rows.len().saturating_sub(1))
        .map(|k| (rows[k + 1][c] - 2.0 * rows[k][c] + rows[k - 1][c]) / (t * t))
        .collect()
}

/// How long a frequency-response run at `hz` settles and then measures (s): 3 s for the 1 s
/// ramp and its transient, then three periods and at least 2 s.
fn response_s(hz: f64) -> (f64, f64) {
    (3.0, (3.0 / hz).max(2.0))
}

/// Refuses, before any run, a frequency-response frequency past the control Nyquist, or one
/// whose run needs more cycles than `run.max_cycles` (its plan would be allocated whole).
fn check_frequencies(config: &Config, options: &MotionTestOptions) -> Result<(), MotionTestError> {
    for &hz in &options.frequencies_hz {
        let period = config.run.control_period_s;
        check_frequency("motion-test frequency", hz, FrequencyUnit::Hz, period)?;
        let (settle, measure) = response_s(hz);
        config
            .run
            .check_cycles(settle + measure, "the settling and measuring")
            .map_err(|source| MotionTestError::Cycles {
                test: format!("frequency response at {hz} Hz"),
                source,
            })?;
    }
    Ok(())
}

/// The frequency response: every degree of freedom at every frequency.
fn frequency_response(
    config: &Config,
    platform: &Arc<Platform>,
    options: &MotionTestOptions,
    kind: ControllerKind,
    stop: &AtomicBool,
) -> Result<Vec<DofResponse>, MotionTestError> {
    let t = config.run.control_period_s;
    let b = &options.backend;
    let cases: Vec<(usize, f64)> = (0..6)
        .flat_map(|d| options.frequencies_hz.iter().map(move |&f| (d, f)))
        .collect();
    crate::par::map_ordered(&cases, options.jobs, |&(d, hz)| {
        let (axis, name) = DOFS[d];
        let w = std::f64::consts::TAU * hz;
        let limit = if d < 3 { 0.01 } else { 1f64.to_radians() };
        let amplitude = limit.min(5.0 / (w * w));
        let (settle, measure) = response_s(hz);
        let src = sinusoid(platform, axis, amplitude, hz, settle + measure);
        let trace = run(
            config,
            platform,
            &src,
            kind,
            b,
            &format!("{name} at {hz} Hz"),
            stop,
        )?;
        let first = (settle / t).ceil() as usize;
        let series = |rows: &[[f64; 6]]| -> Vec<(f64, f64)> {
            rows.iter()
                .enumerate()
                .skip(first)
                .map(|(k, r)| (k as f64 * t, r[d]))
                .collect()
        };
        let short = || MotionTestError::Short(format!("{name} at {hz} Hz"));
        let p = fit(w, &series(&trace.planned)).ok_or_else(short)?;
        let a = fit(w, &series(&trace.actual)).ok_or_else(short)?;
        let h = a.amplitude / p.amplitude;
        Ok(DofResponse {
            dof: name.to_string(),
            frequency_hz: hz,
            amplitude,
            amplitude_ratio: h.norm(),
            phase_deg: h.arg().to_degrees(),
            residual: a.residual,
        })
    })
    .into_iter()
    .collect()
}

/// Runs the five tests.
pub fn run_motion_tests(
    config: &Config,
    platform: &Platform,
    options: &MotionTestOptions,
    stop: &AtomicBool,
) -> Result<MotionTestsReport, MotionTestError> {
    check_frequencies(config, options)?;
    let platform = Arc::new(platform.clone());
    let kind = match options.controller {
        Some(k) => k,
        None => config
            .controller
            .validate()
            .map_err(|e| MotionTestError::Run {
                test: "setup".into(),
                source: Box::new(SessionError::Scenario(
                    crate::config::ConfigError::from(e).into(),
                )),
            })?,
    };
    let responses = frequency_response(config, &platform, options, kind, stop)?;
    let bench = procedures::Bench {
        config,
        platform: &platform,
        backend: &options.backend,
        stop,
    };
    let turn_around = procedures::turn_around(&bench, &options.bump_controllers, options.jobs)?;
    let leg_balance = procedures::leg_balance(&bench, kind)?;
    let repeatability_g = procedures::repeatability(&bench, kind)?;
    let (delay, step_trace) = procedures::transport_delay(&bench, kind)?;
    Ok(MotionTestsReport {
        controller: kind.label(),
        frequency_response: responses,
        turn_around,
        leg_balance,
        repeatability_g,
        transport_delay_s: Limited::new(delay, 0.1),
        step_trace,
    })
}
