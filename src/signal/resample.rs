//! Change of sample period by interpolation.
//!
//! Interpolation does not filter: when the new period is longer than the
//! old one, content above the new Nyquist frequency aliases, so low-pass
//! first (see [`super::Butterworth::filtfilt`]).

use serde::{Deserialize, Serialize};

use super::{check_period, SignalError};

/// Interpolation between samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Interpolation {
    /// Straight lines between samples: never overshoots, but the slope of
    /// the result jumps at every input sample.
    Linear,
    /// Natural cubic spline (second derivative zero at both ends): C²,
    /// error O(T⁴) for smooth signals. The natural end condition is exact
    /// for signals that start and end at rest, as tapered trajectories do.
    CubicSpline,
}

/// Number of samples at `output_period_s` that fit in the time span of
/// `input_len` samples at `input_period_s` (both ends included).
///
/// A relative slack of 1e-9 keeps a span that is a whole number of output
/// periods from losing its last sample to rounding.
pub fn resampled_len(input_len: usize, input_period_s: f64, output_period_s: f64) -> usize {
    if input_len == 0 {
        return 0;
    }
    let span_s = (input_len - 1) as f64 * input_period_s;
    (span_s / output_period_s * (1.0 + 1e-9)).floor() as usize + 1
}

/// Resamples `x` (sampled every `input_period_s`, first sample at t = 0) at
/// `output_period_s`, over the same time span ([`resampled_len`] samples).
pub fn resample(
    x: &[f64],
    input_period_s: f64,
    output_period_s: f64,
    method: Interpolation,
) -> Result<Vec<f64>, SignalError> {
    check_period("input_period_s", input_period_s)?;
    check_period("output_period_s", output_period_s)?;
    let n = x.len();
    if n < 2 {
        return Ok(x.to_vec());
    }
    let m = resampled_len(n, input_period_s, output_period_s);
    let ratio = output_period_s / input_period_s;
    let second = match method {
        Interpolation::Linear => None,
        Interpolation::CubicSpline => Some(natural_spline_second_differences(x)),
    };
    let out = (0..m)
        .map(|j| {
            let pos = (j as f64 * ratio).min((n - 1) as f64);
            let i = (pos.floor() as usize).min(n - 2);
            let u = pos - i as f64;
            let linear = (1.0 - u) * x[i] + u * x[i + 1];
            match &second {
                None => linear,
                // Spline on unit spacing: the cubic correction to the chord.
                Some(s) => {
                    let v = 1.0 - u;
                    linear + ((v * v * v - v) * s[i] + (u * u * u - u) * s[i + 1]) / 6.0
                }
            }
        })
        .collect();
    Ok(out)
}

/// Second differences `M_i = h² y''(t_i)` of the natural cubic spline
/// through `y` on unit spacing: `M_{i−1} + 4 M_i + M_{i+1} = 6 Δ²y_i`,
/// `M_0 = M_{n−1} = 0`, solved by the Thomas algorithm (the matrix is
/// strictly diagonally dominant, so no pivoting is needed).
fn natural_spline_second_differences(y: &[f64]) -> Vec<f64> {
    let n = y.len();
    let mut m = vec![0.0; n];
    if n < 3 {
        return m;
    }
    let inner = n - 2;
    let mut c = vec![0.0; inner];
    let mut d = vec![0.0; inner];
    for k in 0..inner {
        let rhs = 6.0 * (y[k + 2] - 2.0 * y[k + 1] + y[k]);
        let (c_prev, d_prev) = if k == 0 {
            (0.0, 0.0)
        } else {
            (c[k - 1], d[k - 1])
        };
        let denom = 4.0 - c_prev;
        c[k] = 1.0 / denom;
        d[k] = (rhs - d_prev) / denom;
    }
    for k in (0..inner).rev() {
        let next = if k + 1 < inner { m[k + 2] } else { 0.0 };
        m[k + 1] = d[k] - c[k] * next;
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn output_length_covers_the_span() {
        assert_eq!(resampled_len(18_000, 0.005, 0.01), 9000);
        assert_eq!(resampled_len(18_001, 0.005, 0.01), 9001);
        assert_eq!(resampled_len(3, 0.1, 0.07), 3);
        assert_eq!(resampled_len(0, 0.1, 0.07), 0);
    }

    #[test]
    fn linear_reproduces_lines_and_cubic_reproduces_natural_cubics() {
        let line: Vec<f64> = (0..50).map(|i| 1.0 + 0.25 * i as f64).collect();
        let y = resample(&line, 0.01, 0.0037, Interpolation::Linear).unwrap();
        for (j, v) in y.iter().enumerate() {
            assert!((v - (1.0 + 0.25 * j as f64 * 0.37)).abs() < 1e-12);
        }
        let y = resample(&line, 0.01, 0.0037, Interpolation::CubicSpline).unwrap();
        for (j, v) in y.iter().enumerate() {
            assert!((v - (1.0 + 0.25 * j as f64 * 0.37)).abs() < 1e-12);
        }
    }

    #[test]
    fn spline_downsampling_of_smooth_signal_is_accurate() {
        let (dt_in, dt_out, f_hz) = (0.005, 0.01, 2.0);
        // A tone under a window that is flat at both ends, as a tapered
        // trajectory is.
        let n = 2001;
        let span = (n - 1) as f64 * dt_in;
        let g = |t: f64| (PI * t / span).sin().powi(3) * (2.0 * PI * f_hz * t).sin();
        let x: Vec<f64> = (0..n).map(|i| g(i as f64 * dt_in)).collect();
        let up = resample(&x, dt_in, 0.0013, Interpolation::CubicSpline).unwrap();
        let worst = up
            .iter()
            .enumerate()
            .map(|(j, v)| (v - g(j as f64 * 0.0013)).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-6, "{worst}");
        let lin = resample(&x, dt_in, 0.0013, Interpolation::Linear).unwrap();
        let worst_lin = lin
            .iter()
            .enumerate()
            .map(|(j, v)| (v - g(j as f64 * 0.0013)).abs())
            .fold(0.0, f64::max);
        assert!(worst_lin < 1e-3 && worst_lin > 10.0 * worst);
        let down = resample(&x, dt_in, dt_out, Interpolation::CubicSpline).unwrap();
        assert_eq!(down.len(), 1001);
        for (j, v) in down.iter().enumerate() {
            assert!((v - x[2 * j]).abs() < 1e-12);
        }
    }

    #[test]
    fn degenerate_inputs() {
        assert!(resample(&[], 0.1, 0.2, Interpolation::Linear)
            .unwrap()
            .is_empty());
        assert_eq!(
            resample(&[5.0], 0.1, 0.2, Interpolation::CubicSpline).unwrap(),
            vec![5.0]
        );
        assert!(resample(&[1.0, 2.0], 0.0, 0.2, Interpolation::Linear).is_err());
        assert!(resample(&[1.0, 2.0], 0.1, f64::INFINITY, Interpolation::Linear).is_err());
    }
}
