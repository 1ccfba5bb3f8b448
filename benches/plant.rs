//! The rapier plant: one physics step of the full mechanism (13 bodies, 6 rails, 6 universal
//! joints, 6 ball joints), and one 10 ms control period (`write`: the steps plus the read-back,
//! the closure and clearance checks). The model plant's control period is the baseline in the
//! same run, so the ratio survives a noisy machine.

use criterion::{criterion_group, criterion_main, Criterion};
use sp120::backend::{AxisCommand, AxisCommands, ServoBackend};
use sp120::config::Config;
use sp120::plant::{ModelPlant, RapierPlant};
use sp120::platform::Platform;

fn moving(b: &mut dyn ServoBackend, k: &mut usize, base: &AxisCommands) {
    // A 1 mm, 1 Hz wiggle of every axis, so the solver is never warm-started at rest.
    let s = 1e-3 * (*k as f64 * 0.0628).sin();
    let cmd: AxisCommands = std::array::from_fn(|i| AxisCommand {
        position_m: base[i].position_m + s,
        ..Default::default()
    });
    b.write(&cmd).expect("write");
    *k += 1;
}

fn bench(c: &mut Criterion) {
    let cfg = Config::shipped().expect("config");
    let p = Platform::shipped(&cfg.platform).expect("platform");
    let home = p.cockpit.home;
    let period = cfg.run.control_period_s;

    let mut rapier = RapierPlant::new(
        &p,
        &cfg.kinematics,
        cfg.plant.rapier,
        cfg.servo,
        period,
        &home,
    )
    .expect("rapier");
    rapier.configure().expect("configure");
    rapier.enable().expect("enable");
    let s = rapier.read().expect("read");
    let base: AxisCommands = std::array::from_fn(|i| AxisCommand {
        position_m: s[i].position_m,
        ..Default::default()
    });
    c.bench_function("rapier physics step", |b| b.iter(|| rapier.physics_step()));
    let mut k = 0;
    c.bench_function("rapier control period", |b| {
        b.iter(|| moving(&mut rapier, &mut k, &base))
    });
    eprintln!(
        "rapier: closure error {:.3e} m; solver_iterations {}, internal_pgs_iterations {}, step {} s",
        rapier.closure_error_m(),
        cfg.plant.rapier.solver_iterations,
        cfg.plant.rapier.internal_pgs_iterations,
        cfg.plant.rapier.step_s
    );

    let mut model = ModelPlant::new(
        &p,
        &cfg.kinematics,
        cfg.plant.model,
        cfg.servo,
        period,
        &home,
    )
    .expect("model");
    model.configure().expect("configure");
    model.enable().expect("enable");
    let mut k = 0;
    c.bench_function("model control period (baseline)", |b| {
        b.iter(|| moving(&mut model, &mut k, &base))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
