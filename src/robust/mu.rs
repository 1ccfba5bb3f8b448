//! Structured singular value `mu_Delta(M)` for `Delta = diag(delta_1, ..., delta_n)`, one scalar
//! per block (Eq. 35 has two: `delta_m`, `delta_c`; Fig. 11 and Table 1 report `sup_w mu`).
//!
//! `mu(M) = 1 / min{ max|delta_i| : det(I - Delta M) = 0 }`. Three computations:
//!
//! - [`mu_upper_dscaling`]: `mu <= inf_D sigma_bar(D M D^-1)`, `D = diag(d_1, .., d_{n-1}, 1) > 0`.
//!   `sigma_bar(e^X M e^-X)` is convex in the diagonal `X` (Sezginer and Overton, 1990), so a
//!   golden-section search on `log d` finds the infimum for `n = 2`; for `n > 2` cyclic coordinate
//!   searches give a valid bound, tight unless the search stalls at a kink. The infimum equals
//!   `mu` when `2S + F <= 3` (Packard and Doyle, 1993); a 1x1 scalar block is a full block, so
//!   with `n <= 3` blocks (`S = 0`, `F = n`) it is exact: the two blocks of Eq. 35 and the three
//!   of the robust-performance problem both qualify.
//! - [`mu_lower_power_iteration`]: the power iteration of Packard, Fan and Doyle (1988) for
//!   `mu = max_Q rho(Q M)` over diagonal unitary `Q`. Any `Q` it visits gives a valid lower bound
//!   `rho(Q M)`, so the result is a lower bound even if the iteration cycles.
//! - [`mu_real_two_scalar`]: the exact `mu` for two *real* scalars (parametric uncertainty, as
//!   `m` and `c` really are). `det(I - Delta M) = 1 - a d1 - d d2 + e d1 d2` with `a = M11`,
//!   `d = M22`, `e = det M`; its real zeros are the real roots of one quadratic (the imaginary
//!   part of `(a d1 - 1) conj(e d1 - d)`), or, when `M` is real, a hyperbola whose point of least
//!   max-norm lies on a diagonal `d2 = +-d1` or an axis. Every candidate is checked by
//!   substitution.

use nalgebra::{DMatrix, DVector, Schur};
use serde::Serialize;

use super::freq::{golden_max, golden_min, sigma_max};
use super::model::C64;
use super::{Result, RobustError};

/// Bounds on the complex `mu` of a matrix with scalar blocks.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MuBounds {
    /// D-scaling upper bound.
    pub upper: f64,
    /// Lower bound `rho(Q M)` for the best `Q` found.
    pub lower: f64,
    /// The scaling `d_i` (last entry 1) achieving `upper`.
    pub d_scaling: Vec<f64>,
}

fn check_square(m: &DMatrix<C64>) -> Result<usize> {
    let n = m.nrows();
    if n == 0 || m.ncols() != n {
        return Err(RobustError::Dimension(format!(
            "mu needs a non-empty square matrix, got {}x{}",
            n,
            m.ncols()
        )));
    }
    if let Some(v) = m.iter().find(|v| !v.re.is_finite() || !v.im.is_finite()) {
        return Err(RobustError::NonFinite {
            field: "matrix entry",
            value: if v.re.is_finite() { v.im } else { v.re },
        });
    }
    Ok(n)
}

/// `sigma_bar(D M D^-1)` with `D = diag(e^x_1, ..., e^x_{n-1}, 1)`.
fn scaled_sigma(m: &DMatrix<C64>, x: &[f64]) -> Result<f64> {
    let n = m.nrows();
    let d = |i: usize| if i + 1 < n { x[i].exp() } else { 1.0 };
    let scaled = DMatrix::from_fn(n, n, |i, k| m[(i, k)] * (d(i) / d(k)));
    sigma_max(&scaled)
}

/// Half-width of each search bracket in `log d`: e^30 ~ 1e13 covers any useful scaling while
/// keeping `D M D^-1` representable.
const LOG_D_SPAN: f64 = 30.0;

/// D-scaling upper bound on the complex `mu` of `m` with `n` scalar blocks; returns the bound and
/// the scaling `d` (last entry 1).
pub fn mu_upper_dscaling(m: &DMatrix<C64>) -> Result<(f64, Vec<f64>)> {
    let n = check_square(m)?;
    if n == 1 {
        return Ok((m[(0, 0)].norm(), vec![1.0]));
    }
    if n == 2 {
        let (m12, m21) = (m[(0, 1)].norm(), m[(1, 0)].norm());
        if m12 == 0.0 || m21 == 0.0 {
            // Triangular: mu = max|m_ii|, reached only in the limit d -> 0 or infinity.
            let v = m[(0, 0)].norm().max(m[(1, 1)].norm());
            let d = if m12 == 0.0 && m21 == 0.0 {
                1.0
            } else if m12 == 0.0 {
                LOG_D_SPAN.exp()
            } else {
                (-LOG_D_SPAN).exp()
            };
            return Ok((v, vec![d, 1.0]));
        }
        let centre = 0.5 * (m21 / m12).ln();
        let (x, v) = golden_min(
            |x| scaled_sigma(m, &[x]),
            centre - LOG_D_SPAN,
            centre + LOG_D_SPAN,
            1e-12,
        )?;
        let unscaled = sigma_max(m)?;
        return Ok(if unscaled <= v {
            (unscaled, vec![1.0, 1.0])
        } else {
            (v, vec![x.exp(), 1.0])
        });
    }
    let mut x = vec![0.0; n - 1];
    let mut best = scaled_sigma(m, &x)?;
    // Convex in x, so sweeps only stall at kinks of sigma_bar; 50 sweeps of 1e-9-wide golden
    // searches bound the cost of a 3-block robust-performance sweep over a whole grid.
    for _sweep in 0..50 {
        let before = best;
        for k in 0..n - 1 {
            let mut trial = x.clone();
            let (xk, v) = golden_min(
                |t| {
                    trial[k] = t;
                    scaled_sigma(m, &trial)
                },
                x[k] - LOG_D_SPAN,
                x[k] + LOG_D_SPAN,
                1e-9,
            )?;
            if v < best {
                best = v;
                x[k] = xk;
            }
        }
        if before - best <= 1e-10 * before {
            break;
        }
    }
    let mut d: Vec<f64> = x.iter().map(|v| v.exp()).collect();
    d.push(1.0);
    Ok((best, d))
}

/// Spectral radius of a complex square matrix.
fn spectral_radius(m: &DMatrix<C64>) -> Result<f64> {
    let n = m.nrows();
    if n == 1 {
        return Ok(m[(0, 0)].norm());
    }
    if n == 2 {
        let (a, b, c, d) = (m[(0, 0)], m[(0, 1)], m[(1, 0)], m[(1, 1)]);
        let half_tr = (a + d) * 0.5;
        let disc = (half_tr * half_tr - (a * d - b * c)).sqrt();
        return Ok((half_tr + disc).norm().max((half_tr - disc).norm()));
    }
    let schur = Schur::try_new(m.clone(), f64::EPSILON, 100_000)
        .ok_or(RobustError::NoConvergence("complex Schur decomposition"))?;
    // A complex Schur form is triangular, so its diagonal holds the eigenvalues.
    let (_, t) = schur.unpack();
    Ok((0..n).map(|i| t[(i, i)].norm()).fold(0.0, f64::max))
}

/// `rho(M Q)` for `Q = diag(q)`.
fn rho_scaled_columns(m: &DMatrix<C64>, q: &[C64]) -> Result<f64> {
    let n = m.nrows();
    spectral_radius(&DMatrix::from_fn(n, n, |i, k| m[(i, k)] * q[k]))
}

fn unit(z: C64) -> C64 {
    let r = z.norm();
    if r > 0.0 {
        z / r
    } else {
        C64::new(1.0, 0.0)
    }
}

/// Lower bound on the complex `mu` with scalar blocks by the power iteration of Packard, Fan and
/// Doyle: `beta a = M b`, `z_i = |w_i| a_i/|a_i|`, `beta w = M^* z`, `b_i = |a_i| w_i/|w_i|`. At a
/// fixed point `M Q a = beta a` with `q_i = (w_i/|w_i|)/(a_i/|a_i|)`, so `beta <= rho(M Q) <= mu`.
/// Deterministic: it starts from the all-ones vector and from the top right singular vector of
/// `M`, and returns the largest `rho(M Q)` met.
pub fn mu_lower_power_iteration(m: &DMatrix<C64>) -> Result<f64> {
    let n = check_square(m)?;
    if n == 1 {
        return Ok(m[(0, 0)].norm());
    }
    let m_adj = m.adjoint();
    let mut starts = vec![DVector::from_element(n, C64::new(1.0, 0.0))];
    if let Some(svd) = m.clone().try_svd(false, true, f64::EPSILON, 10_000) {
        if let Some(v_t) = svd.v_t {
            let (imax, _) =
                svd.singular_values
                    .iter()
                    .enumerate()
                    .fold(
                        (0, -1.0),
                        |acc, (i, &s)| if s > acc.1 { (i, s) } else { acc },
                    );
            starts.push(v_t.row(imax).adjoint());
        }
    }
    let mut best = 0.0f64;
    for start in starts {
        let mut b = start;
        let mut w: Option<DVector<C64>> = None;
        let mut beta_prev = f64::NAN;
        for _ in 0..500 {
            let mut a = m * &b;
            let beta = a.norm();
            if beta == 0.0 {
                break;
            }
            a /= C64::new(beta, 0.0);
            let w_prev = w.take().unwrap_or_else(|| a.clone());
            let z = DVector::from_fn(n, |i, _| unit(a[i]) * w_prev[i].norm());
            let mut w_new = &m_adj * z;
            let beta_w = w_new.norm();
            if beta_w == 0.0 {
                break;
            }
            w_new /= C64::new(beta_w, 0.0);
            b = DVector::from_fn(n, |i, _| unit(w_new[i]) * a[i].norm());
            if b.norm() == 0.0 {
                break;
            }
            let q: Vec<C64> = (0..n).map(|i| unit(w_new[i]) / unit(a[i])).collect();
            best = best.max(rho_scaled_columns(m, &q)?);
            w = Some(w_new);
            if (beta - beta_prev).abs() <= 1e-14 * beta {
                break;
            }
            beta_prev = beta;
        }
    }
    Ok(best)
}

/// `max_theta rho(diag(e^{j theta}, 1) M)`: for two complex scalar blocks this *is* `mu`
/// (Doyle, 1982), computed on 144 phases and refined by golden section around the best three.
fn two_block_phase_sweep(m: &DMatrix<C64>) -> Result<f64> {
    let rho = |theta: f64| {
        let q = [C64::from_polar(1.0, theta), C64::new(1.0, 0.0)];
        rho_scaled_columns(m, &q)
    };
    let samples = 144;
    let step = std::f64::consts::TAU / samples as f64;
    let values = (0..samples)
        .map(|i| rho(i as f64 * step))
        .collect::<Result<Vec<f64>>>()?;
    let mut order: Vec<usize> = (0..samples).collect();
    order.sort_by(|&i, &j| values[j].total_cmp(&values[i]));
    let mut best = values[order[0]];
    for &i in order.iter().take(3) {
        let centre = i as f64 * step;
        let (_, v) = golden_max(rho, centre - step, centre + step, 1e-12)?;
        best = best.max(v);
    }
    Ok(best)
}

/// Upper and lower bounds on the complex `mu` of `m` with one complex scalar per row/column.
/// For two blocks the lower bound also takes the global phase sweep, so both bounds equal `mu`
/// to rounding.
pub fn mu_complex_scalar(m: &DMatrix<C64>) -> Result<MuBounds> {
    let n = check_square(m)?;
    let (upper, d_scaling) = mu_upper_dscaling(m)?;
    let mut lower = mu_lower_power_iteration(m)?;
    if n == 2 {
        lower = lower.max(two_block_phase_sweep(m)?);
    }
    // The lower bound is attained by a perturbation, so an upper bound below it can only be
    // rounding in the last bits of the SVD.
    Ok(MuBounds {
        upper: upper.max(lower),
        lower,
        d_scaling,
    })
}

/// Real roots of `c2 x^2 + c1 x + c0` (complex coefficients), keeping roots whose imaginary part
/// is negligible.
fn real_roots_complex_quadratic(c2: C64, c1: C64, c0: C64) -> Vec<f64> {
    let scale = c2.norm().max(c1.norm()).max(c0.norm());
    if scale == 0.0 {
        return Vec::new();
    }
    let roots: Vec<C64> = if c2.norm() <= 1e-14 * scale {
        if c1.norm() <= 1e-14 * scale {
            Vec::new()
        } else {
            vec![-c0 / c1]
        }
    } else {
        let disc = (c1 * c1 - c2 * c0 * 4.0).sqrt();
        // Pick the sign that avoids cancellation, then use Vieta for the other root.
        let q = if (c1.conj() * disc).re >= 0.0 {
            (c1 + disc) * -0.5
        } else {
            (c1 - disc) * -0.5
        };
        if q.norm() == 0.0 {
            vec![C64::new(0.0, 0.0)]
        } else {
            vec![q / c2, c0 / q]
        }
    };
    roots
        .into_iter()
        .filter(|r| r.im.abs() <= 1e-9 * r.norm().max(1e-300))
        .map(|r| r.re)
        .collect()
}

/// Exact `mu` for real scalar perturbations: `n = 1` or `n = 2` blocks (see the module docs).
/// Returns 0 when no real perturbation makes `I - Delta M` singular.
pub fn mu_real_two_scalar(m: &DMatrix<C64>) -> Result<f64> {
    let n = check_square(m)?;
    if n == 1 {
        let v = m[(0, 0)];
        return Ok(if v.im.abs() <= 1e-12 * v.norm() {
            v.norm()
        } else {
            0.0
        });
    }
    if n != 2 {
        return Err(RobustError::Dimension(format!(
            "exact real mu is implemented for 1 or 2 scalar blocks, got {n}"
        )));
    }
    let a = m[(0, 0)];
    let d = m[(1, 1)];
    let e = a * d - m[(0, 1)] * m[(1, 0)];
    let f = |d1: f64, d2: f64| C64::new(1.0, 0.0) - a * d1 - d * d2 + e * (d1 * d2);
    let accept = |d1: f64, d2: f64| {
        let size = 1.0 + a.norm() * d1.abs() + d.norm() * d2.abs() + e.norm() * (d1 * d2).abs();
        d1.is_finite() && d2.is_finite() && f(d1, d2).norm() <= 1e-9 * size
    };
    let mut candidates: Vec<(f64, f64)> = Vec::new();
    // Generic case: d2 = (a d1 - 1)/(e d1 - d) must be real.
    let q2 = (a * e.conj()).im;
    let q1 = -(a * d.conj() + e.conj()).im;
    let q0 = -d.im;
    for d1 in real_roots_complex_quadratic(C64::new(q2, 0.0), C64::new(q1, 0.0), C64::new(q0, 0.0))
    {
        let den = e * d1 - d;
        if den.norm() > 0.0 {
            candidates.push((d1, ((a * d1 - 1.0) / den).re));
        }
    }
    // Corners d2 = d1 and d2 = -d1 (where the least max-norm point of a real hyperbola lies).
    let one = C64::new(1.0, 0.0);
    for t in real_roots_complex_quadratic(e, -(a + d), one) {
        candidates.push((t, t));
    }
    for t in real_roots_complex_quadratic(-e, -(a - d), one) {
        candidates.push((t, -t));
    }
    // Axes: (1/a, 0) and (0, 1/d), solutions whenever a (resp. d) is real.
    if a.norm() > 0.0 {
        candidates.push(((one / a).re, 0.0));
    }
    if d.norm() > 0.0 {
        candidates.push((0.0, (one / d).re));
    }
    let r_min = candidates
        .into_iter()
        .filter(|&(d1, d2)| accept(d1, d2))
        .map(|(d1, d2)| d1.abs().max(d2.abs()))
        .filter(|&r| r > 0.0)
        .fold(f64::INFINITY, f64::min);
    Ok(if r_min.is_finite() { 1.0 / r_min } else { 0.0 })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn c(re: f64, im: f64) -> C64 {
        C64::new(re, im)
    }

    fn mat(n: usize, entries: &[C64]) -> DMatrix<C64> {
        DMatrix::from_row_slice(n, n, entries)
    }

    #[test]
    fn diagonal_matrix_mu_is_largest_entry() {
        let m = mat(
            3,
            &[
                c(0.3, 0.4),
                c(0.0, 0.0),
                c(0.0, 0.0),
                c(0.0, 0.0),
                c(-1.2, 0.0),
                c(0.0, 0.0),
                c(0.0, 0.0),
                c(0.0, 0.0),
                c(0.0, 0.9),
            ],
        );
        let b = mu_complex_scalar(&m).unwrap();
        assert!((b.upper - 1.2).abs() < 1e-9);
        assert!((b.lower - 1.2).abs() < 1e-9);
    }

    #[test]
    fn rank_one_mu_is_sum_of_products() {
        // M = u v^*: mu = sum |u_i v_i| for scalar blocks.
        let u = [c(1.0, 2.0), c(-0.5, 0.1), c(0.0, 3.0)];
        let v = [c(0.2, -0.3), c(1.5, 0.5), c(-0.7, 0.0)];
        let m = DMatrix::from_fn(3, 3, |i, k| u[i] * v[k].conj());
        let exact: f64 = u.iter().zip(&v).map(|(a, b)| a.norm() * b.norm()).sum();
        let b = mu_complex_scalar(&m).unwrap();
        assert!(
            (b.upper / exact - 1.0).abs() < 1e-6,
            "{} vs {exact}",
            b.upper
        );
        assert!(
            (b.lower / exact - 1.0).abs() < 1e-9,
            "{} vs {exact}",
            b.lower
        );
        assert!(b.lower <= b.upper);
    }

    #[test]
    fn two_block_bounds_meet() {
        let m = mat(2, &[c(0.3, -0.2), c(1.7, 0.4), c(-0.05, 0.6), c(0.8, 0.1)]);
        let b = mu_complex_scalar(&m).unwrap();
        assert!(b.lower <= b.upper);
        assert!(b.upper - b.lower < 1e-9 * b.upper);
        let power = mu_lower_power_iteration(&m).unwrap();
        assert!(power <= b.upper * (1.0 + 1e-12));
    }

    #[test]
    fn real_mu_of_diagonal_ignores_complex_entries() {
        // det(I - Delta M) = (1 - d1 0.5)(1 - d2 2j): only d1 = 2 is real.
        let m = mat(2, &[c(0.5, 0.0), c(0.0, 0.0), c(0.0, 0.0), c(0.0, 2.0)]);
        assert!((mu_real_two_scalar(&m).unwrap() - 0.5).abs() < 1e-12);
        assert!((mu_complex_scalar(&m).unwrap().upper - 2.0).abs() < 1e-12);
    }

    #[test]
    fn real_mu_of_real_matrix_uses_corners() {
        // M = [[1, 1], [1, 1]]: 1 - d1 - d2 = 0, least max-norm point d1 = d2 = 1/2, mu = 2.
        let m = mat(2, &[c(1.0, 0.0), c(1.0, 0.0), c(1.0, 0.0), c(1.0, 0.0)]);
        assert!((mu_real_two_scalar(&m).unwrap() - 2.0).abs() < 1e-12);
    }

    #[test]
    fn bad_matrices_are_errors() {
        assert!(mu_complex_scalar(&DMatrix::<C64>::zeros(2, 3)).is_err());
        assert!(mu_complex_scalar(&mat(1, &[c(f64::NAN, 0.0)])).is_err());
        assert!(mu_real_two_scalar(&DMatrix::<C64>::zeros(3, 3)).is_err());
    }
}
