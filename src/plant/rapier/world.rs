//! Building the rapier world of the SP-120 from its URDF, and reading it back.
//!
//! rapier3d-urdf turns `urdf/sp120.urdf` into bodies (masses, inertias and collision shapes from
//! the file) and joints (the rails, the revolute pairs of the universal joints). On top of the
//! tree this module adds what URDF cannot say:
//!
//! - the base and the guideways, welded to the root by fixed joints, become fixed bodies;
//! - the cockpit's `floating` joint is dropped: the cockpit is a free body held only by the
//!   six ball joints declared in `<loop_closure>` elements, added after loading. Their anchors
//!   come from the [`Platform`]: the cockpit-side point is `upper_joints_cockpit`, the link-side
//!   point is the same point expressed in the link frame at the assembled home;
//! - in the `impulse` formulation each slider's swing chain (revolute, cross, revolute) becomes
//!   one universal joint: a generic joint locking the three translations and the twist about the
//!   link (frame x along the link at home). The cross's mass and inertia are added to the slider,
//!   whose moving mass the cross is part of (the platform's `moving_mass_kg`). In the
//!   `multibody` formulation the tree is kept as it is, in reduced coordinates;
//! - no body collides with another: every collider has empty collision and solver groups. The
//!   shapes are used only for the clearance check.
//!
//! rapier computes in `f32`; the plant converts at this boundary, so the rest of the crate sees
//! `f64` and nalgebra types.

use std::collections::{HashMap, HashSet};

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};
use rapier3d::math::{Pose, Rotation, Vector};
use rapier3d::parry::mass_properties::MassProperties;
use rapier3d::prelude::*;
use rapier3d_urdf::{urdf_rs, UrdfLoaderOptions, UrdfRobot};

use super::settings::{Formulation, RapierPlantSettings};
use crate::kinematics::{InverseSolution, Pose as CockpitPose};
use crate::platform::{Platform, AXES};

/// One slider's rail in the base frame.
#[derive(Debug, Clone, Copy)]
pub(super) struct Rail {
    /// The guideway origin `c_k` (m).
    pub origin_base: Vector3<f64>,
    /// The rail direction `y_k`.
    pub axis_base: Vector3<f64>,
}

/// A collision shape fixed to a body, for the clearance check.
#[derive(Clone)]
pub(super) struct BodyShape {
    /// The body it moves with.
    pub body: RigidBodyHandle,
    /// The shape's pose in the body frame.
    pub local: Pose,
    /// The shape.
    pub shape: SharedShape,
}

/// The simulated mechanism: the rapier world and the handles the plant needs.
pub(super) struct Mechanism {
    /// The rapier world.
    pub world: PhysicsWorld,
    /// The six slider bodies.
    pub sliders: [RigidBodyHandle; AXES],
    /// The six link bodies.
    pub links: [RigidBodyHandle; AXES],
    /// The cockpit body (its frame is G).
    pub cockpit: RigidBodyHandle,
    /// The six rails.
    pub rails: [Rail; AXES],
    /// Each ball joint's anchor on its link and on the cockpit, in the body frames (m).
    pub ball_anchors: [(Vector, Vector); AXES],
    /// Each link's shapes, shortened at both ends by the clearance margin.
    pub link_shapes: [Vec<BodyShape>; AXES],
    /// The cockpit's shapes.
    pub cockpit_shapes: Vec<BodyShape>,
    /// Each link's lower joint centre in its slider's frame (m).
    lower_in_slider: [Vector; AXES],
    /// Each link's direction (lower to upper joint) in its own frame.
    dir_in_link: [Vector; AXES],
    /// Each link's frame orientation at home.
    link_home_rotation: [Rotation; AXES],
    /// The formulation the world was built with.
    pub formulation: Formulation,
}

/// The f32 rapier pose as an f64 nalgebra isometry.
pub(super) fn to_isometry(p: &Pose) -> Isometry3<f64> {
    let t = p.translation;
    let q = p.rotation;
    Isometry3::from_parts(
        Translation3::new(t.x as f64, t.y as f64, t.z as f64),
        UnitQuaternion::new_normalize(Quaternion::new(
            q.w as f64, q.x as f64, q.y as f64, q.z as f64,
        )),
    )
}

/// An f64 nalgebra isometry as an f32 rapier pose.
fn to_pose(iso: &Isometry3<f64>) -> Pose {
    let t = iso.translation.vector;
    let q = iso.rotation.quaternion();
    Pose::from_parts(
        vec3(&t),
        Rotation::from_xyzw(q.i as f32, q.j as f32, q.k as f32, q.w as f32).normalize(),
    )
}

/// An f64 nalgebra vector as an f32 rapier vector.
pub(super) fn vec3(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x as f32, v.y as f32, v.z as f32)
}

/// An f32 rapier vector as an f64 nalgebra vector.
pub(super) fn nvec(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x as f64, v.y as f64, v.z as f64)
}

fn mass_props(inertial: &urdf_rs::Inertial) -> MassProperties {
    let o = &inertial.origin.xyz;
    let i = &inertial.inertia;
    let m = rapier3d::math::Matrix::from_cols_array(&[
        i.ixx as f32,
        i.ixy as f32,
        i.ixz as f32,
        i.ixy as f32,
        i.iyy as f32,
        i.iyz as f32,
        i.ixz as f32,
        i.iyz as f32,
        i.izz as f32,
    ]);
    let com = Vector::new(o[0] as f32, o[1] as f32, o[2] as f32);
    let rot = urdf_rotation(&inertial.origin);
    // An inertial frame rotated against the link: rotate the tensor into the link frame.
    let r = rapier3d::math::Matrix::from_quat(rot);
    MassProperties::with_inertia_matrix(com, inertial.mass.value as f32, r * m * r.transpose())
}

fn urdf_rotation(p: &urdf_rs::Pose) -> Rotation {
    Rotation::from_euler(
        rapier3d::glamx::EulerRot::ZYX,
        p.rpy[2] as f32,
        p.rpy[1] as f32,
        p.rpy[0] as f32,
    )
}

impl Mechanism {
    /// Builds the world from the platform's URDF, assembled at home.
    pub fn build(platform: &Platform, settings: &RapierPlantSettings) -> Result<Self, String> {
        let robot = urdf_rs::read_from_string(&platform.urdf_text)
            .map_err(|e| format!("the URDF does not parse: {e}"))?;
        let none = InteractionGroups::none();
        let options = UrdfLoaderOptions {
            create_colliders_from_collision_shapes: true,
            create_colliders_from_visual_shapes: false,
            apply_imported_mass_props: true,
            enable_joint_collisions: false,
            make_roots_fixed: true,
            // Link indices must stay those of the URDF.
            squeeze_empty_fixed_links: false,
            rigid_body_blueprint: RigidBodyBuilder::dynamic().can_sleep(false),
            collider_blueprint: ColliderBuilder::default()
                .density(0.0)
                .collision_groups(none)
                .solver_groups(none),
            ..Default::default()
        };
        let urdf = UrdfRobot::from_robot(&robot, options, std::path::Path::new("."));
        let index: HashMap<&str, usize> = urdf
            .links
            .iter()
            .enumerate()
            .map(|(k, l)| (robot.links[l.urdf_link_index].name.as_str(), k))
            .collect();
        let find = |name: &str| {
            index
                .get(name)
                .copied()
                .ok_or_else(|| format!("URDF link {name} is missing"))
        };
        let slider_idx: [usize; AXES] = {
            let v = platform
                .sliders
                .iter()
                .map(|s| find(&s.name))
                .collect::<Result<Vec<_>, _>>()?;
            std::array::from_fn(|i| v[i])
        };
        let link_idx: [usize; AXES] = {
            let v = platform
                .sliders
                .iter()
                .map(|s| find(&s.link.name))
                .collect::<Result<Vec<_>, _>>()?;
            std::array::from_fn(|i| v[i])
        };
        let cockpit_idx = find(&platform.cockpit.name)?;

        // Links welded to a fixed link are fixed.
        let mut fixed: HashSet<usize> = urdf
            .links
            .iter()
            .enumerate()
            .filter(|(_, l)| l.body.body_type() == RigidBodyType::Fixed)
            .map(|(k, _)| k)
            .collect();
        loop {
            let before = fixed.len();
            for j in &urdf.joints {
                let src = &robot.joints[j.urdf_joint_index];
                if src.joint_type == urdf_rs::JointType::Fixed && fixed.contains(&j.link1) {
                    fixed.insert(j.link2);
                }
            }
            if fixed.len() == before {
                break;
            }
        }

        // The bodies between each slider and its link (the crosses).
        let mut swing_owner: HashMap<usize, usize> = HashMap::new();
        for i in 0..AXES {
            let mut cur = link_idx[i];
            while let Some(j) = urdf.joints.iter().find(|j| j.link2 == cur) {
                if j.link1 == slider_idx[i] {
                    break;
                }
                swing_owner.insert(j.link1, i);
                cur = j.link1;
            }
        }

        let mut world = PhysicsWorld::new();
        world.gravity = vec3(&platform.gravity_base);
        let ip = &mut world.integration_parameters;
        ip.dt = settings.step_s as f32;
        ip.num_solver_iterations = settings.solver_iterations;
        ip.num_internal_pgs_iterations = settings.internal_pgs_iterations;
        ip.num_internal_stabilization_iterations = settings.stabilization_iterations;
        ip.max_ccd_substeps = 0;

        let merge = settings.formulation == Formulation::Impulse;
        let home_pose: Vec<Pose> = urdf.links.iter().map(|l| *l.body.position()).collect();
        let mut handles: Vec<Option<RigidBodyHandle>> = vec![None; urdf.links.len()];
        let mut shapes: Vec<Vec<(Pose, SharedShape)>> = vec![Vec::new(); urdf.links.len()];
        for (k, link) in urdf.links.into_iter().enumerate() {
            if merge && swing_owner.contains_key(&k) {
                continue;
            }
            let mut body = link.body;
            if fixed.contains(&k) {
                body.set_body_type(RigidBodyType::Fixed, false);
            }
            if merge {
                if let Some(i) = slider_idx.iter().position(|&s| s == k) {
                    // The slider carries its cross: one rigid moving mass on the rail.
                    let mut props = mass_props(&robot.links[link.urdf_link_index].inertial);
                    for (&c, &owner) in &swing_owner {
                        if owner == i {
                            let rel = home_pose[k].inv_mul(&home_pose[c]);
                            let src = robot
                                .links
                                .iter()
                                .find(|l| index.get(l.name.as_str()) == Some(&c));
                            if let Some(l) = src {
                                props += mass_props(&l.inertial).transform_by(&rel);
                            }
                        }
                    }
                    body.set_additional_mass_properties(props, false);
                }
            }
            let h = world.bodies.insert(body);
            for co in link.colliders {
                // Before insertion a collider's position is its pose relative to the body.
                shapes[k].push((*co.collider.position(), co.collider.shared_shape().clone()));
                world
                    .colliders
                    .insert_with_parent(co.collider, h, &mut world.bodies);
            }
            handles[k] = Some(h);
        }
        let handle = |k: usize| handles[k].ok_or_else(|| "a body was merged away".to_string());

        let sliders: [RigidBodyHandle; AXES] = {
            let v = slider_idx
                .iter()
                .map(|&k| handle(k))
                .collect::<Result<Vec<_>, _>>()?;
            std::array::from_fn(|i| v[i])
        };
        let links: [RigidBodyHandle; AXES] = {
            let v = link_idx
                .iter()
                .map(|&k| handle(k))
                .collect::<Result<Vec<_>, _>>()?;
            std::array::from_fn(|i| v[i])
        };
        let cockpit = handle(cockpit_idx)?;

        for j in urdf.joints {
            let src = &robot.joints[j.urdf_joint_index];
            use urdf_rs::JointType as T;
            if src.joint_type == T::Floating {
                continue; // the cockpit is held by the ball joints alone
            }
            if fixed.contains(&j.link1) && fixed.contains(&j.link2) {
                continue;
            }
            let swing = swing_owner.contains_key(&j.link1)
                || swing_owner.contains_key(&j.link2)
                || (slider_idx.contains(&j.link1) && link_idx.contains(&j.link2));
            if merge && swing {
                continue; // replaced by the universal joint below
            }
            if !matches!(
                src.joint_type,
                T::Prismatic | T::Revolute | T::Continuous | T::Fixed
            ) {
                return Err(format!(
                    "URDF joint {}: type {:?} is not supported by the rapier plant",
                    src.name, src.joint_type
                ));
            }
            let (b1, b2) = (handle(j.link1)?, handle(j.link2)?);
            match settings.formulation {
                Formulation::Impulse => {
                    world.impulse_joints.insert(b1, b2, j.joint, false);
                }
                Formulation::Multibody => {
                    world
                        .multibody_joints
                        .insert(b1, b2, j.joint, false)
                        .ok_or_else(|| {
                            format!(
                                "URDF joint {}: rapier refused it as a multibody joint",
                                src.name
                            )
                        })?;
                }
            }
        }

        let mut lower_in_slider = [Vector::ZERO; AXES];
        let mut dir_in_link = [Vector::X; AXES];
        let mut link_home_rotation = [Rotation::IDENTITY; AXES];
        let mut ball_anchors = [(Vector::ZERO, Vector::ZERO); AXES];
        let cockpit_home = home_pose[cockpit_idx];
        for (i, s) in platform.sliders.iter().enumerate() {
            let slider_home = home_pose[slider_idx[i]];
            let link_home = home_pose[link_idx[i]];
            let on_cockpit = vec3(&platform.upper_joints_cockpit[s.upper_joint].coords);
            let on_link =
                link_home.inverse_transform_point(cockpit_home.transform_point(on_cockpit));
            ball_anchors[i] = (on_link, on_cockpit);
            lower_in_slider[i] = slider_home.inverse_transform_point(link_home.translation);
            dir_in_link[i] = on_link.normalize();
            link_home_rotation[i] = link_home.rotation;
            let ball = SphericalJointBuilder::new()
                .local_anchor1(on_link)
                .local_anchor2(on_cockpit)
                .contacts_enabled(false);
            world.impulse_joints.insert(links[i], cockpit, ball, false);
            if merge {
                // Frame x along the link on both sides, so that the locked ANG_X is the twist.
                let along = Rotation::from_rotation_arc(Vector::X, dir_in_link[i]);
                let frame2 = Pose::from_parts(Vector::ZERO, along);
                let frame1 = slider_home.inv_mul(&link_home) * frame2;
                let universal =
                    GenericJointBuilder::new(JointAxesMask::LIN_AXES | JointAxesMask::ANG_X)
                        .local_frame1(frame1)
                        .local_frame2(frame2)
                        .contacts_enabled(false);
                world
                    .impulse_joints
                    .insert(sliders[i], links[i], universal, false);
            }
        }

        let margin = settings.clearance_joint_margin_m as f32;
        let link_shapes: [Vec<BodyShape>; AXES] = std::array::from_fn(|i| {
            shapes[link_idx[i]]
                .iter()
                .map(|(local, shape)| BodyShape {
                    body: links[i],
                    local: *local,
                    shape: trimmed(shape, margin),
                })
                .collect()
        });
        let cockpit_shapes = shapes[cockpit_idx]
            .iter()
            .map(|(local, shape)| BodyShape {
                body: cockpit,
                local: *local,
                shape: shape.clone(),
            })
            .collect();
        let rails = std::array::from_fn(|i| {
            let g = platform.guideway_of(i);
            Rail {
                origin_base: g.origin_base.coords,
                axis_base: g.rotation_base * Vector3::y(),
            }
        });
        Ok(Self {
            world,
            sliders,
            links,
            cockpit,
            rails,
            ball_anchors,
            link_shapes,
            cockpit_shapes,
            lower_in_slider,
            dir_in_link,
            link_home_rotation,
            formulation: settings.formulation,
        })
    }

    /// Puts the mechanism at rest at the pose of `ik`: each slider on its rail, the cockpit at
    /// the pose, each link from its slider's joint centre to its ball joint, swung from its home
    /// direction by the shortest rotation (no twist about the link, so the universal joint holds).
    ///
    /// The multibody formulation's coordinates start at the assembled home, so it only accepts
    /// the home pose.
    pub fn place(&mut self, platform: &Platform, ik: &InverseSolution) -> Result<(), String> {
        if self.formulation == Formulation::Multibody {
            let home = platform.cockpit.home.to_array();
            let off = ik
                .pose
                .to_array()
                .iter()
                .zip(home)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            if off > 1e-9 {
                return Err(format!(
                    "the multibody formulation starts at the URDF's assembled home, but the plan starts {off:.3e} away from it (use formulation = \"impulse\")"
                ));
            }
            return Ok(());
        }
        let cockpit_pose = to_pose(&ik.pose.to_isometry());
        let bodies = &mut self.world.bodies;
        for i in 0..AXES {
            let rail = self.rails[i];
            let slider = &mut bodies[self.sliders[i]];
            let rot = *slider.rotation();
            let t = rail.origin_base + rail.axis_base * ik.sliders_m[i];
            let slider_pose = Pose::from_parts(vec3(&t), rot);
            slider.set_position(slider_pose, false);
            let lower = slider_pose.transform_point(self.lower_in_slider[i]);
            let upper = cockpit_pose.transform_point(self.ball_anchors[i].1);
            let d_home = self.link_home_rotation[i] * self.dir_in_link[i];
            let swing = Rotation::from_rotation_arc(d_home, (upper - lower).normalize());
            let link = &mut bodies[self.links[i]];
            link.set_position(
                Pose::from_parts(lower, (swing * self.link_home_rotation[i]).normalize()),
                false,
            );
        }
        bodies[self.cockpit].set_position(cockpit_pose, false);
        for h in self
            .sliders
            .iter()
            .chain(&self.links)
            .chain([&self.cockpit])
        {
            let b = &mut bodies[*h];
            b.set_linvel(Vector::ZERO, false);
            b.set_angvel(Vector::ZERO, false);
        }
        Ok(())
    }

    /// Slider `i`'s position along its rail (m).
    pub fn slider_position(&self, i: usize) -> f64 {
        let rail = self.rails[i];
        let t = nvec(self.world.bodies[self.sliders[i]].translation());
        rail.axis_base.dot(&(t - rail.origin_base))
    }

    /// Slider `i`'s velocity along its rail (m/s).
    pub fn slider_velocity(&self, i: usize) -> f64 {
        self.rails[i]
            .axis_base
            .dot(&nvec(self.world.bodies[self.sliders[i]].linvel()))
    }

    /// The simulated cockpit pose, or `None` at the Euler singularity.
    pub fn cockpit_pose(&self) -> Option<CockpitPose> {
        CockpitPose::from_isometry(&to_isometry(self.world.bodies[self.cockpit].position()))
    }

    /// The largest separation of a loop-closing ball joint (m).
    pub fn closure_error_m(&self) -> f64 {
        let cockpit = self.world.bodies[self.cockpit].position();
        (0..AXES)
            .map(|i| {
                let (a, b) = self.ball_anchors[i];
                let on_link = self.world.bodies[self.links[i]]
                    .position()
                    .transform_point(a);
                let on_cockpit = cockpit.transform_point(b);
                nvec(on_link - on_cockpit).norm()
            })
            .fold(0.0, f64::max)
    }

    /// The world pose of a body shape.
    pub fn shape_pose(&self, s: &BodyShape) -> Pose {
        *self.world.bodies[s.body].position() * s.local
    }
}

/// A link's cylinder shortened by `margin` at each end (other shapes unchanged).
fn trimmed(shape: &SharedShape, margin: f32) -> SharedShape {
    match shape.as_cylinder() {
        Some(c) => SharedShape::cylinder((c.half_height - margin).max(1e-4), c.radius),
        None => shape.clone(),
    }
}
