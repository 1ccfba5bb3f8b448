//! The Objective Motion Cueing Test (OMCT) of ICAO 9625 (Ed. 3 and later; Hosman and Advani,
//! The Aeronautical Journal, 2016), run on the whole chain: a sinusoidal aircraft motion at
//! the pilot's reference point goes through the live feed (gate, washout, workspace limiter,
//! look-ahead), the planner, the controller and a backend, and the gain and phase of what the
//! platform delivers at G are estimated by a least-squares fit at the test frequency.
//!
//! The ten tests and their input and output, all in the cockpit frame FLU (x forward, y left,
//! z up; rates about those axes):
//!
//! | test | aircraft input | simulator output | gain unit |
//! |---|---|---|---|
//! | roll, pitch, yaw | that body rate | that body rate | - |
//! | surge, sway, heave | that specific force (deviation from 1 g) | that specific force | - |
//! | pitch-surge | pitch angle | surge specific force | m/s^2 per rad |
//! | roll-sway | roll angle | sway specific force | m/s^2 per rad |
//! | surge-pitch | surge specific force | pitch angle | rad per m/s^2 |
//! | sway-roll | sway specific force | roll angle | rad per m/s^2 |
//!
//! In the rotation tests the aircraft rotates about the reference point, so its specific force
//! turns with it (gravity, `g (sin theta, -sin phi cos theta, -cos phi cos theta)` in FRD): that
//! is what the cross-couplings into surge and sway measure, and a perfect simulator's gain
//! there is g. In the translation tests the attitude stays level; surge-pitch and sway-roll
//! measure the tilt coordination.
//!
//! **Amplitudes.** The standard's input amplitudes were not available to this project, so they
//! are chosen to keep every channel of the classical washout linear at every frequency, which a
//! frequency response presumes: a body rate of `min(0.05 rad/s, 0.1 rad x w)` (the attitude
//! stays within 0.1 rad of level, where `sin` is linear to 0.2 %; the tilt stays far from its
//! 3 deg/s limit), and 0.3 m/s^2 of specific force (the tilt rate it causes peaks at 0.13 x 0.3 =
//! 0.04 rad/s, under the 0.052 rad/s limit; the excursions stay under their knees). The
//! residual of each fit shows how far a chain departs from linear anyway.

pub mod baseline;
pub mod bode;
pub mod expected;
pub mod record;
pub mod run;
pub mod table;

pub use run::{run_omct, OmctError, OmctOptions, OmctRun};

use serde::Serialize;

use crate::cueing::{AircraftState, G};

/// The twelve OMCT frequencies (rad/s), logarithmically spaced from 0.1 to 15.85.
pub const FREQUENCIES_RAD_S: [f64; 12] = [
    0.100, 0.158, 0.251, 0.398, 0.631, 1.000, 1.585, 2.512, 3.981, 6.310, 10.00, 15.85,
];

/// The rotation-rate amplitude at `w` (rad/s).
pub fn rate_amplitude(w: f64) -> f64 {
    (0.1 * w).min(0.05)
}

/// The specific-force amplitude (m/s^2).
pub const SPECIFIC_FORCE_AMPLITUDE: f64 = 0.3;

/// One of the ten tests.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum OmctTest {
    /// Roll rate to roll rate.
    Roll,
    /// Pitch rate to pitch rate.
    Pitch,
    /// Yaw rate to yaw rate.
    Yaw,
    /// Surge specific force to surge specific force.
    Surge,
    /// Sway to sway.
    Sway,
    /// Heave to heave.
    Heave,
    /// Pitch angle to surge specific force.
    PitchSurge,
    /// Roll angle to sway specific force.
    RollSway,
    /// Surge specific force to pitch angle (tilt coordination).
    SurgePitch,
    /// Sway specific force to roll angle (tilt coordination).
    SwayRoll,
}

/// All ten, in the order of the standard's tables.
pub const TESTS: [OmctTest; 10] = [
    OmctTest::Roll,
    OmctTest::Pitch,
    OmctTest::Yaw,
    OmctTest::Surge,
    OmctTest::Sway,
    OmctTest::Heave,
    OmctTest::PitchSurge,
    OmctTest::RollSway,
    OmctTest::SurgePitch,
    OmctTest::SwayRoll,
];

/// What a test drives: a rotation about one axis, or a specific force along one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Drive {
    Rotation(usize),
    Force(usize),
}

/// What a test reads from the delivered motion.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Output {
    /// The delivered body rate about an axis (0 x, 1 y, 2 z).
    Rate(usize),
    /// The delivered specific force along an axis.
    Force(usize),
    /// The platform's attitude angle about an axis (0 roll, 1 pitch).
    Angle(usize),
}

/// What a test compares the output against.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Input {
    /// The aircraft's body rate about an axis.
    Rate(usize),
    /// The aircraft's attitude angle about an axis.
    Angle(usize),
    /// The aircraft's specific force along an axis (deviation from level flight).
    Force(usize),
}

impl OmctTest {
    /// The name used on the command line and in reports (`roll`, `pitch-surge`, ...).
    pub fn name(self) -> &'static str {
        match self {
            Self::Roll => "roll",
            Self::Pitch => "pitch",
            Self::Yaw => "yaw",
            Self::Surge => "surge",
            Self::Sway => "sway",
            Self::Heave => "heave",
            Self::PitchSurge => "pitch-surge",
            Self::RollSway => "roll-sway",
            Self::SurgePitch => "surge-pitch",
            Self::SwayRoll => "sway-roll",
        }
    }

    /// Parses [`Self::name`]; `all` and `direct` (the first six) as lists.
    pub fn parse_list(text: &str) -> Result<Vec<Self>, String> {
        let mut out = Vec::new();
        for name in text.split(',').map(str::trim) {
            match name {
                "all" => out.extend(TESTS),
                "direct" => out.extend(&TESTS[..6]),
                n => out.push(TESTS.into_iter().find(|t| t.name() == n).ok_or_else(|| {
                    format!(
                        "`{n}` is not an OMCT test ({}, all, direct)",
                        TESTS.map(|t| t.name()).join(", ")
                    )
                })?),
            }
        }
        Ok(out)
    }

    fn drive(self) -> Drive {
        match self {
            Self::Roll | Self::RollSway => Drive::Rotation(0),
            Self::Pitch | Self::PitchSurge => Drive::Rotation(1),
            Self::Yaw => Drive::Rotation(2),
            Self::Surge | Self::SurgePitch => Drive::Force(0),
            Self::Sway | Self::SwayRoll => Drive::Force(1),
            Self::Heave => Drive::Force(2),
        }
    }

    /// The input the gain is relative to.
    pub fn input(self) -> Input {
        match self {
            Self::Roll => Input::Rate(0),
            Self::Pitch => Input::Rate(1),
            Self::Yaw => Input::Rate(2),
            Self::Surge | Self::SurgePitch => Input::Force(0),
            Self::Sway | Self::SwayRoll => Input::Force(1),
            Self::Heave => Input::Force(2),
            Self::PitchSurge => Input::Angle(1),
            Self::RollSway => Input::Angle(0),
        }
    }

    /// The delivered quantity.
    pub fn output(self) -> Output {
        match self {
            Self::Roll => Output::Rate(0),
            Self::Pitch => Output::Rate(1),
            Self::Yaw => Output::Rate(2),
            Self::Surge | Self::PitchSurge => Output::Force(0),
            Self::Sway | Self::RollSway => Output::Force(1),
            Self::Heave => Output::Force(2),
            Self::SurgePitch => Output::Angle(1),
            Self::SwayRoll => Output::Angle(0),
        }
    }

    /// The gain's unit.
    pub fn gain_unit(self) -> &'static str {
        match (self.input(), self.output()) {
            (Input::Angle(_), Output::Force(_)) => "m/s^2 per rad",
            (Input::Force(_), Output::Angle(_)) => "rad per m/s^2",
            _ => "-",
        }
    }

    /// The input's amplitude at `w`: rad/s for a rotation, m/s^2 for a specific force.
    pub fn amplitude(self, w: f64) -> f64 {
        match self.drive() {
            Drive::Rotation(_) => rate_amplitude(w),
            Drive::Force(_) => SPECIFIC_FORCE_AMPLITUDE,
        }
    }

    /// The test's input signal at `t_s` (FLU): the aircraft's rate, attitude or specific-force
    /// deviation the gain is relative to. A rotation's rate is `B sin(w t)` and its angle
    /// `-(B / w) cos(w t)`, centred on level (the washout starts in the steady state of the
    /// first sample, so the initial angle is no step).
    pub fn input_at(self, w: f64, t_s: f64) -> f64 {
        let a = self.amplitude(w);
        match self.input() {
            Input::Rate(_) | Input::Force(_) => a * (w * t_s).sin(),
            Input::Angle(_) => -a / w * (w * t_s).cos(),
        }
    }

    /// The aircraft state at `t_s` for the test at `w`, in the flight model's terms (FRD).
    pub fn aircraft_state(self, w: f64, t_s: f64) -> AircraftState {
        let a = self.amplitude(w);
        let (s, c) = (w * t_s).sin_cos();
        let level = AircraftState {
            t_s,
            specific_force_frd_m_s2: [0.0, 0.0, -G],
            omega_frd_rad_s: [0.0; 3],
            attitude_rad: [0.0; 3],
        };
        match self.drive() {
            Drive::Rotation(axis) => {
                // FLU rate and angle; FRD flips y and z.
                let rate = a * s;
                let angle = -a / w * c;
                let flip = if axis == 0 { 1.0 } else { -1.0 };
                let mut st = level;
                st.omega_frd_rad_s[axis] = flip * rate;
                st.attitude_rad[axis] = flip * angle;
                let [phi, theta, _] = st.attitude_rad;
                st.specific_force_frd_m_s2 = [
                    G * theta.sin(),
                    -G * phi.sin() * theta.cos(),
                    -G * phi.cos() * theta.cos(),
                ];
                st
            }
            Drive::Force(axis) => {
                let dev = a * s;
                let mut st = level;
                match axis {
                    0 => st.specific_force_frd_m_s2[0] = dev,
                    1 => st.specific_force_frd_m_s2[1] = -dev,
                    _ => st.specific_force_frd_m_s2[2] = -(G + dev),
                }
                st
            }
        }
    }
}

/// One test at one frequency: the estimated response.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OmctPoint {
    /// The test.
    pub test: OmctTest,
    /// The frequency (rad/s).
    pub omega_rad_s: f64,
    /// The input amplitude (rad/s or m/s^2).
    pub amplitude: f64,
    /// |output / input| (see [`OmctTest::gain_unit`]).
    pub gain: f64,
    /// arg(output / input) (deg), in (-180, 180].
    pub phase_deg: f64,
    /// The fit's residual: RMS of what the sinusoid at w does not explain, over the fitted
    /// sinusoid's RMS (0: a pure sinusoid; large: a distorted response).
    pub residual: f64,
}
