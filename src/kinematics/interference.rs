//! Link-to-link interference for a pose, from the inverse kinematics alone: what the planner
//! checks before a motion is accepted (the rapier plant checks the simulated bodies during the
//! run).
//!
//! The inverse kinematics admits poses where two links pass through each other: each slider
//! position is solved for its own link. Each link here is a capsule of its collision cylinder's
//! radius around the segment between its joint centres, shortened at both ends by
//! [`Platform::link_joint_margin_m`] (links meet at the ball joints by design). A capsule
//! contains its cylinder, so the clearance reported is never more than the cylinders' own.

use nalgebra::{Point3, Vector3};

use super::{InverseSolution, KinematicsError};
use crate::platform::{Platform, AXES};

/// The smallest link-to-link clearance of a pose and the links it is between.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkClearance {
    /// Surface-to-surface distance (m); negative when the capsules overlap.
    pub distance_m: f64,
    /// The two links (0-based).
    pub links: (usize, usize),
}

/// Each link's trimmed axis segment in the base frame.
pub fn link_segments(
    platform: &Platform,
    ik: &InverseSolution,
) -> [(Point3<f64>, Point3<f64>); AXES] {
    std::array::from_fn(|i| {
        let s = &platform.sliders[i];
        let g = &platform.guideways[s.guideway];
        let lower = g.origin_base
            + g.rotation_base * (s.lower_joint_guideway + Vector3::y() * ik.sliders_m[i]);
        let upper = Point3::from(ik.pose.position_base + ik.upper_arm_base[i]);
        let d = upper - lower;
        let u = d / d.norm();
        let m = platform.link_joint_margin_m.min(0.5 * d.norm());
        (lower + u * m, upper - u * m)
    })
}

/// Refuses a pose whose links pass through each other.
pub fn check_links(platform: &Platform, ik: &InverseSolution) -> Result<(), KinematicsError> {
    let c = link_clearance(platform, ik);
    if c.distance_m < 0.0 {
        return Err(KinematicsError::LinksCross {
            first: c.links.0 + 1,
            second: c.links.1 + 1,
            clearance_m: c.distance_m,
        });
    }
    Ok(())
}

/// The smallest link-to-link clearance at the pose of `ik`.
pub fn link_clearance(platform: &Platform, ik: &InverseSolution) -> LinkClearance {
    let seg = link_segments(platform, ik);
    let mut best = LinkClearance {
        distance_m: f64::INFINITY,
        links: (0, 1),
    };
    for a in 0..AXES {
        for b in a + 1..AXES {
            let d = segment_distance(seg[a], seg[b])
                - platform.sliders[a].link.radius_m
                - platform.sliders[b].link.radius_m;
            if d < best.distance_m {
                best = LinkClearance {
                    distance_m: d,
                    links: (a, b),
                };
            }
        }
    }
    best
}

/// The distance between segments `p1 q1` and `p2 q2`: the closest points minimise
/// `|p1 + s d1 - p2 - t d2|` over `s, t` in `[0, 1]`, solved in closed form with the clamping
/// of each parameter in turn (the parallel case falls out with `s = 0`).
pub fn segment_distance(
    (p1, q1): (Point3<f64>, Point3<f64>),
    (p2, q2): (Point3<f64>, Point3<f64>),
) -> f64 {
    let (d1, d2, r) = (q1 - p1, q2 - p2, p1 - p2);
    let (a, e, f) = (d1.dot(&d1), d2.dot(&d2), d2.dot(&r));
    let eps = 1e-18;
    let (s, t) = if a <= eps && e <= eps {
        (0.0, 0.0)
    } else if a <= eps {
        (0.0, (f / e).clamp(0.0, 1.0))
    } else {
        let c = d1.dot(&r);
        if e <= eps {
            ((-c / a).clamp(0.0, 1.0), 0.0)
        } else {
            let b = d1.dot(&d2);
            let denom = a * e - b * b;
            let mut s = if denom > eps * a * e {
                ((b * f - c * e) / denom).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let mut t = (b * s + f) / e;
            if t < 0.0 {
                t = 0.0;
                s = (-c / a).clamp(0.0, 1.0);
            } else if t > 1.0 {
                t = 1.0;
                s = ((b - c) / a).clamp(0.0, 1.0);
            }
            (s, t)
        }
    };
    ((p1 + d1 * s) - (p2 + d2 * t)).norm()
}
