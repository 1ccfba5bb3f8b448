//! What the pilot feels: the specific force and rotation rate the washout asked for, against
//! those the platform delivered, at the cockpit's reference point G in the cockpit frame.
//!
//! The demand is the aircraft's, after the washout's scale and limit: what the cueing means
//! the pilot to feel. The delivery is differentiated from the cockpit's actual poses (the
//! plant's ground truth, or forward kinematics of the measured sliders on hardware): the
//! acceleration of G by central second differences, the rotation rate from the relative
//! rotation over two periods, and the specific force `R^T (a + (0, 0, g))`, gravity included,
//! so that a tilt is felt as the surge or sway it stands for.

use nalgebra::{Rotation3, UnitQuaternion, Vector3};
use serde::Serialize;

use crate::cueing::perception::{
    compare, Perceived, PerceptionError, PerceptionMetrics, Vestibular, VestibularSettings,
};
use crate::cueing::washout::flu;
use crate::cueing::{AircraftState, Cue, G};
use crate::platform::AXES;
use crate::pose::Pose;
use crate::run::{CycleFrame, ObserverError, RunObserver};

/// The names of the six channels, in order.
pub const CHANNELS: [&str; 6] = ["fx", "fy", "fz", "p", "q", "r"];

/// One cycle's demand, as the feed made it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CueSample {
    /// Specific force asked for, cockpit frame FLU (m/s^2).
    pub specific_force_m_s2: [f64; 3],
    /// Rotation rate asked for, cockpit frame FLU (rad/s).
    pub omega_rad_s: [f64; 3],
    /// The pose planned for it, as it arrived (before the look-ahead delay): x, y, z (base,
    /// m), roll, pitch, yaw (rad).
    pub pose: [f64; 6],
    /// The tilt-coordination part of roll and pitch (rad).
    pub tilt_rad: [f64; 2],
    /// The aircraft's attitude: roll, pitch, yaw (rad).
    pub aircraft_attitude_rad: [f64; 3],
    /// The aircraft's specific force before the washout, body frame FLU (m/s^2).
    pub aircraft_specific_force_flu_m_s2: [f64; 3],
    /// The aircraft's rotation rate before the washout, body frame FLU (rad/s).
    pub aircraft_omega_flu_rad_s: [f64; 3],
}

/// The demand of every cycle, in order.
#[derive(Debug, Clone, Default)]
pub struct CueTrace {
    /// One per cycle from cycle 0.
    pub samples: Vec<CueSample>,
}

impl CueTrace {
    /// Appends a cycle's demand.
    pub fn push(&mut self, cue: &Cue, aircraft: &AircraftState, pose: [f64; 6]) {
        self.samples.push(CueSample {
            specific_force_m_s2: cue.demanded_specific_force_flu_m_s2,
            omega_rad_s: cue.demanded_omega_flu_rad_s,
            pose,
            tilt_rad: cue.tilt_rad,
            aircraft_attitude_rad: aircraft.attitude_rad,
            aircraft_specific_force_flu_m_s2: flu(aircraft.specific_force_frd_m_s2),
            aircraft_omega_flu_rad_s: flu(aircraft.omega_frd_rad_s),
        });
    }

    /// This trace, sampled at `period_s`, taken at each of `cycles` cycles of
    /// `cycle_period_s` from t = 0: the sample nearest each cycle's time, the last one past
    /// the end (a flight log's demand against a run's cycles, at equal periods sample for
    /// sample).
    pub fn at_cycles(&self, period_s: f64, cycle_period_s: f64, cycles: usize) -> CueTrace {
        let Some(last) = self.samples.len().checked_sub(1) else {
            return CueTrace::default();
        };
        let samples = (0..cycles)
            .map(|k| {
                let j = (k as f64 * cycle_period_s / period_s).round() as usize;
                self.samples[j.min(last)]
            })
            .collect();
        CueTrace { samples }
    }
}

/// The cockpit's actual pose and the measured slider positions of every cycle: a
/// [`RunObserver`].
#[derive(Debug, Clone, Default)]
pub struct DeliveredTrace {
    /// One per cycle from cycle 0.
    pub poses: Vec<Pose>,
    /// The sliders' measured positions (m), one per cycle from cycle 0.
    pub sliders_m: Vec<[f64; AXES]>,
}

impl RunObserver for DeliveredTrace {
    fn on_cycle(&mut self, frame: &CycleFrame<'_>) -> Result<(), ObserverError> {
        self.poses.push(*frame.actual);
        self.sliders_m
            .push(std::array::from_fn(|i| frame.states[i].position_m));
        Ok(())
    }
}

/// The largest share of any slider's stroke (limit switch to limit switch) that the run
/// swept, from its lowest measured position to its highest: how much of the workspace a
/// cueing used. 0 for no cycles.
pub fn workspace_use(sliders_m: &[[f64; AXES]], strokes_m: &[[f64; 2]; AXES]) -> f64 {
    (0..AXES)
        .map(|i| {
            let (lo, hi) = sliders_m
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), q| {
                    (lo.min(q[i]), hi.max(q[i]))
                });
            let span = strokes_m[i][1] - strokes_m[i][0];
            if hi >= lo && span > 0.0 {
                (hi - lo) / span
            } else {
                0.0
            }
        })
        .fold(0.0, f64::max)
}

/// The delivered specific force (cockpit frame, m/s^2) and rotation rate (cockpit frame,
/// rad/s) at each inner sample `1..n-1` of `poses`, by central differences. For a sinusoid
/// at w their own responses are known: [`rate_difference_gain`] and
/// [`acceleration_difference_gain`].
pub fn delivered(poses: &[Pose], period_s: f64) -> Vec<([f64; 3], [f64; 3])> {
    let rot = |p: &Pose| p.angles.rotation();
    (1..poses.len().saturating_sub(1))
        .map(|k| {
            let (a, b, c) = (&poses[k - 1], &poses[k], &poses[k + 1]);
            let acc =
                (c.position_base - 2.0 * b.position_base + a.position_base) / (period_s * period_s);
            let r = rot(b);
            let f = r.transpose() * (acc + Vector3::new(0.0, 0.0, G));
            // Through a quaternion: the angle of a rotation matrix read from its trace is NaN
            // when rounding puts the trace a hair past 3 (no rotation at all).
            let rel = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
                rot(c) * rot(a).transpose(),
            ));
            let w_base = rel.scaled_axis() / (2.0 * period_s);
            let w = r.transpose() * w_base;
            ([f.x, f.y, f.z], [w.x, w.y, w.z])
        })
        .collect()
}

/// The gain of the rate's central difference over two periods at `w`: `sin(w T) / (w T)`.
pub fn rate_difference_gain(w: f64, period_s: f64) -> f64 {
    let x = w * period_s;
    if x == 0.0 {
        1.0
    } else {
        x.sin() / x
    }
}

/// The gain of the acceleration's central second difference at `w`:
/// `(sin(w T / 2) / (w T / 2))^2`.
pub fn acceleration_difference_gain(w: f64, period_s: f64) -> f64 {
    let x = 0.5 * w * period_s;
    if x == 0.0 {
        1.0
    } else {
        (x.sin() / x).powi(2)
    }
}

/// One channel's comparison.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ChannelCues {
    /// RMS of delivered minus demanded (m/s^2 or rad/s).
    pub rms_error: f64,
    /// RMS of the demand's deviation from level flight.
    pub demanded_rms: f64,
    /// RMS of the delivery's deviation from rest.
    pub delivered_rms: f64,
    /// Correlation of delivered with demanded (1: same shape); 0 when either is constant.
    pub correlation: f64,
    /// Share of the cycles with a false cue: delivered of the other sign than demanded, and
    /// beyond the threshold.
    pub false_cue_fraction: f64,
}

/// Per run: what the pilot was asked to feel against what the platform delivered.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PilotCues {
    /// Samples compared.
    pub samples: usize,
    /// fx, fy, fz (specific force, m/s^2) and p, q, r (rotation rate, rad/s), cockpit frame
    /// FLU, in [`CHANNELS`] order.
    pub channels: Vec<ChannelCues>,
    /// The transport delay: the lag at which the delivered pose best correlates with the cue
    /// pose as it arrived (s), on the pose channel the cue moved most.
    pub transport_delay_s: f64,
    /// That channel (x, y, z, roll, pitch, yaw).
    pub delay_channel: String,
    /// The correlation at that lag.
    pub delay_correlation: f64,
}

/// Thresholds of [`evaluate`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CueThresholds {
    /// False-cue threshold for specific force (m/s^2).
    pub specific_force_m_s2: f64,
    /// False-cue threshold for rotation rate (rad/s).
    pub omega_rad_s: f64,
    /// Largest lag searched for the delay (s).
    pub max_delay_s: f64,
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

fn rms(v: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x * x, n + 1));
    (s / n.max(1) as f64).sqrt()
}

/// Pearson's correlation of `a` and `b` (equal lengths); 0 when either is constant.
pub fn correlation(a: &[f64], b: &[f64]) -> f64 {
    let (ma, mb) = (mean(a), mean(b));
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma) * (x - ma);
        sbb += (y - mb) * (y - mb);
    }
    if saa <= 0.0 || sbb <= 0.0 {
        0.0
    } else {
        sab / (saa * sbb).sqrt()
    }
}

/// The lag (in samples, with a parabolic refinement) in `0..=max_lag` at which `later` best
/// correlates with `earlier`, and that correlation.
pub fn best_lag(earlier: &[f64], later: &[f64], max_lag: usize) -> (f64, f64) {
    let n = earlier.len().min(later.len());
    let corr = |lag: usize| -> f64 {
        if lag + 2 >= n {
            return f64::NEG_INFINITY;
        }
        correlation(&earlier[..n - lag], &later[lag..n])
    };
    let c: Vec<f64> = (0..=max_lag).map(corr).collect();
    let (best, cb) = c
        .iter()
        .copied()
        .enumerate()
        .fold(
            (0, f64::NEG_INFINITY),
            |acc, (i, x)| if x > acc.1 { (i, x) } else { acc },
        );
    let mut lag = best as f64;
    if best > 0 && best < max_lag {
        let (l, r) = (c[best - 1], c[best + 1]);
        let d = l - 2.0 * cb + r;
        if d < 0.0 && l.is_finite() && r.is_finite() {
            lag += 0.5 * (l - r) / d;
        }
    }
    (lag, cb.max(-1.0))
}

/// Compares `trace` with the `actual` poses of the same cycles at `period_s`.
pub fn evaluate(trace: &CueTrace, actual: &[Pose], period_s: f64, th: &CueThresholds) -> PilotCues {
    let n = trace.samples.len().min(actual.len());
    let got = delivered(&actual[..n], period_s);
    // `got[j]` is sample j + 1.
    let demand = &trace.samples[1..(got.len() + 1).min(n.max(1))];
    let level = [0.0, 0.0, G, 0.0, 0.0, 0.0];
    let mut channels = Vec::with_capacity(6);
    for c in 0..6 {
        let pick = |f: &[f64; 3], w: &[f64; 3]| if c < 3 { f[c] } else { w[c - 3] };
        let want: Vec<f64> = demand
            .iter()
            .map(|d| pick(&d.specific_force_m_s2, &d.omega_rad_s))
            .collect();
        let have: Vec<f64> = got.iter().map(|(f, w)| pick(f, w)).collect();
        let threshold = if c < 3 {
            th.specific_force_m_s2
        } else {
            th.omega_rad_s
        };
        let false_cues = want
            .iter()
            .zip(&have)
            .filter(|(d, a)| {
                let (d, a) = (*d - level[c], *a - level[c]);
                d * a < 0.0 && a.abs() > threshold
            })
            .count();
        channels.push(ChannelCues {
            rms_error: rms(want.iter().zip(&have).map(|(d, a)| a - d)),
            demanded_rms: rms(want.iter().map(|d| d - level[c])),
            delivered_rms: rms(have.iter().map(|a| a - level[c])),
            correlation: correlation(&want, &have),
            false_cue_fraction: false_cues as f64 / want.len().max(1) as f64,
        });
    }
    let names = ["x", "y", "z", "roll", "pitch", "yaw"];
    let cue_pose =
        |c: usize| -> Vec<f64> { trace.samples[..n].iter().map(|s| s.pose[c]).collect() };
    let act_pose = |c: usize| -> Vec<f64> { actual[..n].iter().map(|p| p.to_array()[c]).collect() };
    let spread = |v: &[f64]| rms(v.iter().map(|x| x - mean(v)));
    let channel = (0..6)
        .max_by(|&a, &b| spread(&cue_pose(a)).total_cmp(&spread(&cue_pose(b))))
        .unwrap_or(3);
    let max_lag = (th.max_delay_s / period_s).round() as usize;
    let (lag, corr) = best_lag(&cue_pose(channel), &act_pose(channel), max_lag);
    PilotCues {
        samples: got.len(),
        channels,
        transport_delay_s: lag * period_s,
        delay_channel: names[channel].into(),
        delay_correlation: corr,
    }
}

/// What the pilot perceives of the aircraft's motion (its specific force and rotation rate
/// before the washout, at its reference point) and of the platform's delivered motion at G,
/// both through the vestibular model at the control rate from rest, compared sample by sample
/// over the samples [`delivered`] has: the error of the cueing as felt, which the comparison
/// with the washout's own demand ([`evaluate`]) cannot show. `None` for a run too short to
/// differentiate.
pub fn perceive(
    trace: &CueTrace,
    actual: &[Pose],
    period_s: f64,
    settings: &VestibularSettings,
) -> Result<Option<PerceptionMetrics>, PerceptionError> {
    match percepts(trace, actual, period_s, settings)? {
        Some(p) => compare(&p.aircraft, &p.platform, settings).map(Some),
        None => Ok(None),
    }
}

/// What the pilot perceives in the aircraft and on the platform, cycle by cycle from cycle 1
/// (the delivered motion is a central difference).
#[derive(Debug, Clone, PartialEq)]
pub struct Percepts {
    /// In the aircraft, through the vestibular model.
    pub aircraft: Vec<Perceived>,
    /// On the platform.
    pub platform: Vec<Perceived>,
}

/// The percepts of [`perceive`], `None` for fewer than three cycles.
pub fn percepts(
    trace: &CueTrace,
    actual: &[Pose],
    period_s: f64,
    settings: &VestibularSettings,
) -> Result<Option<Percepts>, PerceptionError> {
    let n = trace.samples.len().min(actual.len());
    let got = delivered(&actual[..n], period_s);
    if got.is_empty() {
        return Ok(None);
    }
    let (mut pilot_in_aircraft, mut pilot_on_platform) = (
        Vestibular::new(settings, period_s)?,
        Vestibular::new(settings, period_s)?,
    );
    // `got[j]` is sample j + 1.
    let aircraft: Vec<Perceived> = trace.samples[1..=got.len()]
        .iter()
        .map(|s| {
            pilot_in_aircraft.step(
                s.aircraft_specific_force_flu_m_s2,
                s.aircraft_omega_flu_rad_s,
            )
        })
        .collect();
    let platform: Vec<Perceived> = got
        .iter()
        .map(|(f, w)| pilot_on_platform.step(*f, *w))
        .collect();
    Ok(Some(Percepts { aircraft, platform }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_still_platform_delivers_one_g_up_and_no_rotation() {
        let p = Pose::from_array([0.0, 0.0, 0.6, 0.0, 0.0, 0.0]);
        let d = delivered(&[p; 3], 0.01);
        assert_eq!(d.len(), 1);
        assert!((d[0].0[2] - G).abs() < 1e-12 && d[0].0[0].abs() < 1e-12);
        assert!(d[0].1.iter().all(|w| w.abs() < 1e-12));
    }

    #[test]
    fn a_tilted_platform_delivers_gravity_as_surge_and_a_constant_rate_is_found() {
        // Pitched nose-up by 0.1 rad: gravity's specific force in the cockpit has
        // x = -g sin(0.1) (see `Washout::tilt_target`).
        let p = Pose::from_array([0.0, 0.0, 0.6, 0.0, 0.1, 0.0]);
        let d = delivered(&[p; 3], 0.01);
        assert!((d[0].0[0] + G * 0.1f64.sin()).abs() < 1e-9, "{:?}", d[0].0);
        // Rolling at 0.2 rad/s about x from level: p = 0.2 in the cockpit frame.
        let roll = |t: f64| Pose::from_array([0.0, 0.0, 0.6, 0.2 * t, 0.0, 0.0]);
        let d = delivered(&[roll(0.0), roll(0.01), roll(0.02)], 0.01);
        assert!((d[0].1[0] - 0.2).abs() < 1e-9, "{:?}", d[0].1);
    }

    #[test]
    fn an_aircraft_moving_as_the_platform_delivers_is_perceived_alike_sample_for_sample() {
        // The platform rolls and surges; the aircraft's state at each cycle is what the
        // platform delivers there, so the two percepts agree exactly if, and only if, the
        // samples are paired cycle for cycle.
        let period = 0.01;
        let poses: Vec<Pose> = (0..600)
            .map(|k| {
                let t = k as f64 * period;
                Pose::from_array([
                    0.05 * (2.0 * t).sin(),
                    0.0,
                    0.6,
                    0.1 * (1.3 * t).sin(),
                    0.0,
                    0.0,
                ])
            })
            .collect();
        let got = delivered(&poses, period);
        let mut trace = CueTrace::default();
        for k in 0..poses.len() {
            let (f, w) = got[k.clamp(1, got.len()) - 1];
            trace.samples.push(CueSample {
                specific_force_m_s2: f,
                omega_rad_s: w,
                pose: poses[k].to_array(),
                tilt_rad: [0.0; 2],
                aircraft_attitude_rad: [0.0; 3],
                aircraft_specific_force_flu_m_s2: f,
                aircraft_omega_flu_rad_s: w,
            });
        }
        let settings = crate::cueing::perception::shipped_for_tests();
        let m = perceive(&trace, &poses, period, &settings)
            .unwrap()
            .unwrap();
        assert_eq!(m.samples, got.len());
        assert_eq!(m.rms_error, [0.0; 6]);
        assert_eq!(m.false_cue_count, [0; 6]);
        for c in [0, 2, 3] {
            assert!(
                (m.correlation[c].unwrap() - 1.0).abs() < 1e-12,
                "{c}: {:?}",
                m.correlation
            );
        }
        // One cycle out of step, and the percepts differ.
        trace.samples.remove(0);
        let shifted = perceive(&trace, &poses[..poses.len() - 1], period, &settings)
            .unwrap()
            .unwrap();
        assert!(shifted.rms_error[3] > 1e-4, "{:?}", shifted.rms_error);
        // Too short to differentiate: no percept.
        assert_eq!(
            perceive(&trace, &poses[..2], period, &settings).unwrap(),
            None
        );
    }

    #[test]
    fn workspace_use_is_the_widest_sweep_over_its_own_stroke() {
        let strokes = [
            [0.0, 1.0],
            [0.0, 2.0],
            [-0.5, 0.5],
            [0.0, 1.0],
            [0.0, 1.0],
            [0.0, 1.0],
        ];
        let mut q = [[0.5, 1.0, 0.0, 0.5, 0.5, 0.5]; 3];
        // Slider 2 sweeps 0.9 of its 2 m (0.45), slider 3 0.4 of its 1 m: 0.45 is the widest.
        q[1][1] = 1.9;
        q[2][1] = 1.0;
        q[1][2] = 0.1;
        q[2][2] = -0.3;
        assert!((workspace_use(&q, &strokes) - 0.45).abs() < 1e-12);
        assert_eq!(workspace_use(&[], &strokes), 0.0);
    }

    #[test]
    fn the_lag_of_a_delayed_copy_is_found_to_a_fraction_of_a_sample() {
        let x: Vec<f64> = (0..2000).map(|k| (k as f64 * 0.01 * 1.3).sin()).collect();
        // Delayed by 7.5 samples: the mean of the 7- and 8-sample shifts.
        let y: Vec<f64> = (0..2000)
            .map(|k| {
                let t = (k as f64 - 7.5) * 0.01 * 1.3;
                t.sin()
            })
            .collect();
        let (lag, c) = best_lag(&x, &y, 50);
        assert!((lag - 7.5).abs() < 0.05, "{lag}");
        assert!(c > 0.999);
    }
}
