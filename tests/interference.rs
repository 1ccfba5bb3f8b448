//! The planner's link interference check: its segment distance against a direct search, and
//! against what it is for: the poses it refuses are those where links really cross.

mod common;

use common::{shipped, Rng};
use nalgebra::Point3;
use sp120::kinematics::interference::{link_clearance, link_segments, segment_distance};
use sp120::kinematics::inverse;

/// The distance from `x` to segment `c d`: the projection clamped to the segment.
fn point_segment(x: Point3<f64>, c: Point3<f64>, d: Point3<f64>) -> f64 {
    let e = d - c;
    let t = ((x - c).dot(&e) / e.dot(&e)).clamp(0.0, 1.0);
    (x - (c + e * t)).norm()
}

/// The segment distance by another route: the distance from a point sliding along the first
/// segment to the second is convex in its parameter, so a ternary search finds its minimum.
fn by_search(a: Point3<f64>, b: Point3<f64>, c: Point3<f64>, d: Point3<f64>) -> f64 {
    let g = |s: f64| point_segment(a + (b - a) * s, c, d);
    let (mut lo, mut hi) = (0.0, 1.0);
    for _ in 0..200 {
        let (m1, m2) = (lo + (hi - lo) / 3.0, hi - (hi - lo) / 3.0);
        if g(m1) < g(m2) {
            hi = m2;
        } else {
            lo = m1;
        }
    }
    g(0.5 * (lo + hi)).min(g(0.0)).min(g(1.0))
}

#[test]
fn segment_distances_match_a_direct_search() {
    let mut rng = Rng::new(11);
    let mut p = || Point3::new(rng.sym(1.0), rng.sym(1.0), rng.sym(1.0));
    let mut worst: f64 = 0.0;
    for k in 0..2000 {
        let (a, b, c) = (p(), p(), p());
        // Every fourth pair is parallel, the degenerate case of the closed form.
        let d = if k % 4 == 0 { c + (b - a) * 0.7 } else { p() };
        let ours = segment_distance((a, b), (c, d));
        worst = worst.max((ours - by_search(a, b, c, d)).abs());
    }
    assert!(worst < 1e-9, "worst difference {worst:e} m");
}

#[test]
fn poses_the_planner_refuses_are_poses_where_links_cross() {
    let (_, p) = shipped();
    let mut rng = Rng::new(5);
    let (mut crossing, mut clear) = (0, 0);
    for _ in 0..3000 {
        let pose = rng.pose_near(&p.cockpit.home, [0.3, 0.3, 0.15, 0.3, 0.3, 0.4]);
        let Ok(ik) = inverse(&p, &pose) else { continue };
        let c = link_clearance(&p, &ik);
        let seg = link_segments(&p, &ik);
        let (a, b) = c.links;
        // The reported pair is the closest of all fifteen.
        for i in 0..6 {
            for j in i + 1..6 {
                let d = segment_distance(seg[i], seg[j])
                    - p.sliders[i].link.radius_m
                    - p.sliders[j].link.radius_m;
                assert!(d >= c.distance_m - 1e-12);
            }
        }
        if c.distance_m < 0.0 {
            crossing += 1;
            // The two link axes really pass within a link diameter of each other.
            assert!(segment_distance(seg[a], seg[b]) < 2.0 * p.sliders[a].link.radius_m + 1e-12);
        } else {
            clear += 1;
        }
    }
    // The inverse kinematics admits crossing poses: the check is not idle.
    assert!(
        crossing > 10 && clear > 100,
        "{crossing} crossing, {clear} clear"
    );
    // At home every link is well clear of every other.
    let home = inverse(&p, &p.cockpit.home).unwrap();
    let c = link_clearance(&p, &home);
    assert!(c.distance_m > 0.05, "{c:?}");
}

/// A motion that holds `pose` still after `t_cross_s`, and home before it.
struct StepTo {
    home: sp120::kinematics::Pose,
    pose: sp120::kinematics::Pose,
    t_cross_s: f64,
}

impl sp120::motion::MotionSource for StepTo {
    fn duration_s(&self) -> f64 {
        1.0
    }

    fn sample(&self, t_s: f64) -> sp120::loads::CockpitMotion {
        let pose = if t_s < self.t_cross_s {
            self.home
        } else {
            self.pose
        };
        sp120::loads::CockpitMotion::at_rest(pose)
    }
}

#[test]
fn the_planner_refuses_crossing_links_for_any_motion_source_and_names_them_and_the_time() {
    let (_, p) = shipped();
    let mut rng = Rng::new(5);
    let (pose, clearance) = (0..20000)
        .find_map(|_| {
            let pose = rng.pose_near(&p.cockpit.home, [0.3, 0.3, 0.15, 0.3, 0.3, 0.4]);
            let ik = inverse(&p, &pose).ok()?;
            let c = link_clearance(&p, &ik);
            (c.distance_m < -0.01).then_some((pose, c))
        })
        .expect("a crossing pose");
    let source = StepTo {
        home: p.cockpit.home,
        pose,
        t_cross_s: 0.5,
    };
    let e = sp120::plan::Plan::build(&p, &source, 0.01, 1.0).unwrap_err();
    let text = format!("{e}: {}", std::error::Error::source(&e).unwrap());
    let (a, b) = (clearance.links.0 + 1, clearance.links.1 + 1);
    assert!(text.contains("t = 0.500 s"), "{text}");
    assert!(
        text.contains(&format!("links {a} and {b} pass through each other")),
        "{text}"
    );
    // The same motion without the crossing pose plans.
    let safe = StepTo {
        home: p.cockpit.home,
        pose: p.cockpit.home,
        t_cross_s: 0.5,
    };
    assert!(sp120::plan::Plan::build(&p, &safe, 0.01, 1.0).is_ok());
}
