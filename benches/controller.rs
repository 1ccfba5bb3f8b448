//! One full controller cycle for six axes: load prediction (IK, J, J^T F) and master selection,
//! the time-index solve and the six setpoints. The in-run baseline is the load prediction
//! alone, so the ratio shows what the ECAM itself costs.

use criterion::{criterion_group, criterion_main, Criterion};
use sp120::axis::{AxisCommands, AxisState, AxisStates};
use sp120::config::Config;
use sp120::controller::{ControllerKind, LoadModel, LoadPredictor};
use sp120::platform::Platform;
use sp120::scenario::Scenario;
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let config = Config::shipped().expect("config");
    let platform = Platform::shipped(&config.platform).expect("platform");
    let s = Scenario::build(config, platform).expect("scenario");
    let n = s.plan.read().len() - 1;
    // Axis states exactly on the plan, as a well-tracking plant would report them.
    let states: Vec<AxisStates> = (0..n)
        .map(|k| {
            let p = s.plan.read().sliders_at(k);
            std::array::from_fn(|i| AxisState {
                position_m: p[i],
                ..Default::default()
            })
        })
        .collect();
    let predictor = LoadPredictor::new(
        s.platform.clone(),
        s.plan.clone(),
        &s.config.kinematics,
        s.config.controller.load_model,
    );
    let mut k = 0usize;
    c.bench_function("load prediction (baseline)", |b| {
        b.iter(|| {
            k = (k + 1) % n;
            predictor.loads_at(black_box(k as f64 * s.plan.read().period_s()))
        })
    });
    // What the links' term of the default load model costs: the paper's J^T F alone.
    let cockpit_only = LoadPredictor::new(
        s.platform.clone(),
        s.plan.clone(),
        &s.config.kinematics,
        LoadModel::Cockpit,
    );
    c.bench_function("load prediction (cockpit model)", |b| {
        b.iter(|| {
            k = (k + 1) % n;
            cockpit_only.loads_at(black_box(k as f64 * s.plan.read().period_s()))
        })
    });
    for kind in [ControllerKind::Switching, ControllerKind::Independent] {
        let mut ctrl = s.controller(kind).expect("controller");
        let mut out: AxisCommands = Default::default();
        let mut k = 0usize;
        c.bench_function(&format!("controller cycle ({})", kind.label()), |b| {
            b.iter(|| {
                // Replays the plan; restarting at the end keeps the time index consistent.
                if k == n {
                    k = 0;
                    ctrl = s.controller(kind).expect("controller");
                }
                let r = ctrl.update(k, black_box(&states[k]), &mut out);
                k += 1;
                r
            })
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
