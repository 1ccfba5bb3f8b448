//! The robustness verification procedure of Fig. 17, for an engineer about to trust a gain.
//!
//! 1. Validate the plant data and intervals (Eq. 33) and the gain.
//! 2. Build the uncertain loop `G1` (Eq. 34a-b) and check the nominal loop is stable.
//! 3. Compute `sup_w mu(G1(jw))` with upper and lower bounds (Table 1, Fig. 11).
//! 4. Robust performance holds when `sup mu < 1` (Eq. 36: then also for `G1 G2`, since the
//!    master-switching controller has `||Gamma_t T^-1||_inf <= 1`, Eq. 29). With two scalar
//!    blocks the upper bound is `mu` itself, so the test is necessary and sufficient.
//! 5. Find the largest gain keeping `sup mu < 1` by scan and bisection on `K_a`, and report the
//!    nominal damping ratio and bandwidth that gain trades against (the tradeoff after Table 2).

use serde::Serialize;

use super::analysis::{
    bandwidth_rad_s, damping_ratio, first_crossing, sup_mu, sup_mu_upper, AnalysisOptions, Crossing,
};
use super::model::SliderModel;
use super::params::RobustParams;
use super::Result;

/// Outcome of [`verify`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Verification {
    /// The gain checked \[V/m\].
    pub ka: f64,
    /// `sup mu`, upper bound.
    pub sup_mu_upper: f64,
    /// `sup mu`, lower bound.
    pub sup_mu_lower: f64,
    /// Frequency of the `sup mu` peak \[rad/s\].
    pub omega_at_peak_rad_s: f64,
    /// `sup mu < 1`: robust stability (and performance, Eq. 36) holds for all `|delta| < 1`.
    pub robust: bool,
    /// `1 / sup mu`: how far the intervals of Eq. 33 could be scaled before robustness is lost.
    pub stability_margin: f64,
    /// Nominal damping ratio at `ka`.
    pub damping_ratio: f64,
    /// Table 1 bandwidth `sqrt(K_c K_a / m_bar)` at `ka` \[rad/s\].
    pub bandwidth_rad_s: f64,
    /// The gain at which `sup mu` first reaches 1, scanning up from `ka_search_min_v_per_m`.
    pub gain_limit: Crossing,
    /// The largest robust gain \[V/m\] when `gain_limit` is a crossing.
    pub max_robust_ka: Option<f64>,
}

/// Runs the Fig. 17 procedure for gain `ka_v_per_m`.
pub fn verify(
    params: &RobustParams,
    ka_v_per_m: f64,
    options: &AnalysisOptions,
) -> Result<Verification> {
    options.validate()?;
    let model = SliderModel::new(params, ka_v_per_m)?;
    model.g1()?.check_stable()?;
    let mu = sup_mu(&model, options)?;
    let gain_limit = first_crossing(
        |ka| sup_mu_upper(&SliderModel::new(params, ka)?, options),
        options.ka_search_min_v_per_m,
        options.ka_search_max_v_per_m,
        options.bisection_rel_tol,
    )?;
    Ok(Verification {
        ka: ka_v_per_m,
        sup_mu_upper: mu.upper,
        sup_mu_lower: mu.lower,
        omega_at_peak_rad_s: mu.omega_at_peak_rad_s,
        robust: mu.upper < 1.0,
        stability_margin: if mu.upper > 0.0 {
            1.0 / mu.upper
        } else {
            f64::INFINITY
        },
        damping_ratio: damping_ratio(params, ka_v_per_m)?,
        bandwidth_rad_s: bandwidth_rad_s(params, ka_v_per_m)?,
        gain_limit,
        max_robust_ka: gain_limit.value(),
    })
}
