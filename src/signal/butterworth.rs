//! Digital Butterworth filters as cascades of second-order sections.
//!
//! Design: the analogue Butterworth prototype of order `n` is factored into
//! `n / 2` quadratic sections `s² + 2 sin θ_k s + 1` (θ_k = π(2k+1)/(2n)) and,
//! for odd `n`, one first-order section `s + 1`. Each factor is mapped to the
//! z-plane separately by the bilinear transform with the corner pre-warped,
//! `K = tan(π f_c T)`, so the digital magnitude at `f_c` is exactly 1/√2
//! (−3.01 dB). Working section by section keeps coefficients well
//! conditioned at low corners (0.25 Hz at 200 Hz sampling puts all poles
//! within 0.01 of z = 1, where a single high-order polynomial would lose
//! most of its digits).
//!
//! Zero-phase filtering ([`Butterworth::filtfilt`]) runs the cascade forward,
//! then backward over the reversed output: the phase cancels and the
//! magnitude is squared (1/2 at the corner, effective order `2n`).

use std::f64::consts::PI;

use rustfft::num_complex::Complex64;

use super::{check_period, SignalError};

/// Pass band of a filter.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FilterKind {
    /// Passes frequencies below the corner.
    LowPass,
    /// Passes frequencies above the corner.
    HighPass,
}

/// One second-order section, `H(z) = (b0 + b1 z⁻¹ + b2 z⁻²) / (1 + a1 z⁻¹ + a2 z⁻²)`.
///
/// A first-order section is stored with `b[2] = a[1] = 0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Biquad {
    /// Numerator coefficients `[b0, b1, b2]`.
    pub b: [f64; 3],
    /// Denominator coefficients `[a1, a2]` (`a0` is normalised to 1).
    pub a: [f64; 2],
}

impl Biquad {
    /// Complex response at `omega` radians per sample.
    pub fn response(&self, omega: f64) -> Complex64 {
        let z1 = Complex64::from_polar(1.0, -omega);
        let z2 = z1 * z1;
        let num = self.b[0] + z1 * self.b[1] + z2 * self.b[2];
        let den = Complex64::new(1.0, 0.0) + z1 * self.a[0] + z2 * self.a[1];
        num / den
    }

    /// Gain for a constant input (the response at z = 1).
    pub fn dc_gain(&self) -> f64 {
        (self.b[0] + self.b[1] + self.b[2]) / (1.0 + self.a[0] + self.a[1])
    }

    /// Direct-form-II-transposed state reached after a unit constant input
    /// has settled; scaled by the first sample it starts a filter without the
    /// step transient a zero state would cause.
    fn steady_state(&self) -> [f64; 2] {
        let y = self.dc_gain();
        let z2 = self.b[2] - self.a[1] * y;
        let z1 = self.b[1] - self.a[0] * y + z2;
        [z1, z2]
    }

    /// Filters `x` in place (direct form II transposed) from state `z`.
    fn run(&self, x: &mut [f64], mut z: [f64; 2]) {
        let [b0, b1, b2] = self.b;
        let [a1, a2] = self.a;
        for v in x.iter_mut() {
            let input = *v;
            let y = b0 * input + z[0];
            z[0] = b1 * input - a1 * y + z[1];
            z[1] = b2 * input - a2 * y;
            *v = y;
        }
    }
}

/// A digital Butterworth low- or high-pass filter.
#[derive(Debug, Clone, PartialEq)]
pub struct Butterworth {
    kind: FilterKind,
    order: usize,
    corner_hz: f64,
    sample_period_s: f64,
    sections: Vec<Biquad>,
}

impl Butterworth {
    /// Designs a filter of `order` (1 to 32) with its −3.01 dB point at
    /// `corner_hz`, for signals sampled every `sample_period_s`.
    ///
    /// The corner must lie strictly between 0 and the Nyquist frequency.
    pub fn new(
        kind: FilterKind,
        order: usize,
        corner_hz: f64,
        sample_period_s: f64,
    ) -> Result<Self, SignalError> {
        check_period("sample_period_s", sample_period_s)?;
        if !(1..=32).contains(&order) {
            return Err(SignalError::InvalidParameter {
                name: "order",
                reason: format!("must be 1 to 32, got {order}"),
            });
        }
        let nyquist_hz = 0.5 / sample_period_s;
        if !(corner_hz.is_finite() && corner_hz > 0.0 && corner_hz < nyquist_hz) {
            return Err(SignalError::InvalidParameter {
                name: "corner_hz",
                reason: format!(
                    "must be within (0, {nyquist_hz}) Hz (the Nyquist frequency), got {corner_hz}"
                ),
            });
        }
        let k = (PI * corner_hz * sample_period_s).tan();
        let mut sections = Vec::with_capacity(order.div_ceil(2));
        for i in 0..order / 2 {
            let theta = PI * (2 * i + 1) as f64 / (2 * order) as f64;
            sections.push(quadratic_section(kind, k, 2.0 * theta.sin()));
        }
        if order % 2 == 1 {
            sections.push(first_order_section(kind, k));
        }
        Ok(Self {
            kind,
            order,
            corner_hz,
            sample_period_s,
            sections,
        })
    }

    /// Shorthand for [`Butterworth::new`] with [`FilterKind::HighPass`].
    pub fn high_pass(
        order: usize,
        corner_hz: f64,
        sample_period_s: f64,
    ) -> Result<Self, SignalError> {
        Self::new(FilterKind::HighPass, order, corner_hz, sample_period_s)
    }

    /// Shorthand for [`Butterworth::new`] with [`FilterKind::LowPass`].
    pub fn low_pass(
        order: usize,
        corner_hz: f64,
        sample_period_s: f64,
    ) -> Result<Self, SignalError> {
        Self::new(FilterKind::LowPass, order, corner_hz, sample_period_s)
    }

    /// Pass band of the filter.
    pub fn kind(&self) -> FilterKind {
        self.kind
    }

    /// Order of one pass.
    pub fn order(&self) -> usize {
        self.order
    }

    /// Corner (−3.01 dB for one pass) in Hz.
    pub fn corner_hz(&self) -> f64 {
        self.corner_hz
    }

    /// Sample period the filter was designed for, in s.
    pub fn sample_period_s(&self) -> f64 {
        self.sample_period_s
    }

    /// The cascade of second-order sections, applied in order.
    pub fn sections(&self) -> &[Biquad] {
        &self.sections
    }

    /// Complex response of one pass at `frequency_hz`.
    pub fn response(&self, frequency_hz: f64) -> Complex64 {
        let omega = 2.0 * PI * frequency_hz * self.sample_period_s;
        self.sections
            .iter()
            .fold(Complex64::new(1.0, 0.0), |acc, s| acc * s.response(omega))
    }

    /// Magnitude of one pass at `frequency_hz` (square it for `filtfilt`).
    pub fn magnitude(&self, frequency_hz: f64) -> f64 {
        self.response(frequency_hz).norm()
    }

    /// Causal single pass starting from a zero state (as a real-time filter
    /// would): phase lag and a start-up transient included.
    pub fn filter(&self, x: &[f64]) -> Vec<f64> {
        let mut y = x.to_vec();
        for s in &self.sections {
            s.run(&mut y, [0.0, 0.0]);
        }
        y
    }

    /// Padding that [`Butterworth::filtfilt`] uses for a signal of `len`
    /// samples: three periods of the corner frequency, at least the
    /// customary `3 (2 m + 1)` samples for `m` sections, at most `len − 1`
    /// (odd reflection needs a sample to reflect).
    ///
    /// Three corner periods let the start-up transient of the slowest poles
    /// (time constant ≈ 1/(2π f_c)) decay inside the padding.
    pub fn default_pad_len(&self, len: usize) -> usize {
        let periods = (3.0 / (self.corner_hz * self.sample_period_s)).ceil() as usize;
        let conventional = 3 * (2 * self.sections.len() + 1);
        periods.max(conventional).min(len.saturating_sub(1))
    }

    /// Zero-phase forward-backward filtering with
    /// [`Butterworth::default_pad_len`] samples of padding at each end.
    pub fn filtfilt(&self, x: &[f64]) -> Vec<f64> {
        self.filtfilt_padded(x, self.default_pad_len(x.len()))
    }

    /// Zero-phase forward-backward filtering with `pad_len` samples of
    /// padding at each end (clamped to `len − 1`).
    ///
    /// Edge handling: the signal is extended at each end by odd reflection
    /// about its end sample (`2 x₀ − x_k`), which continues the value and the
    /// slope; each pass starts from the steady state for its first padded
    /// sample. Together these keep the ends free of the step transients a
    /// zero initial state or zero padding would cause. The padding is
    /// discarded, so the output has the input's length.
    ///
    /// The reflected padding is centred on `2 x_end`, so for a high-pass the
    /// end values should be near zero (as for a baseline-corrected record,
    /// which starts and ends quiet); otherwise that level step leaks in as a
    /// slow transient of amplitude about `x_end`.
    pub fn filtfilt_padded(&self, x: &[f64], pad_len: usize) -> Vec<f64> {
        let n = x.len();
        if n == 0 {
            return Vec::new();
        }
        let pad = pad_len.min(n - 1);
        let mut ext = Vec::with_capacity(n + 2 * pad);
        ext.extend((1..=pad).rev().map(|k| 2.0 * x[0] - x[k]));
        ext.extend_from_slice(x);
        ext.extend((1..=pad).map(|k| 2.0 * x[n - 1] - x[n - 1 - k]));

        self.run_settled(&mut ext);
        ext.reverse();
        self.run_settled(&mut ext);
        ext.reverse();
        ext.drain(..pad);
        ext.truncate(n);
        ext
    }

    /// One pass through the cascade, each section starting in the steady
    /// state for the level its input has at the first sample.
    fn run_settled(&self, x: &mut [f64]) {
        let Some(&first) = x.first() else {
            return;
        };
        let mut level = first;
        for s in &self.sections {
            let z = s.steady_state();
            s.run(x, [z[0] * level, z[1] * level]);
            level *= s.dc_gain();
        }
    }
}

/// Bilinear image of `1/(s² + q s + 1)` (low-pass) or `s²/(s² + q s + 1)`
/// (high-pass) with `s` normalised to the pre-warped corner `K`.
fn quadratic_section(kind: FilterKind, k: f64, q: f64) -> Biquad {
    let k2 = k * k;
    let a0 = 1.0 + q * k + k2;
    let a = [2.0 * (k2 - 1.0) / a0, (1.0 - q * k + k2) / a0];
    let b = match kind {
        FilterKind::LowPass => [k2 / a0, 2.0 * k2 / a0, k2 / a0],
        FilterKind::HighPass => [1.0 / a0, -2.0 / a0, 1.0 / a0],
    };
    Biquad { b, a }
}

/// Bilinear image of `1/(s + 1)` (low-pass) or `s/(s + 1)` (high-pass).
fn first_order_section(kind: FilterKind, k: f64) -> Biquad {
    let a0 = 1.0 + k;
    let a = [(k - 1.0) / a0, 0.0];
    let b = match kind {
        FilterKind::LowPass => [k / a0, k / a0, 0.0],
        FilterKind::HighPass => [1.0 / a0, -1.0 / a0, 0.0],
    };
    Biquad { b, a }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DT: f64 = 0.005;

    fn sine(freq_hz: f64, n: usize) -> Vec<f64> {
        (0..n)
            .map(|i| (2.0 * PI * freq_hz * i as f64 * DT).sin())
            .collect()
    }

    /// Amplitude and phase (rad, relative to sin) of the `freq_hz`
    /// component over `range`, which must span whole periods.
    fn fit(y: &[f64], freq_hz: f64, range: std::ops::Range<usize>) -> (f64, f64) {
        let (mut s, mut c) = (0.0, 0.0);
        let m = range.len() as f64;
        for i in range {
            let ph = 2.0 * PI * freq_hz * i as f64 * DT;
            s += y[i] * ph.sin();
            c += y[i] * ph.cos();
        }
        let (s, c) = (2.0 * s / m, 2.0 * c / m);
        (s.hypot(c), c.atan2(s))
    }

    #[test]
    fn corner_magnitude_is_minus_3_01_db_for_all_orders() {
        for order in 1..=8 {
            for kind in [FilterKind::LowPass, FilterKind::HighPass] {
                let f = Butterworth::new(kind, order, 0.25, DT).unwrap();
                let m = f.magnitude(0.25);
                // Rounding in z⁻¹ ≈ 1 near this low corner costs a few digits.
                assert!((m - 0.5f64.sqrt()).abs() < 1e-9, "{kind:?} {order}: {m}");
                assert!((20.0 * m.log10() + 3.0103).abs() < 1e-4);
            }
        }
    }

    #[test]
    fn pass_and_stop_band_limits() {
        let hp = Butterworth::high_pass(4, 0.25, DT).unwrap();
        assert!((hp.magnitude(99.999) - 1.0).abs() < 1e-9);
        assert!(hp.magnitude(1e-6) < 1e-20);
        let lp = Butterworth::low_pass(3, 20.0, DT).unwrap();
        assert!((lp.magnitude(0.0) - 1.0).abs() < 1e-12);
        assert!(lp.magnitude(99.999) < 1e-9);
        // Butterworth high-pass roll-off: 20 n dB per decade below the corner.
        let ratio = hp.magnitude(0.025) / hp.magnitude(0.0025);
        assert!((20.0 * ratio.log10() - 80.0).abs() < 0.1);
    }

    #[test]
    fn one_pass_sinusoid_at_corner_is_attenuated_to_one_over_root_two() {
        let f = Butterworth::low_pass(4, 10.0, DT).unwrap();
        let y = f.filter(&sine(10.0, 4000));
        let (amp, _) = fit(&y, 10.0, 2000..4000);
        assert!((amp - 0.5f64.sqrt()).abs() < 1e-4, "{amp}");
    }

    #[test]
    fn filtfilt_at_corner_halves_amplitude_with_zero_phase() {
        let f = Butterworth::high_pass(4, 2.0, DT).unwrap();
        let y = f.filtfilt(&sine(2.0, 8000));
        let (amp, phase) = fit(&y, 2.0, 2000..6000);
        assert!((amp - 0.5).abs() < 1e-4, "{amp}");
        assert!(phase.abs() < 1e-4, "{phase}");
    }

    #[test]
    fn filtfilt_passband_sinusoid_is_unchanged() {
        let hp = Butterworth::high_pass(4, 0.25, DT).unwrap();
        // 60 s of whole periods, so both ends are at zero like a record's.
        let x = sine(5.0, 12001);
        let y = hp.filtfilt(&x);
        let (amp, phase) = fit(&y, 5.0, 0..12000);
        assert!((amp - 1.0).abs() < 1e-3, "{amp}");
        assert!(phase.abs() < 1e-3, "{phase}");
        let worst = x
            .iter()
            .zip(&y)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-3, "{worst}");
    }

    #[test]
    fn filtfilt_keeps_a_constant_through_low_pass_and_kills_it_in_high_pass() {
        let x = vec![3.0; 500];
        let lp = Butterworth::low_pass(5, 5.0, DT).unwrap();
        assert!(lp.filtfilt(&x).iter().all(|v| (v - 3.0).abs() < 1e-9));
        let hp = Butterworth::high_pass(5, 5.0, DT).unwrap();
        assert!(hp.filtfilt(&x).iter().all(|v| v.abs() < 1e-9));
    }

    #[test]
    fn short_inputs_are_handled() {
        let lp = Butterworth::low_pass(2, 5.0, DT).unwrap();
        assert!(lp.filtfilt(&[]).is_empty());
        assert!((lp.filtfilt(&[2.0])[0] - 2.0).abs() < 1e-12);
        assert_eq!(lp.filtfilt(&[1.0, 2.0, 3.0]).len(), 3);
    }

    #[test]
    fn invalid_designs_are_rejected() {
        assert!(Butterworth::low_pass(0, 1.0, DT).is_err());
        assert!(Butterworth::low_pass(2, 100.0, DT).is_err());
        assert!(Butterworth::low_pass(2, 0.0, DT).is_err());
        assert!(Butterworth::low_pass(2, f64::NAN, DT).is_err());
        assert!(Butterworth::low_pass(2, 1.0, 0.0).is_err());
    }
}
