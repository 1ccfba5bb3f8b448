//! The platform trajectory produced from a ground motion, and the report of
//! how it was produced.

use serde::Serialize;

use super::ScalingLaw;

/// A translation trajectory for the platform, per axis X, Y, Z, uniformly
/// sampled from t = 0. Velocity and acceleration are the derivatives of the
/// position (to discretisation error), not separately processed signals.
#[derive(Debug, Clone, PartialEq)]
pub struct GroundTrajectory {
    /// Sample period, s.
    pub sample_period_s: f64,
    /// Position per axis, m.
    pub position_m: [Vec<f64>; 3],
    /// Velocity per axis, m/s.
    pub velocity_m_s: [Vec<f64>; 3],
    /// Acceleration per axis, m/s².
    pub accel_m_s2: [Vec<f64>; 3],
}

impl GroundTrajectory {
    /// Number of samples per axis.
    pub fn len(&self) -> usize {
        self.position_m[0].len()
    }

    /// True when there are no samples.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Time from the first to the last sample, s.
    pub fn duration_s(&self) -> f64 {
        self.len().saturating_sub(1) as f64 * self.sample_period_s
    }

    /// Time of sample `i`, s.
    pub fn time_s(&self, i: usize) -> f64 {
        i as f64 * self.sample_period_s
    }

    /// Largest absolute position, velocity and acceleration per axis.
    pub fn peaks(&self) -> AxisPeaks {
        AxisPeaks {
            position_m: self.position_m.each_ref().map(|x| peak_abs(x)),
            velocity_m_s: self.velocity_m_s.each_ref().map(|x| peak_abs(x)),
            accel_m_s2: self.accel_m_s2.each_ref().map(|x| peak_abs(x)),
        }
    }

    /// The trajectory multiplied by `factor` (time unchanged).
    pub fn scaled(&self, factor: f64) -> Self {
        let mul = |a: &[Vec<f64>; 3]| a.each_ref().map(|x| x.iter().map(|v| v * factor).collect());
        Self {
            sample_period_s: self.sample_period_s,
            position_m: mul(&self.position_m),
            velocity_m_s: mul(&self.velocity_m_s),
            accel_m_s2: mul(&self.accel_m_s2),
        }
    }
}

fn peak_abs(x: &[f64]) -> f64 {
    x.iter().fold(0.0, |m, v| m.max(v.abs()))
}

/// Peak absolute values per axis (X, Y, Z).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AxisPeaks {
    /// Peak displacement, m.
    pub position_m: [f64; 3],
    /// Peak velocity, m/s.
    pub velocity_m_s: [f64; 3],
    /// Peak acceleration, m/s².
    pub accel_m_s2: [f64; 3],
}

/// What [`super::process_ground_motion`] did, for logs and result files.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ProcessingReport {
    /// Per axis, the record that drives it (`None`: held at zero).
    pub sources: [Option<String>; 3],
    /// Sample period of the record, s.
    pub record_sample_period_s: f64,
    /// Duration of the record, s.
    pub record_duration_s: f64,
    /// Peak absolute input acceleration per axis, g, before any processing.
    pub record_peak_accel_g: [f64; 3],
    /// Degree of the polynomial removed from the acceleration.
    pub baseline_degree: usize,
    /// High-pass corner, Hz (prototype time).
    pub highpass_corner_hz: f64,
    /// Order of each Butterworth pass.
    pub filter_order: usize,
    /// Anti-alias low-pass corner applied, Hz (model time), if any: none when the configured
    /// one is not below the record's Nyquist frequency.
    pub lowpass_corner_hz: Option<f64>,
    /// Length of each end taper, s (prototype time).
    pub taper_s: f64,
    /// Scaling law used.
    pub scaling: ScalingLaw,
    /// The factor applied (≤ 1): the length scale λ, `scale_fraction` times the admissible
    /// one.
    pub scale_factor: f64,
    /// The largest factor ≤ 1 that keeps the motion inside the workspace, found by bisection.
    pub admissible_scale: f64,
    /// Factor applied to displacement (λ).
    pub length_scale: f64,
    /// Factor applied to time (1, or √λ under similitude).
    pub time_scale: f64,
    /// Factor applied to velocity (λ / time scale).
    pub velocity_scale: f64,
    /// Factor applied to acceleration (λ / time scale²; 1 under similitude).
    pub accel_scale: f64,
    /// Sample period of the trajectory, s.
    pub sample_period_s: f64,
    /// Samples per axis in the trajectory.
    pub samples: usize,
    /// Duration of the trajectory, s.
    pub duration_s: f64,
    /// Peaks of the processed ground motion at the record's rate, unscaled.
    pub peaks_unscaled: AxisPeaks,
    /// Peaks of the trajectory as delivered (scaled, resampled).
    pub peaks_scaled: AxisPeaks,
    /// Remarks: truncations, aliasing risks, time compression.
    pub notes: Vec<String>,
}

/// A fit predicate for [`super::process_ground_motion`]: every axis's peak
/// position within `(1 − margin)` of its half-range `half_range_m`
/// (e.g. `[0.25, 0.25, 0.1]` m and a margin of 0.1 keep X and Y within
/// ±0.225 m).
///
/// This checks the translation envelope only; a caller with the platform's
/// inverse kinematics should pass a predicate that checks the actuator
/// strokes along the whole trajectory instead.
pub fn fits_half_range(half_range_m: [f64; 3], margin: f64) -> impl Fn(&GroundTrajectory) -> bool {
    move |t: &GroundTrajectory| {
        let peaks = t.peaks().position_m;
        peaks
            .iter()
            .zip(&half_range_m)
            .all(|(p, h)| *p <= (1.0 - margin) * h)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn peaks_scaling_and_fit_predicate() {
        let t = GroundTrajectory {
            sample_period_s: 0.01,
            position_m: [vec![0.0, -0.3, 0.1], vec![0.0; 3], vec![0.0, 0.05, 0.0]],
            velocity_m_s: [vec![0.0, 1.0, -2.0], vec![0.0; 3], vec![0.0; 3]],
            accel_m_s2: [vec![0.0; 3], vec![0.0; 3], vec![0.0, 0.0, 9.0]],
        };
        assert_eq!(t.len(), 3);
        assert!((t.duration_s() - 0.02).abs() < 1e-15);
        let p = t.peaks();
        assert_eq!(p.position_m, [0.3, 0.0, 0.05]);
        assert_eq!(p.velocity_m_s[0], 2.0);
        assert_eq!(p.accel_m_s2[2], 9.0);
        let fits = fits_half_range([0.25, 0.25, 0.1], 0.1);
        assert!(!fits(&t));
        assert!(fits(&t.scaled(0.74)));
        assert!(!fits(&t.scaled(0.76)));
    }
}
