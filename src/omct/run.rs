//! Running the tests: one live run per test and frequency, fed by a sinusoidal aircraft, on
//! all cores; the rows in test-major order whatever the threads did.

use std::sync::atomic::AtomicBool;

use super::{OmctPoint, OmctTest, Output};
use crate::config::Config;
use crate::controller::ControllerKind;
use crate::cueing::Gate;
use crate::live::cues::delivered;
use crate::live::source::{AircraftSource, Poll, SourceError};
use crate::platform::Platform;
use crate::scenario::BackendChoice;
use crate::session::{live_from, LiveOptions, SessionError};
use crate::settings::{check_frequency, FrequencyError, FrequencyUnit, InvalidSetting};
use crate::signal::sine_fit::fit;

/// Errors of an OMCT.
#[derive(Debug, thiserror::Error)]
pub enum OmctError {
    /// A run failed.
    #[error("OMCT {test} at {omega_rad_s} rad/s")]
    Run {
        /// The test.
        test: &'static str,
        /// The frequency.
        omega_rad_s: f64,
        /// Why.
        source: Box<SessionError>,
    },
    /// A run delivered too little to fit.
    #[error("OMCT {test} at {omega_rad_s} rad/s: the run gave too few cycles to fit")]
    Short {
        /// The test.
        test: &'static str,
        /// The frequency.
        omega_rad_s: f64,
    },
    /// A frequency the control loop cannot carry.
    #[error(transparent)]
    Frequency(#[from] FrequencyError),
    /// A frequency whose run would take more cycles than `run.max_cycles`.
    #[error("OMCT at {omega_rad_s} rad/s")]
    Cycles {
        /// The frequency.
        omega_rad_s: f64,
        /// The bound it passes.
        #[source]
        source: InvalidSetting,
    },
}

/// What to run.
#[derive(Debug, Clone)]
pub struct OmctOptions {
    /// The tests.
    pub tests: Vec<OmctTest>,
    /// The frequencies (rad/s).
    pub frequencies_rad_s: Vec<f64>,
    /// The controller (default: the config's).
    pub controller: Option<ControllerKind>,
    /// The backend.
    pub backend: BackendChoice,
    /// Threads.
    pub jobs: usize,
}

/// One finished run, as its fit saw it: what a progress bar counts and a recording logs.
#[derive(Debug, Clone, Copy)]
pub struct OmctRun<'a> {
    /// The run's place in test-major order.
    pub index: usize,
    /// The estimate.
    pub point: &'a OmctPoint,
    /// The measured window: time (s), input, output (the differencing not divided out) and
    /// the fitted sinusoid of the output.
    pub samples: &'a [[f64; 4]],
}

/// The aircraft of one test: its state at each cycle's time, until `end_s`.
struct Sine {
    test: OmctTest,
    w: f64,
    period_s: f64,
    end_s: f64,
    next: usize,
}

impl AircraftSource for Sine {
    fn poll(&mut self, cycle_s: f64, gate: &mut Gate) -> Result<Poll, SourceError> {
        let mut latest = None;
        loop {
            let t = self.next as f64 * self.period_s;
            if t > cycle_s + 1e-9 || t > self.end_s {
                break;
            }
            latest = gate.state(self.test.aircraft_state(self.w, t)).or(latest);
            self.next += 1;
        }
        Ok(Poll {
            latest,
            now_s: cycle_s,
        })
    }

    fn finished(&self) -> bool {
        self.next as f64 * self.period_s > self.end_s
    }

    fn describe(&self) -> String {
        format!("OMCT {} at {} rad/s", self.test.name(), self.w)
    }
}

/// How long a run settles before it is measured (s): ten of the washout's slowest time
/// constants, so that the start's transient has decayed below the smallest gains measured.
/// The MPC has no filters of its own; the slowest dynamics its cost weighs (the canal's
/// adaptation aside, which the held reference cancels) are the otolith's long time constant,
/// so ten of those.
pub fn settle_s(config: &Config) -> f64 {
    let c = &config.cueing;
    if c.kind == crate::cueing::CueingKind::Mpc {
        return 10.0 * config.perception.otolith_tau_l_s;
    }
    let mut slowest = c
        .translation_hp_rad_s
        .min(c.rotation_hp_rad_s)
        .min(c.tilt_lp_rad_s);
    if c.translation_hp_break_rad_s > 0.0 {
        slowest = slowest.min(c.translation_hp_break_rad_s);
    }
    10.0 / slowest
}

/// How long a run at `w` measures (s): whole periods, at least two and at least 10 s.
pub fn measure_s(w: f64) -> f64 {
    let period = std::f64::consts::TAU / w;
    (10.0 / period).ceil().max(2.0) * period
}

/// Runs `options` on `config` and `platform`; `done` is called after each run, from the
/// thread that ran it (a progress bar, a recording).
pub fn run_omct(
    config: &Config,
    platform: &Platform,
    options: &OmctOptions,
    done: &(dyn Fn(OmctRun<'_>) + Sync),
    stop: &AtomicBool,
) -> Result<Vec<OmctPoint>, OmctError> {
    check_cases(config, options)?;
    let cases: Vec<(usize, OmctTest, f64)> = options
        .tests
        .iter()
        .flat_map(|&t| options.frequencies_rad_s.iter().map(move |&w| (t, w)))
        .enumerate()
        .map(|(i, (t, w))| (i, t, w))
        .collect();
    crate::par::map_ordered(&cases, options.jobs, |&(index, test, w)| {
        let (point, samples) = one(config, platform, options, test, w, stop)?;
        done(OmctRun {
            index,
            point: &point,
            samples: &samples,
        });
        Ok(point)
    })
    .into_iter()
    .collect()
}

/// Refuses, before any run, a frequency past the control Nyquist or one whose run (settling
/// and measuring) needs more cycles than `run.max_cycles`: the live feed would otherwise end
/// the run early and the fit see a cut window, or the settling alone outlast the bound.
fn check_cases(config: &Config, options: &OmctOptions) -> Result<(), OmctError> {
    let period = config.run.control_period_s;
    for &w in &options.frequencies_rad_s {
        check_frequency("OMCT frequency", w, FrequencyUnit::RadPerS, period)?;
        config
            .run
            .check_cycles(run_s(config, w), "the settling and measuring")
            .map_err(|source| OmctError::Cycles {
                omega_rad_s: w,
                source,
            })?;
    }
    Ok(())
}

/// How long a run at `w` lasts (s): the settling, then the measured window.
fn run_s(config: &Config, w: f64) -> f64 {
    settle_s(config) + measure_s(w)
}

fn one(
    config: &Config,
    platform: &Platform,
    options: &OmctOptions,
    test: OmctTest,
    w: f64,
    stop: &AtomicBool,
) -> Result<(OmctPoint, Vec<[f64; 4]>), OmctError> {
    let period = config.run.control_period_s;
    let settle = settle_s(config);
    let end = run_s(config, w);
    let mut config = config.clone();
    config.run.duration_s = end;
    config.run.name = format!("omct {} {w}", test.name());
    let source = Sine {
        test,
        w,
        period_s: period,
        end_s: end + 1.0,
        next: 0,
    };
    let live = LiveOptions {
        controller: options.controller,
        backend: options.backend.clone(),
        realtime: false,
    };
    let err = |e: SessionError| OmctError::Run {
        test: test.name(),
        omega_rad_s: w,
        source: Box::new(e),
    };
    let out = live_from(
        config.clone(),
        platform.clone(),
        Box::new(source),
        &live,
        None,
        &mut crate::run::NoObserver,
        &mut |_| {},
        stop,
    )
    .map_err(err)?;
    out.report.map_err(err)?;
    let poses = &out.delivered;
    let home = platform.cockpit.home.to_array();
    let got = delivered(poses, period);
    // Cycle k is time k T; `got[j]` is cycle j + 1.
    let first = (settle / period).ceil() as usize;
    let mut u = Vec::new();
    let mut y = Vec::new();
    for k in first.max(1)..poses.len().saturating_sub(1) {
        let t = k as f64 * period;
        let (f, rate) = got[k - 1];
        let value = match test.output() {
            Output::Rate(a) => rate[a],
            Output::Force(a) => f[a],
            Output::Angle(a) => poses[k].to_array()[3 + a] - home[3 + a],
        };
        u.push((t, test.input_at(w, t)));
        y.push((t, value));
    }
    let short = || OmctError::Short {
        test: test.name(),
        omega_rad_s: w,
    };
    let (fu, fy) = (fit(w, &u).ok_or_else(short)?, fit(w, &y).ok_or_else(short)?);
    // The central differences that turn poses into rates and specific forces have a known
    // response of their own at w (under 0.5 % at 15.85 rad/s and 100 Hz): divided out, so the
    // gain is the chain's.
    let differencing = match test.output() {
        Output::Rate(_) => crate::live::cues::rate_difference_gain(w, period),
        Output::Force(_) => crate::live::cues::acceleration_difference_gain(w, period),
        Output::Angle(_) => 1.0,
    };
    let h = fy.amplitude / fu.amplitude / differencing;
    let point = OmctPoint {
        test,
        omega_rad_s: w,
        amplitude: test.amplitude(w),
        gain: h.norm(),
        phase_deg: h.arg().to_degrees(),
        residual: fy.residual,
    };
    let samples = u
        .iter()
        .zip(&y)
        .map(|(&(t, input), &(_, output))| {
            let fitted = (fy.amplitude * nalgebra::Complex::from_polar(1.0, w * t)).im + fy.offset;
            [t, input, output, fitted]
        })
        .collect();
    Ok((point, samples))
}
