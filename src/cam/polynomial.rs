//! Polynomial cam profile, Eq. (1)-(2) of Chang et al. (2006).
//!
//! Eq. (1) writes the profile as `f(t) = sum_n c_n t^n` and Eq. (2) finds the
//! `c_n` from the monomial Vandermonde matrix with entries `(iT)^j`. With
//! `T = 0.01 s` and N = 16 that matrix spans 30 orders of magnitude and is
//! numerically singular ([`monomial_vandermonde`] exists so tests can show
//! it). The same unique interpolant is built here in Newton form on the
//! scaled time `s = (t - t0)/T`, whose nodes are the integers `0..N-1`: the
//! divided differences are then plain forward differences divided by `k`, with
//! no cancellation-amplifying solve.
//!
//! Root finding (Eq. 4, "generally N-1 solutions") converts the Newton form
//! once per window to monomial coefficients in `u = (s - c)/h`, which maps the
//! window onto `[-1, 1]` where monomials are well scaled, and isolates roots
//! recursively: the roots of `f^(j+1)` split the interval into pieces on which
//! `f^(j)` is monotone, so each piece holds at most one root of `f^(j)`, found
//! by bracketed Newton (bisection fallback). A short search region on which
//! a curvature or Taylor bound proves `f'` free of zeros (the usual case:
//! one control period away from any extremum) skips the recursion and costs
//! a handful of evaluations. Level 0 runs on the accurate
//! Newton form in absolute time, so a reported root satisfies `|f(t) - x|` at
//! the rounding level.

use core::ops::ControlFlow;

use nalgebra::DMatrix;

use super::error::CamError;
use super::roots::{bracketed_root, deriv_coeffs, falling, horner, snap, RootBuf, CAP};
use super::window::CamWindow;
use super::{clip_to_domain, sign, CamProfile, CamRoot};

/// Largest number of planned points accepted by [`PolynomialProfile`]:
/// degree 15. Beyond that the equispaced interpolant oscillates between the
/// points (Runge's phenomenon) and its root structure stops meaning anything.
pub const MAX_POLYNOMIAL_POINTS: usize = 16;

/// The degree N-1 interpolant through N equispaced planned points (Eq. 1).
///
/// Outside [`domain`](CamProfile::domain) `eval` extrapolates the polynomial,
/// which grows like `s^(N-1)`: the solver only searches inside the domain.
#[derive(Debug, Clone, PartialEq)]
pub struct PolynomialProfile {
    t0_s: f64,
    period_s: f64,
    len: usize,
    /// Newton divided differences on the integer nodes of `s`.
    newton: [f64; CAP],
    /// Coefficient of `u^i` in `f`; those of `d^j f / du^j` follow by
    /// [`deriv_coeffs`] when the recursion needs them.
    mono: [f64; CAP],
    /// Coefficients of `df/du`, used by every monotonicity test.
    mono_d1: [f64; CAP],
    /// Rounding bound of Horner evaluation of `d^j f / du^j` on `|u| <= 1`:
    /// values within it are treated as zero, which is how tangencies (double
    /// roots) are recognised.
    tols: [f64; CAP],
    /// Degree after dropping exactly-zero leading coefficients.
    degree: usize,
    /// Bound of `|f''(u)|` on `|u| <= 1` (coefficient magnitudes plus
    /// rounding): a cheap first monotonicity test.
    curvature_bound: f64,
    center_s: f64,
    half_width_s: f64,
}

impl PolynomialProfile {
    /// Builds the interpolant through `values_m` at `t0_s + n period_s`.
    pub fn new(t0_s: f64, period_s: f64, values_m: &[f64]) -> Result<Self, CamError> {
        Self::from_window(&CamWindow::new(t0_s, period_s, values_m)?)
    }

    /// Builds the interpolant of a validated window.
    pub fn from_window(window: &CamWindow<'_>) -> Result<Self, CamError> {
        let mut p = Self::empty();
        p.rebuild(window)?;
        Ok(p)
    }

    /// Storage for [`rebuild`](Self::rebuild); not a valid profile until then.
    pub(crate) fn empty() -> Self {
        Self {
            t0_s: 0.0,
            period_s: 1.0,
            len: 0,
            newton: [0.0; CAP],
            mono: [0.0; CAP],
            mono_d1: [0.0; CAP],
            tols: [0.0; CAP],
            degree: 0,
            curvature_bound: 0.0,
            center_s: 0.0,
            half_width_s: 1.0,
        }
    }

    /// Refits in place to a new window; never allocates. On error `self` is
    /// left unchanged.
    pub fn rebuild(&mut self, window: &CamWindow<'_>) -> Result<(), CamError> {
        let values = window.values_m();
        let n = values.len();
        if n > MAX_POLYNOMIAL_POINTS {
            return Err(CamError::TooManyPointsForPolynomial {
                field: "values_m",
                len: n,
                max: MAX_POLYNOMIAL_POINTS,
            });
        }
        self.t0_s = window.t0_s();
        self.period_s = window.period_s();
        self.len = n;

        let a = &mut self.newton;
        *a = [0.0; CAP];
        a[..n].copy_from_slice(values);
        // Unit node spacing: the k-th divided difference divides by k.
        for k in 1..n {
            for i in (k..n).rev() {
                a[i] = (a[i] - a[i - 1]) / k as f64;
            }
        }

        let c = (n - 1) as f64 / 2.0;
        let h = c;
        self.center_s = c;
        self.half_width_s = h;

        // Horner on the Newton form with s = h u + c expands it in u.
        let mut m = [0.0; CAP];
        m[0] = a[n - 1];
        for (deg, k) in (0..n - 1).rev().enumerate() {
            let shift = c - k as f64;
            m[deg + 1] = m[deg] * h;
            for j in (1..=deg).rev() {
                m[j] = m[j] * shift + m[j - 1] * h;
            }
            m[0] = m[0] * shift + a[k];
        }
        let d = n - 1;
        self.degree = (0..=d).rev().find(|&k| m[k] != 0.0).unwrap_or(0);
        self.mono = m;
        self.mono_d1 = deriv_coeffs(&m, d, 1);
        self.tols = [0.0; CAP];
        self.curvature_bound = 0.0;
        for j in 0..=d {
            let mag: f64 = (j..=d).map(|k| (m[k] * falling(k, j)).abs()).sum();
            self.tols[j] = 2.0 * (d + 1) as f64 * f64::EPSILON * mag;
            if j == 2 {
                self.curvature_bound = mag + self.tols[j];
            }
        }
        Ok(())
    }

    /// Number of planned points N.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Always false: a profile holds at least two points.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Rounding bound of evaluating `f` on the window, m.
    #[cfg(test)]
    pub(crate) fn rounding_bound_m(&self) -> f64 {
        self.tols[0]
    }

    /// Newton divided differences `a_k` on `s = (t - t0)/T`:
    /// `f = sum_k a_k prod_{j<k} (s - j)`.
    pub fn newton_coefficients(&self) -> &[f64] {
        &self.newton[..self.len]
    }

    /// Value and `df/ds` at scaled time `s`.
    fn eval_s(&self, s: f64) -> (f64, f64) {
        let n = self.len;
        let a = &self.newton;
        let mut p = a[n - 1];
        let mut dp = 0.0;
        for k in (0..n - 1).rev() {
            let f = s - k as f64;
            dp = dp * f + p;
            p = p * f + a[k];
        }
        (p, dp)
    }

    fn s_of_t(&self, t_s: f64) -> f64 {
        (t_s - self.t0_s) / self.period_s
    }

    fn u_of_t(&self, t_s: f64) -> f64 {
        (self.s_of_t(t_s) - self.center_s) / self.half_width_s
    }

    fn t_of_u(&self, u: f64) -> f64 {
        self.t0_s + self.period_s * (self.center_s + self.half_width_s * u)
    }

    fn value_and_slope(&self, t_s: f64) -> (f64, f64) {
        let (p, dp) = self.eval_s(self.s_of_t(t_s));
        (p, dp / self.period_s)
    }

    /// Critical points of `f` (roots of `f'`) in `[ua, ub]`, in `u`, ascending.
    fn critical_points_u(&self, ua: f64, ub: f64) -> RootBuf {
        let d = self.degree;
        let mut crit = RootBuf::new();
        // f^(d) is a nonzero constant: no roots; start at the linear level.
        for j in (1..d).rev() {
            let mut roots = RootBuf::new();
            self.level_roots(j, ua, ub, &crit, &mut roots);
            crit = roots;
        }
        crit
    }

    /// Roots of `f^(j)` in `[ua, ub]`, given the roots of `f^(j+1)`.
    fn level_roots(&self, j: usize, ua: f64, ub: f64, crit: &RootBuf, out: &mut RootBuf) {
        let d = self.degree;
        let cj = deriv_coeffs(&self.mono, d, j);
        let dcj = deriv_coeffs(&self.mono, d, j + 1);
        let c = &cj[..=d - j];
        let dc = &dcj[..d - j];
        let tol = self.tols[j];
        let f = |u: f64| snap(horner(c, u), tol);
        let breakpoints = crit
            .as_slice()
            .iter()
            .copied()
            .filter(|&u| u > ua && u < ub)
            .chain(core::iter::once(ub));
        let mut prev_u = ua;
        let mut prev_v = f(ua);
        if prev_v == 0.0 {
            out.push_dedupe(ua);
        }
        for u in breakpoints {
            if u <= prev_u && u != ub {
                continue;
            }
            let v = f(u);
            if prev_v != 0.0 && v != 0.0 && (prev_v < 0.0) != (v < 0.0) {
                let (root, _) = bracketed_root(prev_u, u, (prev_v, v), tol, |x| {
                    (horner(c, x), horner(dc, x))
                });
                out.push(root);
            }
            if v == 0.0 {
                out.push_dedupe(u);
            }
            prev_u = u;
            prev_v = v;
        }
    }

    /// True when `f'` provably has no zero on `[ua, ub]`: `|f'(m)|` at the
    /// midpoint exceeds a bound of its variation over the half-width (a
    /// global curvature bound, then the Taylor series at `m`), rounding
    /// included. Lets the common case, a short region on a monotone stretch,
    /// skip the recursive isolation.
    fn provably_monotone(&self, ua: f64, ub: f64) -> bool {
        let d = self.degree;
        if d < 2 {
            return true;
        }
        let m = 0.5 * (ua + ub);
        let r = 0.5 * (ub - ua);
        let d1 = horner(&self.mono_d1[..d], m);
        // Cheap test first: one evaluation against a global curvature bound.
        // It settles all but the cycles next to an extremum.
        if d1.abs() > self.curvature_bound * r + self.tols[1] {
            return true;
        }
        let mut bound = self.tols[1];
        // w = r^i / i!, the Taylor weight of f^(1+i)(m).
        let mut w = 1.0;
        for i in 1..d {
            w *= r / i as f64;
            let di = deriv_coeffs(&self.mono, d, 1 + i);
            bound += w * (horner(&di[..d - i], m).abs() + self.tols[1 + i]);
        }
        d1.abs() > bound
    }

    /// Critical points of `f` strictly inside `(a, b)`, absolute time,
    /// ascending.
    fn critical_points_t(&self, a: f64, b: f64) -> RootBuf {
        let (ua, ub) = (self.u_of_t(a), self.u_of_t(b));
        let mut out = RootBuf::new();
        if self.provably_monotone(ua, ub) {
            return out;
        }
        let mut prev = a;
        for &u in self.critical_points_u(ua, ub).as_slice() {
            let t = self.t_of_u(u);
            if t > prev && t < b {
                out.push(t);
                prev = t;
            }
        }
        out
    }
}

/// `a`, the critical points, `b`: the ends of the pieces on which `f` is
/// monotone. The flag marks critical points, where a root is a tangency.
fn breakpoints(a: f64, b: f64, crit: &RootBuf) -> impl Iterator<Item = (f64, bool)> + '_ {
    core::iter::once((a, false))
        .chain(crit.as_slice().iter().map(|&t| (t, true)))
        .chain(core::iter::once((b, false)))
}

impl CamProfile for PolynomialProfile {
    fn eval(&self, t_s: f64) -> f64 {
        self.eval_s(self.s_of_t(t_s)).0
    }

    fn slope(&self, t_s: f64) -> f64 {
        self.value_and_slope(t_s).1
    }

    fn domain(&self) -> (f64, f64) {
        (
            self.t0_s,
            self.t0_s + (self.len.saturating_sub(1)) as f64 * self.period_s,
        )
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
        if self.len < 2 || !x_m.is_finite() {
            return;
        }
        let Some((a, b)) = clip_to_domain(t_a_s, t_b_s, self.domain()) else {
            return;
        };
        let tol = self.tols[0] + 2.0 * f64::EPSILON * x_m.abs();
        let g = |t: f64| snap(self.eval(t) - x_m, tol);
        if self.degree == 0 {
            // A constant profile equal to x is a plateau: report its start as a
            // tangency, since no slope sign can be read from it.
            if g(a) == 0.0 {
                let _ = visit(CamRoot {
                    t_s: a,
                    slope_m_s: 0.0,
                });
            }
            return;
        }
        let crit = self.critical_points_t(a, b);
        let mut bps = breakpoints(a, b, &crit);
        let mut last: Option<f64> = None;
        // `slope`: known slope, or None to compute it; tangencies pass 0.
        let mut emit = |t: f64, slope: Option<f64>| -> ControlFlow<()> {
            if last == Some(t) {
                return ControlFlow::Continue(());
            }
            last = Some(t);
            let slope_m_s = slope.unwrap_or_else(|| self.slope(t));
            visit(CamRoot { t_s: t, slope_m_s })
        };
        let at_breakpoint = |tangent: bool| tangent.then_some(0.0);
        let Some((mut prev_t, first_tangent)) = bps.next() else {
            return;
        };
        let mut prev_v = g(prev_t);
        if prev_v == 0.0 && emit(prev_t, at_breakpoint(first_tangent)).is_break() {
            return;
        }
        for (t, tangent) in bps {
            let v = g(t);
            if prev_v != 0.0 && v != 0.0 && (prev_v < 0.0) != (v < 0.0) {
                let (root, slope_m_s) = bracketed_root(prev_t, t, (prev_v, v), tol, |x| {
                    let (p, dp) = self.value_and_slope(x);
                    (p - x_m, dp)
                });
                if emit(root, Some(slope_m_s)).is_break() {
                    return;
                }
            }
            if v == 0.0 && emit(t, at_breakpoint(tangent)).is_break() {
                return;
            }
            prev_t = t;
            prev_v = v;
        }
    }

    fn closest_approach(&self, x_m: f64, t_a_s: f64, t_b_s: f64, slope_sign: f64) -> Option<f64> {
        if self.len < 2 || !x_m.is_finite() {
            return None;
        }
        let (a, b) = clip_to_domain(t_a_s, t_b_s, self.domain())?;
        let want = sign(slope_sign);
        let crit = self.critical_points_t(a, b);
        let mut bps = breakpoints(a, b, &crit).map(|(t, _)| t);
        let mut best: Option<(f64, f64)> = None;
        let mut consider = |t: f64, e: f64| {
            if best.is_none_or(|(_, be)| e.abs() < be) {
                best = Some((t, e.abs()));
            }
        };
        let mut l = bps.next()?;
        for r in bps {
            let l = core::mem::replace(&mut l, r);
            // f is monotone on the piece, so its midpoint slope is the piece's.
            if want != 0.0 && sign(self.slope(0.5 * (l + r))) != want {
                continue;
            }
            let el = self.eval(l) - x_m;
            let er = self.eval(r) - x_m;
            // A zero is the global minimum and the pieces come in time order,
            // so the first one found is the earliest.
            if el == 0.0 {
                return Some(l);
            }
            if er == 0.0 {
                return Some(r);
            }
            if (el < 0.0) != (er < 0.0) {
                let f_tol = self.tols[0] + 2.0 * f64::EPSILON * x_m.abs();
                let (root, _) = bracketed_root(l, r, (el, er), f_tol, |x| {
                    let (p, dp) = self.value_and_slope(x);
                    (p - x_m, dp)
                });
                return Some(root);
            }
            consider(l, el);
            consider(r, er);
        }
        best.map(|(t, _)| t)
    }
}

/// The monomial Vandermonde matrix of Eq. (2): entry `(i, j) = (i T)^j`,
/// `i, j = 0..n-1`. Exposed to demonstrate why the profile does not solve it.
pub fn monomial_vandermonde(n: usize, period_s: f64) -> DMatrix<f64> {
    DMatrix::from_fn(n, n, |i, j| (i as f64 * period_s).powi(j as i32))
}

#[cfg(test)]
mod tests {
    use super::*;

    const T: f64 = 0.01;

    fn sine(n: usize, t0: f64) -> Vec<f64> {
        (0..n)
            .map(|k| 0.1 * (2.0 * core::f64::consts::PI * 0.5 * (t0 + k as f64 * T)).sin())
            .collect()
    }

    #[test]
    fn reproduces_planned_points_up_to_16() {
        for n in 2..=MAX_POLYNOMIAL_POINTS {
            let t0 = 12.34;
            let y = sine(n, t0);
            let p = PolynomialProfile::new(t0, T, &y).unwrap();
            for (k, &yk) in y.iter().enumerate() {
                let e = (p.eval(t0 + k as f64 * T) - yk).abs();
                assert!(e < 1e-9, "n={n} k={k} err={e}");
            }
        }
    }

    #[test]
    fn reproduces_rough_points_at_16() {
        // Deterministic pseudo-random data: the worst case for interpolation.
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        let y: Vec<f64> = (0..16)
            .map(|_| {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                0.2 * ((state >> 11) as f64 / (1u64 << 53) as f64) - 0.1
            })
            .collect();
        let p = PolynomialProfile::new(3.0, T, &y).unwrap();
        for (k, &yk) in y.iter().enumerate() {
            assert!((p.eval(3.0 + k as f64 * T) - yk).abs() < 1e-9);
        }
    }

    #[test]
    fn exact_for_polynomial_data_and_slope() {
        // A cubic is reproduced exactly, derivative included.
        let f = |t: f64| 0.02 + 0.3 * t - 2.0 * t * t + 5.0 * t * t * t;
        let df = |t: f64| 0.3 - 4.0 * t + 15.0 * t * t;
        let y: Vec<f64> = (0..8).map(|k| f(k as f64 * T)).collect();
        let p = PolynomialProfile::new(0.0, T, &y).unwrap();
        for i in 0..50 {
            let t = i as f64 * 0.07 * T / 0.5;
            assert!((p.eval(t) - f(t)).abs() < 1e-12);
            assert!((p.slope(t) - df(t)).abs() < 1e-9);
        }
        // Higher divided differences vanish up to rounding.
        assert!(p.newton_coefficients()[4..].iter().all(|a| a.abs() < 1e-15));
    }

    #[test]
    fn closest_respects_slope_sign() {
        // A parabola peaking at 0.1 m mid-window.
        let y: Vec<f64> = (0..9)
            .map(|k| 0.1 - 1e-3 * (k as f64 - 4.0).powi(2))
            .collect();
        let p = PolynomialProfile::new(0.0, T, &y).unwrap();
        let (a, b) = p.domain();
        // Above the peak: nearest rising point is the peak itself.
        let t = p.closest_approach(0.2, a, b, 1.0).unwrap();
        assert!((t - 4.0 * T).abs() < 1e-9);
        // Below everything on the rising part: its start.
        assert_eq!(p.closest_approach(0.0, a, 3.0 * T, 1.0), Some(0.0));
        // No falling part before the peak.
        assert_eq!(p.closest_approach(0.0, a, 3.0 * T, -1.0), None);
    }

    #[test]
    fn rejects_too_many_points() {
        let y = vec![0.0; 17];
        assert!(matches!(
            PolynomialProfile::new(0.0, T, &y),
            Err(CamError::TooManyPointsForPolynomial { len: 17, .. })
        ));
    }

    #[test]
    fn rebuild_keeps_state_on_error() {
        let mut p = PolynomialProfile::new(0.0, T, &sine(8, 0.0)).unwrap();
        let before = p.clone();
        let long = vec![0.0; 20];
        let w = CamWindow::new(1.0, T, &long).unwrap();
        assert!(p.rebuild(&w).is_err());
        assert_eq!(p, before);
    }
}
