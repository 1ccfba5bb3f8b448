//! How faithfully a run reproduced its target, judged as the users of a rig judge it: the
//! attitude error, the time base (the lag of the time index and the translation error against
//! the wall-clock plan), and the table's achieved acceleration against the target, per
//! translational axis, by the three reference values of shake-table laboratories (the RMS error
//! of the acceleration time history, the share of the 5 %-damped response spectrum outside its
//! tolerance band, and the error of the peak acceleration; Chen, Kek, Hu and Lai, Earthquakes
//! and Structures 15(6), 2018, from 1 209 tests of Taiwan's NCREE).
//!
//! The attitude error alone is blind to the time base: a ground motion plans zero attitude, so
//! a controller that slows the replay scores well on it while changing the motion's
//! accelerations and spectrum. These metrics see that.
//!
//! Everything here works on per-cycle series (the [`Series`] a run's trace collects), so the
//! same numbers can be taken over any horizon: a study compares two runs over the cycles both
//! ran, up to the first trip of either ([`Series::fidelity_until`]).

use serde::{Deserialize, Serialize};

use crate::settings::{invalid, positive, InvalidSetting};
use crate::signal::spectrum::{
    log_frequencies, nrmse, peak_error_ratio, response_spectra_until, share_outside,
};
use crate::signal::SignalError;

/// The `[fidelity]` section: how the achieved table acceleration is judged.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FidelitySettings {
    /// Damping ratio of the response spectrum's oscillators.
    pub spectrum_damping: f64,
    /// The band of interest, lowest and highest oscillator frequency (Hz).
    pub spectrum_band_hz: [f64; 2],
    /// Log-spaced spectral ordinates over the band.
    pub spectrum_points: usize,
    /// The tolerance band as fractions of the target's ordinate: below, above.
    pub spectrum_tolerance: [f64; 2],
    /// An axis whose target acceleration has an RMS below this is not judged (m/s^2).
    pub min_target_rms_m_s2: f64,
}

impl FidelitySettings {
    /// Range checks, naming the dotted key.
    pub fn validate(&self) -> Result<(), InvalidSetting> {
        let d = self.spectrum_damping;
        if !(d.is_finite() && (0.0..1.0).contains(&d)) {
            return Err(invalid("fidelity.spectrum_damping", "must be in [0, 1)"));
        }
        let [lo, hi] = self.spectrum_band_hz;
        if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && lo < hi) {
            return Err(invalid(
                "fidelity.spectrum_band_hz",
                "must be [low, high] with 0 < low < high, finite",
            ));
        }
        if !(2..=1000).contains(&self.spectrum_points) {
            return Err(invalid("fidelity.spectrum_points", "must be in 2..=1000"));
        }
        for (k, t) in self.spectrum_tolerance.iter().enumerate() {
            if !(t.is_finite() && *t >= 0.0) || (k == 0 && *t >= 1.0) {
                return Err(invalid(
                    "fidelity.spectrum_tolerance",
                    "must be [below, above], below in [0, 1), above >= 0, finite",
                ));
            }
        }
        positive(
            "fidelity.min_target_rms_m_s2",
            self.min_target_rms_m_s2,
            false,
        )
    }

    /// The band's ordinates (Hz).
    pub fn frequencies_hz(&self) -> Result<Vec<f64>, SignalError> {
        log_frequencies(
            self.spectrum_band_hz[0],
            self.spectrum_band_hz[1],
            self.spectrum_points,
        )
    }
}

/// The achieved table acceleration of one axis against its target.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AxisFidelity {
    /// RMS of achieved minus target acceleration over the target's RMS.
    pub accel_nrmse: f64,
    /// Share of the band's spectral ordinates outside the tolerance band.
    pub spectrum_outside_share: f64,
    /// |achieved peak - target peak| / target peak.
    pub pga_error_ratio: f64,
    /// The target's peak acceleration (m/s^2).
    pub target_pga_m_s2: f64,
}

/// Every fidelity metric of a run (or of its first cycles).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct Fidelity {
    /// Cycles judged.
    pub cycles: usize,
    /// RMS attitude error: roll, pitch, yaw (rad).
    pub rms_attitude_rad: [f64; 3],
    /// Largest absolute attitude error: roll, pitch, yaw (rad).
    pub max_attitude_rad: [f64; 3],
    /// RMS distance of the actual G from the plan's G at the same wall-clock time (m).
    pub rms_translation_wallclock_m: f64,
    /// Largest lag of the time index behind the wall clock (s).
    pub max_time_index_lag_s: f64,
    /// RMS of that lag (s).
    pub rms_time_index_lag_s: f64,
    /// The table's acceleration per axis x, y, z of the base frame; `None` for an axis whose
    /// target is still (below `min_target_rms_m_s2`) or a run too short to judge.
    pub accel: [Option<AxisFidelity>; 3],
}

impl Fidelity {
    /// The magnitude of the RMS attitude error, sqrt(roll^2 + pitch^2 + yaw^2) (rad).
    pub fn attitude_score_rad(&self) -> f64 {
        self.rms_attitude_rad
            .iter()
            .map(|v| v * v)
            .sum::<f64>()
            .sqrt()
    }

    /// The worst judged axis of each acceleration metric: NRMSE, spectrum share, PGA ratio.
    pub fn worst_accel(&self) -> [Option<f64>; 3] {
        let worst = |f: fn(&AxisFidelity) -> f64| {
            self.accel
                .iter()
                .flatten()
                .map(f)
                .fold(None, |m: Option<f64>, v| Some(m.map_or(v, |m| m.max(v))))
        };
        [
            worst(|a| a.accel_nrmse),
            worst(|a| a.spectrum_outside_share),
            worst(|a| a.pga_error_ratio),
        ]
    }
}

/// A run's per-cycle series, as the loop saw them at kT.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Series {
    /// Control period (s).
    pub period_s: f64,
    /// Actual position of G in the base frame (m).
    pub actual_base_m: Vec<[f64; 3]>,
    /// Planned position of G at the same wall-clock time, base frame (m).
    pub planned_base_m: Vec<[f64; 3]>,
    /// Actual minus planned roll, pitch, yaw (rad).
    pub attitude_error_rad: Vec<[f64; 3]>,
    /// The time index's lag behind the wall clock (s).
    pub time_index_lag_s: Vec<f64>,
}

impl Series {
    /// Cycles held.
    pub fn len(&self) -> usize {
        self.actual_base_m.len()
    }

    /// Whether no cycle was seen.
    pub fn is_empty(&self) -> bool {
        self.actual_base_m.is_empty()
    }

    /// The metrics over the whole run.
    pub fn fidelity(&self, settings: &FidelitySettings) -> Result<Fidelity, SignalError> {
        Ok(self
            .fidelity_until(settings, &[self.len()])?
            .pop()
            .unwrap_or_default())
    }

    /// The metrics over the first `ends[j]` cycles, for each j (each clamped to the run): the
    /// response spectra of all horizons come from one pass over the samples.
    pub fn fidelity_until(
        &self,
        settings: &FidelitySettings,
        ends: &[usize],
    ) -> Result<Vec<Fidelity>, SignalError> {
        let n = self.len();
        let ends: Vec<usize> = ends.iter().map(|e| (*e).min(n)).collect();
        let mut out: Vec<Fidelity> = ends.iter().map(|e| self.time_metrics(*e)).collect();
        let freqs = settings.frequencies_hz()?;
        for axis in 0..3 {
            let target = second_difference(&self.planned_base_m, axis, self.period_s);
            let achieved = second_difference(&self.actual_base_m, axis, self.period_s);
            // Accelerations are defined for cycles 1..n-1: a horizon of e cycles holds e - 2.
            let acc_ends: Vec<usize> = ends.iter().map(|e| e.saturating_sub(2)).collect();
            let judged: Vec<usize> = acc_ends
                .iter()
                .copied()
                .filter(|e| *e >= 2 && rms(&target[..*e]) >= settings.min_target_rms_m_s2)
                .collect();
            if judged.is_empty() {
                continue;
            }
            let spectra = |a: &[f64]| {
                response_spectra_until(a, self.period_s, settings.spectrum_damping, &freqs, &judged)
            };
            let (s_target, s_achieved) = (spectra(&target)?, spectra(&achieved)?);
            for (j, e) in acc_ends.iter().enumerate() {
                let Some(h) = judged.iter().position(|x| x == e) else {
                    continue;
                };
                let (t, a) = (&target[..*e], &achieved[..*e]);
                let [below, above] = settings.spectrum_tolerance;
                out[j].accel[axis] = match (nrmse(a, t), peak_error_ratio(a, t)) {
                    (Some(accel_nrmse), Some(pga_error_ratio)) => Some(AxisFidelity {
                        accel_nrmse,
                        spectrum_outside_share: share_outside(
                            &s_achieved[h],
                            &s_target[h],
                            below,
                            above,
                        )?,
                        pga_error_ratio,
                        target_pga_m_s2: t.iter().fold(0.0, |m: f64, v| m.max(v.abs())),
                    }),
                    _ => None,
                };
            }
        }
        Ok(out)
    }

    /// Attitude, translation and lag over the first `end` cycles.
    fn time_metrics(&self, end: usize) -> Fidelity {
        let n = end.max(1) as f64;
        let mean_sq = |f: &dyn Fn(usize) -> f64| ((0..end).map(f).sum::<f64>() / n).sqrt();
        let trans = |k: usize| {
            let (a, p) = (self.actual_base_m[k], self.planned_base_m[k]);
            (0..3).map(|c| (a[c] - p[c]).powi(2)).sum::<f64>()
        };
        Fidelity {
            cycles: end,
            rms_attitude_rad: std::array::from_fn(|c| {
                mean_sq(&|k| self.attitude_error_rad[k][c].powi(2))
            }),
            max_attitude_rad: std::array::from_fn(|c| {
                self.attitude_error_rad[..end]
                    .iter()
                    .fold(0.0, |m: f64, e| m.max(e[c].abs()))
            }),
            rms_translation_wallclock_m: mean_sq(&trans),
            max_time_index_lag_s: self.time_index_lag_s[..end]
                .iter()
                .fold(0.0, |m: f64, v| m.max(*v)),
            rms_time_index_lag_s: mean_sq(&|k| self.time_index_lag_s[k].powi(2)),
            accel: [None; 3],
        }
    }
}

/// The central second difference of one coordinate, at cycles 1..n-1 (m/s^2): how an
/// accelerometer on the table sampled at the control rate would see it, for the achieved and
/// the target motion alike.
fn second_difference(positions: &[[f64; 3]], axis: usize, period_s: f64) -> Vec<f64> {
    let t2 = period_s * period_s;
    positions
        .windows(3)
        .map(|w| (w[2][axis] - 2.0 * w[1][axis] + w[0][axis]) / t2)
        .collect()
}

fn rms(v: &[f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings() -> FidelitySettings {
        FidelitySettings {
            spectrum_damping: 0.05,
            spectrum_band_hz: [1.0, 10.0],
            spectrum_points: 20,
            spectrum_tolerance: [0.1, 0.3],
            min_target_rms_m_s2: 0.01,
        }
    }

    /// A 2 Hz sine of 1 m/s^2 on x, planned; `gain` and `delay` cycles for the achieved.
    fn sine(n: usize, gain: f64, delay: usize) -> Series {
        let t = 0.01;
        let w = 2.0 * std::f64::consts::PI * 2.0;
        let x = |k: f64| -(1.0 / (w * w)) * (w * k * t).sin();
        Series {
            period_s: t,
            planned_base_m: (0..n).map(|k| [x(k as f64), 0.0, 0.5]).collect(),
            actual_base_m: (0..n)
                .map(|k| [gain * x(k as f64 - delay as f64), 0.0, 0.5])
                .collect(),
            attitude_error_rad: vec![[0.0; 3]; n],
            time_index_lag_s: vec![delay as f64 * t; n],
        }
    }

    #[test]
    fn a_perfect_replay_scores_zero_and_a_still_axis_is_not_judged() {
        let f = sine(1000, 1.0, 0).fidelity(&settings()).unwrap();
        let x = f.accel[0].unwrap();
        assert!(x.accel_nrmse < 1e-12 && x.pga_error_ratio < 1e-12);
        assert_eq!(x.spectrum_outside_share, 0.0);
        assert!(f.accel[1].is_none() && f.accel[2].is_none());
        assert_eq!(f.rms_translation_wallclock_m, 0.0);
    }

    #[test]
    fn a_gain_error_shows_in_every_acceleration_metric() {
        // Achieved = 1.2 x target: NRMSE 0.2 and PGA ratio 0.2 exactly; every spectral ordinate
        // is 1.2 x, inside +30 %.
        let x = sine(1000, 1.2, 0).fidelity(&settings()).unwrap().accel[0].unwrap();
        assert!((x.accel_nrmse - 0.2).abs() < 1e-9, "{x:?}");
        assert!((x.pga_error_ratio - 0.2).abs() < 1e-9, "{x:?}");
        assert_eq!(x.spectrum_outside_share, 0.0);
        let x = sine(1000, 0.5, 0).fidelity(&settings()).unwrap().accel[0].unwrap();
        assert_eq!(x.spectrum_outside_share, 1.0);
    }

    #[test]
    fn a_delay_is_seen_by_the_time_history_and_the_wallclock_translation() {
        // A 5-cycle delay of a 2 Hz sine: the error is |1 - exp(-i w d)| = 2 sin(w d / 2) of
        // the amplitude, so the NRMSE is 2 sin(pi 2 0.05) = 0.618 (the sampled second
        // difference scales both alike); the peak and the spectrum are unchanged.
        let f = sine(2000, 1.0, 5).fidelity(&settings()).unwrap();
        let x = f.accel[0].unwrap();
        let expect = 2.0 * (std::f64::consts::PI * 2.0 * 0.05).sin();
        assert!((x.accel_nrmse - expect).abs() < 0.01, "{x:?} vs {expect}");
        assert!(
            x.pga_error_ratio < 0.01 && x.spectrum_outside_share == 0.0,
            "{x:?}"
        );
        assert!(f.rms_translation_wallclock_m > 0.0);
        assert!((f.max_time_index_lag_s - 0.05).abs() < 1e-12);
    }

    #[test]
    fn horizons_match_the_series_cut_at_them() {
        let s = sine(1500, 1.1, 2);
        let ends = [400, 900, 1500];
        let at = s.fidelity_until(&settings(), &ends).unwrap();
        for (j, e) in ends.iter().enumerate() {
            let mut cut = s.clone();
            cut.actual_base_m.truncate(*e);
            cut.planned_base_m.truncate(*e);
            cut.attitude_error_rad.truncate(*e);
            cut.time_index_lag_s.truncate(*e);
            assert_eq!(at[j], cut.fidelity(&settings()).unwrap(), "horizon {e}");
        }
    }

    #[test]
    fn bad_settings_name_their_key() {
        let mut s = settings();
        s.spectrum_band_hz = [5.0, 1.0];
        assert!(s.validate().unwrap_err().key.contains("spectrum_band_hz"));
        let mut s = settings();
        s.spectrum_tolerance = [1.0, 0.3];
        assert!(s.validate().unwrap_err().key.contains("spectrum_tolerance"));
    }
}
