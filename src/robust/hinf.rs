//! The H-infinity norm `||G||_inf = sup_w sigma_bar(G(jw))` (Table 1, first row), two ways:
//!
//! - [`hinf_norm_grid`]: the largest singular value over a frequency grid, with golden-section
//!   refinement of the peaks and the end points `w = 0` and `w = infinity` added.
//! - [`hinf_norm_hamiltonian`]: the exact value by the Hamiltonian iteration of Boyd,
//!   Balakrishnan and Kabamba (1989) in the quadratically convergent form of Bruinsma and
//!   Steinbuch (1990): for `gamma > sigma_bar(D)`, `gamma` is a singular value of `G(jw)` exactly
//!   when `jw` is an eigenvalue of
//!
//! ```text
//! H(gamma) = [ A + B R^-1 D' C          B R^-1 B'              ]      R = gamma^2 I - D' D
//!            [ -C' (I + D R^-1 D') C    -(A + B R^-1 D' C)'    ]
//! ```
//!
//! (Zhou, *Essentials of Robust Control*, Lemma 4.7), and `||G||_inf < gamma` exactly when `H(gamma)`
//! has no imaginary eigenvalue (with `A` stable). The iteration raises a lower bound `gamma_lb`,
//! attained at some frequency, until `(1 + 2 tol) gamma_lb` has no imaginary eigenvalue.

use nalgebra::{DMatrix, Schur};
use serde::Serialize;

use super::freq::{peak_over, sigma_max, singular_values, Peak};
use super::model::StateSpace;
use super::{check_positive, Result, RobustError};

/// Result of the Hamiltonian iteration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct HinfNorm {
    /// `||G||_inf`: a value of `sigma_bar(G(jw))` attained at `omega_rad_s`, hence a lower bound,
    /// and within `rel_tol` of the true norm when `certified`.
    pub norm: f64,
    /// Frequency at which `norm` is attained \[rad/s\]; `f64::INFINITY` if at `w = infinity`.
    pub omega_rad_s: f64,
    /// The last `gamma` tested, `(1 + 2 rel_tol) norm`.
    pub upper_bound: f64,
    /// True when `H(upper_bound)` was found free of imaginary eigenvalues, which proves
    /// `norm <= ||G||_inf < upper_bound`.
    pub certified: bool,
    /// Number of Hamiltonian eigenvalue problems solved.
    pub iterations: usize,
}

/// Peak of `sigma_bar(G(jw))` over the listed frequencies only (rad/s, ascending), refined when
/// `refine`. Use this to reproduce a tabulated value computed on a known grid.
pub fn sigma_peak_on_grid(sys: &StateSpace, omegas: &[f64], refine: bool) -> Result<Peak> {
    peak_over(|w| sigma_max(&sys.response(w)?), omegas, refine)
}

/// `||G||_inf` from a frequency sweep: the refined grid peak (see [`sigma_peak_on_grid`]),
/// compared with `sigma_bar(G(0))` and `sigma_bar(D)` so that peaks at DC or at infinity are not
/// missed by a grid that stops short of them. The system must be stable.
pub fn hinf_norm_grid(sys: &StateSpace, omegas: &[f64]) -> Result<Peak> {
    sys.check_stable()?;
    let mut best = sigma_peak_on_grid(sys, omegas, true)?;
    let dc = sigma_max(&sys.response(0.0)?)?;
    if dc > best.value {
        best = Peak {
            omega_rad_s: 0.0,
            value: dc,
        };
    }
    let inf = sigma_max(&sys.response_at_infinity())?;
    if inf > best.value {
        best = Peak {
            omega_rad_s: f64::INFINITY,
            value: inf,
        };
    }
    Ok(best)
}

/// Largest singular value of a real matrix.
fn real_sigma_max(m: &DMatrix<f64>) -> Result<f64> {
    if m.is_empty() {
        return Ok(0.0);
    }
    let svd = m
        .clone()
        .try_svd(false, false, f64::EPSILON, 10_000)
        .ok_or(RobustError::NoConvergence("singular value decomposition"))?;
    Ok(svd.singular_values.iter().copied().fold(0.0, f64::max))
}

/// Frequencies `w >= 0` where `gamma` is a singular value of `G(jw)`, from the imaginary
/// eigenvalues of `H(gamma)`.
fn crossing_frequencies(sys: &StateSpace, gamma: f64) -> Result<Vec<f64>> {
    let (a, b, c, d) = (sys.a(), sys.b(), sys.c(), sys.d());
    let n = sys.states();
    let m = sys.inputs();
    let p = sys.outputs();
    let r = DMatrix::<f64>::identity(m, m) * (gamma * gamma) - d.transpose() * d;
    let r_inv = r
        .try_inverse()
        .ok_or(RobustError::NoConvergence("inverse of gamma^2 I - D'D"))?;
    let a_bar = a + b * &r_inv * d.transpose() * c;
    let x = b * &r_inv * b.transpose();
    let y = c.transpose() * (DMatrix::<f64>::identity(p, p) + d * &r_inv * d.transpose()) * c;
    // The blocks can differ by ten orders of magnitude (B R^-1 B' ~ 1/(m_bar gamma)^2); the
    // similarity diag(I, alpha I) balances them without moving any eigenvalue.
    let (nx, ny) = (x.norm(), y.norm());
    let alpha = if nx > 0.0 && ny > 0.0 {
        (ny / nx).sqrt()
    } else {
        1.0
    };
    let mut h = DMatrix::<f64>::zeros(2 * n, 2 * n);
    h.view_mut((0, 0), (n, n)).copy_from(&a_bar);
    h.view_mut((0, n), (n, n)).copy_from(&(x * alpha));
    h.view_mut((n, 0), (n, n)).copy_from(&(-y / alpha));
    h.view_mut((n, n), (n, n)).copy_from(&(-a_bar.transpose()));
    let h_norm = h.norm();
    let schur = Schur::try_new(h, f64::EPSILON, 100_000).ok_or(RobustError::NoConvergence(
        "Schur decomposition of the Hamiltonian",
    ))?;
    let mut omegas: Vec<f64> = Vec::new();
    for lambda in schur.complex_eigenvalues().iter() {
        let mag = lambda.norm();
        // Off-axis pairs split from the axis like sqrt(gamma - peak), so at the gamma tested
        // (2 rel_tol above the peak) their real parts are far above this threshold.
        if lambda.re.abs() > 1e-6 * mag + 1e-13 * h_norm {
            continue;
        }
        let w = lambda.im.abs();
        // Guard against an eigenvalue that is only numerically near the axis: gamma must really
        // be a singular value of G(jw).
        let sv = singular_values(&sys.response(w)?)?;
        if sv.iter().any(|s| (s / gamma - 1.0).abs() < 1e-5)
            && !omegas
                .iter()
                .any(|&o| (o - w).abs() <= 1e-9 * w.max(1e-300))
        {
            omegas.push(w);
        }
    }
    omegas.sort_by(f64::total_cmp);
    Ok(omegas)
}

/// `||G||_inf` of a stable system by the Bruinsma-Steinbuch Hamiltonian iteration, to relative
/// accuracy `rel_tol` (e.g. 1e-9; accepted range (0, 0.01]).
pub fn hinf_norm_hamiltonian(sys: &StateSpace, rel_tol: f64) -> Result<HinfNorm> {
    check_positive("rel_tol", rel_tol)?;
    if rel_tol > 0.01 {
        return Err(RobustError::OutOfRange {
            field: "rel_tol",
            value: rel_tol,
            reason: "must be <= 0.01",
        });
    }
    sys.check_stable()?;
    let d_norm = real_sigma_max(sys.d())?;
    let mut best = HinfNorm {
        norm: d_norm,
        omega_rad_s: f64::INFINITY,
        upper_bound: d_norm,
        certified: sys.states() == 0,
        iterations: 0,
    };
    if sys.states() == 0 {
        return Ok(best);
    }
    // Starting candidates: DC and the pole frequencies with a decade either side. A non-zero
    // G of degree n cannot vanish at all of these 3n + 1 points, so gamma_lb > 0 unless G = 0.
    let mut candidates = vec![0.0];
    for pole in sys.poles()? {
        let w = pole.norm();
        candidates.extend([0.1 * w, w, 10.0 * w, pole.im.abs()]);
    }
    for &w in &candidates {
        let s = sigma_max(&sys.response(w)?)?;
        if s > best.norm {
            best.norm = s;
            best.omega_rad_s = w;
        }
    }
    if best.norm == 0.0 {
        best.certified = true;
        return Ok(best);
    }
    for iteration in 1..=100 {
        let gamma = (1.0 + 2.0 * rel_tol) * best.norm;
        best.upper_bound = gamma;
        best.iterations = iteration;
        let omegas = crossing_frequencies(sys, gamma)?;
        if omegas.is_empty() {
            best.certified = true;
            return Ok(best);
        }
        let mut improved = false;
        let mut probes: Vec<f64> = omegas
            .windows(2)
            .map(|p| {
                if p[0] > 0.0 {
                    (p[0] * p[1]).sqrt()
                } else {
                    0.5 * (p[0] + p[1])
                }
            })
            .collect();
        probes.extend_from_slice(&omegas);
        for w in probes {
            let s = sigma_max(&sys.response(w)?)?;
            if s > best.norm * (1.0 + rel_tol) {
                improved = true;
            }
            if s > best.norm {
                best.norm = s;
                best.omega_rad_s = w;
            }
        }
        if !improved {
            // Crossings remain but the peak between them is already within tolerance.
            return Ok(best);
        }
    }
    Err(RobustError::NoConvergence(
        "Hamiltonian H-infinity iteration",
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robust::freq::FrequencyGrid;

    /// `w_n^2 / (s^2 + 2 zeta w_n s + w_n^2)` as a state-space system.
    fn second_order(zeta: f64, wn: f64) -> StateSpace {
        StateSpace::new(
            DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -wn * wn, -2.0 * zeta * wn]),
            DMatrix::from_row_slice(2, 1, &[0.0, wn * wn]),
            DMatrix::from_row_slice(1, 2, &[1.0, 0.0]),
            DMatrix::zeros(1, 1),
        )
        .unwrap()
    }

    #[test]
    fn second_order_resonance_closed_form() {
        for &(zeta, wn) in &[(0.1, 1.0), (0.3, 0.05), (0.5124, 0.065), (0.7, 20.0)] {
            let exact = 1.0 / (2.0 * zeta * (1.0f64 - zeta * zeta).sqrt());
            let omega_peak = wn * (1.0f64 - 2.0 * zeta * zeta).sqrt();
            let sys = second_order(zeta, wn);
            let h = hinf_norm_hamiltonian(&sys, 1e-10).unwrap();
            assert!(h.certified);
            assert!(
                (h.norm / exact - 1.0).abs() < 1e-9,
                "zeta {zeta}: {} vs {exact}",
                h.norm
            );
            assert!((h.omega_rad_s / omega_peak - 1.0).abs() < 1e-3);
            let grid = FrequencyGrid::new(wn * 1e-3, wn * 1e3, 121)
                .unwrap()
                .omegas()
                .unwrap();
            let g = hinf_norm_grid(&sys, &grid).unwrap();
            assert!((g.value / exact - 1.0).abs() < 1e-9);
        }
    }

    #[test]
    fn overdamped_peak_is_at_dc() {
        let sys = second_order(2.0, 1.0);
        let h = hinf_norm_hamiltonian(&sys, 1e-10).unwrap();
        assert!(h.certified);
        assert!((h.norm - 1.0).abs() < 1e-12);
        assert_eq!(h.omega_rad_s, 0.0);
    }

    #[test]
    fn unstable_system_is_rejected() {
        let sys = second_order(-0.1, 1.0);
        assert!(matches!(
            hinf_norm_hamiltonian(&sys, 1e-9),
            Err(RobustError::Unstable { .. })
        ));
        assert!(hinf_norm_hamiltonian(&second_order(0.5, 1.0), 0.0).is_err());
    }
}
