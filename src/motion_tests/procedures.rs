//! The four time-domain tests after the frequency response, one function each: the
//! turn-around bump (every controller), leg balance, repeatability and transport delay.

use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use super::{accel, run, sinusoid, LegBalance, Limited, MotionTestError, Step, Trace, TurnAround};
use crate::config::Config;
use crate::controller::ControllerKind;
use crate::motion::sinusoid::PoseAxis;
use crate::motion::MotionSource;
use crate::platform::{Platform, AXES};
use crate::scenario::BackendChoice;
use crate::signal::sine_fit::fit;

/// What every test runs on.
pub(super) struct Bench<'a> {
    pub(super) config: &'a Config,
    pub(super) platform: &'a Arc<Platform>,
    pub(super) backend: &'a BackendChoice,
    pub(super) stop: &'a AtomicBool,
}

impl Bench<'_> {
    fn run(
        &self,
        source: &dyn MotionSource,
        controller: ControllerKind,
        test: &str,
    ) -> Result<Trace, MotionTestError> {
        run(
            self.config,
            self.platform,
            source,
            controller,
            self.backend,
            test,
            self.stop,
        )
    }

    fn period_s(&self) -> f64 {
        self.config.run.control_period_s
    }
}

/// The surge acceleration's largest departure from the plan near the reversals of a 0.1 Hz,
/// 5 cm surge, against its largest elsewhere, per controller, with the trace around the worst.
pub(super) fn turn_around(
    bench: &Bench,
    controllers: &[ControllerKind],
    jobs: usize,
) -> Result<Vec<TurnAround>, MotionTestError> {
    let t = bench.period_s();
    let hz = 0.1;
    let turn = sinusoid(bench.platform, PoseAxis::X, 0.05, hz, 1.0 + 2.0 / hz);
    crate::par::map_ordered(controllers, jobs, |&k| {
        let trace = bench.run(&turn, k, &format!("turn-around ({})", k.label()))?;
        let (ap, aa) = (accel(&trace.planned, 0, t), accel(&trace.actual, 0, t));
        // Reversals of the planned velocity after the ramp: sin(w t) has its extremes at
        // t = (n + 1/2) / (2 f).
        let reversals: Vec<f64> = (0..)
            .map(|n| (n as f64 + 0.5) / (2.0 * hz))
            .take_while(|r| *r < turn.duration_s() - 0.5)
            .filter(|r| *r > 1.5)
            .collect();
        let (mut bump, mut elsewhere, mut worst_at) = (0.0f64, 0.0f64, 0.0);
        for (j, (p, a)) in ap.iter().zip(&aa).enumerate() {
            let tj = (j + 1) as f64 * t;
            if tj < 1.5 {
                continue;
            }
            let d = (a - p).abs();
            if reversals.iter().any(|r| (tj - r).abs() <= 0.25) {
                if d > bump {
                    bump = d;
                    worst_at = tj;
                }
            } else {
                elsewhere = elsewhere.max(d);
            }
        }
        let trace = ap
            .iter()
            .zip(&aa)
            .enumerate()
            .map(|(j, (p, a))| ((j + 1) as f64 * t, *p, *a))
            .filter(|(tj, _, _)| (tj - worst_at).abs() <= 1.0)
            .collect();
        Ok(TurnAround {
            controller: k.label(),
            bump_m_s2: bump,
            elsewhere_m_s2: elsewhere,
            trace,
        })
    })
    .into_iter()
    .collect()
}

/// The spread of the six sliders' amplitude ratios and phases on a 0.5 Hz, 2 cm heave, which
/// moves them all alike.
pub(super) fn leg_balance(
    bench: &Bench,
    kind: ControllerKind,
) -> Result<LegBalance, MotionTestError> {
    let t = bench.period_s();
    let hz = 0.5;
    let heave = sinusoid(bench.platform, PoseAxis::Z, 0.02, hz, 2.0 + 4.0 / hz);
    let trace = bench.run(&heave, kind, "leg balance")?;
    let w = std::f64::consts::TAU * hz;
    let first = (2.0 / t).ceil() as usize;
    let mut amps = Vec::new();
    let mut phases = Vec::new();
    for i in 0..AXES {
        let column = |rows: &[[f64; AXES]]| -> Vec<(f64, f64)> {
            rows.iter()
                .enumerate()
                .skip(first)
                .map(|(k, r)| (k as f64 * t, r[i]))
                .collect()
        };
        let short = || MotionTestError::Short("leg balance".into());
        let m = fit(w, &column(&trace.sliders)).ok_or_else(short)?;
        let p = fit(w, &column(&trace.planned_sliders)).ok_or_else(short)?;
        let h = m.amplitude / p.amplitude;
        amps.push(h.norm());
        phases.push(h.arg().to_degrees());
    }
    let spread = |v: &[f64]| {
        v.iter().copied().fold(f64::NEG_INFINITY, f64::max)
            - v.iter().copied().fold(f64::INFINITY, f64::min)
    };
    Ok(LegBalance {
        amplitude_spread_percent: 100.0 * spread(&amps),
        phase_spread_deg: spread(&phases),
    })
}

/// The largest difference of the surge acceleration between two runs of the same 1 Hz, 1 cm
/// surge (g), against 0.05 g.
pub(super) fn repeatability(
    bench: &Bench,
    kind: ControllerKind,
) -> Result<Limited, MotionTestError> {
    let t = bench.period_s();
    let surge = sinusoid(bench.platform, PoseAxis::X, 0.01, 1.0, 6.0);
    let one = bench.run(&surge, kind, "repeatability (1)")?;
    let two = bench.run(&surge, kind, "repeatability (2)")?;
    let (a1, a2) = (accel(&one.actual, 0, t), accel(&two.actual, 0, t));
    let worst = a1
        .iter()
        .zip(&a2)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    Ok(Limited::new(worst / crate::cueing::G, 0.05))
}

/// An acceleration step's trace: time (s), planned and actual heave from where each started
/// (m).
pub(super) type StepTrace = Vec<(f64, f64, f64)>;

/// The lag of the actual heave behind the planned one on an acceleration step, where each
/// first passes 0.1 mm (s; infinite if either never does), and the step's trace.
pub(super) fn transport_delay(
    bench: &Bench,
    kind: ControllerKind,
) -> Result<(f64, StepTrace), MotionTestError> {
    let t = bench.period_s();
    let step = Step {
        home: bench.platform.cockpit.home.to_array(),
        a: 0.5,
        t0: 1.0,
        tau: 0.2,
        end: 3.0,
    };
    let trace = bench.run(&step, kind, "transport delay")?;
    let z0p = trace.planned[0][2];
    let z0a = trace.actual[0][2];
    let threshold = 1e-4;
    // The crossing of the threshold, interpolated between the cycles either side of it.
    let first_past = |rows: &[[f64; 6]], z0: f64| {
        let k = rows.iter().position(|r| (r[2] - z0).abs() > threshold)?;
        let (a, b) = ((rows[k.max(1) - 1][2] - z0).abs(), (rows[k][2] - z0).abs());
        let frac = if b > a {
            (threshold - a) / (b - a)
        } else {
            1.0
        };
        Some((k as f64 - 1.0 + frac.clamp(0.0, 1.0)) * t)
    };
    let delay = match (
        first_past(&trace.planned, z0p),
        first_past(&trace.actual, z0a),
    ) {
        (Some(p), Some(a)) => a - p,
        _ => f64::INFINITY,
    };
    let step_trace = trace
        .planned
        .iter()
        .zip(&trace.actual)
        .enumerate()
        .map(|(k, (p, a))| (k as f64 * t, p[2] - z0p, a[2] - z0a))
        .collect();
    Ok((delay, step_trace))
}
