//! The least-squares fit of a sinusoid at a known frequency (what a frequency-response test
//! estimates its gain and phase with): `y = a sin(w t) + b cos(w t) + c`,
//! its complex amplitude `a + j b` (so that `y = Im((a + j b) e^{j w t}) + c`) and the residual.

use nalgebra::{Complex, Matrix3, Vector3};

/// A fitted sinusoid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sinusoid {
    /// The complex amplitude `a + j b`.
    pub amplitude: Complex<f64>,
    /// The constant `c`.
    pub offset: f64,
    /// RMS of `y` minus the fit, over the RMS of the fitted sinusoid (without `c`).
    pub residual: f64,
}

/// Fits `(t, y)` pairs at `w` rad/s; `None` when there are too few points or the basis is
/// degenerate (under three points, or w T a multiple of pi).
pub fn fit(w: f64, samples: &[(f64, f64)]) -> Option<Sinusoid> {
    if samples.len() < 3 {
        return None;
    }
    let mut ata = Matrix3::zeros();
    let mut aty = Vector3::zeros();
    for &(t, y) in samples {
        let row = Vector3::new((w * t).sin(), (w * t).cos(), 1.0);
        ata += row * row.transpose();
        aty += row * y;
    }
    let x = ata.try_inverse()? * aty;
    let (mut res, mut sig) = (0.0, 0.0);
    for &(t, y) in samples {
        let s = x[0] * (w * t).sin() + x[1] * (w * t).cos();
        res += (y - s - x[2]).powi(2);
        sig += s * s;
    }
    Some(Sinusoid {
        amplitude: Complex::new(x[0], x[1]),
        offset: x[2],
        residual: if sig > 0.0 {
            (res / sig).sqrt()
        } else {
            f64::INFINITY
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sinusoid_with_an_offset_and_noise_free_is_recovered_exactly() {
        let w = 1.3;
        let samples: Vec<(f64, f64)> = (0..500)
            .map(|k| {
                let t = k as f64 * 0.01;
                (t, 0.7 * (w * t + 0.4).sin() + 2.0)
            })
            .collect();
        let f = fit(w, &samples).unwrap();
        assert!((f.amplitude.norm() - 0.7).abs() < 1e-12);
        assert!((f.amplitude.arg() - 0.4).abs() < 1e-12);
        assert!((f.offset - 2.0).abs() < 1e-12);
        assert!(f.residual < 1e-10);
    }

    #[test]
    fn a_harmonic_shows_in_the_residual() {
        let w = 2.0;
        let samples: Vec<(f64, f64)> = (0..2000)
            .map(|k| {
                let t = k as f64 * 0.01;
                (t, (w * t).sin() + 0.1 * (3.0 * w * t).sin())
            })
            .collect();
        let f = fit(w, &samples).unwrap();
        assert!((f.residual - 0.1).abs() < 0.01, "{}", f.residual);
    }
}
