//! One-sided power spectral density by Welch's method.
//!
//! The signal is cut into segments of `segment_len` samples overlapping by
//! half; each segment has its mean removed, is multiplied by a periodic Hann
//! window `w`, and transformed. With `fs = 1/T`, the periodogram of a segment
//! is `|X_k|² / (fs Σ w²)`, doubled for the bins other than DC and Nyquist
//! that stand for both signs of frequency; the segments' periodograms are
//! averaged. With this scaling the rectangle-rule integral
//! `Σ_k P_k Δf` equals the window-weighted mean square of each
//! (mean-removed) segment, averaged over segments — for a stationary signal,
//! its variance. Samples after the last whole segment are not used.

use std::f64::consts::PI;

use rustfft::num_complex::Complex64;
use rustfft::FftPlanner;

use super::{check_period, SignalError};

/// A one-sided power spectral density on the frequency grid `k Δf`,
/// `k = 0 ..= segment_len / 2`.
#[derive(Debug, Clone, PartialEq)]
pub struct Psd {
    /// Bin spacing Δf = 1 / (segment_len T), in Hz.
    pub frequency_step_hz: f64,
    /// Density in (signal unit)² per Hz, one value per bin.
    pub density: Vec<f64>,
    /// Number of segments averaged.
    pub segments: usize,
}

impl Psd {
    /// Frequency of bin `k`, in Hz.
    pub fn frequency_hz(&self, k: usize) -> f64 {
        k as f64 * self.frequency_step_hz
    }

    /// Frequencies of all bins, in Hz.
    pub fn frequencies_hz(&self) -> Vec<f64> {
        (0..self.density.len())
            .map(|k| self.frequency_hz(k))
            .collect()
    }

    /// Integral of the density over all bins (`Σ P_k Δf`), in (signal unit)².
    pub fn total_power(&self) -> f64 {
        self.density.iter().sum::<f64>() * self.frequency_step_hz
    }

    /// Frequency of the bin with the largest density, in Hz (0 when empty).
    pub fn peak_frequency_hz(&self) -> f64 {
        let mut best = (0, f64::NEG_INFINITY);
        for (k, &p) in self.density.iter().enumerate() {
            if p > best.1 {
                best = (k, p);
            }
        }
        self.frequency_hz(best.0)
    }

    /// Lowest frequency below which `fraction` (0 to 1) of the total power
    /// lies, in Hz.
    ///
    /// Each bin's power is spread uniformly over `[k Δf − Δf/2, k Δf + Δf/2]`
    /// (clipped at 0) and the cumulative power is interpolated linearly
    /// within the bin where it crosses the target, so the answer is not
    /// quantised to Δf. Returns 0 when the total power is 0.
    pub fn frequency_below_fraction_hz(&self, fraction: f64) -> f64 {
        let total: f64 = self.density.iter().sum();
        if total <= 0.0 || self.density.is_empty() {
            return 0.0;
        }
        let target = fraction.clamp(0.0, 1.0) * total;
        let df = self.frequency_step_hz;
        let mut cumulative = 0.0;
        for (k, &p) in self.density.iter().enumerate() {
            if cumulative + p >= target && p > 0.0 {
                let lo = if k == 0 { 0.0 } else { (k as f64 - 0.5) * df };
                let hi = (k as f64 + 0.5) * df;
                return lo + (hi - lo) * (target - cumulative) / p;
            }
            cumulative += p;
        }
        (self.density.len() as f64 - 0.5) * df
    }
}

/// Welch PSD of `x` sampled every `sample_period_s`, with Hann-windowed
/// segments of `segment_len` samples (even, ≥ 4) overlapping by 50 %.
///
/// Longer segments give finer resolution (Δf = 1/(segment_len T)) but
/// fewer averages, hence a noisier estimate.
pub fn welch_psd(x: &[f64], sample_period_s: f64, segment_len: usize) -> Result<Psd, SignalError> {
    check_period("sample_period_s", sample_period_s)?;
    if segment_len < 4 || segment_len % 2 == 1 {
        return Err(SignalError::InvalidParameter {
            name: "segment_len",
            reason: format!("must be even and at least 4, got {segment_len}"),
        });
    }
    if x.len() < segment_len {
        return Err(SignalError::TooShort {
            operation: "Welch PSD",
            needed: segment_len,
            got: x.len(),
        });
    }
    // Periodic Hann: with 50 % overlap its shifted copies sum to a constant,
    // so every sample in the interior gets the same total weight.
    let window: Vec<f64> = (0..segment_len)
        .map(|i| 0.5 - 0.5 * (2.0 * PI * i as f64 / segment_len as f64).cos())
        .collect();
    let window_power: f64 = window.iter().map(|w| w * w).sum();
    let fft = FftPlanner::<f64>::new().plan_fft_forward(segment_len);
    let step = segment_len / 2;
    let bins = segment_len / 2 + 1;
    let mut density = vec![0.0; bins];
    let mut buf = vec![Complex64::new(0.0, 0.0); segment_len];
    let mut segments = 0;
    let mut start = 0;
    while start + segment_len <= x.len() {
        let seg = &x[start..start + segment_len];
        let mean = seg.iter().sum::<f64>() / segment_len as f64;
        for ((b, &v), &w) in buf.iter_mut().zip(seg).zip(&window) {
            *b = Complex64::new((v - mean) * w, 0.0);
        }
        fft.process(&mut buf);
        for (d, b) in density.iter_mut().zip(&buf) {
            *d += b.norm_sqr();
        }
        segments += 1;
        start += step;
    }
    let fs = 1.0 / sample_period_s;
    let scale = 1.0 / (fs * window_power * segments as f64);
    for (k, d) in density.iter_mut().enumerate() {
        let one_sided = if k == 0 || k == bins - 1 { 1.0 } else { 2.0 };
        *d *= scale * one_sided;
    }
    Ok(Psd {
        frequency_step_hz: fs / segment_len as f64,
        density,
        segments,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Deterministic uniform noise in [−1, 1) (64-bit LCG, high bits).
    fn noise(n: usize, seed: u64) -> Vec<f64> {
        let mut s = seed;
        (0..n)
            .map(|_| {
                s = s
                    .wrapping_mul(6_364_136_223_846_793_005)
                    .wrapping_add(1_442_695_040_888_963_407);
                (s >> 11) as f64 / (1u64 << 52) as f64 - 1.0
            })
            .collect()
    }

    #[test]
    fn sinusoid_power_integrates_to_half_amplitude_squared() {
        let (amp, f_hz, dt) = (0.3, 3.7, 0.005);
        let x: Vec<f64> = (0..18_000)
            .map(|i| amp * (2.0 * PI * f_hz * i as f64 * dt + 0.4).sin())
            .collect();
        let psd = welch_psd(&x, dt, 1024).unwrap();
        let expected = amp * amp / 2.0;
        assert!((psd.total_power() - expected).abs() < 1e-3 * expected);
        assert!((psd.peak_frequency_hz() - f_hz).abs() <= psd.frequency_step_hz);
        // Hann leakage is confined to the neighbouring bins.
        let near: f64 = psd
            .density
            .iter()
            .enumerate()
            .filter(|(k, _)| (psd.frequency_hz(*k) - f_hz).abs() < 3.0 * psd.frequency_step_hz)
            .map(|(_, p)| p * psd.frequency_step_hz)
            .sum();
        assert!(near > 0.999 * expected);
    }

    #[test]
    fn parseval_integral_equals_variance_of_stationary_noise() {
        let dt = 0.01;
        let x: Vec<f64> = noise(65_536, 7).iter().map(|v| 2.0 + 0.5 * v).collect();
        let mean = x.iter().sum::<f64>() / x.len() as f64;
        let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / x.len() as f64;
        let psd = welch_psd(&x, dt, 256).unwrap();
        assert!(
            (psd.total_power() - var).abs() < 0.01 * var,
            "{} vs {var}",
            psd.total_power()
        );
        // White noise: flat density var / (fs / 2).
        let level = var / (0.5 / dt);
        let mid = &psd.density[10..118];
        let avg = mid.iter().sum::<f64>() / mid.len() as f64;
        assert!((avg - level).abs() < 0.02 * level);
    }

    #[test]
    fn parseval_is_exact_for_a_single_segment_of_a_windowed_signal() {
        // One segment: Σ P Δf must equal the Hann-weighted mean square exactly.
        let dt = 0.02;
        let x = noise(512, 3);
        let psd = welch_psd(&x, dt, 512).unwrap();
        let mean = x.iter().sum::<f64>() / 512.0;
        let (mut num, mut den) = (0.0, 0.0);
        for (i, v) in x.iter().enumerate() {
            let w = 0.5 - 0.5 * (2.0 * PI * i as f64 / 512.0).cos();
            num += ((v - mean) * w).powi(2);
            den += w * w;
        }
        assert!((psd.total_power() - num / den).abs() < 1e-12 * num / den);
        assert_eq!(psd.segments, 1);
    }

    #[test]
    fn fraction_frequency_of_two_tones() {
        // 1 Hz with power 0.5 and 8 Hz with power 0.02: 95 % lies below
        // ~1 Hz, 99.9 % needs the 8 Hz tone.
        let dt = 0.005;
        let x: Vec<f64> = (0..40_000)
            .map(|i| {
                let t = i as f64 * dt;
                (2.0 * PI * t).sin() + 0.2 * (2.0 * PI * 8.0 * t).sin()
            })
            .collect();
        let psd = welch_psd(&x, dt, 2048).unwrap();
        let f95 = psd.frequency_below_fraction_hz(0.95);
        assert!((f95 - 1.0).abs() < 2.0 * psd.frequency_step_hz, "{f95}");
        let f999 = psd.frequency_below_fraction_hz(0.999);
        assert!((f999 - 8.0).abs() < 2.0 * psd.frequency_step_hz, "{f999}");
        assert!(psd.frequency_below_fraction_hz(1.0) <= 100.0);
    }

    #[test]
    fn bad_arguments_are_rejected() {
        assert!(welch_psd(&[0.0; 10], 0.01, 16).is_err());
        assert!(welch_psd(&[0.0; 100], 0.01, 15).is_err());
        assert!(welch_psd(&[0.0; 100], -1.0, 16).is_err());
        let zero = welch_psd(&[1.0; 64], 0.01, 16).unwrap();
        assert_eq!(zero.total_power(), 0.0);
        assert_eq!(zero.frequency_below_fraction_hz(0.99), 0.0);
    }
}
