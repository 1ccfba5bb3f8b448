//! Baseline correction: removal of the mean or of a least-squares polynomial
//! trend.
//!
//! The fit uses Legendre polynomials on the sample index mapped to [−1, 1],
//! orthonormalised over the actual samples by modified Gram–Schmidt. That
//! avoids the normal equations of the monomial basis, whose condition number
//! grows like 10^degree and ruins the fit of long records well before the
//! degrees used in strong-motion processing (up to ~6).

use super::SignalError;

/// Returns `x` minus its mean (an empty input stays empty).
pub fn remove_mean(x: &[f64]) -> Vec<f64> {
    if x.is_empty() {
        return Vec::new();
    }
    let mean = x.iter().sum::<f64>() / x.len() as f64;
    x.iter().map(|v| v - mean).collect()
}

/// The least-squares polynomial of `degree` in time through `x`, evaluated
/// at each sample.
///
/// Needs more samples than `degree` (degree 0 is the mean).
pub fn polynomial_trend(x: &[f64], degree: usize) -> Result<Vec<f64>, SignalError> {
    let n = x.len();
    if n <= degree {
        return Err(SignalError::TooShort {
            operation: "polynomial trend fit",
            needed: degree + 1,
            got: n,
        });
    }
    let basis = orthonormal_basis(n, degree);
    let mut trend = vec![0.0; n];
    for q in &basis {
        let coeff: f64 = q.iter().zip(x).map(|(a, b)| a * b).sum();
        for (t, v) in trend.iter_mut().zip(q) {
            *t += coeff * v;
        }
    }
    Ok(trend)
}

/// Returns `x` minus its least-squares polynomial trend of `degree`
/// (0: mean, 1: straight line).
pub fn detrend_polynomial(x: &[f64], degree: usize) -> Result<Vec<f64>, SignalError> {
    let trend = polynomial_trend(x, degree)?;
    Ok(x.iter().zip(&trend).map(|(v, t)| v - t).collect())
}

/// Orthonormal (over the `n` samples) basis of polynomials up to `degree`.
fn orthonormal_basis(n: usize, degree: usize) -> Vec<Vec<f64>> {
    let u: Vec<f64> = if n == 1 {
        vec![0.0]
    } else {
        (0..n)
            .map(|i| 2.0 * i as f64 / (n - 1) as f64 - 1.0)
            .collect()
    };
    let mut basis: Vec<Vec<f64>> = Vec::with_capacity(degree + 1);
    let (mut p_prev, mut p) = (vec![0.0; n], vec![1.0; n]);
    for k in 0..=degree {
        let mut q = p.clone();
        // Two sweeps of Gram–Schmidt: the second removes what rounding left
        // of the first ("twice is enough").
        for _ in 0..2 {
            for b in &basis {
                let dot: f64 = q.iter().zip(b).map(|(a, c)| a * c).sum();
                for (qi, bi) in q.iter_mut().zip(b) {
                    *qi -= dot * bi;
                }
            }
        }
        let norm = q.iter().map(|v| v * v).sum::<f64>().sqrt();
        if norm > 0.0 {
            q.iter_mut().for_each(|v| *v /= norm);
            basis.push(q);
        }
        // Legendre recurrence (k+1) P_{k+1} = (2k+1) u P_k − k P_{k−1}.
        let kf = k as f64;
        let next: Vec<f64> = (0..n)
            .map(|i| ((2.0 * kf + 1.0) * u[i] * p[i] - kf * p_prev[i]) / (kf + 1.0))
            .collect();
        p_prev = std::mem::replace(&mut p, next);
    }
    basis
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_is_removed() {
        let y = remove_mean(&[1.0, 2.0, 3.0, 6.0]);
        assert_eq!(y, vec![-2.0, -1.0, 0.0, 3.0]);
        assert!(remove_mean(&[]).is_empty());
    }

    #[test]
    fn polynomial_of_fitted_degree_is_removed_exactly() {
        let n = 20_000;
        let x: Vec<f64> = (0..n)
            .map(|i| {
                let t = i as f64 * 0.005;
                1.5 - 0.3 * t + 0.02 * t * t - 1e-4 * t * t * t
            })
            .collect();
        let r = detrend_polynomial(&x, 3).unwrap();
        assert!(r.iter().all(|v| v.abs() < 1e-9), "{:e}", r[0]);
    }

    #[test]
    fn linear_detrend_leaves_an_orthogonal_signal() {
        // A symmetric-in-time cosine over whole periods has no linear part.
        let n = 1000;
        let x: Vec<f64> = (0..n)
            .map(|i| (2.0 * std::f64::consts::PI * i as f64 / (n - 1) as f64 * 4.0).cos())
            .collect();
        let shifted: Vec<f64> = x
            .iter()
            .enumerate()
            .map(|(i, v)| v + 2.0 + 0.01 * i as f64)
            .collect();
        let r = detrend_polynomial(&shifted, 1).unwrap();
        let mean_x = x.iter().sum::<f64>() / n as f64;
        for (a, b) in r.iter().zip(&x) {
            assert!((a - (b - mean_x)).abs() < 1e-9);
        }
    }

    #[test]
    fn too_few_samples_is_an_error() {
        assert!(polynomial_trend(&[1.0, 2.0], 2).is_err());
        assert_eq!(polynomial_trend(&[4.0], 0).unwrap(), vec![4.0]);
    }
}
