//! Live motion cueing: aircraft states arriving while the platform moves (FlightGear's native
//! FDM or X-Plane's `DATA` over UDP, or a flight log replayed against the clock), through the
//! gate and the washout ([`crate::cueing`]), into a plan that grows one sample a cycle.
//!
//! The ECAM fits its cam profiles to planned points *ahead* of its time index. Live, those
//! points do not exist yet, so the plan is delayed: the cue computed at cycle k becomes the
//! plan's sample k + M ([`LiveSettings::lookahead_periods`]), which gives the controller M
//! periods of real look-ahead at the price of M T of transport delay. Where the cam window
//! reaches past what has arrived (M < 2, or the window longer than M), the plan is extrapolated
//! from the last cue's velocity and acceleration, and that tail is replaced as cues arrive.
//!
//! - [`source`]: where aircraft states come from.
//! - [`feed`]: the [`crate::run::PlanFeed`] that turns them into plan samples.
//! - [`cues`]: what the pilot was asked to feel against what the platform delivered.

pub mod cues;
pub mod feed;
pub mod source;

pub use cues::{CueTrace, DeliveredTrace, PilotCues};
pub use feed::{FeedCounts, FeedSetup, LiveFeed, LiveFeedError};
pub use source::{AircraftSource, SourceError, SourceSpec};

use serde::Deserialize;

use crate::cueing::GateSettings;
use crate::settings::{invalid, positive, InvalidSetting};

/// The farthest an eyepoint may be from the centre of gravity (m): half the longest aircraft.
pub const MAX_EYEPOINT_OFFSET_M: f64 = 50.0;

/// The `[live]` section: a live run's look-ahead, its gate, its workspace limiter and the
/// thresholds its pilot-cue metrics use.
#[derive(Debug, Clone, Deserialize, serde::Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct LiveSettings {
    /// M: the cue of cycle k is planned for cycle k + M, so the ECAM sees M periods ahead and
    /// the platform follows M T late.
    pub lookahead_periods: usize,
    /// How long `sp120 live` waits for the first accepted state before giving up (s).
    pub first_data_timeout_s: f64,
    /// No accepted state for this long stops the run: the supervisor's controlled stop and
    /// park (s).
    pub stale_after_s: f64,
    /// Most rate of change of the specific force the gate passes on (m/s^3).
    pub max_specific_force_rate_m_s3: f64,
    /// Most rate of change of a body rate the gate passes on (rad/s^2).
    pub max_omega_rate_rad_s2: f64,
    /// The planned poses keep every slider this far inside its limit switches (m) ...
    pub stroke_margin_m: f64,
    /// ... every two sliders on a guideway this much more than their smallest gap apart (m) ...
    pub gap_margin_m: f64,
    /// ... and every two links at least this far apart (m).
    pub min_link_clearance_m: f64,
    /// Time constant of the workspace limiter's scale coming down to what a pose needs (s).
    pub workspace_attack_s: f64,
    /// ... and of its going back up to 1 (s).
    pub workspace_release_s: f64,
    /// A delivered specific force of the wrong sign beyond this is a false cue (m/s^2).
    pub false_cue_specific_force_m_s2: f64,
    /// A delivered rotation rate of the wrong sign beyond this is a false cue (rad/s).
    pub false_cue_omega_rad_s: f64,
    /// The transport delay is searched for up to this lag (s).
    pub max_delay_s: f64,
    /// Where the pilot's eyepoint is from the aircraft's centre of gravity, body frame FRD
    /// (m), for X-Plane, whose g-loads are the centre of gravity's: its states are moved there
    /// ([`crate::cueing::lever`]). FlightGear's FDM packets and the flight logs are at the
    /// pilot already.
    #[serde(default)]
    pub xplane_eyepoint_frd_m: [f64; 3],
}

impl LiveSettings {
    /// Range checks, naming the dotted key of the first bad value.
    pub fn validate(&self) -> Result<(), InvalidSetting> {
        if self.lookahead_periods > 100 {
            return Err(invalid(
                "live.lookahead_periods",
                &format!("{} is more than 100 periods", self.lookahead_periods),
            ));
        }
        positive(
            "live.first_data_timeout_s",
            self.first_data_timeout_s,
            false,
        )?;
        positive("live.stale_after_s", self.stale_after_s, false)?;
        positive(
            "live.max_specific_force_rate_m_s3",
            self.max_specific_force_rate_m_s3,
            false,
        )?;
        positive(
            "live.max_omega_rate_rad_s2",
            self.max_omega_rate_rad_s2,
            false,
        )?;
        positive("live.stroke_margin_m", self.stroke_margin_m, true)?;
        positive("live.gap_margin_m", self.gap_margin_m, true)?;
        positive("live.min_link_clearance_m", self.min_link_clearance_m, true)?;
        positive("live.workspace_attack_s", self.workspace_attack_s, false)?;
        positive("live.workspace_release_s", self.workspace_release_s, false)?;
        positive(
            "live.false_cue_specific_force_m_s2",
            self.false_cue_specific_force_m_s2,
            false,
        )?;
        positive(
            "live.false_cue_omega_rad_s",
            self.false_cue_omega_rad_s,
            false,
        )?;
        positive("live.max_delay_s", self.max_delay_s, false)?;
        for (i, x) in self.xplane_eyepoint_frd_m.iter().enumerate() {
            if !x.is_finite() || x.abs() > MAX_EYEPOINT_OFFSET_M {
                return Err(invalid(
                    &format!("live.xplane_eyepoint_frd_m[{i}]"),
                    &format!("{x} m: must be finite and within {MAX_EYEPOINT_OFFSET_M} m of the centre of gravity"),
                ));
            }
        }
        Ok(())
    }

    /// The gate's bounds.
    pub fn gate(&self) -> GateSettings {
        GateSettings {
            max_specific_force_rate_m_s3: self.max_specific_force_rate_m_s3,
            max_omega_rate_rad_s2: self.max_omega_rate_rad_s2,
            stale_after_s: self.stale_after_s,
        }
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn an_eyepoint_that_is_not_finite_or_past_any_aircraft_is_refused_naming_its_entry() {
        let shipped = crate::config::Config::shipped().unwrap().live;
        assert_eq!(shipped.xplane_eyepoint_frd_m, [0.0; 3]);
        for (i, x, ok) in [
            (0, 49.0, true),
            (2, -50.0, true),
            (1, f64::NAN, false),
            (2, 50.5, false),
            (0, f64::NEG_INFINITY, false),
        ] {
            let mut live = shipped.clone();
            live.xplane_eyepoint_frd_m[i] = x;
            match live.validate() {
                Ok(()) => assert!(ok, "{x} accepted"),
                Err(e) => {
                    assert!(!ok, "{x} refused: {e}");
                    assert_eq!(e.key, format!("live.xplane_eyepoint_frd_m[{i}]"));
                }
            }
        }
    }
}
