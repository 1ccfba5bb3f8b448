//! # Robust stability and performance of one slider (Section 4.2 of the paper)
//!
//! Chang, Chieng, Liao and Jeng (2006), Section 4.2, model each slider of the SP-120 as a mass
//! `m` with viscous damping `c`, driven by an AC servo under proportional position control with
//! gain `K_a` (Eq. 30-32). Mass and damping are known only to lie in intervals (Eq. 33):
//! `m = m_bar + Delta_m delta_m`, `c = c_bar + Delta_c delta_c`, `|delta| < 1`. The uncertain loop
//! is written as an upper LFT of the 5x5 packed matrix `M` of Eq. 34a, whose transfer matrix
//! `G1(s) = M22 + M21 (sI - M11)^-1 M12` (Eq. 34b) maps `[w1, w2, y_r]` to `[z1, z2, y]`, with
//! `w = diag(delta_m, delta_c) z` (Eq. 35). Table 1 lists `||G1||_inf`, `sup_w mu(G1(jw))` and a
//! bandwidth per gain, Table 2 the mass bound `m_H` at which `sup mu` reaches one, and Fig. 17 a
//! procedure to verify a gain.
//!
//! This module makes that analysis a library:
//!
//! - [`params`]: [`RobustParams`], the plant constants, intervals and gains (units in names).
//! - [`model`]: [`SliderModel`] (Eq. 33-34a) and a general [`StateSpace`] (Eq. 34b) with its
//!   frequency response; [`Channel`] picks sub-blocks of `G1`.
//! - [`freq`]: logarithmic [`FrequencyGrid`]s and peak search with golden-section refinement.
//! - [`hinf`]: the H-infinity norm, by a refined grid peak and exactly by the Hamiltonian
//!   (Boyd-Balakrishnan / Bruinsma-Steinbuch) iteration.
//! - [`mu`]: structured singular value bounds for scalar blocks: a D-scaling upper bound, a
//!   Packard-Doyle power-iteration lower bound, and the exact real `mu` for two real scalars.
//! - [`analysis`]: per-gain [`GainReport`]s (Table 1-2 columns), damping ratio, bandwidth, the gain
//!   for a damping ratio, the critical mass bound (Table 2) and the curves of Figs. 10-11.
//! - [`verify`](mod@verify): the Fig. 17 procedure: does a gain keep `sup mu < 1`, and which is the
//!   largest gain that does.
//! - [`paper`]: the paper's published numbers, as reference data for tests and reports.
//! - [`settings`]: [`RobustSettings`], the `[robust]` section of `assets/sp120.toml`, and
//!   [`fold_servo`], the `[servo]` section written as Eq. 34a.
//!
//! ## What reproduces the paper, and what does not
//!
//! With the paper's constants ([`RobustParams::paper`]):
//!
//! - Table 1 bandwidth row: `sqrt(K_c K_a / m_bar)`, every printed digit.
//! - "damping ratio 0.707 at `K_a` = 6.3": `zeta = (c_bar + K_c K_n)/(2 sqrt(K_c K_a m_bar))`
//!   gives 0.70718 at 6.3 and 6.3033 for 0.707.
//! - Table 1 `||G1||_inf` row: reproduced to every printed digit by the peak of
//!   `sigma_bar` of [`Channel::MassTracking`] (`[w1, y_r] -> [z1, y]`) sampled on
//!   [`FrequencyGrid::paper_table1`] (`logspace(-3, 1, 200)`). The whole 3x3 `G1` of Eq. 34a has
//!   `||G1||_inf` = 267.34, 26.75, 5.44, 3.16, 2.92 (peaks at DC for the low gains, where
//!   `G1(0)` has the row `[-1/k, -1/k, 1]`), and is what [`GainReport::hinf_norm`] reports.
//! - Table 1 `sup mu` row, Table 2 and "0.801358": *not* reproduced. For Eq. 34a as printed the
//!   `w -> z` channel is rank one, so `mu = (Delta_m w^2 + Delta_c w)/|m_bar (jw)^2 + b jw + k|`
//!   exactly, giving `sup mu` = 0.836, 0.860, 1.000, 1.153, 1.206 (and 1.044 at 6.3) and
//!   critical `m_H` = 666, 481, 250, 183, 169 kg. The paper's low-gain values (0.666652, just
//!   under `Delta_m/m_bar` = 2/3) match `|G1_11|` at the grid's last point, 10 rad/s, but no
//!   channel, block structure (with or without a performance block) or real/mixed variant of the
//!   printed model matches the whole row; the paper's values lie *below* the exact `mu` of the
//!   printed model, so they cannot be upper bounds of it.
//!
//! Frequencies are in rad/s, masses in kg, damping in kg/s (N s/m). All computations are
//! deterministic (fixed grids, fixed starting vectors) and return [`RobustError`] instead of
//! panicking on bad input.

pub mod analysis;
pub mod freq;
pub mod hinf;
pub mod model;
pub mod mu;
pub mod paper;
pub mod params;
pub mod settings;
pub mod verify;

pub use analysis::{
    analyze, analyze_gain, bandwidth_3db_rad_s, bandwidth_rad_s, critical_m_high_kg, damping_ratio,
    gain_for_damping_ratio, mu_curve, sigma_curve, sup_mu, AnalysisOptions, Crossing, GainReport,
    MuPoint, MuStructure, SigmaPoint, SupMu,
};
pub use freq::{FrequencyGrid, Peak};
pub use hinf::{hinf_norm_grid, hinf_norm_hamiltonian, sigma_peak_on_grid, HinfNorm};
pub use model::{Channel, SliderModel, StateSpace};
pub use mu::{
    mu_complex_scalar, mu_lower_power_iteration, mu_real_two_scalar, mu_upper_dscaling, MuBounds,
};
pub use params::RobustParams;
pub use settings::{fold_servo, RobustSettings, VerifyServo, VerifySettings};
pub use verify::{verify, Verification};

/// Everything that can go wrong in this module. Parameters are named by their field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RobustError {
    /// A parameter is NaN or infinite.
    #[error("parameter `{field}` must be finite, got {value}")]
    NonFinite {
        /// Field or argument name.
        field: &'static str,
        /// The offending value.
        value: f64,
    },
    /// A parameter that must be strictly positive is not.
    #[error("parameter `{field}` must be positive, got {value}")]
    NonPositive {
        /// Field or argument name.
        field: &'static str,
        /// The offending value.
        value: f64,
    },
    /// A lower bound exceeds its upper bound.
    #[error("`{low_field}` = {low} must not exceed `{high_field}` = {high}")]
    InvertedRange {
        /// Name of the lower bound.
        low_field: &'static str,
        /// Lower bound value.
        low: f64,
        /// Name of the upper bound.
        high_field: &'static str,
        /// Upper bound value.
        high: f64,
    },
    /// A parameter is outside the range the computation accepts.
    #[error("parameter `{field}` = {value} is out of range: {reason}")]
    OutOfRange {
        /// Field or argument name.
        field: &'static str,
        /// The offending value.
        value: f64,
        /// Which range is accepted.
        reason: &'static str,
    },
    /// Matrix dimensions do not fit together.
    #[error("dimension mismatch: {0}")]
    Dimension(String),
    /// The system has a pole with non-negative real part, so its H-infinity norm is infinite.
    #[error("system is not asymptotically stable: pole {re} + {im}j")]
    Unstable {
        /// Real part of the offending pole \[1/s\].
        re: f64,
        /// Imaginary part of the offending pole \[rad/s\].
        im: f64,
    },
    /// `jw I - A` is singular: a pole lies on the imaginary axis at this frequency.
    #[error("frequency response is singular at omega = {omega_rad_s} rad/s")]
    Singular {
        /// Frequency \[rad/s\].
        omega_rad_s: f64,
    },
    /// A numerical routine did not converge.
    #[error("{0} did not converge")]
    NoConvergence(&'static str),
}

/// Result alias of this module.
pub type Result<T> = std::result::Result<T, RobustError>;

/// Rejects NaN and infinities, naming the field.
pub(crate) fn check_finite(field: &'static str, value: f64) -> Result<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(RobustError::NonFinite { field, value })
    }
}

/// Rejects non-finite and non-positive values, naming the field.
pub(crate) fn check_positive(field: &'static str, value: f64) -> Result<f64> {
    check_finite(field, value)?;
    if value > 0.0 {
        Ok(value)
    } else {
        Err(RobustError::NonPositive { field, value })
    }
}
