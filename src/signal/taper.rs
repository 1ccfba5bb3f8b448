//! End tapers that bring a motion smoothly to rest.
//!
//! The classic half-cosine (Tukey) ramp `(1 − cos πu)/2` has a second
//! derivative that jumps at both ends of the ramp; applied to a displacement
//! it leaves the acceleration stepping from 0 to `w''(0) d(0)` when the
//! motion starts. This module uses the integrated-Hann ramp
//! `w(u) = u − sin(2πu)/(2π)` instead: its derivative `1 − cos 2πu` is a
//! raised cosine, and `w`, `w'`, `w''` meet 0 and 1 with zero slope and
//! curvature at both ends of the ramp, so a tapered trajectory starts and
//! ends at rest with continuous velocity and acceleration.

use std::f64::consts::PI;

use super::{check_period, SignalError};

/// A taper over `n` samples: a ramp up over the first `taper_s`, flat at 1,
/// and a mirrored ramp down over the last `taper_s`, with its first and
/// second time derivatives.
#[derive(Debug, Clone, PartialEq)]
pub struct EndTaper {
    /// Weight at each sample (0 at both ends, 1 in the middle).
    pub weight: Vec<f64>,
    /// Time derivative of the weight, in 1/s.
    pub weight_rate_per_s: Vec<f64>,
    /// Second time derivative of the weight, in 1/s².
    pub weight_accel_per_s2: Vec<f64>,
}

impl EndTaper {
    /// Builds the taper for `n` samples every `sample_period_s` with ramps of
    /// `taper_s` each. The two ramps must fit in the record
    /// (`2 taper_s ≤ (n − 1) T`); `taper_s = 0` gives the identity taper.
    pub fn new(n: usize, sample_period_s: f64, taper_s: f64) -> Result<Self, SignalError> {
        check_period("sample_period_s", sample_period_s)?;
        let span_s = n.saturating_sub(1) as f64 * sample_period_s;
        if !(taper_s.is_finite() && taper_s >= 0.0 && 2.0 * taper_s <= span_s) {
            return Err(SignalError::InvalidParameter {
                name: "taper_s",
                reason: format!(
                    "both ramps must fit in the {span_s} s record: need 0 ≤ taper_s ≤ {}, got {taper_s}",
                    0.5 * span_s
                ),
            });
        }
        let mut weight = vec![1.0; n];
        let mut rate = vec![0.0; n];
        let mut accel = vec![0.0; n];
        if taper_s > 0.0 {
            for i in 0..n {
                let t = i as f64 * sample_period_s;
                let from_end = span_s - t;
                let (u, sign) = if t < taper_s {
                    (t / taper_s, 1.0)
                } else if from_end < taper_s {
                    (from_end / taper_s, -1.0)
                } else {
                    continue;
                };
                let phase = 2.0 * PI * u;
                weight[i] = u - phase.sin() / (2.0 * PI);
                rate[i] = sign * (1.0 - phase.cos()) / taper_s;
                accel[i] = 2.0 * PI * phase.sin() / (taper_s * taper_s);
            }
        }
        Ok(Self {
            weight,
            weight_rate_per_s: rate,
            weight_accel_per_s2: accel,
        })
    }

    /// Multiplies `x` by the weight (slices of another length are tapered
    /// over their common prefix).
    pub fn apply(&self, x: &[f64]) -> Vec<f64> {
        x.iter().zip(&self.weight).map(|(v, w)| v * w).collect()
    }

    /// Tapers a consistent (position, velocity, acceleration) triple so it
    /// stays consistent: by the product rule, `(w d)' = w v + w' d` and
    /// `(w d)'' = w a + 2 w' v + w'' d`.
    pub fn apply_kinematic(
        &self,
        position: &[f64],
        velocity: &[f64],
        accel: &[f64],
    ) -> [Vec<f64>; 3] {
        let n = self
            .weight
            .len()
            .min(position.len())
            .min(velocity.len())
            .min(accel.len());
        let mut out = [
            Vec::with_capacity(n),
            Vec::with_capacity(n),
            Vec::with_capacity(n),
        ];
        for i in 0..n {
            let (w, dw, ddw) = (
                self.weight[i],
                self.weight_rate_per_s[i],
                self.weight_accel_per_s2[i],
            );
            let (d, v, a) = (position[i], velocity[i], accel[i]);
            out[0].push(w * d);
            out[1].push(w * v + dw * d);
            out[2].push(w * a + 2.0 * dw * v + ddw * d);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn taper_shape_and_derivatives() {
        let dt = 0.01;
        let t = EndTaper::new(1001, dt, 2.0).unwrap();
        assert_eq!(t.weight[0], 0.0);
        assert!(t.weight[1000].abs() < 1e-12);
        assert_eq!(t.weight[500], 1.0);
        assert!((t.weight[100] - 0.5).abs() < 1e-12);
        assert!(t.weight_rate_per_s[0].abs() < 1e-12 && t.weight_accel_per_s2[0].abs() < 1e-12);
        // Derivatives agree with central differences of the weight.
        for i in 1..1000 {
            let fd = (t.weight[i + 1] - t.weight[i - 1]) / (2.0 * dt);
            assert!((fd - t.weight_rate_per_s[i]).abs() < 1e-3, "{i}");
            let fdd = (t.weight[i + 1] - 2.0 * t.weight[i] + t.weight[i - 1]) / (dt * dt);
            assert!((fdd - t.weight_accel_per_s2[i]).abs() < 1e-2, "{i}");
        }
    }

    #[test]
    fn kinematic_taper_brings_motion_to_rest_consistently() {
        let dt = 0.01;
        let n = 1001;
        let w = 2.0 * PI * 0.7;
        let d: Vec<f64> = (0..n).map(|i| 0.2 + (w * i as f64 * dt).sin()).collect();
        let v: Vec<f64> = (0..n).map(|i| w * (w * i as f64 * dt).cos()).collect();
        let a: Vec<f64> = (0..n).map(|i| -w * w * (w * i as f64 * dt).sin()).collect();
        let taper = EndTaper::new(n, dt, 1.5).unwrap();
        let [dt_, vt, at] = taper.apply_kinematic(&d, &v, &a);
        for x in [&dt_, &vt, &at] {
            assert!(x[0].abs() < 1e-12 && x[n - 1].abs() < 1e-9);
        }
        for i in 1..n - 1 {
            let fd = (dt_[i + 1] - dt_[i - 1]) / (2.0 * dt);
            assert!((fd - vt[i]).abs() < 4e-3, "{i}");
        }
        assert_eq!(taper.apply(&d)[500], d[500]);
    }

    #[test]
    fn ramps_must_fit() {
        assert!(EndTaper::new(101, 0.01, 0.6).is_err());
        assert!(EndTaper::new(101, 0.01, -1.0).is_err());
        let id = EndTaper::new(101, 0.01, 0.0).unwrap();
        assert!(id.weight.iter().all(|&w| w == 1.0));
    }
}
