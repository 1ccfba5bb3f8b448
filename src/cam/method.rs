//! Choice between the polynomial (Eq. 1-2) and piecewise-linear (Eq. 8-9)
//! profiles.
//!
//! The paper (Section 1) recommends the polynomial method only when "the
//! frequencies of the active body are less than one-tenth of half of the
//! system's sampling frequency", i.e. below `f_Nyquist / 10 = 1/(20 T)`, and
//! the piecewise-linear method otherwise.
//!
//! # Measure
//! "The frequencies of the motion" is made concrete as the **occupied
//! bandwidth**: the lowest frequency `f_p` such that the bins at or below it
//! hold the fraction `p` (0.99 recommended) of the spectrum's total power.
//! Bins at `f <= 0` (DC) are left out, because a constant offset, however
//! large, is reproduced exactly by either method and would otherwise mask
//! the motion. The polynomial method is chosen iff `f_p < 1/(20 T)`. A
//! spectrum with no power above DC (a still axis) counts as `f_p = 0`.

use serde::{Deserialize, Serialize};

use super::error::{check_all_finite, check_finite, check_period, CamError};

/// The profile kind in use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CamMethod {
    /// Degree N-1 interpolant, Eq. (1)-(2).
    Polynomial,
    /// Linear interpolant, Eq. (8)-(9).
    PiecewiseLinear,
}

/// The configured choice: fixed, or decided from the spectrum.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CamMethodSetting {
    /// Decide by [`select_method`]'s bandwidth rule.
    Auto,
    /// Always [`CamMethod::Polynomial`].
    Polynomial,
    /// Always [`CamMethod::PiecewiseLinear`].
    PiecewiseLinear,
}

/// The outcome of [`select_method`] and the numbers behind it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MethodDecision {
    /// The method to use.
    pub method: CamMethod,
    /// `f_p`: frequency below which `power_fraction` of the non-DC power lies, Hz.
    pub occupied_bandwidth_hz: f64,
    /// `1/(20 T)`: one tenth of the Nyquist frequency, Hz.
    pub threshold_hz: f64,
    /// The fraction `p` used.
    pub power_fraction: f64,
    /// True when the setting fixed the method and the numbers were only
    /// reported.
    pub forced: bool,
}

/// One tenth of the Nyquist frequency `1/(2T)`, Hz.
pub fn polynomial_threshold_hz(period_s: f64) -> f64 {
    0.1 / (2.0 * period_s)
}

/// The lowest bin frequency at or below which `power_fraction` of the
/// power at `f > 0` lies, Hz (0 when there is no such power).
///
/// `freqs_hz` must be ascending and pair with `power`; power must be finite
/// and non-negative; `power_fraction` in `(0, 1]`.
pub fn occupied_bandwidth_hz(
    freqs_hz: &[f64],
    power: &[f64],
    power_fraction: f64,
) -> Result<f64, CamError> {
    if freqs_hz.len() != power.len() {
        return Err(CamError::LengthMismatch {
            field: "power",
            len: power.len(),
            other_field: "freqs_hz",
            other_len: freqs_hz.len(),
        });
    }
    check_all_finite("freqs_hz", freqs_hz)?;
    check_all_finite("power", power)?;
    check_finite("power_fraction", power_fraction)?;
    if !(power_fraction > 0.0 && power_fraction <= 1.0) {
        return Err(CamError::FractionOutOfRange {
            field: "power_fraction",
            value: power_fraction,
        });
    }
    if let Some(i) = (1..freqs_hz.len()).find(|&i| freqs_hz[i] < freqs_hz[i - 1]) {
        return Err(CamError::NotAscending {
            field: "freqs_hz",
            index: i,
        });
    }
    if let Some(&value) = power.iter().find(|&&p| p < 0.0) {
        return Err(CamError::Negative {
            field: "power",
            value,
        });
    }
    let bins = || freqs_hz.iter().zip(power).filter(|(f, _)| **f > 0.0);
    let total: f64 = bins().map(|(_, p)| p).sum();
    if total <= 0.0 {
        return Ok(0.0);
    }
    let target = power_fraction * total;
    let mut acc = 0.0;
    let mut last_f = 0.0;
    for (&f, &p) in bins() {
        acc += p;
        last_f = f;
        if acc >= target {
            return Ok(f);
        }
    }
    // Rounding can leave the running sum a hair short of p = 1.
    Ok(last_f)
}

/// Applies the paper's rule (see the [module docs](self)) to a one-sided
/// power spectrum of the motion sampled at `period_s`.
///
/// The bandwidth is computed and reported for every setting, so forced
/// choices can still be checked against the rule in telemetry.
pub fn select_method(
    setting: CamMethodSetting,
    freqs_hz: &[f64],
    power: &[f64],
    period_s: f64,
    power_fraction: f64,
) -> Result<MethodDecision, CamError> {
    check_period("period_s", period_s)?;
    let occupied_bandwidth_hz = occupied_bandwidth_hz(freqs_hz, power, power_fraction)?;
    let threshold_hz = polynomial_threshold_hz(period_s);
    let (method, forced) = match setting {
        CamMethodSetting::Auto if occupied_bandwidth_hz < threshold_hz => {
            (CamMethod::Polynomial, false)
        }
        CamMethodSetting::Auto => (CamMethod::PiecewiseLinear, false),
        CamMethodSetting::Polynomial => (CamMethod::Polynomial, true),
        CamMethodSetting::PiecewiseLinear => (CamMethod::PiecewiseLinear, true),
    };
    Ok(MethodDecision {
        method,
        occupied_bandwidth_hz,
        threshold_hz,
        power_fraction,
        forced,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const T: f64 = 0.01;

    /// 0..50 Hz in 0.5 Hz bins, a line at `peak_hz` plus a small floor.
    fn spectrum(peak_hz: f64) -> (Vec<f64>, Vec<f64>) {
        let f: Vec<f64> = (0..=100).map(|i| i as f64 * 0.5).collect();
        let p = f
            .iter()
            .map(|&fi| if fi == peak_hz { 1.0 } else { 1e-6 })
            .collect();
        (f, p)
    }

    #[test]
    fn threshold_is_a_tenth_of_nyquist() {
        // T = 10 ms: Nyquist 50 Hz, threshold 5 Hz.
        assert!((polynomial_threshold_hz(T) - 5.0).abs() < 1e-12);
    }

    #[test]
    fn slow_motion_is_polynomial_fast_is_piecewise() {
        let (f, p) = spectrum(1.0);
        let d = select_method(CamMethodSetting::Auto, &f, &p, T, 0.99).unwrap();
        assert_eq!(d.method, CamMethod::Polynomial);
        assert_eq!(d.occupied_bandwidth_hz, 1.0);
        let (f, p) = spectrum(8.0);
        let d = select_method(CamMethodSetting::Auto, &f, &p, T, 0.99).unwrap();
        assert_eq!(d.method, CamMethod::PiecewiseLinear);
        assert_eq!(d.occupied_bandwidth_hz, 8.0);
        // Exactly at the threshold is not "less than".
        let (f, p) = spectrum(5.0);
        let d = select_method(CamMethodSetting::Auto, &f, &p, T, 0.99).unwrap();
        assert_eq!(d.method, CamMethod::PiecewiseLinear);
    }

    #[test]
    fn dc_is_ignored_and_forced_settings_report() {
        let f = [0.0, 1.0, 10.0];
        let p = [1e6, 1.0, 0.001];
        let d = select_method(CamMethodSetting::PiecewiseLinear, &f, &p, T, 0.99).unwrap();
        assert_eq!(d.method, CamMethod::PiecewiseLinear);
        assert!(d.forced);
        assert_eq!(d.occupied_bandwidth_hz, 1.0);
        // 2% of the power at 10 Hz pushes f_99 there.
        let p = [0.0, 0.98, 0.02];
        assert_eq!(occupied_bandwidth_hz(&f, &p, 0.99).unwrap(), 10.0);
        assert_eq!(
            occupied_bandwidth_hz(&f, &[5.0, 0.0, 0.0], 0.99).unwrap(),
            0.0
        );
    }

    #[test]
    fn settings_deserialize_snake_case() {
        #[derive(Deserialize)]
        struct C {
            a: CamMethodSetting,
            b: CamMethodSetting,
            c: CamMethod,
        }
        let c: C =
            toml::from_str("a = \"auto\"\nb = \"piecewise_linear\"\nc = \"polynomial\"").unwrap();
        assert_eq!(c.a, CamMethodSetting::Auto);
        assert_eq!(c.b, CamMethodSetting::PiecewiseLinear);
        assert_eq!(c.c, CamMethod::Polynomial);
    }

    #[test]
    fn rejects_bad_spectra() {
        assert!(matches!(
            occupied_bandwidth_hz(&[0.0, 1.0], &[1.0], 0.99),
            Err(CamError::LengthMismatch { .. })
        ));
        assert!(matches!(
            occupied_bandwidth_hz(&[1.0, 0.5], &[1.0, 1.0], 0.99),
            Err(CamError::NotAscending {
                field: "freqs_hz",
                index: 1
            })
        ));
        assert!(matches!(
            occupied_bandwidth_hz(&[0.0, 1.0], &[1.0, -1.0], 0.99),
            Err(CamError::Negative { field: "power", .. })
        ));
        assert!(matches!(
            occupied_bandwidth_hz(&[0.0, 1.0], &[1.0, 1.0], 0.0),
            Err(CamError::FractionOutOfRange { .. })
        ));
        assert!(matches!(
            select_method(CamMethodSetting::Auto, &[0.0], &[1.0], 0.0, 0.99),
            Err(CamError::NonPositivePeriod {
                field: "period_s",
                ..
            })
        ));
    }
}
