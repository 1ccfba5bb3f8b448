//! The simulated mechanism (built in [`super::build`]) and its read-back: slider states, cockpit
//! pose, closure error, and placing the bodies at a pose.
//!
//! rapier computes in `f32`; the plant converts at this boundary, so the rest of the crate sees
//! `f64` and nalgebra types.

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};
use rapier3d::math::{Pose, Rotation, Vector};
use rapier3d::prelude::*;

use super::settings::Formulation;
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

/// Where a slider's drive force acts and its position is read: a point of a body.
#[derive(Debug, Clone, Copy)]
pub(super) struct Drive {
    /// The body the point belongs to: the slider, or the link the slider is lumped into.
    pub body: RigidBodyHandle,
    /// The point in the body frame.
    pub point_local: Vector,
    /// The point's rail coordinate when the slider is at 0 (m).
    pub offset_m: f64,
}

impl Default for Drive {
    fn default() -> Self {
        Self {
            body: RigidBodyHandle::invalid(),
            point_local: Vector::ZERO,
            offset_m: 0.0,
        }
    }
}

/// The simulated mechanism: the rapier world and the handles the plant needs.
pub(super) struct Mechanism {
    /// The rapier world.
    pub world: PhysicsWorld,
    /// The six slider drives.
    pub drives: [Drive; AXES],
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
    pub lower_in_slider: [Vector; AXES],
    /// Each link's direction (lower to upper joint) in its own frame.
    pub dir_in_link: [Vector; AXES],
    /// Each slider's frame orientation (fixed by its rail).
    pub slider_home_rotation: [Rotation; AXES],
    /// Each link's frame orientation at home.
    pub link_home_rotation: [Rotation; AXES],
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

impl Mechanism {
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
                    "the multibody formulation starts at the URDF's assembled home, but the plan starts {off:.3e} away from it (use formulation = \"lumped\" or \"impulse\")"
                ));
            }
            return Ok(());
        }
        let cockpit_pose = to_pose(&ik.pose.to_isometry());
        let bodies = &mut self.world.bodies;
        for i in 0..AXES {
            let rail = self.rails[i];
            let t = rail.origin_base + rail.axis_base * ik.sliders_m[i];
            let slider_pose = Pose::from_parts(vec3(&t), self.slider_home_rotation[i]);
            if self.formulation == Formulation::Impulse {
                bodies[self.drives[i].body].set_position(slider_pose, false);
            }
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
            .drives
            .iter()
            .map(|d| &d.body)
            .chain(&self.links)
            .chain([&self.cockpit])
        {
            let b = &mut bodies[*h];
            b.set_linvel(Vector::ZERO, false);
            b.set_angvel(Vector::ZERO, false);
        }
        Ok(())
    }

    /// The world position of slider `i`'s drive point.
    fn drive_point(&self, i: usize) -> Vector {
        let d = &self.drives[i];
        self.world.bodies[d.body]
            .position()
            .transform_point(d.point_local)
    }

    /// Slider `i`'s position along its rail (m).
    pub fn slider_position(&self, i: usize) -> f64 {
        let rail = self.rails[i];
        let t = nvec(self.drive_point(i));
        rail.axis_base.dot(&(t - rail.origin_base)) - self.drives[i].offset_m
    }

    /// Slider `i`'s velocity along its rail (m/s).
    pub fn slider_velocity(&self, i: usize) -> f64 {
        let body = &self.world.bodies[self.drives[i].body];
        let v = body.velocity_at_point(self.drive_point(i));
        self.rails[i].axis_base.dot(&nvec(v))
    }

    /// Replaces the external force on slider `i` by `force_n` along its rail.
    pub fn set_slider_force(&mut self, i: usize, force_n: f64) {
        let point = self.drive_point(i);
        let f = vec3(&(self.rails[i].axis_base * force_n));
        let body = &mut self.world.bodies[self.drives[i].body];
        body.reset_forces(false);
        body.reset_torques(false);
        body.add_force_at_point(f, point, false);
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
