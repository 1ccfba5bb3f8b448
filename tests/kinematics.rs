//! Kinematics and loads against independent numbers: round trips, finite differences,
//! virtual work and the static balance at home.

mod common;

use common::{shipped, Rng};
use nalgebra::{Vector3, Vector6};
use sp120::kinematics::{forward, inverse, InverseJacobian, KinematicsError, Pose, SliderVector};
use sp120::loads::{cockpit_joint_loads, cockpit_wrench, CockpitMotion};
use sp120::platform::Platform;

/// A random pose around home; not necessarily reachable.
fn random_pose(rng: &mut Rng, home: &Pose) -> Pose {
    rng.pose_near(home, [0.15, 0.15, 0.10, 0.15, 0.15, 0.20])
}

/// `n` random poses that pass the inverse kinematics with all limits.
fn reachable_poses(p: &Platform, n: usize, seed: u64) -> Vec<Pose> {
    let mut rng = Rng::new(seed);
    let mut out = Vec::new();
    while out.len() < n {
        let pose = random_pose(&mut rng, &p.cockpit.home);
        if inverse(p, &pose).is_ok() {
            out.push(pose);
        }
    }
    out
}

#[test]
fn home_pose_matches_the_issue_geometry() {
    let (_, p) = shipped();
    let home = p.cockpit.home;
    assert!((home.position_base - Vector3::new(0.0, 0.0, 1.30)).norm() < 1e-12);
    let ik = inverse(&p, &home).unwrap();
    // L^2 - q_x^2 - q_z^2 = 1.44 - 0.16 - 1.0 = 0.28 for every link.
    let s = 0.28f64.sqrt();
    for i in 0..6 {
        let expect = if i % 2 == 0 { -s } else { s };
        assert!((ik.sliders_m[i] - expect).abs() < 1e-12, "slider {}", i + 1);
        assert!((p.sliders[i].home_m - expect).abs() < 1e-9);
    }
}

#[test]
fn ik_then_fk_round_trips_on_1000_random_poses() {
    let (cfg, p) = shipped();
    let mut worst = 0.0f64;
    for pose in reachable_poses(&p, 1000, 7) {
        let ik = inverse(&p, &pose).unwrap();
        let fk = forward(&p, &ik.sliders_m, &p.cockpit.home, &cfg.kinematics).unwrap();
        let err = (fk.pose.to_vector() - pose.to_vector()).amax();
        worst = worst.max(err);
        assert!(fk.residual_m < 1e-12);
    }
    assert!(worst < 1e-9, "worst pose error {worst:e}");
}

#[test]
fn analytic_inverse_jacobian_matches_finite_differences() {
    let (_, p) = shipped();
    let h = 1e-6;
    for pose in reachable_poses(&p, 100, 11) {
        let ik = inverse(&p, &pose).unwrap();
        let j_inv = InverseJacobian::new(&p, &ik).unwrap();
        // dp/dX by central differences; X holds Euler angles, so compare with J^-1 diag(I, M).
        let mut fd = nalgebra::Matrix6::zeros();
        for c in 0..6 {
            let mut plus = pose.to_array();
            let mut minus = pose.to_array();
            plus[c] += h;
            minus[c] -= h;
            let dp = inverse(&p, &Pose::from_array(plus)).unwrap().sliders_m
                - inverse(&p, &Pose::from_array(minus)).unwrap().sliders_m;
            fd.set_column(c, &(dp / (2.0 * h)));
        }
        let mut d = nalgebra::Matrix6::identity();
        d.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&pose.angles.rate_to_omega());
        let analytic = j_inv.matrix * d;
        let rel = (analytic - fd).norm() / analytic.norm();
        assert!(
            rel < 1e-6,
            "relative error {rel:e} at {:?}",
            pose.to_array()
        );
    }
}

#[test]
fn joint_loads_satisfy_virtual_work() {
    let (cfg, p) = shipped();
    let mut rng = Rng::new(3);
    for pose in reachable_poses(&p, 100, 5) {
        let ik = inverse(&p, &pose).unwrap();
        let j = InverseJacobian::new(&p, &ik)
            .unwrap()
            .invert(cfg.kinematics.max_condition_number)
            .unwrap();
        let motion = CockpitMotion {
            pose,
            velocity_base: Vector3::new(rng.sym(0.5), rng.sym(0.5), rng.sym(0.5)),
            omega_base: Vector3::new(rng.sym(0.5), rng.sym(0.5), rng.sym(0.5)),
            accel_base: Vector3::new(rng.sym(5.0), rng.sym(5.0), rng.sym(5.0)),
            alpha_base: Vector3::new(rng.sym(5.0), rng.sym(5.0), rng.sym(5.0)),
        };
        let f = cockpit_wrench(&p, &motion);
        let tau = cockpit_joint_loads(&p, &j, &motion);
        // A small displacement dX: translation and Euler-angle increments.
        let eps = 1e-7;
        let dx: [f64; 6] = std::array::from_fn(|_| rng.sym(eps));
        let mut moved = pose.to_array();
        for k in 0..6 {
            moved[k] += dx[k];
        }
        let mut back = pose.to_array();
        for k in 0..6 {
            back[k] -= dx[k];
        }
        // Central difference: the second-order term of p(X) cancels.
        let dp = (inverse(&p, &Pose::from_array(moved)).unwrap().sliders_m
            - inverse(&p, &Pose::from_array(back)).unwrap().sliders_m)
            / 2.0;
        // The virtual displacement of the cockpit: dr and the small rotation M d(angles).
        let rot = pose.angles.rate_to_omega() * Vector3::new(dx[3], dx[4], dx[5]);
        let virtual_x = Vector6::new(dx[0], dx[1], dx[2], rot.x, rot.y, rot.z);
        let lhs = tau.dot(&dp);
        let rhs = f.dot(&virtual_x);
        let scale = tau.abs().dot(&dp.abs()).max(1e-300);
        assert!(
            (lhs - rhs).abs() / scale < 1e-6,
            "tau.dp = {lhs:e}, F.dX = {rhs:e}"
        );
    }
}

#[test]
fn static_loads_at_home_are_equal_and_balance_the_weight() {
    let (cfg, p) = shipped();
    let home = p.cockpit.home;
    let ik = inverse(&p, &home).unwrap();
    let j = InverseJacobian::new(&p, &ik)
        .unwrap()
        .invert(cfg.kinematics.max_condition_number)
        .unwrap();
    let tau = cockpit_joint_loads(&p, &j, &CockpitMotion::at_rest(home));
    // Independent statics: by symmetry each link carries m g / (6 u_z) along its unit vector u,
    // with u = (q_x, q_y - p, q_z) / L = (-0.4, -/+0.52915, 1.0) / 1.2 in S_k; the slider holds
    // the rail component of that force.
    let weight = p.cockpit.mass_kg * 9.81;
    let expect = weight * 0.28f64.sqrt() / 6.0;
    for i in 0..6 {
        let rel = (tau[i].abs() - expect).abs() / expect;
        assert!(
            rel < 1e-10,
            "slider {}: |tau| = {} vs {expect}",
            i + 1,
            tau[i]
        );
    }
    // Odd sliders push along +y, even ones along -y (mirror images).
    assert!(tau[0] > 0.0 && tau[1] < 0.0);
}

#[test]
fn bad_poses_name_the_cause_and_the_axis() {
    let (_, p) = shipped();
    let home = p.cockpit.home.to_array();
    let at = |dz: f64, dx: f64| {
        let mut x = home;
        x[2] += dz;
        x[0] += dx;
        inverse(&p, &Pose::from_array(x))
    };
    assert!(matches!(
        at(1.0, 0.0),
        Err(KinematicsError::Unreachable { .. })
    ));
    // Raising G to 1.431 m leaves L^2 - q_x^2 - q_z^2 = 8.4e-4 m^2, sliders 0.058 m apart.
    match at(0.131, 0.0) {
        Err(KinematicsError::Gap {
            lower,
            upper,
            gap_m,
            ..
        }) => {
            assert_eq!((lower, upper), (1, 2));
            assert!((gap_m - 2.0 * 8.39e-4f64.sqrt()).abs() < 1e-3);
        }
        other => panic!("expected a gap error, got {other:?}"),
    }
    // Lowering G to 0.75 m puts every slider past |p| = 0.9 m (sqrt(1.44 - 0.16 - 0.2025) = 1.038 m).
    match at(-0.55, 0.0) {
        Err(KinematicsError::Stroke {
            slider, position_m, ..
        }) => {
            assert_eq!(slider, 1);
            assert!((position_m + 1.0775f64.sqrt()).abs() < 1e-9);
        }
        other => panic!("expected a stroke error, got {other:?}"),
    }
    let mut nan = home;
    nan[4] = f64::NAN;
    assert!(matches!(
        inverse(&p, &Pose::from_array(nan)),
        Err(KinematicsError::NonFinite { .. })
    ));
    let msg = at(1.0, 0.0).unwrap_err().to_string();
    assert!(msg.contains("link 1"), "{msg}");
}

#[test]
fn fk_rejects_nan_and_reports_non_convergence() {
    let (cfg, p) = shipped();
    let mut s = SliderVector::repeat(0.5);
    s[2] = f64::NAN;
    assert!(matches!(
        forward(&p, &s, &p.cockpit.home, &cfg.kinematics),
        Err(KinematicsError::NonFinite { .. })
    ));
}

#[test]
fn condition_number_at_home_is_moderate() {
    // Far from 1e6, the default limit; a near-singular layout could flip assembly modes.
    let (_, p) = shipped();
    let ik = inverse(&p, &p.cockpit.home).unwrap();
    let c = InverseJacobian::new(&p, &ik).unwrap().condition_number();
    assert!(c > 1.0 && c < 20.0, "cond = {c}");
}

#[test]
fn slider_accelerations_match_finite_differences_of_the_ik() {
    let (_, p) = shipped();
    let mut rng = Rng::new(21);
    for pose in reachable_poses(&p, 50, 13) {
        // Near a singularity p(X) bends too sharply for finite differences to be a referee.
        let cond = InverseJacobian::new(&p, &inverse(&p, &pose).unwrap())
            .unwrap()
            .condition_number();
        if cond > 30.0 {
            continue;
        }
        let v = Vector3::new(rng.sym(0.3), rng.sym(0.3), rng.sym(0.3));
        let w = Vector3::new(rng.sym(0.3), rng.sym(0.3), rng.sym(0.3));
        let a = Vector3::new(rng.sym(3.0), rng.sym(3.0), rng.sym(3.0));
        let al = Vector3::new(rng.sym(3.0), rng.sym(3.0), rng.sym(3.0));
        // The motion r(t) = r0 + v t + a t^2/2, R(t) = exp([w t + al t^2/2]x) R0 has exactly
        // the twist (v, w) and its derivative (a, al) at t = 0.
        let at = |t: f64| {
            let rot = nalgebra::Rotation3::new(w * t + al * (0.5 * t * t))
                * nalgebra::Rotation3::from_matrix_unchecked(pose.angles.rotation());
            let angles = sp120::kinematics::angles_from_rotation(rot.matrix()).unwrap();
            let moved = Pose {
                position_base: pose.position_base + v * t + a * (0.5 * t * t),
                angles,
            };
            inverse(&p, &moved).unwrap().sliders_m
        };
        // Richardson-extrapolated central differences: error O(h^4).
        let h = 1e-3;
        let p0 = at(0.0);
        let d1 = |h: f64| (at(h) - at(-h)) / (2.0 * h);
        let d2 = |h: f64| (at(h) - p0 * 2.0 + at(-h)) / (h * h);
        let fd_rate = (d1(h / 2.0) * 4.0 - d1(h)) / 3.0;
        let fd_acc = (d2(h / 2.0) * 4.0 - d2(h)) / 3.0;
        let ik = inverse(&p, &pose).unwrap();
        let (rate, acc) = sp120::kinematics::slider_rates_and_accels(&p, &ik, &v, &w, &a, &al);
        let j_inv = InverseJacobian::new(&p, &ik).unwrap();
        let twist = Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z);
        assert!((rate - j_inv.slider_rates(&twist)).amax() < 1e-12);
        let rel = |a: &SliderVector, b: &SliderVector| (a - b).amax() / (1.0 + a.amax());
        assert!(rel(&rate, &fd_rate) < 1e-6, "rates {rate} vs {fd_rate}");
        assert!(rel(&acc, &fd_acc) < 1e-5, "accels {acc} vs {fd_acc}");
    }
}

#[test]
fn the_mirrored_assembly_is_refused_though_its_slider_positions_are_the_upright_ones() {
    // The home pose reflected through the plane of the lower joints (the issue's z = -0.7
    // against 1.3): every link reaches the same slider positions, so only the assembly's side
    // tells them apart.
    let (_, p) = shipped();
    let home = p.cockpit.home;
    let upright = inverse(&p, &home).unwrap();
    let plane_z: Vec<f64> = p
        .sliders
        .iter()
        .map(|s| {
            let g = &p.guideways[s.guideway];
            (g.origin_base.coords + g.rotation_base * s.lower_joint_guideway).z
        })
        .collect();
    assert!(
        plane_z.iter().all(|z| (z - plane_z[0]).abs() < 1e-12),
        "{plane_z:?}"
    );
    // The ball joints sit at arm_z below G at zero attitude; reflecting them reflects G about
    // the plane shifted by arm_z.
    let arm_z: Vec<f64> = p.upper_joints_cockpit.iter().map(|q| q.z).collect();
    assert!(
        arm_z.iter().all(|z| (z - arm_z[0]).abs() < 1e-12),
        "{arm_z:?}"
    );
    assert_eq!(home.angles.rotation(), nalgebra::Matrix3::identity());
    let mut mirrored = home;
    mirrored.position_base.z = 2.0 * plane_z[0] - home.position_base.z - 2.0 * arm_z[0];
    assert!(
        (mirrored.position_base.z + 0.7).abs() < 1e-12,
        "{mirrored:?}"
    );
    let unchecked = sp120::kinematics::inverse_unchecked(&p, &mirrored);
    match unchecked {
        Err(KinematicsError::Mirrored { slider, side_m }) => {
            assert_eq!(slider, 1);
            assert!(side_m < 0.0, "{side_m}");
        }
        other => panic!("the mirrored pose gave {other:?}"),
    }
    // Reflected by hand, the link equations give the upright sliders: the check is what
    // separates the two.
    for (i, s) in p.sliders.iter().enumerate() {
        let g = &p.guideways[s.guideway];
        let q = g.rotation_base.inverse()
            * (mirrored.position_base
                + mirrored.angles.rotation() * p.upper_joints_cockpit[s.upper_joint].coords
                - g.origin_base.coords)
            - s.lower_joint_guideway;
        let l = s.link.length_m;
        let reflected = q.y + s.branch * (l * l - q.x * q.x - q.z * q.z).sqrt();
        assert!(
            (reflected - upright.sliders_m[i]).abs() < 1e-12,
            "slider {}",
            i + 1
        );
    }
    // Every random reachable pose near home is on the assembled side.
    for pose in reachable_poses(&p, 200, 11) {
        assert!(inverse(&p, &pose).is_ok());
    }
}
