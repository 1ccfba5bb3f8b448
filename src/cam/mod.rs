//! Electronic cam (ECAM) profiles and the time-index ("inverse cam") solver of
//! Chang, Chieng, Liao & Jeng, *A novel master switching method for electronic
//! cam control*, Control Engineering Practice 14 (2006) 107-120, Section 2.
//!
//! # The scheme
//! Motion planning produces N points per axis over a window starting at the
//! absolute time `t0`: `f_i(t0 + nT)`, `n = 0..N-1`, with `T` the control
//! period and `t_VR = N T` the planning period (Fig. 2, 3). Each axis' points
//! become a cam profile `f_i(t)`, a function of a common *time index* `t`:
//!
//! * [`PolynomialProfile`]: the degree N-1 interpolant of Eq. (1)-(2), for
//!   smooth (low-frequency) motion;
//! * [`PiecewiseLinearProfile`]: the `sum c_n |t - nT|` basis of Eq. (8)-(9),
//!   i.e. the linear interpolant, for higher-frequency motion.
//!
//! Each control cycle the controller predicts the master's next position
//! `x_hat = x_k + v_hat T` (Eq. 3, [`predict_master_position_m`]), solves the
//! master's profile for the time index `t_hat` in `(t_lo, t_hi]`
//! (the paper's `t_k < t_hat <= (k+1)T`) with
//! `sign(f'(t_hat)) = sign(v_hat)` (Eq. 4-6 and 10-11, [`solve_time_index`]),
//! and evaluates every slave's profile at `t_hat` (Eq. 7, 12).
//!
//! [`select_method`] applies the paper's rule for choosing between the two
//! profile kinds (polynomial only below one tenth of the Nyquist frequency).
//!
//! # Conventions
//! Times are absolute seconds (`_s`), positions metres (`_m`), velocities
//! metres per second (`_m_s`). A profile's [`domain`](CamProfile::domain) is
//! `[t0, t0 + (N-1)T]`, the span of its planned points.
//!
//! # Hot path
//! [`Profile`] dispatches by `match` (no virtual call) and is rebuilt in place
//! by [`Profile::rebuild`] without allocating once its storage has grown to the
//! window size; the solver itself never allocates.

pub mod error;
pub mod method;
pub mod piecewise;
pub mod polynomial;
mod roots;
pub mod solve;
pub mod window;

use core::ops::ControlFlow;

pub use error::CamError;
pub use method::{
    occupied_bandwidth_hz, polynomial_threshold_hz, select_method, CamMethod, CamMethodSetting,
    MethodDecision,
};
pub use piecewise::{
    abs_basis_coefficients, abs_basis_matrix, eval_abs_basis, PiecewiseLinearProfile,
};
pub use polynomial::{monomial_vandermonde, PolynomialProfile, MAX_POLYNOMIAL_POINTS};
pub use solve::{
    predict_master_position_m, solve_time_index, FallbackPolicy, SolveOptions, SolveOutcome,
    TimeIndex, TimeIndexQuery,
};
pub use window::{CamWindow, Profile};

/// A real root of `f(t) = x` found by [`CamProfile::for_each_root`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CamRoot {
    /// Absolute time of the root, s.
    pub t_s: f64,
    /// `f'(t_s)`, m/s. Exactly `0.0` for a tangency (double root, or a
    /// piecewise-linear knot where the slope changes sign, or a plateau), so a
    /// tangency never satisfies the slope-sign rule of Eq. (6)/(11) for a
    /// moving master.
    pub slope_m_s: f64,
}

/// A cam profile `f(t)`: one axis' planned positions over a window as a
/// function of the absolute time index `t`.
///
/// Object-safe (`&dyn CamProfile`, `Box<dyn CamProfile>`) and `Send + Sync`.
pub trait CamProfile: Send + Sync {
    /// Position at time index `t_s`, m. Outside [`domain`](Self::domain) the
    /// implementation's extrapolation applies (see each type).
    fn eval(&self, t_s: f64) -> f64;

    /// Derivative `df/dt` at `t_s`, m/s.
    fn slope(&self, t_s: f64) -> f64;

    /// `(t0, t0 + (N-1)T)`: the absolute times of the first and last planned
    /// points, s.
    fn domain(&self) -> (f64, f64);

    /// The control period `T` between planned points, s.
    fn period_s(&self) -> f64;

    /// Visits every real root of `f(t) = x_m` in `[t_a_s, t_b_s] ∩ domain`
    /// in ascending time, each exactly once; stops early when `visit` returns
    /// [`ControlFlow::Break`]. Does not allocate.
    fn for_each_root(
        &self,
        x_m: f64,
        t_a_s: f64,
        t_b_s: f64,
        visit: &mut dyn FnMut(CamRoot) -> ControlFlow<()>,
    );

    /// The earliest `t` in `[t_a_s, t_b_s] ∩ domain` minimising
    /// `|f(t) - x_m|` over the closure of the set where `sign(f') =
    /// slope_sign`; over the whole interval when `slope_sign == 0`.
    /// `None` when no part of the interval has that slope sign (or the
    /// intersection with the domain is empty).
    fn closest_approach(&self, x_m: f64, t_a_s: f64, t_b_s: f64, slope_sign: f64) -> Option<f64>;

    /// Solves the time index for this profile as master: see
    /// [`solve_time_index`].
    fn time_index(
        &self,
        query: &TimeIndexQuery,
        options: &SolveOptions,
    ) -> Result<TimeIndex, CamError> {
        solve_time_index(self, query, options)
    }
}

/// `[t_a, t_b] ∩ [d0, d1]`, or `None` when empty.
pub(crate) fn clip_to_domain(t_a_s: f64, t_b_s: f64, domain: (f64, f64)) -> Option<(f64, f64)> {
    let a = t_a_s.max(domain.0);
    let b = t_b_s.min(domain.1);
    // NaN bounds fail this comparison and yield None, as they should.
    if a <= b {
        Some((a, b))
    } else {
        None
    }
}

/// `sign` of Eq. (6): 1, -1, or 0 for zero (and NaN).
pub(crate) fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}
