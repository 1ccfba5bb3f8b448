//! Planning windows and the enum-dispatched, rebuild-in-place [`Profile`].
//!
//! A window is the N planned points of one axis at `t0 + nT` (Fig. 2, 3;
//! `t_VR = N T`). [`CamWindow`] validates it once; every profile constructor
//! takes a validated window.

use core::ops::ControlFlow;

use super::error::{check_all_finite, check_finite, check_period, CamError};
use super::method::CamMethod;
use super::piecewise::PiecewiseLinearProfile;
use super::polynomial::PolynomialProfile;
use super::{CamProfile, CamRoot};

/// A validated planning window: at least two finite points at
/// `t0_s + n period_s`, `period_s > 0`. Borrows the points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CamWindow<'a> {
    t0_s: f64,
    period_s: f64,
    values_m: &'a [f64],
}

impl<'a> CamWindow<'a> {
    /// Validates and wraps a window.
    pub fn new(t0_s: f64, period_s: f64, values_m: &'a [f64]) -> Result<Self, CamError> {
        check_finite("t0_s", t0_s)?;
        check_period("period_s", period_s)?;
        if values_m.len() < 2 {
            return Err(CamError::TooFewPoints {
                field: "values_m",
                len: values_m.len(),
            });
        }
        check_all_finite("values_m", values_m)?;
        Ok(Self {
            t0_s,
            period_s,
            values_m,
        })
    }

    /// Absolute time of the first point, s.
    pub fn t0_s(&self) -> f64 {
        self.t0_s
    }

    /// Control period T, s.
    pub fn period_s(&self) -> f64 {
        self.period_s
    }

    /// The planned points, m.
    pub fn values_m(&self) -> &'a [f64] {
        self.values_m
    }

    /// Number of points N (at least 2).
    pub fn len(&self) -> usize {
        self.values_m.len()
    }

    /// Always false: a window holds at least two points.
    pub fn is_empty(&self) -> bool {
        self.values_m.is_empty()
    }

    /// Absolute time of the last point, `t0 + (N-1)T`, s.
    pub fn end_s(&self) -> f64 {
        self.t0_s + (self.len() - 1) as f64 * self.period_s
    }

    /// The paper's planning period `t_VR = N T`, s.
    pub fn planning_period_s(&self) -> f64 {
        self.len() as f64 * self.period_s
    }

    /// Builds the enum-dispatched profile of the given kind.
    pub fn build(&self, method: CamMethod) -> Result<Profile, CamError> {
        Profile::new(method, self)
    }

    /// Builds a boxed trait object of the given kind (allocates; for code
    /// that wants `dyn CamProfile`, not for the hot path).
    pub fn build_boxed(&self, method: CamMethod) -> Result<Box<dyn CamProfile>, CamError> {
        Ok(match method {
            CamMethod::Polynomial => Box::new(PolynomialProfile::from_window(self)?),
            CamMethod::PiecewiseLinear => Box::new(PiecewiseLinearProfile::from_window(self)),
        })
    }
}

/// A cam profile of either kind, dispatched by `match`, holding storage for
/// both so that [`rebuild`](Self::rebuild) never allocates, even when the
/// method switches, once the piecewise storage has seen the largest window.
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    method: CamMethod,
    polynomial: PolynomialProfile,
    piecewise: PiecewiseLinearProfile,
}

impl Profile {
    /// Builds a profile of kind `method` from `window`, reserving piecewise
    /// storage for windows of this size.
    pub fn new(method: CamMethod, window: &CamWindow<'_>) -> Result<Self, CamError> {
        Self::with_capacity(method, window, window.len())
    }

    /// As [`new`](Self::new), reserving piecewise storage for windows of up
    /// to `max_points` points, so later rebuilds up to that size do not
    /// allocate.
    pub fn with_capacity(
        method: CamMethod,
        window: &CamWindow<'_>,
        max_points: usize,
    ) -> Result<Self, CamError> {
        let mut p = Self {
            method,
            polynomial: PolynomialProfile::empty(),
            piecewise: PiecewiseLinearProfile::with_capacity(max_points.max(window.len())),
        };
        p.rebuild(method, window)?;
        Ok(p)
    }

    /// Refits in place to `window` as kind `method`. On error `self` is left
    /// unchanged. Allocation-free except when a piecewise window exceeds
    /// every earlier size.
    pub fn rebuild(&mut self, method: CamMethod, window: &CamWindow<'_>) -> Result<(), CamError> {
        match method {
            CamMethod::Polynomial => self.polynomial.rebuild(window)?,
            CamMethod::PiecewiseLinear => self.piecewise.rebuild(window),
        }
        self.method = method;
        Ok(())
    }

    /// The kind currently in use.
    pub fn method(&self) -> CamMethod {
        self.method
    }

    /// The active profile as a trait object.
    pub fn as_dyn(&self) -> &dyn CamProfile {
        match self.method {
            CamMethod::Polynomial => &self.polynomial,
            CamMethod::PiecewiseLinear => &self.piecewise,
        }
    }
}

impl CamProfile for Profile {
    #[inline]
    fn eval(&self, t_s: f64) -> f64 {
        match self.method {
            CamMethod::Polynomial => self.polynomial.eval(t_s),
            CamMethod::PiecewiseLinear => self.piecewise.eval(t_s),
        }
    }

    #[inline]
    fn slope(&self, t_s: f64) -> f64 {
        match self.method {
            CamMethod::Polynomial => self.polynomial.slope(t_s),
            CamMethod::PiecewiseLinear => self.piecewise.slope(t_s),
        }
    }

    fn domain(&self) -> (f64, f64) {
        match self.method {
            CamMethod::Polynomial => self.polynomial.domain(),
            CamMethod::PiecewiseLinear => self.piecewise.domain(),
        }
    }

    fn period_s(&self) -> f64 {
        match self.method {
            CamMethod::Polynomial => self.polynomial.period_s(),
            CamMethod::PiecewiseLinear => self.piecewise.period_s(),
        }
    }

    fn for_each_root(
        &self,
        x_m: f64,
        t_a_s: f64,
        t_b_s: f64,
        visit: &mut dyn FnMut(CamRoot) -> ControlFlow<()>,
    ) {
        match self.method {
            CamMethod::Polynomial => self.polynomial.for_each_root(x_m, t_a_s, t_b_s, visit),
            CamMethod::PiecewiseLinear => self.piecewise.for_each_root(x_m, t_a_s, t_b_s, visit),
        }
    }

    fn closest_approach(&self, x_m: f64, t_a_s: f64, t_b_s: f64, slope_sign: f64) -> Option<f64> {
        match self.method {
            CamMethod::Polynomial => self
                .polynomial
                .closest_approach(x_m, t_a_s, t_b_s, slope_sign),
            CamMethod::PiecewiseLinear => self
                .piecewise
                .closest_approach(x_m, t_a_s, t_b_s, slope_sign),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn window_validation_names_fields() {
        assert!(matches!(
            CamWindow::new(f64::NAN, 0.01, &[0.0, 1.0]),
            Err(CamError::NonFinite { field: "t0_s", .. })
        ));
        assert!(matches!(
            CamWindow::new(0.0, -0.01, &[0.0, 1.0]),
            Err(CamError::NonPositivePeriod {
                field: "period_s",
                ..
            })
        ));
        assert!(matches!(
            CamWindow::new(0.0, 0.01, &[0.0]),
            Err(CamError::TooFewPoints {
                field: "values_m",
                len: 1
            })
        ));
        assert!(matches!(
            CamWindow::new(0.0, 0.01, &[0.0, f64::INFINITY]),
            Err(CamError::NonFinite {
                field: "values_m",
                index: Some(1),
                ..
            })
        ));
        let w = CamWindow::new(1.0, 0.01, &[0.0; 10]).unwrap();
        assert!((w.end_s() - 1.09).abs() < 1e-12);
        assert!((w.planning_period_s() - 0.1).abs() < 1e-12);
    }

    #[test]
    fn switching_methods_in_place() {
        let y: Vec<f64> = (0..8).map(|k| 0.01 * (k as f64).powi(2)).collect();
        let w = CamWindow::new(2.0, 0.01, &y).unwrap();
        let mut p = w.build(CamMethod::PiecewiseLinear).unwrap();
        let t = 2.0 + 2.5 * 0.01;
        assert!((p.eval(t) - 0.065).abs() < 1e-12);
        p.rebuild(CamMethod::Polynomial, &w).unwrap();
        assert_eq!(p.method(), CamMethod::Polynomial);
        assert!((p.eval(t) - 0.0625).abs() < 1e-12);
        assert_eq!(p.as_dyn().eval(t), p.eval(t));
        // A 20-point window cannot be polynomial: the profile is untouched.
        let long = [0.0; 20];
        let w20 = CamWindow::new(3.0, 0.01, &long).unwrap();
        assert!(p.rebuild(CamMethod::Polynomial, &w20).is_err());
        assert_eq!(p.method(), CamMethod::Polynomial);
        assert!((p.eval(t) - 0.0625).abs() < 1e-12);
        let boxed = w.build_boxed(CamMethod::Polynomial).unwrap();
        assert!((boxed.eval(t) - 0.0625).abs() < 1e-12);
    }
}
