//! Cumulative trapezoid integration of uniformly sampled signals.

/// Running integral of `x` sampled every `sample_period_s`, starting at
/// `initial`: `y[0] = initial`, `y[i] = y[i−1] + T (x[i−1] + x[i]) / 2`.
///
/// The output has the input's length. The trapezoid rule is exact for
/// piecewise-linear signals; for a sinusoid at frequency f it underestimates
/// the amplitude by about (2π f T)²/12 (0.8 % at 10 Hz sampled at 200 Hz,
/// 2e-4 at 1.5 Hz).
pub fn cumulative_trapezoid(x: &[f64], sample_period_s: f64, initial: f64) -> Vec<f64> {
    let mut y = Vec::with_capacity(x.len());
    let mut acc = initial;
    let half = 0.5 * sample_period_s;
    for (i, &v) in x.iter().enumerate() {
        if i > 0 {
            acc += half * (x[i - 1] + v);
        }
        y.push(acc);
    }
    y
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn linear_ramp_is_integrated_exactly() {
        let y = cumulative_trapezoid(&[0.0, 1.0, 2.0, 3.0], 0.5, 1.0);
        assert_eq!(y, vec![1.0, 1.25, 2.0, 3.25]);
        assert!(cumulative_trapezoid(&[], 0.1, 0.0).is_empty());
    }

    #[test]
    fn constant_acceleration_gives_exact_parabola() {
        let (a_m_s2, dt) = (2.5, 0.01);
        let a = vec![a_m_s2; 1001];
        let v = cumulative_trapezoid(&a, dt, 0.0);
        let d = cumulative_trapezoid(&v, dt, 0.0);
        for (i, di) in d.iter().enumerate() {
            let t = i as f64 * dt;
            assert!((di - 0.5 * a_m_s2 * t * t).abs() < 1e-9);
        }
    }

    #[test]
    fn double_integral_of_cosine_acceleration_matches_analytic_displacement() {
        // a = −A ω² cos ωt  ⇒  v = −A ω sin ωt (v0 = 0), d = A cos ωt (d0 = A).
        let (amp_m, f_hz, dt) = (0.1, 1.5, 0.005);
        let w = 2.0 * PI * f_hz;
        let a: Vec<f64> = (0..4000)
            .map(|i| -amp_m * w * w * (w * i as f64 * dt).cos())
            .collect();
        let v = cumulative_trapezoid(&a, dt, 0.0);
        let d = cumulative_trapezoid(&v, dt, amp_m);
        // Each integration loses (ωT)²/12 of the amplitude of (cos ωt − 1).
        let tol = 4.4 * (w * dt).powi(2) / 12.0 * amp_m;
        for (i, di) in d.iter().enumerate() {
            let exact = amp_m * (w * i as f64 * dt).cos();
            assert!((di - exact).abs() < tol, "{i}: {di} vs {exact}");
        }
    }
}
