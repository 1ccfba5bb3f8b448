//! Signal-processing tools for ground-motion records and trajectories.
//!
//! Pure numerics on `f64` slices sampled at a uniform period; nothing here
//! knows about files or platforms. Every function is deterministic and
//! returns [`SignalError`] instead of panicking on bad parameters.
//!
//! - [`butterworth`]: Butterworth low/high-pass design as second-order
//!   sections (bilinear transform with pre-warping), causal filtering and
//!   zero-phase forward-backward filtering ([`Butterworth::filtfilt`]).
//! - [`baseline`]: mean and least-squares polynomial trend removal.
//! - [`integrate`]: cumulative trapezoid integration.
//! - [`psd`]: one-sided power spectral density by Welch's method.
//! - [`mod@resample`]: change of sample period by linear or natural cubic-spline
//!   interpolation.
//! - [`spectrum`]: the damped response spectrum of a base acceleration and the
//!   shake-table fidelity measures built on it.
//! - [`taper`]: smooth end tapers that bring a motion to rest with
//!   consistent velocity and acceleration.

pub mod baseline;
pub mod butterworth;
pub mod integrate;
pub mod psd;
pub mod resample;
pub mod sine_fit;
pub mod spectrum;
pub mod taper;

pub use baseline::{detrend_polynomial, polynomial_trend, remove_mean};
pub use butterworth::{Biquad, Butterworth, FilterKind};
pub use integrate::cumulative_trapezoid;
pub use psd::{welch_psd, Psd};
pub use resample::{resample, resampled_len, Interpolation};
pub use taper::EndTaper;

/// Error from a signal-processing routine: a parameter outside its domain
/// or a signal too short for the requested operation.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SignalError {
    /// A parameter is outside the range the routine accepts.
    #[error("invalid parameter `{name}`: {reason}")]
    InvalidParameter {
        /// Name of the offending parameter.
        name: &'static str,
        /// Why the value is rejected, with the value itself.
        reason: String,
    },
    /// The signal has fewer samples than the operation needs.
    #[error("{operation} needs at least {needed} samples, got {got}")]
    TooShort {
        /// The operation that was attempted.
        operation: &'static str,
        /// Minimum number of samples.
        needed: usize,
        /// Number of samples supplied.
        got: usize,
    },
}

/// Checks that a sample period is finite and positive.
pub(crate) fn check_period(name: &'static str, period_s: f64) -> Result<(), SignalError> {
    if period_s.is_finite() && period_s > 0.0 {
        Ok(())
    } else {
        Err(SignalError::InvalidParameter {
            name,
            reason: format!("must be finite and > 0 s, got {period_s}"),
        })
    }
}
