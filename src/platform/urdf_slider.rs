//! One slider of the URDF: its rail on a guideway, the loop closure that hangs from it, and
//! the branch and assembly mode its home pose puts it in.

use nalgebra::{Isometry3, Point3, Vector3};

use super::urdf::{build_link, pose_of, vec3, Closure, Ctx, Tree, UrdfError, ASSEMBLY_TOLERANCE_M};
use super::{Guideway, Slider};

/// What every slider is read against.
pub(super) struct SliderContext<'a> {
    pub(super) robot: &'a urdf_rs::Robot,
    pub(super) tree: &'a Tree<'a>,
    pub(super) closures: &'a [Closure],
    pub(super) cockpit_name: &'a str,
    pub(super) cockpit_pose: &'a Isometry3<f64>,
    pub(super) ctx: &'a Ctx<'a>,
}

/// What the sliders read so far share, each listed once: the guideways and the upper joints.
#[derive(Default)]
pub(super) struct Shared {
    pub(super) guideways: Vec<Guideway>,
    pub(super) upper_joints: Vec<Point3<f64>>,
}

impl Shared {
    /// The index of the guideway `name` at `pose`, listed if new.
    fn guideway(&mut self, name: &str, pose: &Isometry3<f64>) -> usize {
        if let Some(k) = self.guideways.iter().position(|g| g.name == name) {
            return k;
        }
        self.guideways.push(Guideway {
            name: name.to_string(),
            origin_base: Point3::from(pose.translation.vector),
            rotation_base: pose.rotation.to_rotation_matrix(),
        });
        self.guideways.len() - 1
    }

    /// The index of the upper joint at `q` (cockpit frame), listed if new.
    fn upper_joint(&mut self, q: Point3<f64>) -> usize {
        if let Some(k) = self.upper_joints.iter().position(|p| (p - q).norm() < 1e-9) {
            return k;
        }
        self.upper_joints.push(q);
        self.upper_joints.len() - 1
    }
}

/// The rail of `joint`: along its guideway link's +y axis, through the link's origin, with
/// limit switches and ratings. Its home position along the rail (m).
fn rail(joint: &urdf_rs::Joint, jname: &str, ctx: &Ctx) -> Result<f64, UrdfError> {
    let origin = pose_of(&joint.origin);
    let axis = origin.rotation * vec3(&joint.axis.xyz);
    if (axis.normalize() - Vector3::y()).norm() > 1e-9 {
        return Err(ctx.err(jname, "the rail axis must be the guideway link's +y axis"));
    }
    let t = origin.translation.vector;
    if t.x.abs() > 1e-12 || t.z.abs() > 1e-12 {
        return Err(ctx.err(jname, "the slider origin must lie on the guideway's y axis"));
    }
    let limit = &joint.limit;
    if !(limit.lower < limit.upper) || !limit.lower.is_finite() || !limit.upper.is_finite() {
        return Err(ctx.err(
            jname,
            "needs a <limit> with lower < upper (the limit switches)",
        ));
    }
    if !(limit.effort > 0.0) || !(limit.velocity > 0.0) {
        return Err(ctx.err(jname, "needs positive effort (N) and velocity (m/s) limits"));
    }
    Ok(t.y)
}

/// The loop closure whose link hangs from `slider_link`, ending on the cockpit through a
/// chain of swing joints.
fn closure_of<'c>(
    around: &SliderContext<'c>,
    slider_link: &str,
    jname: &str,
) -> Result<&'c Closure, UrdfError> {
    let (tree, ctx) = (around.tree, around.ctx);
    let closure = around
        .closures
        .iter()
        .find(|c| tree.has_ancestor(&c.parent_link, slider_link))
        .ok_or_else(|| ctx.err(jname, "no <loop_closure> link hangs from this slider"))?;
    if closure.child_link != around.cockpit_name {
        return Err(ctx.err(
            format!("loop_closure {}", closure.name),
            "all loop closures must end on the same cockpit link",
        ));
    }
    tree.check_swing_chain(&closure.parent_link, slider_link, ctx)?;
    Ok(closure)
}

/// Where the slider sits relative to its upper joint at home (the branch, +1 above) and the
/// side of the guideway's plane the upper joint is on (the assembly mode), both in the
/// guideway's frame.
fn modes(
    slider_y_m: f64,
    lower_joint_guideway: &Vector3<f64>,
    q_guideway: &Point3<f64>,
    cname: &str,
    ctx: &Ctx,
) -> Result<(f64, f64), UrdfError> {
    let branch = if slider_y_m + lower_joint_guideway.y > q_guideway.y {
        1.0
    } else {
        -1.0
    };
    let rise = q_guideway.z - lower_joint_guideway.z;
    if rise.abs() < ASSEMBLY_TOLERANCE_M {
        return Err(ctx.err(
            cname,
            "has its upper joint in its guideway's plane at home, so the assembly mode is undefined",
        ));
    }
    Ok((branch, rise.signum()))
}

/// The slider of the prismatic `joint`, its guideway and upper joint listed in `shared`.
pub(super) fn build_slider(
    joint: &urdf_rs::Joint,
    around: &SliderContext,
    shared: &mut Shared,
) -> Result<Slider, UrdfError> {
    let (tree, ctx) = (around.tree, around.ctx);
    let jname = format!("joint {}", joint.name);
    let home_m = rail(joint, &jname, ctx)?;
    let guideway_name = &joint.parent.link;
    let gpose = tree.home_pose(guideway_name, ctx)?;
    let guideway = shared.guideway(guideway_name, &gpose);

    let slider_link = &joint.child.link;
    let closure = closure_of(around, slider_link, &jname)?;
    let cname = format!("loop_closure {}", closure.name);
    // Lower joint centre = the link frame's origin, measured in S_k and referred to p = 0.
    let link_pose = tree.home_pose(&closure.parent_link, ctx)?;
    let lower_at_home = gpose.inverse() * Point3::from(link_pose.translation.vector);
    let lower_joint_guideway = lower_at_home.coords - home_m * Vector3::y();
    let length_m = closure.parent_xyz.norm();
    if !(length_m > 0.0) {
        return Err(ctx.err(
            &cname,
            "the link's upper joint must be away from its lower joint",
        ));
    }
    // The home assembly must close.
    let end_base = link_pose * Point3::from(closure.parent_xyz);
    let q_base = around.cockpit_pose * Point3::from(closure.child_xyz);
    let gap = (end_base - q_base).norm();
    if gap > ASSEMBLY_TOLERANCE_M {
        return Err(ctx.err(
            &cname,
            format!("is not assembled at zero joint coordinates: the joint centres are {gap:.3e} m apart"),
        ));
    }
    let upper_joint = shared.upper_joint(Point3::from(closure.child_xyz));
    let (branch, assembly_side) = modes(
        home_m,
        &lower_joint_guideway,
        &(gpose.inverse() * q_base),
        &cname,
        ctx,
    )?;
    let limit = &joint.limit;
    Ok(Slider {
        name: slider_link.clone(),
        joint: joint.name.clone(),
        guideway,
        home_m,
        stroke_m: [home_m + limit.lower, home_m + limit.upper],
        effort_rating_n: limit.effort,
        velocity_rating_m_s: limit.velocity,
        lower_joint_guideway,
        upper_joint,
        branch,
        assembly_side,
        moving_mass_kg: tree.chain_mass(around.robot, slider_link, &closure.parent_link),
        link: build_link(around.robot, &closure.parent_link, length_m, ctx)?,
    })
}
