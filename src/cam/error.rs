//! Errors of the cam module: every variant names the offending field so a
//! bad configuration or a bad planning window can be traced to its source.

use thiserror::Error;

/// Why a cam window, a profile, a time-index query or a method selection was
/// rejected.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CamError {
    /// A profile needs at least two planned points (one segment).
    #[error("`{field}` holds {len} point(s); a cam profile needs at least 2")]
    TooFewPoints {
        /// Name of the rejected field.
        field: &'static str,
        /// Number of points supplied.
        len: usize,
    },
    /// The polynomial interpolant of Eq. (1) is limited to
    /// [`MAX_POLYNOMIAL_POINTS`](crate::cam::MAX_POLYNOMIAL_POINTS) points: beyond
    /// that, equispaced interpolation is ill-conditioned (Runge) and the
    /// profile oscillates between the planned points.
    #[error("`{field}` holds {len} points; the polynomial profile accepts at most {max}")]
    TooManyPointsForPolynomial {
        /// Name of the rejected field.
        field: &'static str,
        /// Number of points supplied.
        len: usize,
        /// Largest accepted number of points.
        max: usize,
    },
    /// A value that must be finite is NaN or infinite.
    #[error("`{field}`{} is not finite ({value})", index.map(|i| format!("[{i}]")).unwrap_or_default())]
    NonFinite {
        /// Name of the rejected field.
        field: &'static str,
        /// Element index when the field is a slice.
        index: Option<usize>,
        /// The rejected value.
        value: f64,
    },
    /// The control period T must be strictly positive.
    #[error("`{field}` must be > 0 s, got {value}")]
    NonPositivePeriod {
        /// Name of the rejected field.
        field: &'static str,
        /// The rejected value.
        value: f64,
    },
    /// A value that must be non-negative is negative.
    #[error("`{field}` must be >= 0, got {value}")]
    Negative {
        /// Name of the rejected field.
        field: &'static str,
        /// The rejected value.
        value: f64,
    },
    /// The search region `(t_lo, t_hi]` is empty.
    #[error("empty search region: `t_hi_s` ({t_hi_s}) must exceed `t_lo_s` ({t_lo_s})")]
    EmptyRegion {
        /// Lower (open) end of the region, s.
        t_lo_s: f64,
        /// Upper (closed) end of the region, s.
        t_hi_s: f64,
    },
    /// Two slices that must pair element by element differ in length.
    #[error("`{field}` holds {len} values but `{other_field}` holds {other_len}")]
    LengthMismatch {
        /// Name of the rejected field.
        field: &'static str,
        /// Its length.
        len: usize,
        /// Name of the field it must match.
        other_field: &'static str,
        /// That field's length.
        other_len: usize,
    },
    /// A slice that must be sorted ascending is not.
    #[error("`{field}` must be ascending, but element {index} is smaller than its predecessor")]
    NotAscending {
        /// Name of the rejected field.
        field: &'static str,
        /// Index of the first out-of-order element.
        index: usize,
    },
    /// A fraction outside its allowed range.
    #[error("`{field}` must lie in (0, 1], got {value}")]
    FractionOutOfRange {
        /// Name of the rejected field.
        field: &'static str,
        /// The rejected value.
        value: f64,
    },
    /// The linear system of Eq. (2) or Eq. (9) could not be solved.
    #[error("the {matrix} of `{field}` is singular")]
    Singular {
        /// Which matrix failed.
        matrix: &'static str,
        /// Name of the field whose system failed.
        field: &'static str,
    },
}

/// Checks that `value` is finite.
pub(crate) fn check_finite(field: &'static str, value: f64) -> Result<(), CamError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(CamError::NonFinite {
            field,
            index: None,
            value,
        })
    }
}

/// Checks that every element of `values` is finite.
pub(crate) fn check_all_finite(field: &'static str, values: &[f64]) -> Result<(), CamError> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(CamError::NonFinite {
            field,
            index: Some(i),
            value: values[i],
        }),
    }
}

/// Checks that a period is finite and strictly positive.
pub(crate) fn check_period(field: &'static str, value: f64) -> Result<(), CamError> {
    check_finite(field, value)?;
    if value > 0.0 {
        Ok(())
    } else {
        Err(CamError::NonPositivePeriod { field, value })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_name_the_field() {
        let e = check_all_finite("values_m", &[0.0, f64::NAN]).unwrap_err();
        assert_eq!(e.to_string(), "`values_m`[1] is not finite (NaN)");
        let e = check_period("period_s", 0.0).unwrap_err();
        assert!(e.to_string().contains("`period_s`"));
        let e = check_finite("x_hat_m", f64::INFINITY).unwrap_err();
        assert_eq!(e.to_string(), "`x_hat_m` is not finite (inf)");
    }
}
