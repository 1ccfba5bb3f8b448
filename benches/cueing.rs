//! The live path's front end, per 10 ms cycle: one FGNetFDM packet parsed and gated, one
//! washout step, and the inverse kinematics of the pose it gives (what the planner would check
//! next). The baseline in the same run is the inverse kinematics alone, so the ratios survive
//! a noisy machine; issue 16's target for the whole live cycle is under 50 us.

use criterion::{criterion_group, criterion_main, Criterion};
use sp120::config::Config;
use sp120::cueing::{fgnetfdm, AircraftState, Gate, Protocol, Washout};
use sp120::kinematics::{inverse, Pose};
use sp120::platform::Platform;
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let cfg = Config::shipped().expect("config");
    let p = Platform::shipped(&cfg.platform).expect("platform");
    let home = p.cockpit.home.to_array();
    let state = |t_s: f64| AircraftState {
        t_s,
        specific_force_frd_m_s2: [0.8 * (t_s).sin(), 0.3, -9.81 + 0.5 * (2.0 * t_s).cos()],
        omega_frd_rad_s: [0.05, -0.02, 0.1 * (t_s).sin()],
        attitude_rad: [0.2, 0.05, 1.0],
    };
    c.bench_function("ik", |b| {
        let pose = Pose::from_array(home);
        b.iter(|| inverse(&p, black_box(&pose)).expect("ik"))
    });
    let mut washout = Washout::new(&cfg.cueing, 0.01).expect("washout");
    washout.start(&state(0.0));
    let mut t = 0.0;
    c.bench_function("washout step", |b| {
        b.iter(|| {
            t += 0.01;
            washout.step(black_box(&state(t)))
        })
    });
    let mut gate = Gate::new(cfg.live.gate());
    let mut washout = Washout::new(&cfg.cueing, 0.01).expect("washout");
    washout.start(&state(0.0));
    let mut t = 0.0;
    c.bench_function("packet+gate+washout+ik", |b| {
        b.iter(|| {
            t += 0.01;
            let packet = fgnetfdm::encode(&state(t));
            // A packet identical to the last (it happens after long runs: the packet holds
            // no time) is dropped as a duplicate; the step then uses the state itself.
            let s = gate
                .packet(Protocol::FgNetFdm, black_box(&packet), t)
                .unwrap_or_else(|| state(t));
            let cue = washout.step(&s);
            let pose: [f64; 6] = std::array::from_fn(|i| home[i] + cue.pose_offset[i]);
            inverse(&p, &Pose::from_array(pose)).expect("ik")
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
