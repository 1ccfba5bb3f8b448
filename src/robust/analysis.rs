//! Per-gain analysis of Section 4.2: the columns of Tables 1 and 2, the damping-ratio example,
//! and the curves of Figs. 10 (`sigma_bar(G1(jw))`) and 11 (`mu(G1(jw))`).
//!
//! - Bandwidth, Table 1 row 3: the nominal undamped natural frequency `sqrt(K_c K_a / m_bar)`,
//!   which reproduces every printed digit. It is not the -3 dB bandwidth of `y_r -> y`
//!   ([`bandwidth_3db_rad_s`]), which for the overdamped low gains is ten times lower.
//! - Damping ratio: `zeta = (c_bar + K_c K_n) / (2 sqrt(K_c K_a m_bar))`, the ratio of the
//!   nominal loop `m_bar s^2 + (c_bar + K_c K_n) s + K_c K_a`; it gives 0.707 at `K_a` = 6.3.
//! - `sup mu`: over the frequency grid (refined at peaks) and, optionally, `w = infinity` where
//!   `G1 = D`: well-posedness needs `mu(D) < 1` too (`mu(D) = Delta_m / m_bar`, the mass going to
//!   zero at `delta_m = -m_bar/Delta_m`).
//! - Critical mass bound, Table 2: the first `m_H` (with `m_L` fixed) at which `sup mu` reaches 1,
//!   by a geometric scan and bisection.

use serde::{Deserialize, Serialize};

use super::freq::{peak_of_samples, singular_values, FrequencyGrid};
use super::hinf::{hinf_norm_grid, hinf_norm_hamiltonian, sigma_peak_on_grid};
use super::model::{Channel, SliderModel, StateSpace};
use super::mu::{mu_complex_scalar, mu_real_two_scalar, mu_upper_dscaling};
use super::params::RobustParams;
use super::{check_positive, Result, RobustError};

/// Which structured perturbation `mu` is taken against.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MuStructure {
    /// `Delta = diag(delta_m, delta_c)` on the 2x2 `w -> z` channel of `G1` (Eq. 35): robust
    /// stability. Also gets the exact real-parameter `mu`.
    RobustStability,
    /// `diag(delta_m, delta_c, delta_p)` on the whole 3x3 `G1`, `delta_p` a complex performance
    /// block closing `y -> y_r`: robust performance of `|y / y_r| < 1`.
    RobustPerformance,
}

impl MuStructure {
    fn channel(self) -> Channel {
        match self {
            MuStructure::RobustStability => Channel::Uncertainty,
            MuStructure::RobustPerformance => Channel::Full,
        }
    }
}

/// Settings of the frequency sweeps and searches.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AnalysisOptions {
    /// Frequency grid for norms, `mu` and curves.
    pub grid: FrequencyGrid,
    /// Polish grid peaks by golden-section search.
    pub refine_peaks: bool,
    /// Include `w = infinity` (`G1 = D`) in `sup mu`.
    pub include_infinity: bool,
    /// `mu` structure for `sup mu`, the critical mass and [`super::verify()`].
    pub structure: MuStructure,
    /// Relative accuracy of the Hamiltonian H-infinity iteration.
    pub hamiltonian_rel_tol: f64,
    /// Relative accuracy of the bisections on `m_H` and `K_a`.
    pub bisection_rel_tol: f64,
    /// Largest `m_H` \[kg\] tried when looking for the critical mass bound.
    pub m_high_search_limit_kg: f64,
    /// Smallest gain \[V/m\] tried when looking for the largest robust gain.
    pub ka_search_min_v_per_m: f64,
    /// Largest gain \[V/m\] tried when looking for the largest robust gain.
    pub ka_search_max_v_per_m: f64,
}

impl Default for AnalysisOptions {
    fn default() -> Self {
        Self {
            grid: FrequencyGrid::default(),
            refine_peaks: true,
            include_infinity: true,
            structure: MuStructure::RobustStability,
            hamiltonian_rel_tol: 1e-10,
            bisection_rel_tol: 1e-6,
            m_high_search_limit_kg: 1e7,
            ka_search_min_v_per_m: 1e-3,
            ka_search_max_v_per_m: 1e4,
        }
    }
}

impl AnalysisOptions {
    /// The sampling that reproduces Table 1's norm row: [`FrequencyGrid::paper_table1`], no
    /// refinement, `w = infinity` excluded.
    pub fn paper_table1() -> Self {
        Self {
            grid: FrequencyGrid::paper_table1(),
            refine_peaks: false,
            include_infinity: false,
            ..Self::default()
        }
    }

    /// Checks every field.
    pub fn validate(&self) -> Result<()> {
        self.grid.validate()?;
        check_positive("hamiltonian_rel_tol", self.hamiltonian_rel_tol)?;
        check_positive("bisection_rel_tol", self.bisection_rel_tol)?;
        check_positive("m_high_search_limit_kg", self.m_high_search_limit_kg)?;
        check_positive("ka_search_min_v_per_m", self.ka_search_min_v_per_m)?;
        check_positive("ka_search_max_v_per_m", self.ka_search_max_v_per_m)?;
        if self.ka_search_min_v_per_m >= self.ka_search_max_v_per_m {
            return Err(RobustError::InvertedRange {
                low_field: "ka_search_min_v_per_m",
                low: self.ka_search_min_v_per_m,
                high_field: "ka_search_max_v_per_m",
                high: self.ka_search_max_v_per_m,
            });
        }
        Ok(())
    }
}

/// Supremum of `mu` over frequency.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SupMu {
    /// `sup` of the D-scaling upper bound.
    pub upper: f64,
    /// `sup` of the lower bound (never above `upper`).
    pub lower: f64,
    /// `sup` of the exact real-parameter `mu` on the grid (robust stability only).
    pub real: Option<f64>,
    /// Frequency of the upper-bound peak \[rad/s\]; `f64::INFINITY` if at infinity.
    pub omega_at_peak_rad_s: f64,
}

/// One gain's row of Tables 1 and 2, plus the quantities behind them.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GainReport {
    /// Proportional gain `K_a` \[V/m\].
    pub ka: f64,
    /// `||G1||_inf` of the whole 3x3 `G1` (Eq. 34b), Hamiltonian iteration.
    pub hinf_norm: f64,
    /// `||G1||_inf` from the refined grid sweep (with DC and infinity); agrees with `hinf_norm`.
    pub hinf_norm_grid: f64,
    /// Frequency of the `||G1||_inf` peak \[rad/s\] (0 for a DC peak).
    pub omega_at_hinf_peak_rad_s: f64,
    /// Peak `sigma_bar` of [`Channel::MassTracking`] on the options' grid: the quantity Table 1
    /// prints as `||G1||_inf` when the grid is [`FrequencyGrid::paper_table1`].
    pub hinf_norm_mass_tracking: f64,
    /// `sup mu`, D-scaling upper bound, for the options' structure.
    pub sup_mu_upper: f64,
    /// `sup mu`, lower bound.
    pub sup_mu_lower: f64,
    /// `sup` of the exact real-parameter `mu` (robust stability structure only).
    pub sup_mu_real_upper: Option<f64>,
    /// Frequency of the `sup mu` peak \[rad/s\].
    pub omega_at_peak_rad_s: f64,
    /// Table 1 "bandwidth": `sqrt(K_c K_a / m_bar)` \[rad/s\].
    pub bandwidth_rad_s: f64,
    /// -3 dB bandwidth of the nominal `y_r -> y` \[rad/s\].
    pub bandwidth_3db_rad_s: f64,
    /// Nominal damping ratio.
    pub damping_ratio: f64,
    /// Table 2: first `m_H` \[kg\] at which `sup mu` reaches 1. `None` if `sup mu` stays below 1
    /// up to `m_high_search_limit_kg`, or is already >= 1 at `m_H = 1.01 m_L` (see
    /// [`critical_m_high_kg`] for which).
    pub critical_m_high_kg: Option<f64>,
    /// How the Table 2 search ended: the crossing, or where it gave up.
    pub critical_m_high_search: Crossing,
}

/// Nominal damping ratio `(c_bar + K_c K_n) / (2 sqrt(K_c K_a m_bar))`.
pub fn damping_ratio(params: &RobustParams, ka_v_per_m: f64) -> Result<f64> {
    let m = SliderModel::new(params, ka_v_per_m)?;
    Ok(m.damping_kg_per_s / (2.0 * (m.stiffness_n_per_m * m.m_bar_kg).sqrt()))
}

/// The gain `K_a` \[V/m\] giving nominal damping ratio `zeta`: `((c_bar + K_c K_n)/(2 zeta))^2 /
/// (K_c m_bar)`.
pub fn gain_for_damping_ratio(params: &RobustParams, zeta: f64) -> Result<f64> {
    params.validate_plant()?;
    check_positive("zeta", zeta)?;
    let b = params.c_bar_kg_per_s() + params.k_c_n_per_v * params.k_n_v_s_per_m;
    Ok((b / (2.0 * zeta)).powi(2) / (params.k_c_n_per_v * params.m_bar_kg()))
}

/// Table 1 "bandwidth": nominal natural frequency `sqrt(K_c K_a / m_bar)` \[rad/s\].
pub fn bandwidth_rad_s(params: &RobustParams, ka_v_per_m: f64) -> Result<f64> {
    let m = SliderModel::new(params, ka_v_per_m)?;
    Ok((m.stiffness_n_per_m / m.m_bar_kg).sqrt())
}

/// -3 dB bandwidth of the nominal `y_r -> y` loop `k / (m_bar s^2 + b s + k)` \[rad/s\]: the
/// positive root of `m^2 w^4 + (b^2 - 2 k m) w^2 - k^2 = 0`.
pub fn bandwidth_3db_rad_s(params: &RobustParams, ka_v_per_m: f64) -> Result<f64> {
    let m = SliderModel::new(params, ka_v_per_m)?;
    let (mm, b, k) = (m.m_bar_kg, m.damping_kg_per_s, m.stiffness_n_per_m);
    let p = b * b - 2.0 * k * mm;
    let root = (p * p + 4.0 * mm * mm * k * k).sqrt();
    // Rationalised form of (root - p) / (2 m^2): no cancellation when p >> k m.
    let w2 = if p > 0.0 {
        2.0 * k * k / (root + p)
    } else {
        (root - p) / (2.0 * mm * mm)
    };
    Ok(w2.sqrt())
}

/// A point of Fig. 10.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SigmaPoint {
    /// Frequency \[rad/s\].
    pub omega_rad_s: f64,
    /// Largest singular value.
    pub sigma_max: f64,
    /// All singular values, descending.
    pub singular_values: Vec<f64>,
}

/// Singular values of `sys(jw)` over `omegas` \[rad/s\] (Fig. 10 with `sys = G1`).
pub fn sigma_curve(sys: &StateSpace, omegas: &[f64]) -> Result<Vec<SigmaPoint>> {
    omegas
        .iter()
        .map(|&w| {
            let sv = singular_values(&sys.response(w)?)?;
            Ok(SigmaPoint {
                omega_rad_s: w,
                sigma_max: sv.first().copied().unwrap_or(0.0),
                singular_values: sv,
            })
        })
        .collect()
}

/// A point of Fig. 11.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MuPoint {
    /// Frequency \[rad/s\].
    pub omega_rad_s: f64,
    /// D-scaling upper bound.
    pub upper: f64,
    /// Lower bound.
    pub lower: f64,
    /// Exact real-parameter `mu` (robust stability only).
    pub real: Option<f64>,
}

fn mu_point(sys: &StateSpace, structure: MuStructure, omega_rad_s: f64) -> Result<MuPoint> {
    let m = if omega_rad_s.is_infinite() {
        sys.response_at_infinity()
    } else {
        sys.response(omega_rad_s)?
    };
    let bounds = mu_complex_scalar(&m)?;
    let real = match structure {
        MuStructure::RobustStability => Some(mu_real_two_scalar(&m)?),
        MuStructure::RobustPerformance => None,
    };
    Ok(MuPoint {
        omega_rad_s,
        upper: bounds.upper,
        lower: bounds.lower,
        real,
    })
}

/// `mu(G1(jw))` bounds over `omegas` \[rad/s\] (Fig. 11).
pub fn mu_curve(
    model: &SliderModel,
    structure: MuStructure,
    omegas: &[f64],
) -> Result<Vec<MuPoint>> {
    let sys = model.channel(structure.channel())?;
    omegas
        .iter()
        .map(|&w| mu_point(&sys, structure, w))
        .collect()
}

/// `sup_w mu(G1(jw))` with lower bound and real `mu`, per `options`.
pub fn sup_mu(model: &SliderModel, options: &AnalysisOptions) -> Result<SupMu> {
    options.validate()?;
    let structure = options.structure;
    let sys = model.channel(structure.channel())?;
    let omegas = options.grid.omegas()?;
    let points = omegas
        .iter()
        .map(|&w| mu_point(&sys, structure, w))
        .collect::<Result<Vec<MuPoint>>>()?;
    let uppers: Vec<f64> = points.iter().map(|p| p.upper).collect();
    let peak = peak_of_samples(
        |w| Ok(mu_upper_dscaling(&sys.response(w)?)?.0),
        &omegas,
        &uppers,
        options.refine_peaks,
    )?;
    let mut out = SupMu {
        upper: peak.value,
        lower: points.iter().map(|p| p.lower).fold(0.0, f64::max),
        real: match structure {
            MuStructure::RobustStability => {
                Some(points.iter().filter_map(|p| p.real).fold(0.0, f64::max))
            }
            MuStructure::RobustPerformance => None,
        },
        omega_at_peak_rad_s: peak.omega_rad_s,
    };
    if options.refine_peaks && !omegas.contains(&peak.omega_rad_s) {
        let at_peak = mu_point(&sys, structure, peak.omega_rad_s)?;
        out.lower = out.lower.max(at_peak.lower);
        out.upper = out.upper.max(at_peak.upper);
    }
    if options.include_infinity {
        let inf = mu_point(&sys, structure, f64::INFINITY)?;
        if inf.upper > out.upper {
            out.upper = inf.upper;
            out.omega_at_peak_rad_s = f64::INFINITY;
        }
        out.lower = out.lower.max(inf.lower);
        if let (Some(r), Some(ri)) = (out.real, inf.real) {
            out.real = Some(r.max(ri));
        }
    }
    out.lower = out.lower.min(out.upper);
    Ok(out)
}

/// `sup` of the `mu` upper bound alone: what the bisections need.
pub(crate) fn sup_mu_upper(model: &SliderModel, options: &AnalysisOptions) -> Result<f64> {
    let sys = model.channel(options.structure.channel())?;
    let omegas = options.grid.omegas()?;
    let f = |w: f64| Ok(mu_upper_dscaling(&sys.response(w)?)?.0);
    let mut best = super::freq::peak_over(f, &omegas, options.refine_peaks)?.value;
    if options.include_infinity {
        best = best.max(mu_upper_dscaling(&sys.response_at_infinity())?.0);
    }
    Ok(best)
}

/// Where a monotone-looking function of one parameter first reaches a level.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "result", content = "value", rename_all = "snake_case")]
pub enum Crossing {
    /// The level is first reached here (bisection result).
    At(f64),
    /// The level is not reached up to this parameter value.
    NotReached(f64),
    /// The level is already reached at the start of the search, this value.
    AtStart(f64),
}

impl Crossing {
    /// The crossing value, if the level is crossed inside the search range.
    pub fn value(self) -> Option<f64> {
        match self {
            Crossing::At(v) => Some(v),
            _ => None,
        }
    }
}

/// First `x` in `[start, limit]` with `f(x) >= 1`: geometric scan by factor 1.25, then
/// bisection to relative width `rel_tol`.
pub(crate) fn first_crossing<F>(mut f: F, start: f64, limit: f64, rel_tol: f64) -> Result<Crossing>
where
    F: FnMut(f64) -> Result<f64>,
{
    if f(start)? >= 1.0 {
        return Ok(Crossing::AtStart(start));
    }
    let mut lo = start;
    let mut hi = None;
    while lo < limit {
        let next = (lo * 1.25).min(limit);
        if f(next)? >= 1.0 {
            hi = Some(next);
            break;
        }
        lo = next;
    }
    let Some(mut hi) = hi else {
        return Ok(Crossing::NotReached(limit));
    };
    // The iteration cap and the midpoint test stop a tolerance below machine precision from
    // looping forever.
    for _ in 0..200 {
        if hi - lo <= rel_tol * hi {
            break;
        }
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if f(mid)? >= 1.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Ok(Crossing::At(0.5 * (lo + hi)))
}

/// Table 2: the first upper mass bound `m_H` \[kg\] (with `m_L` and the damping interval fixed) at
/// which `sup mu` reaches 1 for gain `ka_v_per_m`. The scan starts 1% above `m_L`.
pub fn critical_m_high_kg(
    params: &RobustParams,
    ka_v_per_m: f64,
    options: &AnalysisOptions,
) -> Result<Crossing> {
    options.validate()?;
    params.validate_plant()?;
    check_positive("ka_v_per_m", ka_v_per_m)?;
    let start = params.m_low_kg * 1.01;
    if options.m_high_search_limit_kg <= start {
        return Err(RobustError::OutOfRange {
            field: "m_high_search_limit_kg",
            value: options.m_high_search_limit_kg,
            reason: "must exceed 1.01 m_low_kg",
        });
    }
    first_crossing(
        |m_high| {
            sup_mu_upper(
                &SliderModel::new(&params.with_m_high_kg(m_high), ka_v_per_m)?,
                options,
            )
        },
        start,
        options.m_high_search_limit_kg,
        options.bisection_rel_tol,
    )
}

/// The full report for one gain.
pub fn analyze_gain(
    params: &RobustParams,
    ka_v_per_m: f64,
    options: &AnalysisOptions,
) -> Result<GainReport> {
    options.validate()?;
    let model = SliderModel::new(params, ka_v_per_m)?;
    let g1 = model.g1()?;
    let omegas = options.grid.omegas()?;
    let hinf = hinf_norm_hamiltonian(&g1, options.hamiltonian_rel_tol)?;
    let grid_peak = hinf_norm_grid(&g1, &omegas)?;
    let mass_tracking = sigma_peak_on_grid(
        &model.channel(Channel::MassTracking)?,
        &omegas,
        options.refine_peaks,
    )?;
    let mu = sup_mu(&model, options)?;
    let critical = critical_m_high_kg(params, ka_v_per_m, options)?;
    Ok(GainReport {
        ka: ka_v_per_m,
        hinf_norm: hinf.norm,
        hinf_norm_grid: grid_peak.value,
        omega_at_hinf_peak_rad_s: hinf.omega_rad_s,
        hinf_norm_mass_tracking: mass_tracking.value,
        sup_mu_upper: mu.upper,
        sup_mu_lower: mu.lower,
        sup_mu_real_upper: mu.real,
        omega_at_peak_rad_s: mu.omega_at_peak_rad_s,
        bandwidth_rad_s: bandwidth_rad_s(params, ka_v_per_m)?,
        bandwidth_3db_rad_s: bandwidth_3db_rad_s(params, ka_v_per_m)?,
        damping_ratio: damping_ratio(params, ka_v_per_m)?,
        critical_m_high_kg: critical.value(),
        critical_m_high_search: critical,
    })
}

/// [`analyze_gain`] for every gain of `params.gains_ka_v_per_m`.
pub fn analyze(params: &RobustParams, options: &AnalysisOptions) -> Result<Vec<GainReport>> {
    params.validate()?;
    params
        .gains_ka_v_per_m
        .iter()
        .map(|&ka| analyze_gain(params, ka, options))
        .collect()
}
