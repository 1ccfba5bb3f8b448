//! Ground acceleration → platform trajectory, as a shake-table operator
//! prepares a record.
//!
//! Per axis, in prototype (record) time:
//! 1. g → m/s², least-squares polynomial baseline removed;
//! 2. zero-phase Butterworth high-pass (`filtfilt`), so the filter shifts no
//!    peak in time;
//! 3. trapezoid integration to velocity and displacement from rest;
//! 4. drift removal: the integration constants (zero initial velocity and
//!    displacement) are not those of the filtered record, which leaves a
//!    linear-plus-slow drift. The chord from the first to the last
//!    displacement is subtracted (and its constant slope from the velocity),
//!    then the same zero-phase high-pass is run over displacement, velocity
//!    and acceleration alike — one LTI filter on all three keeps them each
//!    other's derivatives, and the chord removal puts the displacement's ends
//!    at 0 where the filter's odd-reflection padding needs them;
//! 5. end tapers ([`crate::signal::EndTaper`]) applied by the product rule, so
//!    position, velocity and acceleration all start and end at zero.
//!
//! Then the scaling law and factor (bisection against the caller's `fits`),
//! the optional anti-alias low-pass in model time, and resampling at the
//! control period.

use crate::signal::{self, Butterworth, EndTaper};

use super::{
    Axis, GroundMotion, GroundMotionError, GroundMotionOptions, GroundTrajectory, ProcessingReport,
    ScalingLaw, STANDARD_GRAVITY_M_S2,
};

/// Bisection stops when the bracket on the scale factor is this narrow; the
/// factor returned is then within 1e-6 below the largest that fits.
const SCALE_TOLERANCE: f64 = 1e-6;
/// A processed ground motion: the trajectory to run and how it was made.
#[derive(Debug, Clone, PartialEq)]
pub struct ProcessedGroundMotion {
    /// Trajectory at the control period.
    pub trajectory: GroundTrajectory,
    /// Factors, filters and peaks used.
    pub report: ProcessingReport,
}

/// Steps 1–5 of the module documentation: the processed ground motion in
/// prototype time at the record's sample period, unscaled. Useful for
/// analysis (peak ground displacement, spectra) and as the input of
/// scaling.
pub fn prototype_trajectory(
    motion: &GroundMotion,
    options: &GroundMotionOptions,
) -> Result<GroundTrajectory, GroundMotionError> {
    options.validate(motion)?;
    let dt = motion.sample_period_s;
    let n = motion.len();
    let hp = Butterworth::high_pass(options.filter_order, options.highpass_corner_hz, dt)?;
    let taper = EndTaper::new(n, dt, options.taper_s)?;
    let span_s = (n - 1) as f64 * dt;
    let mut out = GroundTrajectory {
        sample_period_s: dt,
        position_m: Default::default(),
        velocity_m_s: Default::default(),
        accel_m_s2: Default::default(),
    };
    for axis in Axis::ALL {
        let i = axis.index();
        let a: Vec<f64> = motion.accel_g[i]
            .iter()
            .map(|g| g * STANDARD_GRAVITY_M_S2)
            .collect();
        let a = hp.filtfilt(&signal::detrend_polynomial(&a, options.baseline_degree)?);
        let mut v = signal::cumulative_trapezoid(&a, dt, 0.0);
        let mut d = signal::cumulative_trapezoid(&v, dt, 0.0);
        let drift_m_s = (d[n - 1] - d[0]) / span_s;
        for (k, (dk, vk)) in d.iter_mut().zip(v.iter_mut()).enumerate() {
            *dk -= drift_m_s * k as f64 * dt;
            *vk -= drift_m_s;
        }
        let [d, v, a] = [&d, &v, &a].map(|x| hp.filtfilt(x));
        let [d, v, a] = taper.apply_kinematic(&d, &v, &a);
        out.position_m[i] = d;
        out.velocity_m_s[i] = v;
        out.accel_m_s2[i] = a;
    }
    Ok(out)
}

/// Factors (length, time, velocity, acceleration) for law and factor λ.
fn scale_factors(law: ScalingLaw, lambda: f64) -> [f64; 4] {
    match law {
        ScalingLaw::Amplitude => [lambda, 1.0, lambda, lambda],
        // Written out so that the acceleration factor is exactly 1.
        ScalingLaw::Similitude => [lambda, lambda.sqrt(), lambda.sqrt(), 1.0],
    }
}

/// The prototype scaled by λ under `law`, low-passed and resampled.
fn render(
    proto: &GroundTrajectory,
    law: ScalingLaw,
    lambda: f64,
    options: &GroundMotionOptions,
) -> Result<GroundTrajectory, GroundMotionError> {
    let [length, time, velocity, accel] = scale_factors(law, lambda);
    let dt_model = proto.sample_period_s * time;
    let lowpass = effective_lowpass_hz(options, dt_model)
        .map(|f| Butterworth::low_pass(options.filter_order, f, dt_model))
        .transpose()?;
    let convert = |x: &[f64], k: f64| -> Result<Vec<f64>, GroundMotionError> {
        let y: Vec<f64> = x.iter().map(|v| v * k).collect();
        let y = match &lowpass {
            Some(f) => f.filtfilt(&y),
            None => y,
        };
        Ok(signal::resample(
            &y,
            dt_model,
            options.control_period_s,
            options.interpolation,
        )?)
    };
    let mut out = GroundTrajectory {
        sample_period_s: options.control_period_s,
        position_m: Default::default(),
        velocity_m_s: Default::default(),
        accel_m_s2: Default::default(),
    };
    for i in 0..3 {
        out.position_m[i] = convert(&proto.position_m[i], length)?;
        out.velocity_m_s[i] = convert(&proto.velocity_m_s[i], velocity)?;
        out.accel_m_s2[i] = convert(&proto.accel_m_s2[i], accel)?;
    }
    Ok(out)
}

/// Processes `motion` into a platform trajectory at the control period.
///
/// The scale factor λ ≤ `max_scale` is the largest (within 1e-6) for which `fits`
/// accepts the delivered trajectory: λ = `max_scale` if it fits at that scale (1, the
/// default, is the record as recorded; above 1 amplifies a record that leaves the workspace
/// unused), otherwise found by bisection on (0, `max_scale`), which assumes that a trajectory
/// that fits still fits when scaled down (true of displacement and stroke
/// limits). `fits` sees the trajectory exactly as it will be returned;
/// [`super::fits_half_range`] gives a per-axis envelope check.
///
/// Fails with [`GroundMotionError::NoFittingScale`] if no factor down to
/// ~1e-6 fits, and with `InvalidOption` for options out of range.
pub fn process_ground_motion<F>(
    motion: &GroundMotion,
    options: &GroundMotionOptions,
    mut fits: F,
) -> Result<ProcessedGroundMotion, GroundMotionError>
where
    F: FnMut(&GroundTrajectory) -> bool,
{
    let proto = prototype_trajectory(motion, options)?;
    let law = options.scaling;
    // Amplitude scaling commutes with the (linear) low-pass and resampling,
    // so render once and multiply; similitude changes the time base.
    let base = render(&proto, law, 1.0, options)?;
    let candidate = |lambda: f64| -> Result<GroundTrajectory, GroundMotionError> {
        match law {
            ScalingLaw::Amplitude => Ok(base.scaled(lambda)),
            ScalingLaw::Similitude => render(&proto, law, lambda, options),
        }
    };
    let top = options.max_scale;
    let at_top = if top == 1.0 {
        base.clone()
    } else {
        candidate(top)?
    };
    let (admissible, trajectory) = if fits(&at_top) {
        (top, at_top)
    } else {
        let (mut lo, mut hi) = (0.0, top);
        let mut best = None;
        while hi - lo > SCALE_TOLERANCE {
            let mid = 0.5 * (lo + hi);
            let t = candidate(mid)?;
            if fits(&t) {
                lo = mid;
                best = Some(t);
            } else {
                hi = mid;
            }
        }
        match best {
            Some(t) => (lo, t),
            None => return Err(GroundMotionError::NoFittingScale { smallest_scale: hi }),
        }
    };
    // A smaller scale of one that fits still fits.
    let (lambda, trajectory) = if options.scale_fraction < 1.0 {
        let lambda = admissible * options.scale_fraction;
        (lambda, candidate(lambda)?)
    } else {
        (admissible, trajectory)
    };
    let mut report = build_report(motion, options, &proto, &trajectory, lambda);
    report.admissible_scale = admissible;
    Ok(ProcessedGroundMotion { trajectory, report })
}

/// The low-pass corner actually applied: none when the configured one is not below the
/// record's Nyquist frequency in model time (the record holds nothing above it).
fn effective_lowpass_hz(options: &GroundMotionOptions, dt_model: f64) -> Option<f64> {
    options.lowpass_corner_hz.filter(|&f| f < 0.5 / dt_model)
}

fn build_report(
    motion: &GroundMotion,
    options: &GroundMotionOptions,
    proto: &GroundTrajectory,
    trajectory: &GroundTrajectory,
    lambda: f64,
) -> ProcessingReport {
    let [length, time, velocity, accel] = scale_factors(options.scaling, lambda);
    let mut notes = motion.notes.clone();
    for axis in Axis::ALL {
        if !motion.has_component(axis) {
            notes.push(format!("axis {}: no record, held at zero", axis.name()));
        }
    }
    if lambda < 1.0 {
        notes.push(format!(
            "scaled by {lambda:.6} to satisfy the fit predicate"
        ));
    }
    if options.scaling == ScalingLaw::Similitude {
        notes.push(format!(
            "similitude: time compressed by {time:.6}, frequencies raised by {:.6}, accelerations preserved",
            1.0 / time
        ));
    }
    let dt_model = motion.sample_period_s * time;
    let out_nyquist_hz = 0.5 / options.control_period_s;
    let lowpass_hz = effective_lowpass_hz(options, dt_model);
    if let (Some(f), None) = (options.lowpass_corner_hz, lowpass_hz) {
        notes.push(format!(
            "low-pass corner {f} Hz is not below the record's Nyquist frequency {} Hz: no low-pass applied",
            0.5 / dt_model
        ));
    }
    if options.control_period_s > dt_model * (1.0 + 1e-9) {
        match lowpass_hz {
            None => notes.push(format!(
                "downsampled from {dt_model} s to {} s without a low-pass: content above {out_nyquist_hz} Hz aliases",
                options.control_period_s
            )),
            Some(f) if f >= out_nyquist_hz => notes.push(format!(
                "low-pass corner {f} Hz is not below the output Nyquist frequency {out_nyquist_hz} Hz: content above it aliases"
            )),
            Some(_) => {}
        }
    }
    ProcessingReport {
        sources: motion.sources.clone(),
        record_sample_period_s: motion.sample_period_s,
        record_duration_s: motion.duration_s(),
        record_peak_accel_g: motion
            .accel_g
            .each_ref()
            .map(|a| a.iter().fold(0.0, |m: f64, v| m.max(v.abs()))),
        baseline_degree: options.baseline_degree,
        highpass_corner_hz: options.highpass_corner_hz,
        filter_order: options.filter_order,
        lowpass_corner_hz: lowpass_hz,
        taper_s: options.taper_s,
        scaling: options.scaling,
        scale_factor: lambda,
        admissible_scale: lambda,
        length_scale: length,
        time_scale: time,
        velocity_scale: velocity,
        accel_scale: accel,
        sample_period_s: trajectory.sample_period_s,
        samples: trajectory.len(),
        duration_s: trajectory.duration_s(),
        peaks_unscaled: proto.peaks(),
        peaks_scaled: trajectory.peaks(),
        notes,
    }
}

#[cfg(test)]
mod tests {
    use super::super::fits_half_range;
    use super::*;
    use crate::signal::Interpolation;
    use std::f64::consts::PI;

    /// A 2 Hz pulse train under a smooth envelope, 30 s at 0.005 s, on X.
    fn synthetic(amplitude_g: f64) -> GroundMotion {
        let n = 6001;
        let dt = 0.005;
        let a: Vec<f64> = (0..n)
            .map(|i| {
                let t = i as f64 * dt;
                let env = if (8.0..22.0).contains(&t) {
                    (PI * (t - 8.0) / 14.0).sin().powi(2)
                } else {
                    0.0
                };
                amplitude_g * env * (2.0 * PI * 2.0 * t).sin()
            })
            .collect();
        GroundMotion {
            sample_period_s: dt,
            accel_g: [a, vec![0.0; n], vec![0.0; n]],
            sources: [Some("synthetic".into()), None, None],
            notes: Vec::new(),
        }
    }

    fn options(scaling: ScalingLaw) -> GroundMotionOptions {
        GroundMotionOptions {
            control_period_s: 0.01,
            baseline_degree: 1,
            highpass_corner_hz: 0.25,
            filter_order: 4,
            lowpass_corner_hz: Some(25.0),
            taper_s: 5.0,
            scaling,
            interpolation: Interpolation::CubicSpline,
            scale_fraction: 1.0,
            max_scale: 1.0,
        }
    }

    #[test]
    fn synthetic_tone_gives_analytic_displacement_and_ends_at_rest() {
        let m = synthetic(0.5);
        let p = prototype_trajectory(&m, &options(ScalingLaw::Amplitude)).unwrap();
        // 2 Hz is far above the corner: displacement amplitude a / ω².
        let w = 2.0 * PI * 2.0;
        let expected = 0.5 * STANDARD_GRAVITY_M_S2 / (w * w);
        let peak = p.peaks().position_m[0];
        assert!(
            (peak - expected).abs() < 0.01 * expected,
            "{peak} vs {expected}"
        );
        let n = p.len();
        for x in [&p.position_m[0], &p.velocity_m_s[0], &p.accel_m_s2[0]] {
            assert!(x[0].abs() < 1e-12 && x[n - 1].abs() < 1e-9);
        }
        assert!(p.position_m[1].iter().all(|&v| v == 0.0));
    }

    #[test]
    fn amplitude_scaling_fits_the_half_range() {
        let m = synthetic(0.5);
        let r = process_ground_motion(
            &m,
            &options(ScalingLaw::Amplitude),
            fits_half_range([0.01, 0.25, 0.25], 0.0),
        )
        .unwrap();
        let peak = r.trajectory.peaks().position_m[0];
        assert!(peak <= 0.01 && peak > 0.01 * (1.0 - 1e-5), "{peak}");
        let rep = &r.report;
        assert!(rep.scale_factor < 1.0 && rep.time_scale == 1.0);
        assert!((rep.accel_scale - rep.scale_factor).abs() < 1e-15);
        assert_eq!(r.trajectory.len(), 3001);
        assert!(rep.notes.iter().any(|n| n.contains("axis Y: no record")));
    }

    #[test]
    fn similitude_preserves_acceleration_and_compresses_time() {
        let m = synthetic(0.5);
        let opts = options(ScalingLaw::Similitude);
        let r = process_ground_motion(&m, &opts, fits_half_range([0.01, 0.25, 0.25], 0.0)).unwrap();
        let rep = &r.report;
        let lambda = rep.scale_factor;
        assert!((rep.time_scale - lambda.sqrt()).abs() < 1e-12);
        assert_eq!(rep.accel_scale, 1.0);
        assert!((rep.duration_s - 30.0 * lambda.sqrt()).abs() < 0.011);
        let peak_a = rep.peaks_scaled.accel_m_s2[0] / rep.peaks_unscaled.accel_m_s2[0];
        // Resampling at 100 Hz of a tone raised to 2/√λ Hz misses the crest
        // by at most 1 − cos(π f T).
        let f = 2.0 / lambda.sqrt();
        assert!(
            peak_a > (PI * f * 0.01).cos() - 0.02 && peak_a < 1.01,
            "{peak_a} (f {f} Hz)"
        );
        assert!(rep.peaks_scaled.position_m[0] <= 0.01);
    }

    #[test]
    fn record_that_fits_is_not_scaled_and_impossible_fit_errors() {
        let m = synthetic(0.01);
        let r = process_ground_motion(&m, &options(ScalingLaw::Amplitude), |_| true).unwrap();
        assert_eq!(r.report.scale_factor, 1.0);
        let e = process_ground_motion(&m, &options(ScalingLaw::Amplitude), |_| false).unwrap_err();
        assert!(matches!(e, GroundMotionError::NoFittingScale { .. }));
    }

    #[test]
    fn a_record_that_fits_is_amplified_up_to_max_scale() {
        // A peak displacement limit of 5 cm: the record's own peak sets the admissible scale,
        // which may now pass 1.
        let m = synthetic(0.01);
        let mut o = options(ScalingLaw::Amplitude);
        let peak = |t: &GroundTrajectory| t.peaks().position_m[0];
        let unscaled = process_ground_motion(&m, &o, |_| true).unwrap();
        let p1 = peak(&unscaled.trajectory);
        o.max_scale = 1000.0;
        let r = process_ground_motion(&m, &o, |t| peak(t) <= 0.05).unwrap();
        let expect = 0.05 / p1;
        assert!(
            expect > 1.0,
            "the synthetic record must fit as recorded: {p1}"
        );
        assert!(
            (r.report.scale_factor - expect).abs() < 1e-5 * expect.max(1.0),
            "{}",
            r.report.scale_factor
        );
        assert_eq!(r.report.admissible_scale, r.report.scale_factor);
        // Never past max_scale, even when everything fits.
        o.max_scale = 3.0;
        let r = process_ground_motion(&m, &o, |_| true).unwrap();
        assert_eq!(r.report.scale_factor, 3.0);
        o.max_scale = 0.5;
        assert!(prototype_trajectory(&m, &o)
            .unwrap_err()
            .to_string()
            .contains("max_scale"));
    }

    #[test]
    fn options_are_validated() {
        let m = synthetic(0.1);
        let mut o = options(ScalingLaw::Amplitude);
        o.taper_s = 20.0;
        assert!(prototype_trajectory(&m, &o)
            .unwrap_err()
            .to_string()
            .contains("taper_s"));
        let mut o = options(ScalingLaw::Amplitude);
        o.highpass_corner_hz = 150.0;
        assert!(prototype_trajectory(&m, &o).is_err());
        let mut o = options(ScalingLaw::Amplitude);
        o.lowpass_corner_hz = Some(0.1);
        assert!(prototype_trajectory(&m, &o).is_err());
        let mut o = options(ScalingLaw::Amplitude);
        o.lowpass_corner_hz = None;
        let r = process_ground_motion(&m, &o, |_| true).unwrap();
        assert!(r.report.notes.iter().any(|n| n.contains("aliases")));
        // A corner at the record's Nyquist frequency has nothing to remove: skipped, said so,
        // and the result is the unfiltered one exactly.
        let mut at = options(ScalingLaw::Amplitude);
        at.lowpass_corner_hz = Some(0.5 / m.sample_period_s);
        let skipped = process_ground_motion(&m, &at, |_| true).unwrap();
        assert_eq!(skipped.report.lowpass_corner_hz, None);
        assert!(skipped
            .report
            .notes
            .iter()
            .any(|n| n.contains("no low-pass applied")));
        assert_eq!(skipped.trajectory.position_m, r.trajectory.position_m);
    }
}
