//! Piecewise-linear cam profile, Eq. (8)-(12) of Chang et al. (2006).
//!
//! Eq. (8) writes the profile as `f(t) = sum_n c_n |t - nT|` and Eq. (9)
//! finds the `c_n` from the matrix with entries `|i - j| T`. A sum of `|t -
//! nT|` terms is linear between the nodes with kinks at them, and it passes
//! through the N planned points, so on `[0, (N-1)T]` it *is* the linear
//! interpolant. [`abs_basis_matrix`], [`abs_basis_coefficients`] and
//! [`eval_abs_basis`] reproduce the paper's construction (tests check the
//! equality); [`PiecewiseLinearProfile`] evaluates the interpolant directly,
//! which needs no solve, costs O(1) per evaluation instead of O(N), and
//! solves `f(t) = x` in closed form per segment, which is what the case
//! analysis of Eq. (10)-(11) amounts to.
//!
//! Outside the window the two differ. Eq. (8) stays linear beyond the end
//! nodes but with slopes `-sum c_n` (left) and `+sum c_n` (right), which in
//! general are *not* the edge segments' slopes: a constant profile `a`
//! comes out V-shaped with slopes `±2a/((N-1)T)`. [`PiecewiseLinearProfile`]
//! instead continues its first and last segments, the natural extrapolation of
//! the planned motion; the solver never leaves the domain in any case.

use core::ops::ControlFlow;

use nalgebra::{DMatrix, DVector};

use super::error::{check_all_finite, check_period, CamError};
use super::window::CamWindow;
use super::{clip_to_domain, sign, CamProfile, CamRoot};

/// The linear interpolant through N equispaced planned points (Eq. 8 on the
/// window), continued along its first and last segments outside it.
///
/// Derivatives at a knot are right derivatives (left at the last point).
#[derive(Debug, Clone, PartialEq)]
pub struct PiecewiseLinearProfile {
    t0_s: f64,
    period_s: f64,
    values_m: Vec<f64>,
}

impl PiecewiseLinearProfile {
    /// Builds the interpolant through `values_m` at `t0_s + n period_s`.
    pub fn new(t0_s: f64, period_s: f64, values_m: &[f64]) -> Result<Self, CamError> {
        Ok(Self::from_window(&CamWindow::new(
            t0_s, period_s, values_m,
        )?))
    }

    /// Builds the interpolant of a validated window.
    pub fn from_window(window: &CamWindow<'_>) -> Self {
        let mut p = Self::with_capacity(window.len());
        p.rebuild(window);
        p
    }

    /// Storage for [`rebuild`](Self::rebuild) windows of up to `points`
    /// points; not a valid profile until rebuilt.
    pub(crate) fn with_capacity(points: usize) -> Self {
        Self {
            t0_s: 0.0,
            period_s: 1.0,
            values_m: Vec::with_capacity(points),
        }
    }

    /// Refits in place to a new window. Allocates only when the window holds
    /// more points than any earlier one.
    pub fn rebuild(&mut self, window: &CamWindow<'_>) {
        self.t0_s = window.t0_s();
        self.period_s = window.period_s();
        self.values_m.clear();
        self.values_m.extend_from_slice(window.values_m());
    }

    /// Number of planned points N.
    pub fn len(&self) -> usize {
        self.values_m.len()
    }

    /// Always false for a built profile (it holds at least two points).
    pub fn is_empty(&self) -> bool {
        self.values_m.is_empty()
    }

    /// The planned points, m.
    pub fn values_m(&self) -> &[f64] {
        &self.values_m
    }

    fn knot(&self, k: usize) -> f64 {
        self.t0_s + k as f64 * self.period_s
    }

    fn last_segment(&self) -> usize {
        self.values_m.len().saturating_sub(2)
    }

    /// Segment holding `t` with knots assigned to the segment on their right.
    fn segment_right(&self, t_s: f64) -> usize {
        let s = ((t_s - self.t0_s) / self.period_s).floor();
        // `as` saturates negatives and NaN to 0.
        (s.max(0.0) as usize).min(self.last_segment())
    }

    /// Segment holding `t` with knots assigned to the segment on their left.
    fn segment_left(&self, t_s: f64) -> usize {
        let s = ((t_s - self.t0_s) / self.period_s).ceil() - 1.0;
        (s.max(0.0) as usize).min(self.last_segment())
    }

    fn seg_slope(&self, i: usize) -> f64 {
        (self.values_m[i + 1] - self.values_m[i]) / self.period_s
    }

    fn seg_eval(&self, i: usize, t_s: f64) -> f64 {
        let frac = (t_s - self.t0_s) / self.period_s - i as f64;
        let y0 = self.values_m[i];
        y0 + frac * (self.values_m[i + 1] - y0)
    }

    /// Slope of a root at knot `k`: zero where the profile turns there (a
    /// tangency from the solver's point of view), else the right slope.
    fn knot_root_slope(&self, k: usize) -> f64 {
        let left = (k > 0).then(|| self.seg_slope(k - 1));
        let right = (k < self.values_m.len() - 1).then(|| self.seg_slope(k));
        match (left, right) {
            (Some(l), Some(r)) if sign(l) == sign(r) => r,
            (Some(l), None) => l,
            (None, Some(r)) => r,
            _ => 0.0,
        }
    }
}

impl CamProfile for PiecewiseLinearProfile {
    fn eval(&self, t_s: f64) -> f64 {
        if self.values_m.len() < 2 {
            return f64::NAN;
        }
        self.seg_eval(self.segment_right(t_s), t_s)
    }

    fn slope(&self, t_s: f64) -> f64 {
        if self.values_m.len() < 2 {
            return f64::NAN;
        }
        self.seg_slope(self.segment_right(t_s))
    }

    fn domain(&self) -> (f64, f64) {
        (self.t0_s, self.knot(self.values_m.len().saturating_sub(1)))
    }

    fn period_s(&self) -> f64 {
        self.period_s
    }

    fn for_each_root(
        &self,
        x_m: f64,
        t_a_s: f64,
        t_b_s: f64,
        visit: &mut dyn FnMut(CamRoot) -> ControlFlow<()>,
    ) {
        if self.values_m.len() < 2 || !x_m.is_finite() {
            return;
        }
        let Some((a, b)) = clip_to_domain(t_a_s, t_b_s, self.domain()) else {
            return;
        };
        let y = &self.values_m;
        let i_a = self.segment_right(a);
        let i_b = self.segment_left(b).max(i_a);
        let mut last = f64::NAN;
        let mut emit = |t_s: f64, slope_m_s: f64| -> ControlFlow<()> {
            if t_s == last {
                return ControlFlow::Continue(());
            }
            last = t_s;
            visit(CamRoot { t_s, slope_m_s })
        };
        for i in i_a..=i_b {
            let (t_i, t_j) = (self.knot(i), self.knot(i + 1));
            let (lo, hi) = (t_i.max(a), t_j.min(b));
            if i == i_a && t_i >= a && y[i] == x_m && emit(t_i, self.knot_root_slope(i)).is_break()
            {
                return;
            }
            let (e0, e1) = (y[i] - x_m, y[i + 1] - x_m);
            if e0 != 0.0 && e1 != 0.0 && (e0 < 0.0) != (e1 < 0.0) {
                // Eq. (10) on this segment, written in the interpolation form.
                let frac = (-e0 / (e1 - e0)).clamp(0.0, 1.0);
                let t = t_i + frac * self.period_s;
                if t >= lo && t <= hi && emit(t, self.seg_slope(i)).is_break() {
                    return;
                }
            } else if e0 == 0.0 && e1 == 0.0 && lo <= hi && emit(lo, 0.0).is_break() {
                // A plateau at x: its start stands for it, as a tangency.
                return;
            }
            let plateau = e0 == 0.0 && e1 == 0.0;
            if t_j >= a
                && t_j <= b
                && e1 == 0.0
                && !plateau
                && emit(t_j, self.knot_root_slope(i + 1)).is_break()
            {
                return;
            }
        }
    }

    fn closest_approach(&self, x_m: f64, t_a_s: f64, t_b_s: f64, slope_sign: f64) -> Option<f64> {
        if self.values_m.len() < 2 || !x_m.is_finite() {
            return None;
        }
        let (a, b) = clip_to_domain(t_a_s, t_b_s, self.domain())?;
        let want = sign(slope_sign);
        let i_a = self.segment_right(a);
        let i_b = self.segment_left(b).max(i_a);
        let mut best: Option<(f64, f64)> = None;
        for i in i_a..=i_b {
            let (lo, hi) = (self.knot(i).max(a), self.knot(i + 1).min(b));
            // A one-point overlap belongs to the neighbouring segment, unless
            // the whole interval is that point.
            if lo > hi || (lo == hi && a != b) {
                continue;
            }
            let m = self.seg_slope(i);
            if want != 0.0 && sign(m) != want {
                continue;
            }
            let (el, er) = (self.seg_eval(i, lo) - x_m, self.seg_eval(i, hi) - x_m);
            // Zero is the global minimum and segments come in time order.
            if el == 0.0 {
                return Some(lo);
            }
            if er == 0.0 {
                return Some(hi);
            }
            if (el < 0.0) != (er < 0.0) {
                let t = lo + (hi - lo) * (-el / (er - el));
                return Some(t.clamp(lo, hi));
            }
            for (t, e) in [(lo, el.abs()), (hi, er.abs())] {
                if best.is_none_or(|(_, be)| e < be) {
                    best = Some((t, e));
                }
            }
        }
        best.map(|(t, _)| t)
    }
}

/// The `T_matrix` of Eq. (9): entry `(i, j) = |i - j| T`.
///
/// Nonsingular for every `n >= 2` (a distance matrix of distinct points on a
/// line), and well conditioned: its condition number grows only like `n^2`.
pub fn abs_basis_matrix(n: usize, period_s: f64) -> DMatrix<f64> {
    DMatrix::from_fn(n, n, |i, j| i.abs_diff(j) as f64 * period_s)
}

/// Solves Eq. (9), `T_matrix c = F`, for the coefficients of Eq. (8) by LU
/// with partial pivoting.
pub fn abs_basis_coefficients(period_s: f64, values_m: &[f64]) -> Result<DVector<f64>, CamError> {
    check_period("period_s", period_s)?;
    check_all_finite("values_m", values_m)?;
    if values_m.len() < 2 {
        return Err(CamError::TooFewPoints {
            field: "values_m",
            len: values_m.len(),
        });
    }
    let m = abs_basis_matrix(values_m.len(), period_s);
    m.lu()
        .solve(&DVector::from_column_slice(values_m))
        .ok_or(CamError::Singular {
            matrix: "T_matrix of Eq. (9)",
            field: "values_m",
        })
}

/// Evaluates Eq. (8), `f(t) = sum_n c_n |t - t0 - nT|`, at absolute time
/// `t_s` (O(N); the reference form, not the hot path).
pub fn eval_abs_basis(coeffs: &[f64], t0_s: f64, period_s: f64, t_s: f64) -> f64 {
    coeffs
        .iter()
        .enumerate()
        .map(|(n, c)| c * (t_s - t0_s - n as f64 * period_s).abs())
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    const T: f64 = 0.01;

    fn roots(p: &PiecewiseLinearProfile, x: f64, a: f64, b: f64) -> Vec<CamRoot> {
        let mut v = Vec::new();
        p.for_each_root(x, a, b, &mut |r| {
            v.push(r);
            ControlFlow::Continue(())
        });
        v
    }

    #[test]
    fn t_matrix_solution_is_the_linear_interpolant() {
        let y: Vec<f64> = (0..16)
            .map(|k| 0.1 * (2.0 * core::f64::consts::PI * 7.0 * k as f64 * T).sin() + 0.3)
            .collect();
        let c = abs_basis_coefficients(T, &y).unwrap();
        let p = PiecewiseLinearProfile::new(0.0, T, &y).unwrap();
        for i in 0..=1500 {
            let t = i as f64 * 15.0 * T / 1500.0;
            let e = (eval_abs_basis(c.as_slice(), 0.0, T, t) - p.eval(t)).abs();
            assert!(e < 1e-9, "t={t} err={e}");
        }
    }

    #[test]
    fn eq8_extrapolates_with_its_own_slopes() {
        // Constant 0.2 m over 11 points: Eq. (8) is V-shaped outside.
        let y = [0.2; 11];
        let c = abs_basis_coefficients(T, &y).unwrap();
        let sum: f64 = c.iter().sum();
        let expected = 2.0 * 0.2 / (10.0 * T);
        assert!((sum - expected).abs() < 1e-9);
        let right = eval_abs_basis(c.as_slice(), 0.0, T, 10.0 * T + 0.05);
        let left = eval_abs_basis(c.as_slice(), 0.0, T, -0.05);
        assert!((right - (0.2 + expected * 0.05)).abs() < 1e-9);
        assert!((left - (0.2 + expected * 0.05)).abs() < 1e-9);
        // The profile continues its edge segments instead.
        let p = PiecewiseLinearProfile::new(0.0, T, &y).unwrap();
        assert_eq!(p.eval(10.0 * T + 0.05), 0.2);
        assert_eq!(p.eval(-0.05), 0.2);
    }

    #[test]
    fn t_matrix_is_well_conditioned() {
        let m = abs_basis_matrix(16, T);
        let sv = m.singular_values();
        let cond = sv.max() / sv.min();
        assert!(cond < 1e3, "cond = {cond}");
    }

    #[test]
    fn reproduces_points_and_segment_roots() {
        let y = [0.0, 0.01, 0.03, 0.02, 0.02, -0.01];
        let p = PiecewiseLinearProfile::new(5.0, T, &y).unwrap();
        for (k, &yk) in y.iter().enumerate() {
            assert!((p.eval(5.0 + k as f64 * T) - yk).abs() < 1e-15);
        }
        let (a, b) = p.domain();
        // 0.015: rising in segment 1, falling in segment 4.
        let r = roots(&p, 0.015, a, b);
        assert_eq!(r.len(), 2);
        assert!((r[0].t_s - (5.0 + 1.25 * T)).abs() < 1e-12 && r[0].slope_m_s > 0.0);
        assert!(r[1].slope_m_s < 0.0);
        for ri in &r {
            assert!((p.eval(ri.t_s) - 0.015).abs() < 1e-15);
        }
        // At the peak knot (0.03): one tangency.
        let r = roots(&p, 0.03, a, b);
        assert_eq!(r.len(), 1);
        assert_eq!(r[0].slope_m_s, 0.0);
        assert!((r[0].t_s - (5.0 + 2.0 * T)).abs() < 1e-12);
        // At the plateau (0.02): the crossing in segment 2, the plateau start,
        // not the plateau end again.
        let r = roots(&p, 0.02, a, b);
        assert_eq!(r.len(), 2, "{r:?}");
        assert!(r[0].slope_m_s > 0.0);
        assert_eq!(r[1].slope_m_s, 0.0);
        // Crossing through a knot with same-sign slopes keeps the slope.
        let r = roots(&p, 0.01, a, a + 2.0 * T);
        assert_eq!(r.len(), 1);
        assert!(r[0].slope_m_s > 0.0);
    }

    #[test]
    fn roots_match_brute_force_on_random_windows() {
        let mut state = 0x853c_49e6_748f_ea9b_u64;
        let mut rnd = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut total = 0;
        for _ in 0..500 {
            let n = 2 + (rnd() * 30.0) as usize;
            let y: Vec<f64> = (0..n).map(|_| 0.1 * (rnd() - 0.5)).collect();
            let t0 = 100.0 * rnd();
            let p = PiecewiseLinearProfile::new(t0, T, &y).unwrap();
            let (d0, d1) = p.domain();
            let (u, v) = (rnd(), rnd());
            let a = d0 - 0.1 * T + (d1 - d0 + 0.2 * T) * u.min(v);
            let b = d0 - 0.1 * T + (d1 - d0 + 0.2 * T) * u.max(v);
            let x = 0.1 * (rnd() - 0.5);
            let found = roots(&p, x, a, b);
            // Expected: one crossing per segment whose end values straddle x
            // strictly inside the clipped interval.
            let (ca, cb) = (a.max(d0), b.min(d1));
            let expected = (0..n - 1)
                .filter(|&i| {
                    let (e0, e1) = (y[i] - x, y[i + 1] - x);
                    if (e0 < 0.0) == (e1 < 0.0) {
                        return false;
                    }
                    let t = p.knot(i) + T * (-e0 / (e1 - e0));
                    t >= ca && t <= cb
                })
                .count();
            assert_eq!(found.len(), expected, "n={n} x={x} [{a}, {b}]");
            for w in found.windows(2) {
                assert!(w[0].t_s < w[1].t_s);
            }
            for r in &found {
                assert!(r.t_s >= ca && r.t_s <= cb);
                // One ulp of t (1.4e-14 s at 100 s) at up to 10 m/s.
                let bound = 1e-15 + 4.0 * f64::EPSILON * r.t_s.abs() * r.slope_m_s.abs();
                assert!((p.eval(r.t_s) - x).abs() < bound);
                assert_eq!(sign(r.slope_m_s), sign(p.slope(r.t_s)));
            }
            total += found.len();
        }
        assert!(total > 500, "{total}");
    }

    #[test]
    fn visiting_stops_on_break() {
        let p = PiecewiseLinearProfile::new(0.0, T, &[0.0, 0.02, 0.0, 0.02, 0.0]).unwrap();
        let mut seen = 0;
        p.for_each_root(0.01, 0.0, 4.0 * T, &mut |_| {
            seen += 1;
            ControlFlow::Break(())
        });
        assert_eq!(seen, 1);
    }

    #[test]
    fn closest_on_segments() {
        let y = [0.0, 0.01, 0.03, 0.02];
        let p = PiecewiseLinearProfile::new(0.0, T, &y).unwrap();
        let (a, b) = p.domain();
        assert_eq!(p.closest_approach(0.05, a, b, 1.0), Some(2.0 * T));
        assert_eq!(p.closest_approach(0.05, a, b, -1.0), Some(2.0 * T));
        assert_eq!(p.closest_approach(0.05, a, T, -1.0), None);
        let t = p.closest_approach(0.025, a, b, -1.0).unwrap();
        assert!((t - 2.5 * T).abs() < 1e-12);
    }

    #[test]
    fn rejects_bad_input() {
        assert!(matches!(
            PiecewiseLinearProfile::new(0.0, T, &[1.0]),
            Err(CamError::TooFewPoints {
                field: "values_m",
                len: 1
            })
        ));
        assert!(matches!(
            abs_basis_coefficients(-T, &[1.0, 2.0]),
            Err(CamError::NonPositivePeriod {
                field: "period_s",
                ..
            })
        ));
    }
}
