//! Building a [`Platform`] from URDF text.
//!
//! The tree (base, guideways, sliders on prismatic joints, links on the joints that let them
//! swing, the cockpit) is parsed with urdf-rs, the same parser the rapier plant uses. The six
//! link-to-cockpit ball joints cannot be expressed in URDF; they are declared in `<loop_closure>`
//! elements, which standard URDF tools skip:
//!
//! ```xml
//! <loop_closure name="ball_1" type="spherical">
//!   <parent link="link_1" xyz="1.2 0 0"/>   <!-- the joint centre in the link frame -->
//!   <child link="cockpit" xyz="0 0.6 -0.3"/> <!-- the same point in the cockpit frame -->
//! </loop_closure>
//! ```
//!
//! Everything the kinematics needs is derived from the assembled home (all joint coordinates
//! zero), and the loader checks that the URDF really is assembled there. Before that, every
//! number of every link and joint is checked to be finite and physically plausible, and the
//! closures to be six distinct ones (`urdf_checks`).

use std::collections::HashMap;
use std::path::PathBuf;

use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};

use super::urdf_slider::{build_slider, Shared, SliderContext};
use super::{Cockpit, Link, Platform, Slider, AXES};
use crate::platform::PlatformSettings;
use crate::pose::Pose;

/// How far an assembled joint may be from closing at home before the file is rejected (m).
pub(super) const ASSEMBLY_TOLERANCE_M: f64 = 1e-6;

/// Errors from loading the platform model.
#[derive(Debug, thiserror::Error)]
pub enum UrdfError {
    /// The file could not be read.
    #[error("cannot read URDF file {path}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// urdf-rs or the XML parser rejected the file.
    #[error("URDF file {file} is malformed: {message}")]
    Malformed {
        /// The file.
        file: String,
        /// What the parser said.
        message: String,
    },
    /// The file parses but does not describe an SP-120-like platform.
    #[error("URDF file {file}: {element}: {message}")]
    Model {
        /// The file.
        file: String,
        /// The URDF element (link, joint or loop closure) at fault.
        element: String,
        /// What is wrong.
        message: String,
    },
    /// A `[platform]` setting does not fit this platform.
    #[error("URDF file {file}: {setting}")]
    Setting {
        /// The file.
        file: String,
        /// The setting and why.
        setting: crate::settings::InvalidSetting,
    },
}

pub(super) struct Ctx<'a> {
    file: &'a str,
}

impl Ctx<'_> {
    pub(super) fn err(&self, element: impl Into<String>, message: impl Into<String>) -> UrdfError {
        UrdfError::Model {
            file: self.file.to_string(),
            element: element.into(),
            message: message.into(),
        }
    }
}

/// A declared loop closure.
pub(super) struct Closure {
    pub(super) name: String,
    pub(super) parent_link: String,
    pub(super) parent_xyz: Vector3<f64>,
    pub(super) child_link: String,
    pub(super) child_xyz: Vector3<f64>,
}

pub(super) fn build(
    text: &str,
    file: &str,
    settings: &PlatformSettings,
) -> Result<Platform, UrdfError> {
    let ctx = Ctx { file };
    let depth = super::nesting::depth(text);
    if depth > super::nesting::MAX_DEPTH {
        return Err(UrdfError::Malformed {
            file: file.to_string(),
            message: format!(
                "elements nested {depth} deep, more than {} (a URDF nests about 5): refused \
                 before parsing",
                super::nesting::MAX_DEPTH
            ),
        });
    }
    let robot = urdf_rs::read_from_string(text).map_err(|e| UrdfError::Malformed {
        file: file.to_string(),
        message: e.to_string(),
    })?;
    // Every number finite and plausible, and the six closures distinct, before any is used.
    super::urdf_checks::check_robot(&robot, &ctx)?;
    let closures = parse_closures(text, &ctx)?;
    super::urdf_checks::check_closures(&closures, &ctx)?;
    let tree = Tree::new(&robot, &ctx)?;

    // Sliders: the prismatic joints, numbered by the trailing number of their child link.
    let mut prismatic: Vec<&urdf_rs::Joint> = robot
        .joints
        .iter()
        .filter(|j| j.joint_type == urdf_rs::JointType::Prismatic)
        .collect();
    if prismatic.len() != AXES {
        return Err(ctx.err(
            "robot",
            format!(
                "needs {AXES} prismatic slider joints, found {}",
                prismatic.len()
            ),
        ));
    }
    prismatic.sort_by_key(|j| trailing_number(&j.child.link));

    let cockpit_name = match closures.first() {
        Some(c) => c.child_link.clone(),
        None => {
            return Err(ctx.err(
                "robot",
                "no <loop_closure> elements declare the ball joints",
            ))
        }
    };
    let cockpit_pose = tree.home_pose(&cockpit_name, &ctx)?;

    let mut sliders: Vec<Slider> = Vec::with_capacity(AXES);
    let around = SliderContext {
        robot: &robot,
        tree: &tree,
        closures: &closures,
        cockpit_name: &cockpit_name,
        cockpit_pose: &cockpit_pose,
        ctx: &ctx,
    };
    let mut shared = Shared::default();
    for joint in &prismatic {
        sliders.push(build_slider(joint, &around, &mut shared)?);
    }
    let Shared {
        guideways,
        upper_joints,
    } = shared;
    let sliders: [Slider; AXES] = sliders
        .try_into()
        .map_err(|_| ctx.err("robot", "slider count changed while loading"))?;

    let cockpit = build_cockpit(&robot, &cockpit_name, &cockpit_pose, &ctx)?;
    let gap_pairs = gap_pairs(&sliders, guideways.len());
    // A margin that covers a whole link turns the interference checks off without a word.
    let shortest = sliders
        .iter()
        .map(|s| s.link.length_m)
        .fold(f64::INFINITY, f64::min);
    if 2.0 * settings.link_joint_margin_m >= shortest {
        return Err(UrdfError::Setting {
            file: file.to_string(),
            setting: crate::settings::invalid(
                "platform.link_joint_margin_m",
                &format!(
                    "{} m at each end leaves nothing of the shortest link ({shortest} m) to check for interference: must be below half of it",
                    settings.link_joint_margin_m
                ),
            ),
        });
    }
    Ok(Platform {
        guideways,
        sliders,
        upper_joints_cockpit: upper_joints,
        cockpit,
        gravity_base: Vector3::from(settings.gravity_base_m_s2),
        min_slider_gap_m: settings.min_slider_gap_m,
        gap_pairs,
        link_joint_margin_m: settings.link_joint_margin_m,
        urdf: super::Urdf {
            text: text.into(),
            source: file.to_string(),
            robot: std::sync::Arc::new(robot),
        },
    })
}

pub(super) fn build_link(
    robot: &urdf_rs::Robot,
    name: &str,
    length_m: f64,
    ctx: &Ctx,
) -> Result<Link, UrdfError> {
    let link = find_link(robot, name, ctx)?;
    let inertial = &link.inertial;
    let com = vec3(&inertial.origin.xyz);
    // The link frame's x axis runs along the link, so the mass centre sits on it.
    if com.y.abs() > 1e-9 || com.z.abs() > 1e-9 {
        return Err(ctx.err(
            format!("link {name}"),
            "the link's mass centre must lie on its x axis (the line between its joints)",
        ));
    }
    let inertia = inertia_in_link(inertial);
    let radius_m = link
        .collision
        .iter()
        .filter_map(|c| match c.geometry {
            urdf_rs::Geometry::Cylinder { radius, .. }
            | urdf_rs::Geometry::Capsule { radius, .. } => Some(radius),
            _ => None,
        })
        .fold(0.0, f64::max);
    Ok(Link {
        name: name.to_string(),
        length_m,
        mass_kg: inertial.mass.value,
        com_fraction: com.x / length_m,
        inertia_transverse_kg_m2: 0.5 * (inertia[(1, 1)] + inertia[(2, 2)]),
        radius_m,
    })
}

fn build_cockpit(
    robot: &urdf_rs::Robot,
    name: &str,
    pose: &Isometry3<f64>,
    ctx: &Ctx,
) -> Result<Cockpit, UrdfError> {
    let link = find_link(robot, name, ctx)?;
    let inertial = &link.inertial;
    if vec3(&inertial.origin.xyz).norm() > 1e-9 {
        return Err(ctx.err(
            format!("link {name}"),
            "the cockpit frame G must have its origin at the mass centre (inertial origin 0 0 0)",
        ));
    }
    if !(inertial.mass.value > 0.0) {
        return Err(ctx.err(format!("link {name}"), "the cockpit needs a positive mass"));
    }
    let home = Pose::from_isometry(pose).ok_or_else(|| {
        ctx.err(
            format!("link {name}"),
            "home attitude is at the Euler singularity",
        )
    })?;
    Ok(Cockpit {
        name: name.to_string(),
        mass_kg: inertial.mass.value,
        inertia_cockpit: inertia_in_link(inertial),
        home,
    })
}

fn gap_pairs(sliders: &[Slider; AXES], guideways: usize) -> Vec<(usize, usize)> {
    let mut pairs = Vec::new();
    for k in 0..guideways {
        let mut on: Vec<usize> = (0..AXES).filter(|&i| sliders[i].guideway == k).collect();
        on.sort_by(|&a, &b| sliders[a].home_m.total_cmp(&sliders[b].home_m));
        pairs.extend(on.windows(2).map(|w| (w[0], w[1])));
    }
    pairs
}

/// The inertia tensor about the mass centre, in the link frame.
fn inertia_in_link(inertial: &urdf_rs::Inertial) -> Matrix3<f64> {
    let i = &inertial.inertia;
    let local = Matrix3::new(
        i.ixx, i.ixy, i.ixz, //
        i.ixy, i.iyy, i.iyz, //
        i.ixz, i.iyz, i.izz,
    );
    let r = pose_of(&inertial.origin).rotation.to_rotation_matrix();
    r.matrix() * local * r.matrix().transpose()
}

fn find_link<'a>(
    robot: &'a urdf_rs::Robot,
    name: &str,
    ctx: &Ctx,
) -> Result<&'a urdf_rs::Link, UrdfError> {
    robot
        .links
        .iter()
        .find(|l| l.name == name)
        .ok_or_else(|| ctx.err(format!("link {name}"), "is referenced but not defined"))
}

pub(super) fn vec3(v: &urdf_rs::Vec3) -> Vector3<f64> {
    Vector3::new(v[0], v[1], v[2])
}

/// A URDF origin as an isometry (rpy is fixed-axis roll, pitch, yaw: R = Rz Ry Rx).
pub(super) fn pose_of(p: &urdf_rs::Pose) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::from(vec3(&p.xyz)),
        UnitQuaternion::from_euler_angles(p.rpy[0], p.rpy[1], p.rpy[2]),
    )
}

fn trailing_number(name: &str) -> u64 {
    let digits: String = name
        .chars()
        .rev()
        .take_while(|c| c.is_ascii_digit())
        .collect::<Vec<_>>()
        .into_iter()
        .rev()
        .collect();
    digits.parse().unwrap_or(u64::MAX)
}

/// The kinematic tree at zero joint coordinates.
pub(super) struct Tree<'a> {
    parent_joint: HashMap<&'a str, &'a urdf_rs::Joint>,
}

impl<'a> Tree<'a> {
    fn new(robot: &'a urdf_rs::Robot, ctx: &Ctx) -> Result<Self, UrdfError> {
        let mut parent_joint = HashMap::new();
        for j in &robot.joints {
            if parent_joint.insert(j.child.link.as_str(), j).is_some() {
                return Err(ctx.err(
                    format!("link {}", j.child.link),
                    "has two parent joints (close loops with <loop_closure> instead)",
                ));
            }
            for l in [&j.parent.link, &j.child.link] {
                find_link(robot, l, ctx)?;
            }
        }
        Ok(Self { parent_joint })
    }

    pub(super) fn home_pose(&self, link: &str, ctx: &Ctx) -> Result<Isometry3<f64>, UrdfError> {
        let mut pose = Isometry3::identity();
        let mut current = link;
        let mut depth = 0;
        while let Some(j) = self.parent_joint.get(current) {
            pose = pose_of(&j.origin) * pose;
            current = j.parent.link.as_str();
            depth += 1;
            if depth > 1000 {
                return Err(ctx.err(format!("link {link}"), "the joint tree has a cycle"));
            }
        }
        Ok(pose)
    }

    pub(super) fn has_ancestor(&self, link: &str, ancestor: &str) -> bool {
        let mut current = link;
        for _ in 0..1000 {
            if current == ancestor {
                return true;
            }
            match self.parent_joint.get(current) {
                Some(j) => current = j.parent.link.as_str(),
                None => return false,
            }
        }
        false
    }

    /// The joints between a slider and its link must only rotate, about one centre.
    pub(super) fn check_swing_chain(
        &self,
        link: &str,
        slider: &str,
        ctx: &Ctx,
    ) -> Result<(), UrdfError> {
        let mut current = link;
        while current != slider {
            let Some(j) = self.parent_joint.get(current) else {
                break;
            };
            use urdf_rs::JointType::*;
            if !matches!(j.joint_type, Revolute | Continuous | Spherical) {
                return Err(ctx.err(
                    format!("joint {}", j.name),
                    "joints between a slider and its link must be revolute, continuous or spherical",
                ));
            }
            if j.parent.link != slider && vec3(&j.origin.xyz).norm() > 1e-12 {
                return Err(ctx.err(
                    format!("joint {}", j.name),
                    "the joints of a universal joint must share one centre (origin xyz 0 0 0)",
                ));
            }
            current = j.parent.link.as_str();
        }
        Ok(())
    }

    /// Mass of the slider and of the joint parts between it and the link (excluded).
    pub(super) fn chain_mass(&self, robot: &urdf_rs::Robot, slider: &str, link: &str) -> f64 {
        let mass = |name: &str| {
            robot
                .links
                .iter()
                .find(|l| l.name == name)
                .map_or(0.0, |l| l.inertial.mass.value)
        };
        let mut total = mass(slider);
        let mut current = link;
        while let Some(j) = self.parent_joint.get(current) {
            if j.parent.link == slider {
                break;
            }
            total += mass(&j.parent.link);
            current = j.parent.link.as_str();
        }
        total
    }
}

fn parse_closures(text: &str, ctx: &Ctx) -> Result<Vec<Closure>, UrdfError> {
    let doc = roxmltree::Document::parse(text).map_err(|e| UrdfError::Malformed {
        file: ctx.file.to_string(),
        message: e.to_string(),
    })?;
    let mut out = Vec::new();
    for node in doc
        .root_element()
        .children()
        .filter(|n| n.has_tag_name("loop_closure"))
    {
        let name = node.attribute("name").unwrap_or("(unnamed)").to_string();
        let el = format!("loop_closure {name}");
        if node.attribute("type") != Some("spherical") {
            return Err(ctx.err(&el, "only type=\"spherical\" (ball joints) is supported"));
        }
        let end = |tag: &str| -> Result<(String, Vector3<f64>), UrdfError> {
            let n = node
                .children()
                .find(|c| c.has_tag_name(tag))
                .ok_or_else(|| ctx.err(&el, format!("needs a <{tag} link=.. xyz=..> element")))?;
            let link = n
                .attribute("link")
                .ok_or_else(|| ctx.err(&el, format!("<{tag}> needs a link attribute")))?;
            let xyz = n.attribute("xyz").unwrap_or("0 0 0");
            let v: Vec<f64> = xyz
                .split_whitespace()
                .map(|s| s.parse::<f64>())
                .collect::<Result<_, _>>()
                .map_err(|_| ctx.err(&el, format!("<{tag}> xyz=\"{xyz}\" is not three numbers")))?;
            if v.len() != 3 || v.iter().any(|x| !x.is_finite()) {
                return Err(ctx.err(&el, format!("<{tag}> xyz=\"{xyz}\" is not three numbers")));
            }
            Ok((link.to_string(), Vector3::new(v[0], v[1], v[2])))
        };
        let (parent_link, parent_xyz) = end("parent")?;
        let (child_link, child_xyz) = end("child")?;
        out.push(Closure {
            name,
            parent_link,
            parent_xyz,
            child_link,
            child_xyz,
        });
    }
    Ok(out)
}
