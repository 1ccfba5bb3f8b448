//! Interference: the smallest link-to-link and link-to-cockpit clearance, by parry3d distance
//! queries on the collision shapes of the URDF.
//!
//! Links meet each other and the cockpit at their ball joints by design (links 1 and 2 share one
//! ball), so each link's cylinder is shortened at both ends by
//! `platform.link_joint_margin_m` before it is measured; the rest of the link is what
//! can hit another link or the cockpit's underside.

use rapier3d::parry::query;

use super::world::{BodyShape, Mechanism};
use crate::platform::AXES;

/// The smallest clearance now and the pair it is between.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Clearance {
    /// The distance (m); 0 when shapes touch or overlap.
    pub distance_m: f64,
    /// What the closest pair is, for fault messages.
    pub pair: Pair,
}

/// Which two parts are closest.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Pair {
    /// Links `a` and `b` (0-based).
    Links(usize, usize),
    /// Link `a` (0-based) and the cockpit.
    LinkCockpit(usize),
}

impl std::fmt::Display for Pair {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Pair::Links(a, b) => write!(f, "links {} and {}", a + 1, b + 1),
            Pair::LinkCockpit(a) => write!(f, "link {} and the cockpit", a + 1),
        }
    }
}

fn distance(m: &Mechanism, a: &[BodyShape], b: &[BodyShape]) -> f64 {
    let mut best = f64::INFINITY;
    for sa in a {
        let pa = m.shape_pose(sa);
        for sb in b {
            let pb = m.shape_pose(sb);
            // Every pair here is convex-convex, which parry always supports.
            if let Ok(d) = query::distance(&pa, &*sa.shape, &pb, &*sb.shape) {
                best = best.min(d.distance as f64);
            }
        }
    }
    best
}

/// The smallest clearance of the mechanism in its current state.
pub(super) fn min_clearance(m: &Mechanism) -> Clearance {
    let mut out = Clearance {
        distance_m: f64::INFINITY,
        pair: Pair::Links(0, 1),
    };
    for a in 0..AXES {
        for b in a + 1..AXES {
            let d = distance(m, &m.link_shapes[a], &m.link_shapes[b]);
            if d < out.distance_m {
                out = Clearance {
                    distance_m: d,
                    pair: Pair::Links(a, b),
                };
            }
        }
        let d = distance(m, &m.link_shapes[a], &m.cockpit_shapes);
        if d < out.distance_m {
            out = Clearance {
                distance_m: d,
                pair: Pair::LinkCockpit(a),
            };
        }
    }
    out
}
