//! One kinematics evaluation at one pose: IK, J^-1, J and the loads J^T F; and forward
//! kinematics as the run does it every cycle (Newton-Raphson seeded with the last cycle's
//! pose, 1 mm and 1 mrad away). The baseline in the same run is IK alone, so the ratios survive
//! a noisy machine.

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::Vector3;
use sp120::config::Config;
use sp120::kinematics::{forward, inverse, InverseJacobian, Pose};
use sp120::loads::{cockpit_joint_loads, CockpitMotion};
use sp120::platform::Platform;
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let cfg = Config::shipped().expect("config");
    let p = Platform::shipped(&cfg.platform).expect("platform");
    let pose = Pose::from_array([0.05, -0.03, 1.32, 0.04, -0.03, 0.05]);
    let motion = CockpitMotion {
        pose,
        velocity_base: Vector3::new(0.1, 0.2, -0.1),
        omega_base: Vector3::new(0.05, -0.02, 0.1),
        accel_base: Vector3::new(1.0, -2.0, 0.5),
        alpha_base: Vector3::new(0.3, 0.1, -0.4),
    };
    let limit = cfg.kinematics.max_condition_number;
    c.bench_function("ik", |b| {
        b.iter(|| inverse(&p, black_box(&pose)).expect("ik"))
    });
    c.bench_function("ik+jinv+j+loads", |b| {
        b.iter(|| {
            let ik = inverse(&p, black_box(&pose)).expect("ik");
            let j = InverseJacobian::new(&p, &ik)
                .expect("jinv")
                .invert(limit)
                .expect("j");
            cockpit_joint_loads(&p, &j, black_box(&motion))
        })
    });
    let sliders = inverse(&p, &pose).expect("ik").sliders_m;
    let seed = Pose::from_array([0.051, -0.031, 1.321, 0.041, -0.031, 0.051]);
    c.bench_function("fk from the last cycle's pose", |b| {
        b.iter(|| forward(&p, black_box(&sliders), black_box(&seed), &cfg.kinematics).expect("fk"))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
