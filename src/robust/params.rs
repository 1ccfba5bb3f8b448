//! Plant constants, parameter intervals and gains of the slider model (Eq. 30-33).

use serde::{Deserialize, Serialize};

use super::{check_finite, check_positive, Result, RobustError};

/// Parameters of the uncertain slider model of Eq. 30-33.
///
/// Units follow from the model: `K_c K_a` is a stiffness \[N/m\] and `K_c K_n` adds to the viscous
/// damping \[kg/s\] (Eq. 34a), so with `K_c` in N/V the gain `K_a` is in V/m and `K_n` in V s/m.
/// The paper calls `K_c` and `K_n` "AC servo-motor constants" with the machine constant `K_f`
/// (Eq. 31) folded in.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobustParams {
    /// Servo force constant `K_c` \[N/V\] (the paper: 0.0529).
    pub k_c_n_per_v: f64,
    /// Servo velocity constant `K_n` \[V s/m\] (the paper: 0.00242552).
    pub k_n_v_s_per_m: f64,
    /// Lower bound `m_L` of the slider's equivalent mass \[kg\] (the paper: 50).
    pub m_low_kg: f64,
    /// Upper bound `m_H` of the slider's equivalent mass \[kg\] (the paper: 250).
    pub m_high_kg: f64,
    /// Lower bound `c_L` of the slider's viscous damping \[kg/s\] (the paper: 5).
    pub c_low_kg_per_s: f64,
    /// Upper bound `c_H` of the slider's viscous damping \[kg/s\] (the paper: 15).
    pub c_high_kg_per_s: f64,
    /// Proportional position gains `K_a` \[V/m\] to analyse (the paper's Table 1: 0.1, 1, 5, 10, 12).
    pub gains_ka_v_per_m: Vec<f64>,
}

impl RobustParams {
    /// The paper's published constants (Section 4.2 and Table 1).
    pub fn paper() -> Self {
        Self {
            k_c_n_per_v: super::paper::K_C,
            k_n_v_s_per_m: super::paper::K_N,
            m_low_kg: super::paper::M_LOW_KG,
            m_high_kg: super::paper::M_HIGH_KG,
            c_low_kg_per_s: super::paper::C_LOW_KG_PER_S,
            c_high_kg_per_s: super::paper::C_HIGH_KG_PER_S,
            gains_ka_v_per_m: super::paper::GAINS_KA.to_vec(),
        }
    }

    /// Checks every field: all finite, constants and bounds positive, `low <= high`, gains > 0.
    pub fn validate(&self) -> Result<()> {
        self.validate_plant()?;
        for &ka in &self.gains_ka_v_per_m {
            check_positive("gains_ka_v_per_m", ka)?;
        }
        Ok(())
    }

    /// Checks the plant fields only (everything but the gain list).
    pub fn validate_plant(&self) -> Result<()> {
        check_positive("k_c_n_per_v", self.k_c_n_per_v)?;
        // K_n = 0 (no velocity term) is a legitimate plant; only its sign is constrained.
        check_finite("k_n_v_s_per_m", self.k_n_v_s_per_m)?;
        if self.k_n_v_s_per_m < 0.0 {
            return Err(RobustError::OutOfRange {
                field: "k_n_v_s_per_m",
                value: self.k_n_v_s_per_m,
                reason: "must be >= 0",
            });
        }
        check_positive("m_low_kg", self.m_low_kg)?;
        check_positive("m_high_kg", self.m_high_kg)?;
        check_positive("c_low_kg_per_s", self.c_low_kg_per_s)?;
        check_positive("c_high_kg_per_s", self.c_high_kg_per_s)?;
        if self.m_low_kg > self.m_high_kg {
            return Err(RobustError::InvertedRange {
                low_field: "m_low_kg",
                low: self.m_low_kg,
                high_field: "m_high_kg",
                high: self.m_high_kg,
            });
        }
        if self.c_low_kg_per_s > self.c_high_kg_per_s {
            return Err(RobustError::InvertedRange {
                low_field: "c_low_kg_per_s",
                low: self.c_low_kg_per_s,
                high_field: "c_high_kg_per_s",
                high: self.c_high_kg_per_s,
            });
        }
        Ok(())
    }

    /// Nominal mass `m_bar = (m_H + m_L)/2` \[kg\] (Eq. 33).
    pub fn m_bar_kg(&self) -> f64 {
        0.5 * (self.m_high_kg + self.m_low_kg)
    }

    /// Mass half-range `Delta_m = (m_H - m_L)/2` \[kg\] (Eq. 33).
    pub fn delta_m_kg(&self) -> f64 {
        0.5 * (self.m_high_kg - self.m_low_kg)
    }

    /// Nominal damping `c_bar = (c_H + c_L)/2` \[kg/s\] (Eq. 33).
    pub fn c_bar_kg_per_s(&self) -> f64 {
        0.5 * (self.c_high_kg_per_s + self.c_low_kg_per_s)
    }

    /// Damping half-range `Delta_c = (c_H - c_L)/2` \[kg/s\] (Eq. 33).
    pub fn delta_c_kg_per_s(&self) -> f64 {
        0.5 * (self.c_high_kg_per_s - self.c_low_kg_per_s)
    }

    /// The same parameters with another upper mass bound `m_H` \[kg\] (Table 2 varies it).
    pub fn with_m_high_kg(&self, m_high_kg: f64) -> Self {
        Self {
            m_high_kg,
            ..self.clone()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_params_are_valid_and_give_eq33_midpoints() {
        let p = RobustParams::paper();
        p.validate().unwrap();
        assert_eq!(p.m_bar_kg(), 150.0);
        assert_eq!(p.delta_m_kg(), 100.0);
        assert_eq!(p.c_bar_kg_per_s(), 10.0);
        assert_eq!(p.delta_c_kg_per_s(), 5.0);
    }

    #[test]
    fn invalid_fields_are_named() {
        let mut p = RobustParams::paper();
        p.m_high_kg = f64::NAN;
        assert!(matches!(
            p.validate(),
            Err(RobustError::NonFinite {
                field: "m_high_kg",
                ..
            })
        ));
        let mut p = RobustParams::paper();
        p.k_c_n_per_v = 0.0;
        assert!(matches!(
            p.validate(),
            Err(RobustError::NonPositive {
                field: "k_c_n_per_v",
                ..
            })
        ));
        let mut p = RobustParams::paper();
        p.m_low_kg = 300.0;
        assert!(matches!(
            p.validate(),
            Err(RobustError::InvertedRange {
                low_field: "m_low_kg",
                ..
            })
        ));
        let mut p = RobustParams::paper();
        p.gains_ka_v_per_m.push(-1.0);
        assert!(matches!(
            p.validate(),
            Err(RobustError::NonPositive {
                field: "gains_ka_v_per_m",
                ..
            })
        ));
    }
}
