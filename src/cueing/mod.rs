//! Motion cueing: aircraft motion at the pilot's reference point turned into platform poses by
//! the classical washout, in the structure of Reid and Nahon ("Flight simulation motion-base
//! drive algorithms: part 1", UTIAS Report 296, 1985).
//!
//! Three channels, each scaled and limited first:
//! - **translation**: the specific force, rotated into the base frame by the platform's current
//!   attitude and with gravity removed, high-passed (second or third order) and integrated
//!   twice into a displacement that washes back to home;
//! - **tilt coordination**: the low-passed surge and sway specific force rendered by tilting
//!   the cockpit so that gravity supplies it, rate-limited (3 deg/s by default) so that the tilt
//!   itself stays below the pilot's threshold of rotation;
//! - **rotation**: the body rates, high-passed and integrated into angles that wash back.
//!
//! The result is limited smoothly towards per-axis excursions: unchanged up to 70 % of each,
//! then bent towards it ([`washout::soft_limit`]); the inverse kinematics, not this module,
//! decides what the platform admits.
//!
//! Aircraft states arrive from a flight log ([`crate::motion::FlightLog`]) or as FlightGear
//! native FDM packets ([`fgnetfdm`]), and pass a [`Gate`] that drops what is bad and bounds
//! what jumps before the washout sees them.
//!
//! Frames: [`AircraftState`] is in the aircraft body frame as flight models give it, x forward,
//! y right, z down (FRD). The platform's base frame is x forward, y left, z up, so FRD vectors
//! enter as `(x, -y, -z)`. In level flight the specific force is `(0, 0, -g)` FRD: the seat
//! pushes up.

pub mod fgnetfdm;
mod filter;
pub mod gate;
pub mod lever;
pub mod mpc;
pub mod packet;
pub mod perception;
pub mod washout;
pub mod xplane;

pub use filter::{Analog, Cascade, Section};
pub use gate::{Gate, GateCounts, GateSettings};
pub use mpc::{CueingKind, MpcSettings};
pub use packet::{PacketError, Protocol};
pub use washout::{soft_limit, Cue, Washout};

use serde::Deserialize;

use crate::settings::{invalid, positive, InvalidSetting};

/// Standard gravity (m/s^2), as flight models use it.
pub const G: f64 = 9.80665;

/// What no aircraft state holds, whether it arrives in a packet or a flight log: a specific
/// force past 10 g (m/s^2), past any aircraft's structure ...
pub const MAX_SPECIFIC_FORCE_M_S2: f64 = 10.0 * G;
/// ... a body rate past 10 rad/s, past any aircraft's roll rate ...
pub const MAX_RATE_RAD_S: f64 = 10.0;
/// ... or an attitude angle past 7 rad, a little beyond the 2 pi a flight model wraps its
/// heading into.
pub const MAX_ANGLE_RAD: f64 = 7.0;

/// The aircraft's motion at the pilot's reference point, at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AircraftState {
    /// Time (s).
    pub t_s: f64,
    /// Specific force, aircraft body frame FRD (m/s^2); `(0, 0, -g)` in level flight.
    pub specific_force_frd_m_s2: [f64; 3],
    /// Angular velocity, body frame FRD: p, q, r (rad/s).
    pub omega_frd_rad_s: [f64; 3],
    /// Attitude: roll, pitch, yaw (rad).
    pub attitude_rad: [f64; 3],
}

/// The `[cueing]` section: which algorithm, the classical washout's parameters (which the
/// model-predictive cueing falls back to) and the `[cueing.mpc]` table. The defaults are the
/// `classical` preset (see [`CueingSettings::preset`] and `assets/sp120.toml`).
#[derive(Debug, Clone, Deserialize, serde::Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CueingSettings {
    /// The algorithm: `classical` or `mpc`.
    #[serde(default)]
    pub kind: CueingKind,
    /// Scale on the specific force (surge, sway, heave), applied before everything else.
    pub translation_scale: [f64; 3],
    /// Limit on the scaled specific force's deviation from level flight, per axis (m/s^2).
    pub translation_limit_m_s2: [f64; 3],
    /// Natural frequency of the translational high-pass (rad/s).
    pub translation_hp_rad_s: f64,
    /// Its damping ratio.
    pub translation_hp_zeta: f64,
    /// Break frequency of the third-order term `s / (s + w_b)` (rad/s); 0 for second order.
    pub translation_hp_break_rad_s: f64,
    /// Natural frequency of the tilt coordination's low-pass (rad/s).
    pub tilt_lp_rad_s: f64,
    /// Its damping ratio.
    pub tilt_lp_zeta: f64,
    /// Most tilt rate (rad/s): kept below the pilot's rotation threshold.
    pub tilt_rate_limit_rad_s: f64,
    /// Most tilt angle (rad).
    pub tilt_max_rad: f64,
    /// Scale on the body rates (roll, pitch, yaw).
    pub rotation_scale: [f64; 3],
    /// Limit on the scaled body rates (rad/s).
    pub rotation_limit_rad_s: [f64; 3],
    /// Natural frequency of the rotational high-pass (rad/s).
    pub rotation_hp_rad_s: f64,
    /// Its damping ratio.
    pub rotation_hp_zeta: f64,
    /// Soft excursion limits of the output about home: x, y, z (m), roll, pitch, yaw (rad);
    /// the cue is unchanged up to 70 % of each and never reaches it.
    pub excursion: [f64; 6],
    /// Model-predictive cueing's parameters, used when `kind = "mpc"`.
    #[serde(default)]
    pub mpc: MpcSettings,
}

impl Default for CueingSettings {
    fn default() -> Self {
        Self::preset("classical").unwrap_or_else(|| unreachable!("the classical preset exists"))
    }
}

/// The presets kept as `[cueing]` overlay files in `assets/cueing/`, each applied on top of
/// the `classical` preset: what `sp120 tune` found, and the untuned MPC.
const FILE_PRESETS: &[(&str, &str)] = &[
    ("mpc", include_str!("../../assets/cueing/mpc.toml")),
    (
        "classical-tuned",
        include_str!("../../assets/cueing/classical-tuned.toml"),
    ),
    (
        "mpc-tuned",
        include_str!("../../assets/cueing/mpc-tuned.toml"),
    ),
];

/// The named presets.
pub const PRESETS: &[&str] = &["classical", "gentle", "mpc", "classical-tuned", "mpc-tuned"];

impl CueingSettings {
    /// A named preset: `classical` (the default) or `gentle` (half the gains, slower washout,
    /// for a first run of an unknown flight).
    ///
    /// Where the values come from: the structure and the 3 deg/s tilt-rate limit are the
    /// classical algorithm's (Reid and Nahon 1985; the limit is the rotation threshold it keeps
    /// tilt under). The break frequencies and scales are chosen for the SP-120's workspace
    /// (about +/-0.25 m and +/-15 deg about home), not taken from a publication: a 2.5 rad/s
    /// critically damped translational washout keeps a 0.5 g surge onset, scaled by 0.5, under
    /// 0.1 m; 0.25 rad/s makes it third order, so a sustained input leaves no offset; tilt's
    /// 5 rad/s low-pass lets it take over the sustained part within a second; the 1 rad/s
    /// rotational washout passes the onset of a roll into a turn and returns before the
    /// +/-15 deg are reached.
    pub fn preset(name: &str) -> Option<Self> {
        let classical = Self {
            translation_scale: [0.5, 0.5, 0.5],
            translation_limit_m_s2: [5.0, 5.0, 5.0],
            translation_hp_rad_s: 2.5,
            translation_hp_zeta: 1.0,
            translation_hp_break_rad_s: 0.25,
            tilt_lp_rad_s: 5.0,
            tilt_lp_zeta: 1.0,
            tilt_rate_limit_rad_s: 3f64.to_radians(),
            tilt_max_rad: 10f64.to_radians(),
            rotation_scale: [0.5, 0.5, 0.5],
            rotation_limit_rad_s: [0.5, 0.5, 0.5],
            rotation_hp_rad_s: 1.0,
            rotation_hp_zeta: 1.0,
            excursion: [0.15, 0.15, 0.10, 0.20, 0.20, 0.30],
            kind: CueingKind::Classical,
            mpc: MpcSettings::default(),
        };
        match name {
            "classical" => Some(classical),
            "gentle" => Some(Self {
                translation_scale: [0.25; 3],
                translation_hp_rad_s: 1.5,
                rotation_scale: [0.25; 3],
                rotation_hp_rad_s: 0.7,
                ..classical
            }),
            _ => {
                let (_, text) = FILE_PRESETS.iter().find(|(n, _)| *n == name)?;
                overlay(&classical, text)
            }
        }
    }

    /// Range checks, naming the dotted key of the first bad value.
    pub fn validate(&self) -> Result<(), InvalidSetting> {
        let triple = |key: &str, v: &[f64], zero_ok: bool| -> Result<(), InvalidSetting> {
            for (i, x) in v.iter().enumerate() {
                positive(&format!("cueing.{key}[{i}]"), *x, zero_ok)?;
            }
            Ok(())
        };
        triple("translation_scale", &self.translation_scale, true)?;
        triple("translation_limit_m_s2", &self.translation_limit_m_s2, true)?;
        triple("rotation_scale", &self.rotation_scale, true)?;
        triple("rotation_limit_rad_s", &self.rotation_limit_rad_s, true)?;
        triple("excursion", &self.excursion, false)?;
        self.mpc.validate()?;
        positive(
            "cueing.translation_hp_rad_s",
            self.translation_hp_rad_s,
            false,
        )?;
        positive(
            "cueing.translation_hp_zeta",
            self.translation_hp_zeta,
            false,
        )?;
        positive(
            "cueing.translation_hp_break_rad_s",
            self.translation_hp_break_rad_s,
            true,
        )?;
        positive("cueing.tilt_lp_rad_s", self.tilt_lp_rad_s, false)?;
        positive("cueing.tilt_lp_zeta", self.tilt_lp_zeta, false)?;
        positive(
            "cueing.tilt_rate_limit_rad_s",
            self.tilt_rate_limit_rad_s,
            true,
        )?;
        positive("cueing.rotation_hp_rad_s", self.rotation_hp_rad_s, false)?;
        positive("cueing.rotation_hp_zeta", self.rotation_hp_zeta, false)?;
        if !(self.tilt_max_rad >= 0.0 && self.tilt_max_rad < std::f64::consts::FRAC_PI_4) {
            return Err(invalid(
                "cueing.tilt_max_rad",
                &format!("must be in [0, pi/4), got {}", self.tilt_max_rad),
            ));
        }
        Ok(())
    }
}

/// `base` with the `[cueing]` table of the TOML `text` laid over it, key by key (tables
/// merged, everything else replaced); `None` if the text is not such an overlay.
fn overlay(base: &CueingSettings, text: &str) -> Option<CueingSettings> {
    fn merge(into: &mut toml::Table, from: &toml::Table) {
        for (k, v) in from {
            match (into.get_mut(k), v) {
                (Some(toml::Value::Table(a)), toml::Value::Table(b)) => merge(a, b),
                _ => {
                    into.insert(k.clone(), v.clone());
                }
            }
        }
    }
    let file: toml::Table = toml::from_str(text).ok()?;
    let over = file.get("cueing")?.as_table()?;
    let mut table = toml::Table::try_from(base).ok()?;
    merge(&mut table, over);
    table.try_into().ok()
}
