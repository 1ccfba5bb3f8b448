//! Building the rapier world of the SP-120 from its URDF.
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
//! - the swing chain of each slider (revolute, cross, revolute) depends on the [`Formulation`]:
//!   - `impulse`: one universal joint from slider to link, a generic joint locking the three
//!     translations and the twist about the link (frame x along the link at home). The cross's
//!     mass is added to the slider, whose moving mass the cross is part of;
//!   - `lumped`: the slider and its cross become a point mass at the link's lower joint centre,
//!     added to the link. A slider only translates, so its kinetic and potential energy are
//!     those of a point mass at that centre, which moves with it: the lumping is exact. The
//!     rail becomes two generic joints from the guideway to the link, one locking the two
//!     translations across the rail at the joint centre, one locking the twist about the link;
//!   - `multibody`: the tree as it is, in reduced coordinates;
//! - the rails' URDF travel limits are not made rapier joint limits: the plant stops the run at
//!   a limit switch (the stroke) before an end stop could act, and a limit row per rail would
//!   cost solver time in every substep of every run;
//! - no body collides with another, and no collider is put in the world: the collision shapes
//!   are kept beside it for the clearance check, so rapier's broad and narrow phases have
//!   nothing to do.
//!
//! rapier computes in `f32`; the plant converts at this boundary, so the rest of the crate sees
//! `f64` and nalgebra types.

use std::collections::{HashMap, HashSet};

use nalgebra::Vector3;
use rapier3d::math::{Pose, Rotation, Vector};
use rapier3d::parry::mass_properties::MassProperties;
use rapier3d::prelude::*;
use rapier3d_urdf::{UrdfLoaderOptions, UrdfRobot};

use super::settings::{Formulation, RapierPlantSettings};
use super::world::{vec3, BodyShape, Drive, Mechanism, Rail};
use crate::platform::{Platform, AXES};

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

/// A link's cylinder shortened by `margin` at each end (other shapes unchanged).
fn trimmed(shape: &SharedShape, margin: f32) -> SharedShape {
    match shape.as_cylinder() {
        Some(c) => SharedShape::cylinder((c.half_height - margin).max(1e-4), c.radius),
        None => shape.clone(),
    }
}

fn per_axis<T: Copy>(f: impl Fn(usize) -> Result<T, String>) -> Result<[T; AXES], String> {
    let v = (0..AXES).map(f).collect::<Result<Vec<_>, _>>()?;
    Ok(std::array::from_fn(|i| v[i]))
}

impl Mechanism {
    /// Builds the world from the platform's URDF, assembled at home.
    pub fn build(platform: &Platform, settings: &RapierPlantSettings) -> Result<Self, String> {
        let robot = &*platform.urdf.robot;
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
        let urdf = UrdfRobot::from_robot(robot, options, std::path::Path::new("."));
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
        let urdf_index: Vec<usize> = urdf.links.iter().map(|l| l.urdf_link_index).collect();
        let inertial = |k: usize| &robot.links[urdf_index[k]].inertial;
        let slider_idx = per_axis(|i| find(&platform.sliders[i].name))?;
        let link_idx = per_axis(|i| find(&platform.sliders[i].link.name))?;
        let cockpit_idx = find(&platform.cockpit.name)?;
        let rail_idx = per_axis(|i| {
            urdf.joints
                .iter()
                .find(|j| j.link2 == slider_idx[i])
                .map(|j| j.link1)
                .ok_or_else(|| format!("URDF link {} has no rail", platform.sliders[i].name))
        })?;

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

        let formulation = settings.formulation;
        let merge = formulation != Formulation::Multibody;
        let lump = formulation == Formulation::Lumped;
        let home_pose: Vec<Pose> = urdf.links.iter().map(|l| *l.body.position()).collect();
        let lower_home = per_axis(|i| Ok(home_pose[link_idx[i]].translation))?;
        // The slider with its cross as one rigid moving mass, in the slider frame.
        let moving_mass = |i: usize| {
            let mut props = mass_props(inertial(slider_idx[i]));
            for (&c, &owner) in &swing_owner {
                if owner == i {
                    let rel = home_pose[slider_idx[i]].inv_mul(&home_pose[c]);
                    props += mass_props(inertial(c)).transform_by(&rel);
                }
            }
            props
        };
        let mut handles: Vec<Option<RigidBodyHandle>> = vec![None; urdf.links.len()];
        let mut shapes: Vec<Vec<(Pose, SharedShape)>> = vec![Vec::new(); urdf.links.len()];
        for (k, link) in urdf.links.into_iter().enumerate() {
            if merge && swing_owner.contains_key(&k) || lump && slider_idx.contains(&k) {
                continue;
            }
            let mut body = link.body;
            if fixed.contains(&k) {
                body.set_body_type(RigidBodyType::Fixed, false);
            }
            if let Some(i) = slider_idx.iter().position(|&s| s == k) {
                if merge {
                    body.set_additional_mass_properties(moving_mass(i), false);
                }
            }
            if let Some(i) = link_idx.iter().position(|&l| l == k) {
                if lump {
                    let m = moving_mass(i).mass();
                    let at = home_pose[k].inverse_transform_point(lower_home[i]);
                    let props = mass_props(inertial(k)) + MassProperties::new(at, m, Vector::ZERO);
                    body.set_additional_mass_properties(props, false);
                }
            }
            let h = world.bodies.insert(body);
            for co in link.colliders {
                // Before insertion a collider's position is its pose relative to the body.
                shapes[k].push((*co.collider.position(), co.collider.shared_shape().clone()));
            }
            handles[k] = Some(h);
        }
        let handle = |k: usize| handles[k].ok_or_else(|| "a body was merged away".to_string());
        let links = per_axis(|i| handle(link_idx[i]))?;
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
            if merge && swing || lump && slider_idx.contains(&j.link2) {
                continue; // replaced below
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
            let mut joint = j.joint;
            joint.limit_axes = JointAxesMask::empty();
            match formulation {
                Formulation::Impulse | Formulation::Lumped => {
                    world.impulse_joints.insert(b1, b2, joint, false);
                }
                Formulation::Multibody => {
                    world
                        .multibody_joints
                        .insert(b1, b2, joint, false)
                        .ok_or_else(|| {
                            format!(
                                "URDF joint {}: rapier refused it as a multibody joint",
                                src.name
                            )
                        })?;
                }
            }
        }

        let cockpit_home = home_pose[cockpit_idx];
        let rails = std::array::from_fn(|i| {
            let g = platform.guideway_of(i);
            Rail {
                origin_base: g.origin_base.coords,
                axis_base: g.rotation_base * Vector3::y(),
            }
        });
        let mut ball_anchors = [(Vector::ZERO, Vector::ZERO); AXES];
        let mut lower_in_slider = [Vector::ZERO; AXES];
        let mut dir_in_link = [Vector::X; AXES];
        let mut drives = [Drive::default(); AXES];
        for (i, s) in platform.sliders.iter().enumerate() {
            let slider_home = home_pose[slider_idx[i]];
            let link_home = home_pose[link_idx[i]];
            let on_cockpit = vec3(&platform.upper_joints_cockpit[s.upper_joint].coords);
            let on_link =
                link_home.inverse_transform_point(cockpit_home.transform_point(on_cockpit));
            ball_anchors[i] = (on_link, on_cockpit);
            lower_in_slider[i] = slider_home.inverse_transform_point(lower_home[i]);
            dir_in_link[i] = on_link.normalize();
            let ball = SphericalJointBuilder::new()
                .local_anchor1(on_link)
                .local_anchor2(on_cockpit)
                .contacts_enabled(false);
            world.impulse_joints.insert(links[i], cockpit, ball, false);
            // Frame x along the link on both sides, so that a locked ANG_X is the twist.
            let along = Rotation::from_rotation_arc(Vector::X, dir_in_link[i]);
            let twist_link = Pose::from_parts(Vector::ZERO, along);
            let twist_lock = |other: Pose, mask: JointAxesMask| {
                GenericJointBuilder::new(mask)
                    .local_frame1(other.inv_mul(&link_home) * twist_link)
                    .local_frame2(twist_link)
                    .contacts_enabled(false)
            };
            match formulation {
                Formulation::Impulse => {
                    let slider = handle(slider_idx[i])?;
                    let universal =
                        twist_lock(slider_home, JointAxesMask::LIN_AXES | JointAxesMask::ANG_X);
                    world
                        .impulse_joints
                        .insert(slider, links[i], universal, false);
                    drives[i] = Drive {
                        body: slider,
                        point_local: Vector::ZERO,
                        offset_m: 0.0,
                    };
                }
                Formulation::Lumped => {
                    let guideway = handle(rail_idx[i])?;
                    let guideway_home = home_pose[rail_idx[i]];
                    // The rail frame: y along the rail, at the joint centre.
                    let g = platform.guideway_of(i);
                    let q = nalgebra::UnitQuaternion::from_rotation_matrix(&g.rotation_base);
                    let rail_frame = Pose::from_parts(
                        lower_home[i],
                        Rotation::from_xyzw(q.i as f32, q.j as f32, q.k as f32, q.w as f32),
                    );
                    let across =
                        GenericJointBuilder::new(JointAxesMask::LIN_X | JointAxesMask::LIN_Z)
                            .local_frame1(guideway_home.inv_mul(&rail_frame))
                            .local_frame2(link_home.inv_mul(&rail_frame))
                            .contacts_enabled(false);
                    world
                        .impulse_joints
                        .insert(guideway, links[i], across, false);
                    let twist = twist_lock(guideway_home, JointAxesMask::ANG_X);
                    world
                        .impulse_joints
                        .insert(guideway, links[i], twist, false);
                    let offset = slider_home.rotation * lower_in_slider[i];
                    drives[i] = Drive {
                        body: links[i],
                        point_local: link_home.inverse_transform_point(lower_home[i]),
                        offset_m: rails[i].axis_base.dot(&super::world::nvec(offset)),
                    };
                }
                Formulation::Multibody => {
                    drives[i] = Drive {
                        body: handle(slider_idx[i])?,
                        point_local: Vector::ZERO,
                        offset_m: 0.0,
                    };
                }
            }
        }

        let margin = platform.link_joint_margin_m as f32;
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
        let slider_home_rotation = per_axis(|i| Ok(home_pose[slider_idx[i]].rotation))?;
        let link_home_rotation = per_axis(|i| Ok(home_pose[link_idx[i]].rotation))?;
        Ok(Self {
            world,
            drives,
            links,
            cockpit,
            rails,
            ball_anchors,
            link_shapes,
            cockpit_shapes,
            lower_in_slider,
            dir_in_link,
            slider_home_rotation,
            link_home_rotation,
            formulation,
        })
    }
}
