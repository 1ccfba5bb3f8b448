//! Elastic response spectra and the scores used to compare a reproduced
//! motion's spectrum or waveform with its target.
//!
//! [`response_spectrum`] integrates a linear single-degree-of-freedom
//! oscillator `u'' + 2ζω u' + ω² u = −a_g(t)` from rest with the exact
//! recurrence for an input linear between samples (Nigam and Jennings 1969;
//! the "piecewise exact" method of Chopra, *Dynamics of Structures*, §5.2).
//! The state is carried as `(ω² u, ω u')`, both in m/s², so the
//! coefficients depend only on the dimensionless step `h = ω T` and on ζ,
//! and no `ω²` can overflow. Chopra's closed-form `C` and `D` are `O(h²)`
//! differences of `O(ζ/h)` terms (off by ~1e-4 for a 100 s oscillator with
//! ζ = 0.05 at 1 kHz), so for `h ≤ 1` the same coefficients are summed from
//! the Taylor series of the step's matrix exponential instead.
//!
//! [`log_frequencies`] builds the usual log-spaced frequency grid, and
//! [`share_outside`], [`nrmse`] and [`peak_error_ratio`] score an achieved
//! spectrum or waveform against a target.

use std::fmt::Display;

use super::{check_period, SignalError};

/// Largest `h = ω T` for which the coefficients are summed as a series.
/// Below it the closed form cancels; above it the series would need many
/// terms whose sizes (up to `(3h)^j / j!`) cost digits.
const SERIES_LIMIT: f64 = 1.0;

/// Cap on the series length; for `h ≤ 1` about 25 terms are summed.
const SERIES_MAX_TERMS: usize = 60;

/// Pseudo-spectral acceleration `PSA(f) = ω² max_t |u(t)|`, in m/s², of a
/// linear oscillator of natural frequency `f` (ω = 2π f) and damping ratio
/// `damping` under the base acceleration `accel_m_s2` sampled every
/// `period_s`, one value per entry of `frequencies_hz`.
///
/// The oscillator starts at rest at the first sample and the input is taken
/// as linear between samples, for which the recurrence is exact whatever
/// the step: a frequency at or above the Nyquist frequency `1 / (2
/// period_s)` is therefore accepted and gives the exact response to the
/// piecewise-linear input (tending to the zero-period acceleration
/// `max |a_g|` for a very stiff oscillator). The peak is taken at the sample
/// instants only, so for an oscillator period of a few samples a peak
/// between samples can be missed. No frequencies give an empty spectrum.
///
/// # Errors
///
/// [`SignalError::TooShort`] with fewer than 2 samples;
/// [`SignalError::InvalidParameter`] for a non-finite sample (the reason
/// names its index), a `damping` outside `[0, 1)`, a frequency that is not
/// finite and positive (or so large that `2π f T` overflows), or a bad
/// `period_s`.
pub fn response_spectrum(
    accel_m_s2: &[f64],
    period_s: f64,
    damping: f64,
    frequencies_hz: &[f64],
) -> Result<Vec<f64>, SignalError> {
    let end = [accel_m_s2.len()];
    let spectra = response_spectra_until(accel_m_s2, period_s, damping, frequencies_hz, &end)?;
    Ok(spectra.into_iter().next().unwrap_or_default())
}

/// The [`response_spectrum`] of each prefix `accel_m_s2[..ends[j]]`, from
/// one pass over the samples per frequency: `out[j][i]` is the PSA at
/// `frequencies_hz[i]` over the first `ends[j]` samples. `ends` may be in
/// any order and repeat.
///
/// # Errors
///
/// Those of [`response_spectrum`] (the whole record is checked, not only the
/// longest prefix), and [`SignalError::InvalidParameter`] for an end outside
/// `2..=accel_m_s2.len()`.
pub fn response_spectra_until(
    accel_m_s2: &[f64],
    period_s: f64,
    damping: f64,
    frequencies_hz: &[f64],
    ends: &[usize],
) -> Result<Vec<Vec<f64>>, SignalError> {
    check_period("period_s", period_s)?;
    let n = accel_m_s2.len();
    if n < 2 {
        return Err(too_short("response spectrum", 2, n));
    }
    if let Some((i, a)) = first_non_finite(accel_m_s2) {
        let reason = format!("sample {i} is not finite ({a})");
        return Err(invalid("accel_m_s2", reason));
    }
    let damping_ok = damping.is_finite() && (0.0..1.0).contains(&damping);
    require(damping_ok, "damping", "must be in [0, 1)", damping)?;
    if let Some((j, e)) = ends.iter().enumerate().find(|(_, e)| !(2..=n).contains(*e)) {
        let reason = format!("end {j} must be in 2..={n}, got {e}");
        return Err(invalid("ends", reason));
    }
    // Validate every frequency before integrating any, so a bad entry at the
    // end of a long grid fails fast.
    let steps = frequencies_hz
        .iter()
        .enumerate()
        .map(|(i, &f)| step_angle(i, f, period_s))
        .collect::<Result<Vec<_>, _>>()?;
    let mut out = vec![Vec::with_capacity(steps.len()); ends.len()];
    let mut peaks = Vec::with_capacity(n);
    for &h in &steps {
        peaks.clear();
        let recurrence = if h <= SERIES_LIMIT {
            Recurrence::series(h, damping)
        } else {
            Recurrence::closed_form(h, damping)
        };
        peaks.extend(recurrence.running_peaks(accel_m_s2));
        for (spectrum, &e) in out.iter_mut().zip(ends) {
            // `peaks[k]` covers the prefix of length k + 1.
            spectrum.push(peaks.get(e - 1).copied().unwrap_or(0.0));
        }
    }
    Ok(out)
}

/// Shorthand for the error of a signal too short for `operation`.
fn too_short(operation: &'static str, needed: usize, got: usize) -> SignalError {
    SignalError::TooShort {
        operation,
        needed,
        got,
    }
}

/// Shorthand for the error of a parameter outside its domain.
fn invalid(name: &'static str, reason: String) -> SignalError {
    SignalError::InvalidParameter { name, reason }
}

/// `Ok` when `ok`, else the error for parameter `name` breaking `rule`,
/// formatted only then so that passing checks cost nothing.
fn require(ok: bool, name: &'static str, rule: &str, got: impl Display) -> Result<(), SignalError> {
    if ok {
        Ok(())
    } else {
        Err(invalid(name, format!("{rule}, got {got}")))
    }
}

/// Index and value of the first non-finite entry, if any.
fn first_non_finite(x: &[f64]) -> Option<(usize, f64)> {
    x.iter().copied().enumerate().find(|(_, v)| !v.is_finite())
}

/// Dimensionless step `h = 2π f T` for frequency number `index`.
fn step_angle(index: usize, frequency_hz: f64, period_s: f64) -> Result<f64, SignalError> {
    let h = std::f64::consts::TAU * frequency_hz * period_s;
    if frequency_hz.is_finite() && frequency_hz > 0.0 && h.is_finite() {
        return Ok(h);
    }
    let rule = "must be finite, > 0 Hz and give a finite 2π f T";
    let reason = format!("frequency {index} {rule}, got {frequency_hz}");
    Err(invalid("frequencies_hz", reason))
}

/// One step of the exact recurrence on the state `z = ω² u`, `w = ω u'`
/// driven by `p = −a_g`: with `x = [z, w, p, p⁺]`, `z⁺ = disp · x` and
/// `w⁺ = vel · x`. `disp` holds Chopra's A, B, C, D and `vel` his A', B',
/// C', D', each scaled by the power of ω that makes it dimensionless.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Recurrence {
    disp: [f64; 4],
    vel: [f64; 4],
}

impl Recurrence {
    /// Coefficients for step `h = ω T > 0` and damping ratio `0 ≤ ζ < 1`
    /// from Chopra's Table 5.2.1, with `k = ω²` and the state scaling folded in.
    fn closed_form(h: f64, zeta: f64) -> Self {
        let s = (1.0 - zeta * zeta).sqrt();
        let q = zeta / s;
        let (sn, cs) = (s * h).sin_cos();
        let e = (-zeta * h).exp();
        let a = e * (q * sn + cs);
        let two_zeta_h = 2.0 * zeta / h;
        let one_m_2z2 = 1.0 - 2.0 * zeta * zeta;
        let c = two_zeta_h + e * ((one_m_2z2 / (s * h) - q) * sn - (1.0 + two_zeta_h) * cs);
        let d = 1.0 - two_zeta_h + e * (-one_m_2z2 / (s * h) * sn + two_zeta_h * cs);
        let cp = -1.0 / h + e * ((1.0 / s + q / h) * sn + cs / h);
        Self {
            disp: [a, e * sn / s, c, d],
            vel: [-e * sn / s, e * (cs - q * sn), cp, (1.0 - a) / h],
        }
    }

    /// The same coefficients, for `h ≥ 0`, from the series of `exp(K)`, `K = h [[0, 1],
    /// [−1, −2ζ]]`: with `Tⱼ = Kʲ / j!`, the transition matrix is `Σ Tⱼ`,
    /// and the responses to the input at the start and end of the step are
    /// `h Σ Tⱼ / (j + 2)` and `h Σ Tⱼ / ((j + 1)(j + 2))`, of which only the
    /// second column is needed because the input enters the velocity row.
    fn series(h: f64, zeta: f64) -> Self {
        let k = [[0.0, h], [-h, -2.0 * zeta * h]];
        let mut term = [[1.0, 0.0], [0.0, 1.0]];
        let mut phi = [[0.0; 2]; 2];
        let (mut now, mut next) = ([0.0; 2], [0.0; 2]);
        // The smallest coefficient, d, is about h²/6, so terms are summed
        // until they are negligible relative to h, not to 1.
        let tol = f64::EPSILON * 1e-2 * h;
        for j in 0..SERIES_MAX_TERMS {
            let jf = j as f64;
            let mut product = [[0.0; 2]; 2];
            let mut largest = 0.0_f64;
            for r in 0..2 {
                for col in 0..2 {
                    phi[r][col] += term[r][col];
                    let v = (term[r][0] * k[0][col] + term[r][1] * k[1][col]) / (jf + 1.0);
                    product[r][col] = v;
                    largest = largest.max(v.abs());
                }
                now[r] += term[r][1] / (jf + 2.0);
                next[r] += term[r][1] / ((jf + 1.0) * (jf + 2.0));
            }
            term = product;
            if largest <= tol {
                break;
            }
        }
        Self {
            disp: [phi[0][0], phi[0][1], h * now[0], h * next[0]],
            vel: [phi[1][0], phi[1][1], h * now[1], h * next[1]],
        }
    }

    /// Running peak of `|ω² u|` over the sample instants, one value per
    /// sample, starting from rest (so the first is 0).
    fn running_peaks<'a>(&'a self, accel_m_s2: &'a [f64]) -> impl Iterator<Item = f64> + 'a {
        let dot = |c: &[f64; 4], x: &[f64; 4]| c.iter().zip(x).map(|(c, x)| c * x).sum::<f64>();
        let steps = accel_m_s2
            .windows(2)
            .scan([0.0_f64; 3], move |state, pair| {
                let [z, w, peak] = *state;
                let x = [z, w, -pair[0], -pair[1]];
                let z = dot(&self.disp, &x);
                *state = [z, dot(&self.vel, &x), peak.max(z.abs())];
                Some(state[2])
            });
        std::iter::once(0.0).chain(steps)
    }
}

/// `points` frequencies spaced evenly in logarithm from `lo_hz` to `hi_hz`,
/// both included exactly.
///
/// # Errors
///
/// [`SignalError::InvalidParameter`] unless `points ≥ 2` and
/// `0 < lo_hz < hi_hz` are finite, or when `points` values cannot be
/// allocated.
pub fn log_frequencies(lo_hz: f64, hi_hz: f64, points: usize) -> Result<Vec<f64>, SignalError> {
    require(points >= 2, "points", "must be at least 2", points)?;
    let lo_ok = lo_hz.is_finite() && lo_hz > 0.0;
    require(lo_ok, "lo_hz", "must be finite and > 0 Hz", lo_hz)?;
    let hi_ok = hi_hz.is_finite() && hi_hz > lo_hz;
    require(hi_ok, "hi_hz", "must be finite and > lo_hz", hi_hz)?;
    let mut out = Vec::new();
    // A huge `points` must come back as an error, not an allocation abort.
    out.try_reserve_exact(points)
        .map_err(|e| invalid("points", format!("cannot allocate: {e}")))?;
    // Difference of logs rather than ln(hi / lo), which overflows for
    // extreme but finite bounds.
    let (ln_lo, span) = (lo_hz.ln(), hi_hz.ln() - lo_hz.ln());
    let last = points - 1;
    out.push(lo_hz);
    out.extend((1..last).map(|i| (ln_lo + span * i as f64 / last as f64).exp()));
    out.push(hi_hz);
    Ok(out)
}

/// Share, in `[0, 1]`, of the ordinates `i` whose ratio
/// `achieved[i] / target[i]` lies outside `[1 − lower, 1 + upper]` (bounds
/// included in the band). `lower` and `upper` are tolerances as fractions,
/// e.g. 0.1 and 0.3. A target ordinate `≤ 0` has no meaningful ratio: it
/// counts as outside unless the achieved ordinate is exactly 0 too.
///
/// # Errors
///
/// [`SignalError::InvalidParameter`] when a tolerance is negative or not
/// finite, the lengths differ, or an ordinate is not finite (the reason
/// names it); [`SignalError::TooShort`] when both are empty.
pub fn share_outside(
    achieved: &[f64],
    target: &[f64],
    lower: f64,
    upper: f64,
) -> Result<f64, SignalError> {
    for (name, tol) in [("lower", lower), ("upper", upper)] {
        let ok = tol.is_finite() && tol >= 0.0;
        require(ok, name, "must be a finite fraction >= 0", tol)?;
    }
    let (na, nt) = (achieved.len(), target.len());
    require(na == nt, "achieved", "must have the target's length", na)?;
    if target.is_empty() {
        return Err(too_short("share_outside", 1, 0));
    }
    for (name, values) in [("achieved", achieved), ("target", target)] {
        if let Some((i, v)) = first_non_finite(values) {
            return Err(invalid(name, format!("ordinate {i} is not finite ({v})")));
        }
    }
    let (lo, hi) = (1.0 - lower, 1.0 + upper);
    let outside = achieved
        .iter()
        .zip(target)
        .filter(|&(&a, &t)| (t <= 0.0 && a != 0.0) || (t > 0.0 && !(lo..=hi).contains(&(a / t))))
        .count();
    Ok(outside as f64 / target.len() as f64)
}

/// Largest absolute value, or `None` when a value is not finite.
fn finite_peak(x: &[f64]) -> Option<f64> {
    x.iter()
        .try_fold(0.0_f64, |m, &v| v.is_finite().then(|| m.max(v.abs())))
}

/// Normalised root-mean-square error `sqrt(Σ (a − t)² / Σ t²)`.
///
/// `None` when the lengths differ, the slices are empty, a value is not
/// finite, or the target is identically zero.
pub fn nrmse(achieved: &[f64], target: &[f64]) -> Option<f64> {
    if achieved.len() != target.len() {
        return None;
    }
    let target_peak = finite_peak(target).filter(|&p| p > 0.0)?;
    // Scaling by the largest magnitude keeps the squares from overflowing
    // or underflowing; the ratio is scale-free.
    let scale = finite_peak(achieved)?.max(target_peak);
    let (mut error, mut energy) = (0.0, 0.0);
    for (&a, &t) in achieved.iter().zip(target) {
        let (a, t) = (a / scale, t / scale);
        error += (a - t) * (a - t);
        energy += t * t;
    }
    Some((error / energy).sqrt()).filter(|v| v.is_finite())
}

/// Relative error of the peak magnitude, `|max|a| − max|t|| / max|t|`.
///
/// The slices may differ in length. `None` when either is empty, a value is
/// not finite, the target's peak is 0, or the ratio overflows.
pub fn peak_error_ratio(achieved: &[f64], target: &[f64]) -> Option<f64> {
    if achieved.is_empty() || target.is_empty() {
        return None;
    }
    let pt = finite_peak(target).filter(|&p| p > 0.0)?;
    let pa = finite_peak(achieved)?;
    Some((pa - pt).abs() / pt).filter(|v| v.is_finite())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{PI, TAU};

    fn assert_rel(got: f64, want: f64, tol: f64, what: &str) {
        let rel = ((got - want) / want).abs();
        assert!(
            rel < tol,
            "{what}: {got} vs {want} (relative error {rel:.1e})"
        );
    }

    fn psa(accel: &[f64], dt: f64, zeta: f64, f: f64) -> f64 {
        response_spectrum(accel, dt, zeta, &[f]).unwrap()[0]
    }

    /// The reason of an `InvalidParameter` error for parameter `want`.
    fn bad<T: std::fmt::Debug>(r: Result<T, SignalError>, want: &str) -> String {
        match r {
            Err(SignalError::InvalidParameter { name, reason }) if name == want => reason,
            other => panic!("expected InvalidParameter {want}, got {other:?}"),
        }
    }

    /// A few incommensurate sines: broadband enough to excite every tested
    /// oscillator, deterministic.
    fn multi_sine(dt: f64, n: usize) -> Vec<f64> {
        let sine = |a: f64, f: f64, phase: f64, t: f64| a * (TAU * f * t + phase).sin();
        let at = |t| sine(0.8, 0.7, 0.0, t) + sine(0.5, 2.3, 0.4, t) + sine(0.3, 5.9, 1.1, t);
        (0..n)
            .map(|i| at(i as f64 * dt) + sine(0.2, 13.1, 2.0, i as f64 * dt))
            .collect()
    }

    #[test]
    fn step_response_peaks_match_closed_form() {
        // u = −(a0/ω²)[1 − e^(−ζωt)(cos ω_d t + ζ/√(1−ζ²) sin ω_d t)] peaks
        // first (and highest) at ω_d t = π. Choosing ω_d = 2π f puts the
        // peak on a sample at t = 1/(2f). T = 0.25 s (h > 1, closed-form
        // path) is exact because a constant is linear; f = 0.02 at 1 kHz
        // (h ≈ 1.3e-4) is deep in the series path.
        let a0 = 3.0;
        for zeta in [0.0_f64, 0.02, 0.05, 0.2] {
            let s = (1.0 - zeta * zeta).sqrt();
            let want = a0 * (1.0 + (-zeta * PI / s).exp());
            for (dt, f, n) in [(0.001, 1.0, 2001), (0.25, 1.0, 9), (0.001, 0.02, 30_001)] {
                let got = psa(&vec![a0; n], dt, zeta, f / s);
                assert_rel(got, want, 1e-9, &format!("ζ {zeta} T {dt} f {f}"));
            }
        }
    }

    #[test]
    fn harmonic_input_gives_steady_state_amplitude() {
        // Steady |u| = a0 / (ω² √((1 − r²)² + (2ζr)²)), so PSA = a0 / √(…),
        // 10 a0 at resonance. Off resonance the start-up transient would add
        // to the peak, so the input is faded in over 20 s with a raised
        // cosine (slow enough that the oscillator follows the steady state),
        // then held for 40 s (ζωt ≈ 12.6). At resonance the transient only
        // delays the build-up, so the fade there lasts one sample.
        let (a0, f0, zeta, dt) = (1.5, 1.0, 0.05, 0.005);
        for (r, fade_s, tol) in [(0.5, 20.0, 0.01), (1.0, dt, 0.005), (2.0, 20.0, 0.01)] {
            let accel: Vec<f64> = (0..12_000)
                .map(|i| {
                    let t = i as f64 * dt;
                    let fade = 0.5 - 0.5 * (PI * (t / fade_s).min(1.0)).cos();
                    a0 * fade * (TAU * r * f0 * t).sin()
                })
                .collect();
            let want = a0 / ((1.0 - r * r).powi(2) + (2.0 * zeta * r).powi(2)).sqrt();
            assert_rel(psa(&accel, dt, zeta, f0), want, tol, &format!("r {r}"));
        }
    }

    #[test]
    fn rigid_oscillator_gives_peak_ground_acceleration() {
        let dt = 0.01;
        let accel = multi_sine(dt, 1000);
        let pga = accel.iter().fold(0.0_f64, |m, a| m.max(a.abs()));
        for f in [200.0, 1000.0] {
            assert_rel(psa(&accel, dt, 0.05, f), pga, 0.01, &format!("{f} Hz"));
        }
    }

    /// Peak `ω² |u|` at the sample instants by classical RK4 with `sub`
    /// steps per sample and the input interpolated linearly.
    fn rk4_psa(accel: &[f64], dt: f64, zeta: f64, f: f64, sub: usize) -> f64 {
        let (w, h) = (TAU * f, dt / sub as f64);
        let rhs = |u: f64, v: f64, a: f64| (v, -a - 2.0 * zeta * w * v - w * w * u);
        let (mut u, mut v, mut peak) = (0.0_f64, 0.0_f64, 0.0_f64);
        for pair in accel.windows(2) {
            let ag = |tau: f64| pair[0] + (pair[1] - pair[0]) * tau / dt;
            for j in 0..sub {
                let t = j as f64 * h;
                let k1 = rhs(u, v, ag(t));
                let k2 = rhs(u + 0.5 * h * k1.0, v + 0.5 * h * k1.1, ag(t + 0.5 * h));
                let k3 = rhs(u + 0.5 * h * k2.0, v + 0.5 * h * k2.1, ag(t + 0.5 * h));
                let k4 = rhs(u + h * k3.0, v + h * k3.1, ag(t + h));
                u += h / 6.0 * (k1.0 + 2.0 * k2.0 + 2.0 * k3.0 + k4.0);
                v += h / 6.0 * (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1);
            }
            peak = peak.max(u.abs());
        }
        w * w * peak
    }

    #[test]
    fn matches_fine_runge_kutta() {
        // 0.5 Hz and 2.3 Hz use the series coefficients, 7, 20 and 70 Hz
        // the closed form; 70 Hz is above the 50 Hz Nyquist frequency.
        let dt = 0.01;
        let accel = multi_sine(dt, 1001);
        let freqs = [0.5, 2.3, 7.0, 20.0, 70.0];
        for zeta in [0.0, 0.05, 0.5] {
            let got = response_spectrum(&accel, dt, zeta, &freqs).unwrap();
            for (&f, &g) in freqs.iter().zip(&got) {
                let want = rk4_psa(&accel, dt, zeta, f, 200);
                assert_rel(g, want, 1e-4, &format!("ζ {zeta} f {f}"));
            }
        }
    }

    #[test]
    fn series_coefficients_match_taylor_expansion_at_tiny_step() {
        // By hand from K = h [[0, 1], [−1, −2ζ]] to second order:
        // c = h²/3 − ζh³/4, d = h²/6 − ζh³/12, dp = h/2 − ζh²/3; the next
        // terms are O(h²) smaller. The closed form is off by ~10 % here.
        let (h, zeta) = (1e-5, 0.05);
        let Recurrence { disp, vel } = Recurrence::series(h, zeta);
        assert_rel(disp[2], h * h / 3.0 - zeta * h.powi(3) / 4.0, 1e-9, "c");
        assert_rel(disp[3], h * h / 6.0 - zeta * h.powi(3) / 12.0, 1e-9, "d");
        assert_rel(vel[3], h / 2.0 - zeta * h * h / 3.0, 1e-9, "dp");
    }

    #[test]
    fn series_and_closed_form_coefficients_agree() {
        for zeta in [0.0, 0.05, 0.5, 0.95] {
            for h in [0.3, 0.7, 1.0, 1.5, 2.0] {
                let s = Recurrence::series(h, zeta);
                let c = Recurrence::closed_form(h, zeta);
                let pairs = s.disp.iter().chain(&s.vel).zip(c.disp.iter().chain(&c.vel));
                for (i, (x, y)) in pairs.enumerate() {
                    let what = format!("ζ {zeta} h {h} coeff {i}: {x} vs {y}");
                    assert!((x - y).abs() < 1e-12, "{what}");
                }
            }
        }
    }

    #[test]
    fn response_spectrum_refuses_bad_input() {
        let ok = [0.0, 1.0, 0.5, -0.2];
        let nan = [0.0, 1.0, 2.0, f64::NAN];
        let reason = bad(response_spectrum(&nan, 0.01, 0.05, &[1.0]), "accel_m_s2");
        assert!(reason.contains("sample 3"), "{reason}");
        for zeta in [1.0, -0.01, f64::NAN, f64::INFINITY] {
            bad(response_spectrum(&ok, 0.01, zeta, &[1.0]), "damping");
        }
        for f in [0.0, -1.0, f64::NAN, f64::INFINITY, f64::MAX] {
            let spectrum = response_spectrum(&ok, 0.01, 0.05, &[1.0, f]);
            let reason = bad(spectrum, "frequencies_hz");
            assert!(reason.contains("frequency 1"), "{reason}");
        }
        bad(response_spectrum(&ok, 0.0, 0.05, &[1.0]), "period_s");
        for short in [&[][..], &[1.0][..]] {
            assert!(matches!(
                response_spectrum(short, 0.01, 0.05, &[1.0]),
                Err(SignalError::TooShort { needed: 2, .. })
            ));
        }
        assert_eq!(response_spectrum(&ok, 0.01, 0.05, &[]), Ok(vec![]));
    }

    #[test]
    fn spectra_until_match_spectra_of_prefixes() {
        let (dt, freqs) = (0.01, [0.5, 3.0, 70.0]);
        let accel = multi_sine(dt, 600);
        let ends = [600, 2, 250, 250, 17];
        let got = response_spectra_until(&accel, dt, 0.05, &freqs, &ends).unwrap();
        for (spectrum, &e) in got.iter().zip(&ends) {
            let whole = response_spectrum(&accel[..e], dt, 0.05, &freqs);
            assert_eq!(Ok(spectrum.clone()), whole, "end {e}");
        }
        for e in [0, 1, 601] {
            let r = response_spectra_until(&accel, dt, 0.05, &freqs, &[e]);
            bad(r, "ends");
        }
    }

    #[test]
    fn log_frequencies_are_geometric_with_exact_ends() {
        let f = log_frequencies(0.1, 100.0, 4).unwrap();
        assert_eq!((f[0], f[3]), (0.1, 100.0));
        for (got, want) in f.iter().zip([0.1, 1.0, 10.0, 100.0]) {
            assert_rel(*got, want, 1e-14, "grid");
        }
        assert_eq!(log_frequencies(2.0, 3.0, 2), Ok(vec![2.0, 3.0]));
        bad(log_frequencies(1.0, 2.0, 1), "points");
        bad(log_frequencies(0.0, 2.0, 5), "lo_hz");
        bad(log_frequencies(2.0, 2.0, 5), "hi_hz");
        bad(log_frequencies(1.0, f64::INFINITY, 5), "hi_hz");
        bad(log_frequencies(1.0, 2.0, usize::MAX), "points");
    }

    #[test]
    fn share_outside_counts_by_hand() {
        // Ratios 0.95 in, 0.85 out (< 0.9), 1.25 in, 1.31 out (> 1.3);
        // target 0 with achieved 0 in, with achieved 0.1 out: 3 of 6.
        let target = [1.0, 1.0, 2.0, 1.0, 0.0, 0.0];
        let achieved = [0.95, 0.85, 2.5, 1.31, 0.0, 0.1];
        assert_eq!(share_outside(&achieved, &target, 0.1, 0.3), Ok(0.5));
        // Band edges are inside: exact binary ratios 0.5 and 1.5.
        assert_eq!(share_outside(&[0.5, 1.5], &[1.0, 1.0], 0.5, 0.5), Ok(0.0));
        bad(share_outside(&[1.0], &[1.0, 2.0], 0.1, 0.3), "achieved");
        let empty = share_outside(&[], &[], 0.1, 0.3);
        assert!(matches!(empty, Err(SignalError::TooShort { .. })));
        bad(share_outside(&[1.0], &[1.0], -0.1, 0.3), "lower");
        bad(share_outside(&[1.0], &[1.0], 0.1, f64::NAN), "upper");
        let reason = bad(
            share_outside(&[1.0, 1.0], &[1.0, f64::NAN], 0.1, 0.3),
            "target",
        );
        assert!(reason.contains("ordinate 1"), "{reason}");
    }

    #[test]
    fn nrmse_and_peak_error_by_hand() {
        // Σ(a−t)² = 1, Σt² = 9.
        let v = nrmse(&[1.0, 2.0, 3.0], &[1.0, 2.0, 2.0]).unwrap();
        assert!((v - 1.0 / 3.0).abs() < 1e-15, "{v}");
        // Same at a scale whose squares would overflow.
        let v = nrmse(&[1e300, 2e300, 3e300], &[1e300, 2e300, 2e300]).unwrap();
        assert!((v - 1.0 / 3.0).abs() < 1e-15, "{v}");
        assert_eq!(nrmse(&[1.0], &[0.0]), None);
        assert_eq!(nrmse(&[1.0], &[1.0, 2.0]), None);
        assert_eq!(nrmse(&[], &[]), None);
        assert_eq!(nrmse(&[f64::NAN], &[1.0]), None);
        // Peaks 1.2 and 1.0.
        let p = peak_error_ratio(&[0.5, -1.2], &[1.0, -0.8, 0.3]).unwrap();
        assert!((p - 0.2).abs() < 1e-12, "{p}");
        assert_eq!(peak_error_ratio(&[1.0], &[0.0, -0.0]), None);
        assert_eq!(peak_error_ratio(&[1.0], &[]), None);
        assert_eq!(peak_error_ratio(&[f64::INFINITY], &[1.0]), None);
    }
}
