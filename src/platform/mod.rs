//! The SP-120 platform: guideways, sliders, links, upper ball joints and the cockpit.
//!
//! A [`Platform`] is built once from `urdf/sp120.urdf` (geometry, inertia, stroke and effort
//! limits, the declared loop closures) and the `[platform]` section of the config (what URDF
//! cannot hold). Everything downstream (kinematics, loads, the simulated plants) reads this one
//! model, so no dimension is repeated in code.
//!
//! Frames: the base frame O has its origin at the base centre and z up. Guideway k has a frame
//! S_k with origin `c_k`, x radially out, y along the rail and z up; slider i's position `p_i`
//! is its coordinate along y_k. The cockpit frame G has its origin at the cockpit's mass centre.

mod nesting;
mod urdf;
mod urdf_checks;
mod urdf_slider;

use serde::Deserialize;

use crate::settings::{invalid, positive, InvalidSetting};
use nalgebra::{Matrix3, Point3, Rotation3, Vector3};

pub use urdf::UrdfError;

use crate::pose::Pose;

/// Platform-level settings that the URDF cannot hold.
#[derive(Debug, Clone, Deserialize, serde::Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PlatformSettings {
    /// Gravity in the base frame (m/s^2).
    pub gravity_base_m_s2: [f64; 3],
    /// Smallest allowed distance between the two sliders of one guideway (m).
    pub min_slider_gap_m: f64,
    /// The length of each link next to each of its joints that interference checks leave out (m).
    pub link_joint_margin_m: f64,
}

impl PlatformSettings {
    /// Range checks, naming the dotted key of the first bad value.
    pub fn validate(&self) -> Result<(), InvalidSetting> {
        if self.gravity_base_m_s2.iter().any(|g| !g.is_finite()) {
            return Err(invalid("platform.gravity_base_m_s2", "must be finite"));
        }
        positive("platform.min_slider_gap_m", self.min_slider_gap_m, true)?;
        positive(
            "platform.link_joint_margin_m",
            self.link_joint_margin_m,
            true,
        )
    }
}

/// The number of sliders (actuated axes) of the SP-120.
pub const AXES: usize = 6;

/// One guideway (rail) fixed to the base.
#[derive(Debug, Clone, PartialEq)]
pub struct Guideway {
    /// The URDF link name of the guideway.
    pub name: String,
    /// Origin `c_k` of the guideway frame S_k in the base frame (m).
    pub origin_base: Point3<f64>,
    /// Rotation from S_k to the base frame: its columns are x_k, y_k (the rail) and z_k.
    pub rotation_base: Rotation3<f64>,
}

/// One slider with the link that it carries.
#[derive(Debug, Clone, PartialEq)]
pub struct Slider {
    /// The URDF link name of the slider.
    pub name: String,
    /// The URDF prismatic joint that moves it.
    pub joint: String,
    /// Index of its guideway in [`Platform::guideways`].
    pub guideway: usize,
    /// Slider position `p_i` at the URDF's zero joint coordinate, the assembled home (m).
    pub home_m: f64,
    /// Limit-switch positions `[lower, upper]` of `p_i` (m).
    pub stroke_m: [f64; 2],
    /// The mechanical force rating of the axis from the URDF `effort` (N).
    pub effort_rating_n: f64,
    /// The velocity rating of the axis from the URDF `velocity` (m/s).
    pub velocity_rating_m_s: f64,
    /// The lower (slider-side) joint centre in S_k when `p_i = 0` (m); the slider moves it along y_k.
    pub lower_joint_guideway: Vector3<f64>,
    /// Index of the upper ball joint in [`Platform::upper_joints_cockpit`] that its link ends at.
    pub upper_joint: usize,
    /// Inverse-kinematics branch: +1 when the slider sits at larger y_k than the upper joint.
    pub branch: f64,
    /// The assembly's side of the guideway: the sign of the upper joint's z_k relative to the
    /// lower joint at home. A pose with the joint on the other side is the mirrored assembly.
    pub assembly_side: f64,
    /// Mass moving with the slider along the rail: the slider plus the joint parts between it and
    /// the link (kg).
    pub moving_mass_kg: f64,
    /// The fixed-length link from the lower to the upper joint.
    pub link: Link,
}

/// A fixed-length link between a slider and an upper ball joint.
#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    /// The URDF link name.
    pub name: String,
    /// Distance between the joint centres (m).
    pub length_m: f64,
    /// Mass (kg).
    pub mass_kg: f64,
    /// Distance of the mass centre from the lower joint, along the link, as a fraction of the
    /// length (0.5 for a uniform rod).
    pub com_fraction: f64,
    /// Moment of inertia about an axis through the mass centre perpendicular to the link (kg m^2).
    pub inertia_transverse_kg_m2: f64,
    /// Radius of the link's collision cylinder (m); 0 when the URDF gives none.
    pub radius_m: f64,
}

/// The cockpit (upper platform with its occupant).
#[derive(Debug, Clone, PartialEq)]
pub struct Cockpit {
    /// The URDF link name.
    pub name: String,
    /// Mass (kg).
    pub mass_kg: f64,
    /// Inertia tensor about G in the cockpit frame (kg m^2).
    pub inertia_cockpit: Matrix3<f64>,
    /// The pose at which the URDF is assembled (all joint coordinates zero).
    pub home: Pose,
}

/// The whole platform model.
#[derive(Debug, Clone, PartialEq)]
pub struct Platform {
    /// The three guideways.
    pub guideways: Vec<Guideway>,
    /// The six sliders, in the paper's numbering (slider i is `sliders[i - 1]`).
    pub sliders: [Slider; AXES],
    /// The upper ball joints `q_k` in the cockpit frame G (m).
    pub upper_joints_cockpit: Vec<Point3<f64>>,
    /// The cockpit.
    pub cockpit: Cockpit,
    /// Gravity in the base frame (m/s^2).
    pub gravity_base: Vector3<f64>,
    /// Smallest allowed distance between neighbouring sliders of one guideway (m).
    pub min_slider_gap_m: f64,
    /// Pairs of slider indices `(lower, upper)` on one guideway, `lower` at smaller y_k, whose
    /// gap `p_upper - p_lower` must stay at least [`Platform::min_slider_gap_m`].
    pub gap_pairs: Vec<(usize, usize)>,
    /// The length of each link next to each of its joints that interference checks leave out
    /// (m): the joint hardware, where links meet by design.
    pub link_joint_margin_m: f64,
    /// The URDF the platform was loaded from, parsed once: the rapier plant builds its bodies
    /// from it and the recording draws its visuals.
    pub urdf: Urdf,
}

/// A platform's URDF: its text, where it came from and the parsed tree.
#[derive(Debug, Clone)]
pub struct Urdf {
    /// The text.
    pub text: std::sync::Arc<str>,
    /// Where it came from (a path, or the shipped file's name), for messages and recordings.
    pub source: String,
    /// The parsed tree.
    pub robot: std::sync::Arc<urdf_rs::Robot>,
}

impl PartialEq for Urdf {
    /// The tree is parsed from the text, so the text decides (urdf-rs trees are not comparable).
    fn eq(&self, other: &Self) -> bool {
        self.text == other.text && self.source == other.source
    }
}

impl Platform {
    /// Loads the platform from a URDF file and the platform settings.
    pub fn from_urdf_file(
        path: impl AsRef<std::path::Path>,
        settings: &PlatformSettings,
    ) -> Result<Self, UrdfError> {
        let path = path.as_ref();
        let text = crate::input::read_regular_to_string(path).map_err(|source| UrdfError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        urdf::build(&text, &path.display().to_string(), settings)
    }

    /// Loads the platform from URDF text; `name` is used in error messages.
    pub fn from_urdf_str(
        text: &str,
        name: &str,
        settings: &PlatformSettings,
    ) -> Result<Self, UrdfError> {
        urdf::build(text, name, settings)
    }

    /// The shipped platform, `urdf/sp120.urdf`, with the given settings.
    pub fn shipped(settings: &PlatformSettings) -> Result<Self, UrdfError> {
        urdf::build(SHIPPED_URDF, "urdf/sp120.urdf (built in)", settings)
    }

    /// The same platform with a point mass of `payload_kg` added to the cockpit at its mass
    /// centre G (the URDF cockpit link's inertial origin): the cockpit's mass grows, its mass
    /// centre and its inertia about G do not. What a simulated plant carries when the
    /// controller's model does not know of it (`[plant] payload_kg`).
    pub fn with_payload(&self, payload_kg: f64) -> Self {
        let mut p = self.clone();
        if payload_kg == 0.0 {
            return p;
        }
        p.cockpit.mass_kg += payload_kg;
        let mut robot = (*self.urdf.robot).clone();
        if let Some(link) = robot.links.iter_mut().find(|l| l.name == p.cockpit.name) {
            link.inertial.mass.value += payload_kg;
        }
        p.urdf.robot = std::sync::Arc::new(robot);
        p
    }

    /// The guideway frame of slider `i` (0-based).
    pub fn guideway_of(&self, i: usize) -> &Guideway {
        &self.guideways[self.sliders[i].guideway]
    }
}

/// The shipped URDF, compiled in so that the binary runs from anywhere.
pub const SHIPPED_URDF: &str = include_str!("../../urdf/sp120.urdf");

/// The path of the shipped URDF relative to the repository root.
pub const SHIPPED_URDF_PATH: &str = "urdf/sp120.urdf";
