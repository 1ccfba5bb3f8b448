//! Numerical kernels of the polynomial profile's root isolation: bracketed
//! Newton, Horner evaluation, derivative coefficients, and an
//! allocation-free root list. Private to the cam module.

use super::polynomial::MAX_POLYNOMIAL_POINTS;

/// Coefficient-array capacity: degree 15 plus one.
pub(crate) const CAP: usize = MAX_POLYNOMIAL_POINTS;
/// Room for the roots found on one recursion level. A nonzero polynomial of
/// degree d has at most d roots; the slack covers roots snapped to within
/// rounding of zero at piece ends, which can only add one per breakpoint.
pub(crate) const ROOT_CAP: usize = 3 * CAP;
/// Bracketed Newton halves its bracket at least every other step, so 200
/// steps exceed the ~2100 halvings between f64's extremes.
const MAX_BRACKET_STEPS: usize = 200;

/// `k! / (k-j)!`, the factor `d^j/du^j` puts on `u^k`.
pub(crate) fn falling(k: usize, j: usize) -> f64 {
    FALLING[k][j]
}

/// `FALLING[k][j] = k! / (k-j)!`: the factor `d^j/du^j` puts on `u^k`.
pub(crate) static FALLING: [[f64; CAP]; CAP] = {
    let mut t = [[0.0; CAP]; CAP];
    let mut k = 0;
    while k < CAP {
        t[k][0] = 1.0;
        let mut j = 1;
        while j <= k {
            t[k][j] = t[k][j - 1] * (k + 1 - j) as f64;
            j += 1;
        }
        k += 1;
    }
    t
};

/// Coefficients of `d^j p / du^j` for `p` of degree `d` with coefficients
/// `c`.
pub(crate) fn deriv_coeffs(c: &[f64; CAP], d: usize, j: usize) -> [f64; CAP] {
    let mut out = [0.0; CAP];
    if j <= d {
        for i in 0..=d - j {
            out[i] = c[i + j] * FALLING[i + j][j];
        }
    }
    out
}

pub(crate) fn horner(c: &[f64], x: f64) -> f64 {
    c.iter().rev().fold(0.0, |acc, &ci| acc * x + ci)
}

pub(crate) fn snap(v: f64, tol: f64) -> f64 {
    if v.abs() <= tol {
        0.0
    } else {
        v
    }
}

/// Root of a function monotone on `[l, r]` whose end values `f_l`, `f_r`
/// have opposite signs: Newton steps from the secant point, kept inside a
/// shrinking bracket, bisection when a step would leave it. Stops when the
/// step is at rounding level, or when `|f| <= f_tol` (the value is rounding
/// noise), taking one last Newton step without re-evaluating. Returns the
/// root and the derivative at the last evaluated point (within a step of the
/// root), which saves the caller an evaluation.
pub(crate) fn bracketed_root(
    l: f64,
    r: f64,
    (f_l, f_r): (f64, f64),
    f_tol: f64,
    f: impl Fn(f64) -> (f64, f64),
) -> (f64, f64) {
    // Orient the bracket so f(neg) < 0 < f(pos).
    let (mut neg, mut pos) = if f_l < 0.0 { (l, r) } else { (r, l) };
    let tol = 4.0 * f64::EPSILON * (l.abs().max(r.abs()) + (r - l).abs());
    // On a short monotone piece f is nearly linear, so the secant point is
    // already close and Newton needs two or three steps from it.
    let secant = l - f_l * (r - l) / (f_r - f_l);
    let mut x = if secant > l.min(r) && secant < l.max(r) {
        secant
    } else {
        0.5 * (l + r)
    };
    let mut dfx = 0.0;
    for _ in 0..MAX_BRACKET_STEPS {
        let (fx, d) = f(x);
        dfx = d;
        if fx == 0.0 {
            return (x, dfx);
        }
        if fx < 0.0 {
            neg = x;
        } else {
            pos = x;
        }
        let (lo, hi) = if neg < pos { (neg, pos) } else { (pos, neg) };
        let newton = x - fx / dfx;
        let newton_ok = newton > lo && newton < hi;
        if fx.abs() <= f_tol {
            return (if newton_ok { newton } else { x }, dfx);
        }
        let next = if newton_ok { newton } else { 0.5 * (lo + hi) };
        if (next - x).abs() <= tol || hi - lo <= tol {
            return (next, dfx);
        }
        x = next;
    }
    (x, dfx)
}

/// A fixed-capacity, allocation-free list of roots in ascending order.
#[derive(Clone, Copy)]
pub(crate) struct RootBuf {
    len: usize,
    v: [f64; ROOT_CAP],
}

impl RootBuf {
    pub(crate) fn new() -> Self {
        Self {
            len: 0,
            v: [0.0; ROOT_CAP],
        }
    }

    pub(crate) fn push(&mut self, x: f64) {
        // Overflow needs a polynomial within rounding of zero over most of the
        // interval; dropping its surplus "roots" loses nothing meaningful.
        if self.len < ROOT_CAP {
            self.v[self.len] = x;
            self.len += 1;
        }
    }

    pub(crate) fn push_dedupe(&mut self, x: f64) {
        if self.len == 0 || self.v[self.len - 1] != x {
            self.push(x);
        }
    }

    pub(crate) fn as_slice(&self) -> &[f64] {
        &self.v[..self.len]
    }
}

#[cfg(test)]
mod tests {
    use core::ops::ControlFlow;

    use crate::cam::{CamProfile, CamRoot, PolynomialProfile};

    const T: f64 = 0.01;

    fn roots(p: &PolynomialProfile, x: f64, a: f64, b: f64) -> Vec<CamRoot> {
        let mut v = Vec::new();
        p.for_each_root(x, a, b, &mut |r| {
            v.push(r);
            ControlFlow::Continue(())
        });
        v
    }

    #[test]
    fn bracketed_root_converges_on_a_cubic() {
        let f = |x: f64| (x * x * x - 2.0, 3.0 * x * x);
        let (r, d) = super::bracketed_root(0.0, 2.0, (-2.0, 6.0), 0.0, f);
        assert!((r - 2f64.cbrt()).abs() < 1e-15);
        assert!((d - 3.0 * r * r).abs() < 1e-6);
    }

    #[test]
    fn finds_all_roots_of_an_oscillating_profile() {
        // 3 Hz over 0.15 s: sin crosses zero at multiples of 1/6 s.
        let y: Vec<f64> = (0..16)
            .map(|k| 0.1 * (2.0 * core::f64::consts::PI * 3.0 * (k as f64 * T) + 0.3).sin())
            .collect();
        let p = PolynomialProfile::new(0.0, T, &y).unwrap();
        let (a, b) = p.domain();
        let r = roots(&p, 0.0, a, b);
        let expected: Vec<f64> = (0..3)
            .map(|m| (m as f64 * core::f64::consts::PI - 0.3) / (6.0 * core::f64::consts::PI))
            .filter(|&t| t >= a && t <= b)
            .collect();
        assert_eq!(r.len(), expected.len(), "{r:?}");
        for (ri, ei) in r.iter().zip(&expected) {
            assert!((ri.t_s - ei).abs() < 1e-6, "{ri:?} vs {ei}");
            assert!(p.eval(ri.t_s).abs() < 1e-15);
        }
        // Levels within the swing cross twice with opposite slopes.
        let r = roots(&p, 0.05, a, b);
        assert_eq!(r.len(), 2);
        assert!(r[0].slope_m_s > 0.0 && r[1].slope_m_s < 0.0);
    }

    #[test]
    fn tangency_is_one_root_with_zero_slope() {
        // f = (s - 3.5)^2 touches 0 at the non-node s = 3.5.
        let y: Vec<f64> = (0..8).map(|k| 1e-3 * (k as f64 - 3.5).powi(2)).collect();
        let p = PolynomialProfile::new(1.0, T, &y).unwrap();
        let (a, b) = p.domain();
        let r = roots(&p, 0.0, a, b);
        assert_eq!(r.len(), 1, "{r:?}");
        assert!((r[0].t_s - (1.0 + 3.5 * T)).abs() < 1e-9);
        assert_eq!(r[0].slope_m_s, 0.0);
        // Slightly above: two simple roots; slightly below: none.
        assert_eq!(roots(&p, 1e-6, a, b).len(), 2);
        assert!(roots(&p, -1e-6, a, b).is_empty());
    }

    /// Brute-force sign changes of `f - x` on a fine grid.
    fn grid_crossings(p: &PolynomialProfile, x: f64) -> Vec<f64> {
        let (a, b) = p.domain();
        let m = 20_000;
        let mut out = Vec::new();
        let mut prev = p.eval(a) - x;
        for i in 1..=m {
            let t = a + (b - a) * i as f64 / m as f64;
            let v = p.eval(t) - x;
            if (prev < 0.0) != (v < 0.0) {
                out.push(t);
            }
            prev = v;
        }
        out
    }

    #[test]
    fn matches_brute_force_on_random_windows() {
        let mut state = 0x9e37_79b9_7f4a_7c15_u64;
        let mut rnd = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut checked = 0;
        for _ in 0..300 {
            let n = 3 + (rnd() * 14.0) as usize;
            let y: Vec<f64> = (0..n).map(|_| 0.1 * (rnd() - 0.5)).collect();
            let p = PolynomialProfile::new(7.0, T, &y).unwrap();
            let (a, b) = p.domain();
            let x = 0.1 * (rnd() - 0.5);
            let found = roots(&p, x, a, b);
            let grid = grid_crossings(&p, x);
            let step = (b - a) / 20_000.0;
            // Every root is a true root, found once, in order.
            for w in found.windows(2) {
                assert!(w[0].t_s < w[1].t_s);
            }
            for r in &found {
                // Wild random interpolants reach ~1e3 m/s, where one ulp of t
                // (~1e-15 s at t = 7 s) alone moves f by ~1e-12 m.
                // Near the window ends such data also cancel heavily in the
                // evaluation itself: allow its rounding bound too.
                let bound = 1e-12
                    + 8.0 * f64::EPSILON * r.t_s.abs() * r.slope_m_s.abs()
                    + 4.0 * p.rounding_bound_m();
                assert!((p.eval(r.t_s) - x).abs() < bound, "residual at {r:?}");
            }
            // Every grid crossing is matched by a root within one grid step
            // (tangencies may add roots the grid cannot see).
            for g in &grid {
                assert!(
                    found.iter().any(|r| (r.t_s - g).abs() <= step * 1.01),
                    "n={n} missed crossing near {g}: {found:?}"
                );
            }
            checked += grid.len();
        }
        assert!(checked > 300, "too few crossings exercised: {checked}");
    }
}
