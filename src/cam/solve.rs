//! The time-index ("inverse cam") solve of Chang et al. (2006): Eq. (3)-(6)
//! for the polynomial profile, Eq. (10)-(11) for the piecewise-linear one.
//!
//! Given the predicted master position `x_hat = x_k + v_hat T` (Eq. 3), find
//! `t_hat` in `(t_lo, t_hi]` (the paper's `t_k < t_hat <= (k+1)T`) with
//! `f_master(t_hat) = x_hat` and `sign(f'_master(t_hat)) = sign(v_hat)`
//! (Eq. 6, 11). The slaves are then evaluated at `t_hat` (Eq. 7, 12).
//!
//! # Root choice
//! * Exactly one root with the right slope sign: [`SolveOutcome::Unique`].
//!   Roots of the wrong sign are ignored, which is the paper's Fig. 6 rule.
//! * Several: [`SolveOutcome::Chosen`], and the **earliest** is taken. It is
//!   the least advance of the time index, so the slaves are commanded no
//!   further ahead than the master's measured progress demands; it is the
//!   root continuous with the previous index (the master reaches `x_hat` there
//!   first), and a later root would skip a stretch of the plan and step every
//!   slave command discontinuously.
//! * None: [`SolveOutcome::NoRoot`], resolved by
//!   [`SolveOptions::no_root_fallback`].
//! * `|v_hat| <= flat_velocity_m_s`: [`SolveOutcome::Flat`], resolved by
//!   [`SolveOptions::flat_fallback`] without solving, because near `f' = 0`
//!   the root is ill-conditioned and `sign(v_hat)` carries no information.
//!
//! # Why fallbacks
//! Taken literally, the rule often has no answer. Even a master exactly on
//! its plan predicts `x_hat = x_k + v_hat T` past `f((k+1)T)` wherever the
//! plan is concave while rising (or convex while falling), so the root lies
//! beyond `t_hi`: about half of all cycles of a sinusoid. Near velocity
//! reversals a master that overshoots the plan's extremum has no root of the
//! right slope sign at all. Holding the index in those cycles stalls every
//! slave and the lag accumulates (0.5 s after 6 s of a 0.5 Hz sinusoid in the
//! integration tests, growing with run time). The fallback is therefore a
//! configurable [`FallbackPolicy`], and the outcome reports which one was
//! applied so the controller can count them.
//!
//! In the same tests [`FallbackPolicy::Closest`] tracks best: it saturates at
//! `t_hi` (or at the extremum) when the master is ahead, and waits at `t_lo`
//! when the master lags behind the index, which is the ECAM intent of slaves
//! following the master. [`FallbackPolicy::Nominal`] never stalls but, once
//! the index is ahead of a lagging master, keeps it pinned to wall-clock time,
//! so the slaves run ahead of the master (1.8x the mean tracking error).

use core::ops::ControlFlow;

use serde::{Deserialize, Serialize};

use super::error::{check_finite, CamError};
use super::{sign, CamProfile};

/// What to do when the slope-sign rule yields no time index.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FallbackPolicy {
    /// Advance the index by one control period: `min(t_lo + T, t_hi)`. The
    /// slaves keep following the plan at nominal speed. Recommended for
    /// [`SolveOutcome::Flat`]: a still master must not freeze moving slaves.
    Nominal,
    /// Keep the index: `t_lo`. The literal reading of the rule; stalls the
    /// slaves until the master catches up.
    Hold,
    /// The earliest `t` in `[t_lo, t_hi]` minimising `|f(t) - x_hat|` where
    /// `sign(f') = sign(v_hat)` (anywhere in the region for [`SolveOutcome::Flat`]);
    /// [`Nominal`](Self::Nominal) when no part of the region has that slope
    /// sign. May return `t_lo`, which then acts like [`Hold`](Self::Hold).
    /// Recommended for [`SolveOutcome::NoRoot`].
    Closest,
}

/// Parameters of [`solve_time_index`], read from the project's config file.
///
/// Recommended values for the SP-120 at `T = 0.01 s` (see the
/// [module docs](self) for the reasons):
///
/// ```toml
/// flat_velocity_m_s = 1e-3      # 10 µm of predicted travel per cycle
/// no_root_fallback = "closest"
/// flat_fallback = "nominal"
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolveOptions {
    /// `|v_hat|` at or below which the master counts as still, m/s; must be
    /// finite and `>= 0`. Zero still treats `v_hat = 0` as flat. Choose it so
    /// that `flat_velocity_m_s * T` is a few times the master's position
    /// noise: below that, `x_hat - x_k` is noise and so is the solved index.
    pub flat_velocity_m_s: f64,
    /// Applied for [`SolveOutcome::NoRoot`].
    pub no_root_fallback: FallbackPolicy,
    /// Applied for [`SolveOutcome::Flat`].
    pub flat_fallback: FallbackPolicy,
}

impl SolveOptions {
    /// Checks the threshold; [`solve_time_index`] calls it too.
    pub fn validate(&self) -> Result<(), CamError> {
        check_finite("flat_velocity_m_s", self.flat_velocity_m_s)?;
        if self.flat_velocity_m_s < 0.0 {
            return Err(CamError::Negative {
                field: "flat_velocity_m_s",
                value: self.flat_velocity_m_s,
            });
        }
        Ok(())
    }
}

/// One control cycle's inputs to the time-index solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimeIndexQuery {
    /// Predicted master position `x_hat_{k+1}` (Eq. 3), m.
    pub x_hat_m: f64,
    /// Estimated master velocity `v_hat_k`, m/s.
    pub v_hat_m_s: f64,
    /// Open lower end of the region, normally the previous index `t_k`, s.
    pub t_lo_s: f64,
    /// Closed upper end of the region, normally `(k+1)T`, s.
    pub t_hi_s: f64,
}

impl TimeIndexQuery {
    /// Checks finiteness and `t_hi_s > t_lo_s`.
    pub fn validate(&self) -> Result<(), CamError> {
        check_finite("x_hat_m", self.x_hat_m)?;
        check_finite("v_hat_m_s", self.v_hat_m_s)?;
        check_finite("t_lo_s", self.t_lo_s)?;
        check_finite("t_hi_s", self.t_hi_s)?;
        if self.t_hi_s > self.t_lo_s {
            Ok(())
        } else {
            Err(CamError::EmptyRegion {
                t_lo_s: self.t_lo_s,
                t_hi_s: self.t_hi_s,
            })
        }
    }
}

/// How a [`TimeIndex`] was obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SolveOutcome {
    /// One root in `(t_lo, t_hi]` with the slope sign of `v_hat`.
    Unique,
    /// `candidates >= 2` such roots; the earliest was taken.
    Chosen {
        /// Number of roots with the right slope sign.
        candidates: usize,
    },
    /// No root with the right slope sign; a fallback was applied.
    NoRoot {
        /// Roots found with the wrong slope sign (or tangencies).
        wrong_sign_roots: usize,
        /// The master is ahead of the plan: the profile still runs the master's way at `t_hi`
        /// but has not reached `x_hat` there. With the index on wall-clock time this is the
        /// common, benign case of a master a little ahead of its setpoint, not a stall.
        master_ahead: bool,
        /// The policy that produced `t_s` (Closest may degrade to Nominal).
        applied: FallbackPolicy,
    },
    /// The master was nearly still; a fallback was applied without solving.
    Flat {
        /// The policy that produced `t_s` (Closest may degrade to Nominal).
        applied: FallbackPolicy,
    },
}

impl SolveOutcome {
    /// The fallback applied, if any.
    pub fn fallback(&self) -> Option<FallbackPolicy> {
        match *self {
            Self::Unique | Self::Chosen { .. } => None,
            Self::NoRoot { applied, .. } | Self::Flat { applied } => Some(applied),
        }
    }
}

/// The solved time index.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimeIndex {
    /// `t_hat_{k+1}`, absolute s. In `(t_lo, t_hi]` for root outcomes; for
    /// fallbacks as the applied [`FallbackPolicy`] defines (`t_lo` for Hold).
    pub t_s: f64,
    /// How it was obtained.
    pub outcome: SolveOutcome,
}

/// Eq. (3): `x_hat_{k+1} = x_k + v_hat_k T`.
pub fn predict_master_position_m(x_k_m: f64, v_hat_m_s: f64, period_s: f64) -> f64 {
    x_k_m + v_hat_m_s * period_s
}

/// Solves the master profile for the time index; see the
/// [module docs](self) for the rule. Never allocates.
///
/// Roots are searched in `(t_lo, t_hi]` intersected with the profile's
/// domain; a region outside the domain has no roots (a fallback applies).
pub fn solve_time_index<P: CamProfile + ?Sized>(
    profile: &P,
    query: &TimeIndexQuery,
    options: &SolveOptions,
) -> Result<TimeIndex, CamError> {
    query.validate()?;
    options.validate()?;
    let q = query;
    if q.v_hat_m_s.abs() <= options.flat_velocity_m_s {
        let (t_s, applied) = fallback(profile, q, options.flat_fallback, 0.0);
        return Ok(TimeIndex {
            t_s,
            outcome: SolveOutcome::Flat { applied },
        });
    }
    let want = sign(q.v_hat_m_s);
    let mut first: Option<f64> = None;
    let mut valid = 0usize;
    let mut wrong = 0usize;
    profile.for_each_root(q.x_hat_m, q.t_lo_s, q.t_hi_s, &mut |r| {
        if r.t_s > q.t_lo_s && r.t_s <= q.t_hi_s {
            if sign(r.slope_m_s) == want {
                valid += 1;
                first.get_or_insert(r.t_s);
            } else {
                wrong += 1;
            }
        }
        ControlFlow::Continue(())
    });
    let result = match (first, valid) {
        (Some(t_s), 1) => TimeIndex {
            t_s,
            outcome: SolveOutcome::Unique,
        },
        (Some(t_s), candidates) => TimeIndex {
            t_s,
            outcome: SolveOutcome::Chosen { candidates },
        },
        (None, _) => {
            let (t_s, applied) = fallback(profile, q, options.no_root_fallback, want);
            let master_ahead = sign(profile.slope(q.t_hi_s)) == want
                && want * (q.x_hat_m - profile.eval(q.t_hi_s)) > 0.0;
            TimeIndex {
                t_s,
                outcome: SolveOutcome::NoRoot {
                    master_ahead,
                    wrong_sign_roots: wrong,
                    applied,
                },
            }
        }
    };
    Ok(result)
}

fn fallback<P: CamProfile + ?Sized>(
    profile: &P,
    q: &TimeIndexQuery,
    policy: FallbackPolicy,
    slope_sign: f64,
) -> (f64, FallbackPolicy) {
    let nominal = (q.t_lo_s + profile.period_s()).min(q.t_hi_s);
    match policy {
        FallbackPolicy::Nominal => (nominal, FallbackPolicy::Nominal),
        FallbackPolicy::Hold => (q.t_lo_s, FallbackPolicy::Hold),
        FallbackPolicy::Closest => {
            match profile.closest_approach(q.x_hat_m, q.t_lo_s, q.t_hi_s, slope_sign) {
                Some(t) => (t, FallbackPolicy::Closest),
                None => (nominal, FallbackPolicy::Nominal),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cam::{PiecewiseLinearProfile, PolynomialProfile};

    const T: f64 = 0.01;

    fn opts(policy: FallbackPolicy) -> SolveOptions {
        SolveOptions {
            flat_velocity_m_s: 1e-3,
            no_root_fallback: policy,
            flat_fallback: policy,
        }
    }

    fn q(x: f64, v: f64, lo: f64, hi: f64) -> TimeIndexQuery {
        TimeIndexQuery {
            x_hat_m: x,
            v_hat_m_s: v,
            t_lo_s: lo,
            t_hi_s: hi,
        }
    }

    #[test]
    fn options_deserialize_strictly() {
        let o: SolveOptions = toml::from_str(
            "flat_velocity_m_s = 1e-3\nno_root_fallback = \"nominal\"\nflat_fallback = \"closest\"\n",
        )
        .unwrap();
        assert_eq!(o.flat_fallback, FallbackPolicy::Closest);
        assert_eq!(o.no_root_fallback, FallbackPolicy::Nominal);
        let bad = toml::from_str::<SolveOptions>(
            "flat_velocity_m_s = 1e-3\nno_root_fallback = \"hold\"\nflat_fallback = \"hold\"\nextra = 1\n",
        );
        assert!(bad.is_err());
        let neg = SolveOptions {
            flat_velocity_m_s: -1.0,
            ..o
        };
        assert!(matches!(
            neg.validate(),
            Err(CamError::Negative {
                field: "flat_velocity_m_s",
                ..
            })
        ));
    }

    #[test]
    fn dual_solution_case_fig6_polynomial() {
        // A parabola with its minimum at s = 2.5 inside the region (2T, 3T]:
        // x slightly above the minimum crosses twice there, falling then rising.
        let y: Vec<f64> = (0..8)
            .map(|k| 0.05 + 1e-3 * (k as f64 - 2.5).powi(2))
            .collect();
        let p = PolynomialProfile::new(0.0, T, &y).unwrap();
        let x = 0.05 + 1e-3 * 0.2f64.powi(2);
        let rise = p
            .time_index(&q(x, 0.05, 2.0 * T, 3.0 * T), &opts(FallbackPolicy::Hold))
            .unwrap();
        assert_eq!(rise.outcome, SolveOutcome::Unique);
        assert!((rise.t_s - 2.7 * T).abs() < 1e-9);
        assert!(p.slope(rise.t_s) > 0.0);
        let fall = p
            .time_index(&q(x, -0.05, 2.0 * T, 3.0 * T), &opts(FallbackPolicy::Hold))
            .unwrap();
        assert_eq!(fall.outcome, SolveOutcome::Unique);
        assert!((fall.t_s - 2.3 * T).abs() < 1e-9);
        assert!(p.slope(fall.t_s) < 0.0);
        for r in [rise, fall] {
            assert!((p.eval(r.t_s) - x).abs() < 1e-12);
        }
    }

    #[test]
    fn a_master_beyond_a_still_rising_plan_is_ahead() {
        let y: Vec<f64> = (0..9).map(|k| 0.01 * k as f64).collect();
        let p = PolynomialProfile::new(0.0, T, &y).unwrap();
        // f(5T) = 0.05 m; the master predicts 0.0501 m, still rising.
        let r = p
            .time_index(
                &q(0.0501, 1.0, 4.0 * T, 5.0 * T),
                &opts(FallbackPolicy::Nominal),
            )
            .unwrap();
        assert_eq!(
            r.outcome,
            SolveOutcome::NoRoot {
                wrong_sign_roots: 0,
                master_ahead: true,
                applied: FallbackPolicy::Nominal
            }
        );
        // Just short of it: the root is inside the window.
        let r = p
            .time_index(
                &q(0.0499, 1.0, 4.0 * T, 5.0 * T),
                &opts(FallbackPolicy::Nominal),
            )
            .unwrap();
        assert_eq!(r.outcome, SolveOutcome::Unique);
    }

    #[test]
    fn no_root_policies() {
        // Peak 0.1 m at s = 4; x above it with v > 0: no right-sign root.
        let y: Vec<f64> = (0..9)
            .map(|k| 0.1 - 1e-3 * (k as f64 - 4.0).powi(2))
            .collect();
        let p = PolynomialProfile::new(0.0, T, &y).unwrap();
        let query = q(0.2, 0.05, 3.5 * T, 5.0 * T);
        let r = p
            .time_index(&query, &opts(FallbackPolicy::Nominal))
            .unwrap();
        // Past the peak: not "ahead", the plan has turned back.
        assert_eq!(
            r.outcome,
            SolveOutcome::NoRoot {
                wrong_sign_roots: 0,
                master_ahead: false,
                applied: FallbackPolicy::Nominal
            }
        );
        assert!((r.t_s - 4.5 * T).abs() < 1e-15);
        let r = p.time_index(&query, &opts(FallbackPolicy::Hold)).unwrap();
        assert_eq!(r.t_s, 3.5 * T);
        assert_eq!(r.outcome.fallback(), Some(FallbackPolicy::Hold));
        let r = p
            .time_index(&query, &opts(FallbackPolicy::Closest))
            .unwrap();
        assert_eq!(r.outcome.fallback(), Some(FallbackPolicy::Closest));
        assert!(
            (r.t_s - 4.0 * T).abs() < 1e-9,
            "peak expected, got {}",
            r.t_s
        );
        // Closest with no rising part degrades to Nominal.
        let falling = q(0.2, 0.05, 4.2 * T, 5.0 * T);
        let r = p
            .time_index(&falling, &opts(FallbackPolicy::Closest))
            .unwrap();
        assert_eq!(r.outcome.fallback(), Some(FallbackPolicy::Nominal));
        assert!((r.t_s - 5.0 * T).abs() < 1e-15);
    }

    #[test]
    fn flat_policies() {
        let p = PiecewiseLinearProfile::new(0.0, T, &[0.0, 0.01, 0.02, 0.03]).unwrap();
        let query = q(0.015, 5e-4, 0.5 * T, 2.5 * T);
        let r = p
            .time_index(&query, &opts(FallbackPolicy::Nominal))
            .unwrap();
        assert_eq!(
            r.outcome,
            SolveOutcome::Flat {
                applied: FallbackPolicy::Nominal
            }
        );
        assert!((r.t_s - 1.5 * T).abs() < 1e-15);
        let r = p
            .time_index(&query, &opts(FallbackPolicy::Closest))
            .unwrap();
        assert!((r.t_s - 1.5 * T).abs() < 1e-12);
        let r = p.time_index(&query, &opts(FallbackPolicy::Hold)).unwrap();
        assert_eq!(r.t_s, 0.5 * T);
    }

    #[test]
    fn several_valid_roots_pick_earliest() {
        // Zig-zag: rises through 0.015 in segments 0 and 2.
        let p = PiecewiseLinearProfile::new(0.0, T, &[0.0, 0.02, 0.0, 0.02, 0.0]).unwrap();
        let r = p
            .time_index(&q(0.015, 1.0, 0.0, 4.0 * T), &opts(FallbackPolicy::Hold))
            .unwrap();
        assert_eq!(r.outcome, SolveOutcome::Chosen { candidates: 2 });
        assert!((r.t_s - 0.75 * T).abs() < 1e-15);
    }

    #[test]
    fn region_is_half_open() {
        let p = PiecewiseLinearProfile::new(0.0, T, &[0.0, 0.01, 0.02]).unwrap();
        // The root at t_lo itself is excluded; the one at t_hi included.
        let o = opts(FallbackPolicy::Hold);
        let r = p.time_index(&q(0.01, 1.0, T, 2.0 * T), &o).unwrap();
        assert!(matches!(r.outcome, SolveOutcome::NoRoot { .. }));
        let r = p.time_index(&q(0.02, 1.0, T, 2.0 * T), &o).unwrap();
        assert_eq!(r.outcome, SolveOutcome::Unique);
        assert_eq!(r.t_s, 2.0 * T);
    }

    #[test]
    fn rejects_bad_queries() {
        let p = PiecewiseLinearProfile::new(0.0, T, &[0.0, 0.01]).unwrap();
        let o = opts(FallbackPolicy::Nominal);
        assert!(matches!(
            p.time_index(&q(f64::NAN, 1.0, 0.0, T), &o),
            Err(CamError::NonFinite {
                field: "x_hat_m",
                ..
            })
        ));
        assert!(matches!(
            p.time_index(&q(0.0, 1.0, T, T), &o),
            Err(CamError::EmptyRegion { .. })
        ));
    }
}
