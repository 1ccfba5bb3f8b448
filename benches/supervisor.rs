//! The supervisor's per-cycle checks: the next setpoints (finite, inside the margins, velocity
//! and acceleration from the two before them) and the measured states. The baseline in the
//! same run is the backends' own command check, the least any cycle does.

use criterion::{criterion_group, criterion_main, Criterion};
use sp120::axis::{AxisCommand, AxisCommands, AxisState, AxisStates};
use sp120::config::Config;
use sp120::platform::{Platform, AXES};
use sp120::supervisor::Limits;
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let cfg = Config::shipped().expect("config");
    let p = Platform::shipped(&cfg.platform).expect("platform");
    let limits =
        Limits::new(&p, &cfg.supervisor, cfg.run.control_period_s).expect("supervisor limits");
    let home: [f64; AXES] = std::array::from_fn(|i| p.sliders[i].home_m);
    // Moving at 0.1 m/s with 0.5 m/s^2: well inside every limit, so every check runs through.
    let t = cfg.run.control_period_s;
    let prev: [f64; AXES] = std::array::from_fn(|i| home[i] + 0.1 * t);
    let prev2 = home;
    let next: AxisCommands = std::array::from_fn(|i| AxisCommand {
        position_m: prev[i] + 0.1 * t + 0.5 * t * t,
        velocity_m_s: 0.1,
        force_n: 20.0,
    });
    let states: AxisStates = std::array::from_fn(|i| AxisState {
        position_m: prev[i],
        velocity_m_s: 0.1,
        force_n: 250.0,
        ..Default::default()
    });
    let strokes: [[f64; 2]; AXES] = std::array::from_fn(|i| p.sliders[i].stroke_m);
    c.bench_function("backend command check", |b| {
        b.iter(|| sp120::backend::check_commands("bench", black_box(&next), &strokes).expect("ok"))
    });
    c.bench_function("supervisor command check", |b| {
        b.iter(|| {
            limits
                .check_commands(black_box(&next), &prev, &prev2)
                .expect("inside the limits")
        })
    });
    c.bench_function("supervisor state check", |b| {
        b.iter(|| {
            limits
                .check_states(black_box(&states), Some(&prev2))
                .expect("inside the limits")
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
