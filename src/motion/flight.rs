//! A recorded flight turned into platform motion by the cueing ([`crate::mca`]: the classical
//! washout or the MPC): the `flight_csv` motion source.
//!
//! The log is the aircraft's motion at the pilot's reference point, one row per sample at a
//! fixed period, with the documented header [`HEADER`] and `#` comment lines:
//! time (s); specific force fx, fy, fz (body frame FRD, m/s^2, `fz` about -9.81 in level
//! flight); body rates p, q, r (rad/s); roll, pitch, yaw (rad). The washout runs over the
//! whole log at its own period, and the poses it gives (about home) are interpolated as a pose
//! CSV is. Every row is checked: finite, plausible, times increasing at one period.

use serde::Deserialize;

use super::pose_csv::PoseCsv;
use super::{MotionError, MotionSource};
use crate::cueing::perception::VestibularSettings;
use crate::cueing::{AircraftState, Cue, CueingSettings};
pub use crate::cueing::{MAX_ANGLE_RAD, MAX_RATE_RAD_S, MAX_SPECIFIC_FORCE_M_S2};
use crate::kinematics::largest_scale;
use crate::loads::CockpitMotion;
use crate::mca::{Deadline, Margins, Mca, McaContext};
use crate::platform::Platform;
use crate::pose::Pose;

/// The expected header.
pub const HEADER: &str =
    "time_s,fx_m_s2,fy_m_s2,fz_m_s2,p_rad_s,q_rad_s,r_rad_s,roll_rad,pitch_rad,yaw_rad";

/// The shipped flights (JSBSim 1.3.3's Cessna 172, F-16 and Boeing 747,
/// `assets/flights/README.md`), built into the binary so that they run from any directory.
pub const BUILTIN: &[(&str, &str)] = &[
    (
        "builtin:assets/flights/b747_takeoff_run.csv",
        include_str!("../../assets/flights/b747_takeoff_run.csv"),
    ),
    (
        "builtin:assets/flights/c172_climbing_turn.csv",
        include_str!("../../assets/flights/c172_climbing_turn.csv"),
    ),
    (
        "builtin:assets/flights/c172_crosswind_at_rest.csv",
        include_str!("../../assets/flights/c172_crosswind_at_rest.csv"),
    ),
    (
        "builtin:assets/flights/c172_elevator_aileron_doublets.csv",
        include_str!("../../assets/flights/c172_elevator_aileron_doublets.csv"),
    ),
    (
        "builtin:assets/flights/c172_takeoff_climb.csv",
        include_str!("../../assets/flights/c172_takeoff_climb.csv"),
    ),
    (
        "builtin:assets/flights/f16_takeoff_to_inverted.csv",
        include_str!("../../assets/flights/f16_takeoff_to_inverted.csv"),
    ),
];

/// The `[motion.flight_csv]` section.
#[derive(Debug, Clone, Deserialize, serde::Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FlightCsvSettings {
    /// The flight log (relative to the file that names it; `builtin:` for a shipped one).
    pub file: String,
    /// The washout's poses keep every slider this far inside its limit switches (m).
    pub stroke_margin_m: f64,
    /// ... every two sliders on a guideway this much more than their smallest gap apart (m).
    pub gap_margin_m: f64,
    /// ... and every two links at least this far apart (m).
    pub min_link_clearance_m: f64,
}

/// A flight log, read and checked.
#[derive(Debug, Clone, PartialEq)]
pub struct FlightLog {
    /// The file it came from.
    pub source: String,
    /// The sample period (s).
    pub period_s: f64,
    /// The samples, times from the first.
    pub samples: Vec<AircraftState>,
}

impl FlightLog {
    /// Reads `path` (or a built-in log named `builtin:...`).
    pub fn from_file(path: &str) -> Result<Self, MotionError> {
        if let Some((_, text)) = BUILTIN.iter().find(|(name, _)| *name == path) {
            return Self::parse(text, path);
        }
        Self::parse(&super::read_text(path)?, path)
    }

    /// Parses a log; `path` names it in errors.
    pub fn parse(text: &str, path: &str) -> Result<Self, MotionError> {
        let err = |line: usize, message: String| MotionError::Line {
            path: path.into(),
            line,
            message,
        };
        let mut samples: Vec<AircraftState> = Vec::new();
        let mut first_step_s = 0.0;
        for (line, v) in super::numeric_rows(text, path, HEADER, 10)? {
            plausible(&v).map_err(|m| err(line, m))?;
            if let Some(last) = samples.last() {
                let dt = v[0] - last.t_s;
                if dt <= 0.0 {
                    return Err(err(line, format!("time {} s does not increase", v[0])));
                }
                // A time is held to a few ulps: at Unix-epoch times (1.7e9 s) 2.4e-7 s, which
                // is the steps' jitter then, not the log's.
                let resolution = 4.0 * f64::EPSILON * v[0].abs().max(last.t_s.abs());
                if samples.len() == 1 {
                    first_step_s = dt;
                } else if (dt - first_step_s).abs() > 1e-6 * first_step_s.max(1e-3) + resolution {
                    return Err(err(
                        line,
                        format!(
                            "sample period {dt} s, not the log's {first_step_s} s: the washout \
                             needs one period (resample the log)"
                        ),
                    ));
                }
            }
            samples.push(AircraftState {
                t_s: v[0],
                specific_force_frd_m_s2: [v[1], v[2], v[3]],
                omega_frd_rad_s: [v[4], v[5], v[6]],
                attitude_rad: [v[7], v[8], v[9]],
            });
        }
        if samples.len() < 2 {
            return Err(err(
                text.lines().count().max(1),
                "needs at least two samples".into(),
            ));
        }
        let t0 = samples[0].t_s;
        // The mean step, which averages out the rounding of each time.
        let period_s = (samples[samples.len() - 1].t_s - t0) / (samples.len() - 1) as f64;
        for s in &mut samples {
            s.t_s -= t0;
        }
        Ok(Self {
            source: path.into(),
            period_s,
            samples,
        })
    }

    /// The cueing's cue for every sample, started in the first one's steady state; the MPC
    /// plans inside `margins` on `platform` with the perception model `perception`, at the
    /// log's own period, its time budget only counted.
    pub fn cues(
        &self,
        settings: &CueingSettings,
        perception: &VestibularSettings,
        platform: &Platform,
        margins: Margins,
    ) -> Result<Vec<Cue>, MotionError> {
        let ctx = McaContext {
            cueing: settings,
            perception,
            platform,
            period_s: self.period_s,
            margins,
            deadline: Deadline::Counted,
        };
        let mut mca = Mca::new(&ctx).map_err(|e| MotionError::Setting {
            key: e.key,
            reason: e.reason,
        })?;
        mca.start(&self.samples[0]);
        Ok(self.samples.iter().map(|s| mca.step(s)).collect())
    }
}

/// Why a row `time, fx, fy, fz, p, q, r, roll, pitch, yaw` is not an aircraft's, if it is not:
/// the bounds are the live gate's ([`crate::cueing`]), so a log and a packet pass alike.
fn plausible(v: &[f64]) -> Result<(), String> {
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(format!("column {} is not finite", i + 1));
    }
    let past = |range: std::ops::Range<usize>, limit: f64| {
        v[range].iter().copied().find(|x| x.abs() > limit)
    };
    if let Some(f) = past(1..4, MAX_SPECIFIC_FORCE_M_S2) {
        return Err(format!(
            "specific force {f} m/s^2 is past 10 g ({MAX_SPECIFIC_FORCE_M_S2} m/s^2): not an aircraft's"
        ));
    }
    if let Some(w) = past(4..7, MAX_RATE_RAD_S) {
        return Err(format!(
            "body rate {w} rad/s is past {MAX_RATE_RAD_S} rad/s"
        ));
    }
    if let Some(a) = past(7..10, MAX_ANGLE_RAD) {
        return Err(format!(
            "attitude angle {a} rad is past {MAX_ANGLE_RAD} rad (a heading wraps at 2 pi)"
        ));
    }
    Ok(())
}

/// The `flight_csv` source: the washout's poses about home, kept inside the workspace,
/// interpolated.
#[derive(Debug, Clone)]
pub struct FlightMotion {
    poses: PoseCsv,
    /// The cue of every sample of the log.
    pub cues: Vec<Cue>,
    /// The share of each cue's offset from home that the workspace let through (1: all).
    pub workspace_scale: Vec<f64>,
}

/// How long the workspace scale takes to close in on the edge and to let go again (s).
const WORKSPACE_SMOOTHING_S: f64 = 1.0;

impl FlightMotion {
    /// Runs the washout over `log` and places its poses about the platform's home, each
    /// offset scaled down as far as the workspace needs (strokes, gaps, link clearance, with
    /// the margins of `limits`), that scale smoothed so that it never rises above what a pose
    /// needs: a window minimum, then a window mean, of the same one-second width. The MPC plans
    /// within `max_slider_acceleration_m_s2` (the supervisor's limit) too.
    pub fn new(
        log: &FlightLog,
        settings: &CueingSettings,
        perception: &VestibularSettings,
        limits: &FlightCsvSettings,
        platform: &Platform,
        max_slider_acceleration_m_s2: f64,
    ) -> Result<Self, MotionError> {
        let home = platform.cockpit.home;
        if !admissible(platform, &home, limits) {
            return Err(MotionError::Setting {
                key: "motion.flight_csv".into(),
                reason: "the home pose itself is outside the margins: loosen them".into(),
            });
        }
        let margins = Margins {
            stroke_margin_m: limits.stroke_margin_m,
            gap_margin_m: limits.gap_margin_m,
            min_link_clearance_m: limits.min_link_clearance_m,
            max_slider_acceleration_m_s2,
        };
        let cues = log.cues(settings, perception, platform, margins)?;
        let h = home.to_array();
        let at = |c: &Cue, s: f64| -> Pose {
            Pose::from_array(std::array::from_fn(|i| h[i] + s * c.pose_offset[i]))
        };
        let needed: Vec<f64> = cues
            .iter()
            .map(|c| largest_scale(|s| admissible(platform, &at(c, s), limits), 1e-4))
            .collect();
        let half = ((WORKSPACE_SMOOTHING_S / log.period_s / 2.0).round() as usize).max(1);
        let window_min = sliding(&needed, half, |w| w.iter().copied().fold(1.0, f64::min));
        let mut scale = sliding(&window_min, half, |w| {
            w.iter().sum::<f64>() / w.len() as f64
        });
        // The mean of minima is at most each sample's need where the admissible set is a
        // segment from home; where it is not, the sample's own need is taken.
        for (k, c) in cues.iter().enumerate() {
            if !admissible(platform, &at(c, scale[k]), limits) {
                scale[k] = needed[k];
            }
        }
        let times: Vec<f64> = cues.iter().map(|c| c.t_s).collect();
        let columns: [Vec<f64>; 6] = std::array::from_fn(|i| {
            cues.iter()
                .zip(&scale)
                .map(|(c, s)| h[i] + s * c.pose_offset[i])
                .collect()
        });
        Ok(Self {
            poses: PoseCsv::from_samples(&times, &columns),
            cues,
            workspace_scale: scale,
        })
    }
}

/// `f` over the window of `half` samples either side of each sample (clipped at the ends).
fn sliding(v: &[f64], half: usize, f: impl Fn(&[f64]) -> f64) -> Vec<f64> {
    (0..v.len())
        .map(|k| f(&v[k.saturating_sub(half)..(k + half + 1).min(v.len())]))
        .collect()
}

/// Whether `pose` keeps the sliders, gaps and links inside `limits`' margins.
fn admissible(platform: &Platform, pose: &Pose, limits: &FlightCsvSettings) -> bool {
    super::within_margins(
        platform,
        pose,
        limits.stroke_margin_m,
        limits.gap_margin_m,
        limits.min_link_clearance_m,
    )
}

impl MotionSource for FlightMotion {
    fn duration_s(&self) -> f64 {
        self.poses.duration_s()
    }

    fn sample(&self, t_s: f64) -> CockpitMotion {
        self.poses.sample(t_s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn log(times: &[&str], roll: &str) -> String {
        let mut t = format!("{HEADER}\n");
        for time in times {
            t += &format!("{time},0,0,-9.8,0,0,0,{roll},0,0\n");
        }
        t
    }

    #[test]
    fn an_attitude_past_the_live_gate_bound_is_refused_naming_the_line() {
        let e = FlightLog::parse(&log(&["0", "0.01"], "1e9"), "x.csv").unwrap_err();
        let m = e.to_string();
        assert!(m.contains("x.csv:2:") && m.contains("1000000000"), "{m}");
        let roll = format!("{}", MAX_ANGLE_RAD * 0.99);
        assert!(FlightLog::parse(&log(&["0", "0.01"], &roll), "x.csv").is_ok());
    }

    #[test]
    fn unix_epoch_times_are_taken_from_the_first_sample() {
        let times: Vec<String> = (0..500)
            .map(|k| format!("{}.{:03}", 1_700_000_000 + k / 100, 10 * (k % 100)))
            .collect();
        let times: Vec<&str> = times.iter().map(String::as_str).collect();
        let l = FlightLog::parse(&log(&times, "0"), "epoch.csv").unwrap();
        assert_eq!(l.samples[0].t_s, 0.0);
        assert!((l.period_s - 0.01).abs() < 1e-9, "{}", l.period_s);
        assert!((l.samples[499].t_s - 4.99).abs() < 1e-6);
        // A step that is really another still is refused.
        let mut uneven = times.clone();
        uneven[300] = "1700000003.001";
        let m = FlightLog::parse(&log(&uneven, "0"), "e.csv")
            .unwrap_err()
            .to_string();
        assert!(
            m.contains("sample period") && m.contains("e.csv:302:"),
            "{m}"
        );
    }
}
