//! The rapier plant in each formulation: one physics step of the full mechanism, and one 10 ms
//! control period (`write`: the steps plus the read-back,
//! the closure and clearance checks). The model plant's control period is the baseline in the
//! same run, so the ratio survives a noisy machine.

use criterion::{criterion_group, criterion_main, Criterion};
use sp120::axis::{AxisCommand, AxisCommands};
use sp120::backend::ServoBackend;
use sp120::config::Config;
use sp120::plant::{Formulation, ModelPlant, RapierPlant, RapierPlantSettings};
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

fn rapier(cfg: &Config, p: &Platform, formulation: Formulation, iterations: usize) -> RapierPlant {
    let settings = RapierPlantSettings {
        formulation,
        solver_iterations: iterations,
        ..cfg.plant.rapier
    };
    let mut plant = RapierPlant::new(
        p,
        &cfg.kinematics,
        settings,
        cfg.servo,
        cfg.run.control_period_s,
        &p.cockpit.home,
    )
    .expect("rapier");
    plant.configure().expect("configure");
    plant.enable().expect("enable");
    plant
}

fn bench(c: &mut Criterion) {
    let cfg = Config::shipped().expect("config");
    let p = Platform::shipped(&cfg.platform).expect("platform");
    let home = p.cockpit.home;
    let period = cfg.run.control_period_s;
    let shipped = cfg.plant.rapier;
    let base: AxisCommands = {
        let s = rapier(&cfg, &p, shipped.formulation, shipped.solver_iterations)
            .read()
            .expect("read");
        std::array::from_fn(|i| AxisCommand {
            position_m: s[i].position_m,
            ..Default::default()
        })
    };

    // The shipped settings, then the 13-body formulation at the substeps its closure needs (the
    // README's table), then reduced coordinates.
    for (name, formulation, iterations) in [
        ("lumped", shipped.formulation, shipped.solver_iterations),
        (
            "impulse",
            Formulation::Impulse,
            2 * shipped.solver_iterations,
        ),
        (
            "multibody",
            Formulation::Multibody,
            shipped.solver_iterations,
        ),
    ] {
        let mut plant = rapier(&cfg, &p, formulation, iterations);
        c.bench_function(&format!("rapier physics step ({name})"), |b| {
            b.iter(|| plant.physics_step())
        });
        let mut k = 0;
        c.bench_function(&format!("rapier control period ({name})"), |b| {
            b.iter(|| moving(&mut plant, &mut k, &base))
        });
        eprintln!(
            "rapier {name}: closure error {:.3e} m; solver_iterations {iterations}, internal_pgs_iterations {}, stabilization_iterations {}, step {} s",
            plant.closure_error_m(),
            shipped.internal_pgs_iterations,
            shipped.stabilization_iterations,
            shipped.step_s
        );
    }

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
