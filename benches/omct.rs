//! The Objective Motion Cueing Test's cost: one run (surge at 1 rad/s: 40 s of settling and
//! 12.6 s of measurement at 100 Hz through the live feed, the switching ECAM and the rapier
//! plant) against the same run on the ideal backend in the same benchmark, and the reduced
//! OMCT of `tests/baselines/omct.json` (12 runs) on all cores. The whole 120-run OMCT is timed
//! by the README's `time sp120 omct` (it takes minutes, too long to sample).

use std::sync::atomic::AtomicBool;

use criterion::{criterion_group, criterion_main, Criterion};
use sp120::config::Config;
use sp120::controller::ControllerKind;
use sp120::omct::{self, OmctOptions, OmctTest};
use sp120::platform::Platform;
use sp120::scenario::BackendChoice;

fn bench(c: &mut Criterion) {
    let cfg = Config::shipped().expect("config");
    let platform = Platform::shipped(&cfg.platform).expect("platform");
    let stop = AtomicBool::new(false);
    let one = |backend: BackendChoice| OmctOptions {
        tests: vec![OmctTest::Surge],
        frequencies_rad_s: vec![1.0],
        controller: Some(ControllerKind::Switching),
        backend,
        jobs: 1,
    };
    let mut g = c.benchmark_group("omct");
    g.sample_size(10);
    for (name, backend) in [
        ("one run (ideal backend)", BackendChoice::Ideal),
        ("one run (rapier plant)", BackendChoice::Plant),
    ] {
        let options = one(backend);
        g.bench_function(name, |b| {
            b.iter(|| omct::run_omct(&cfg, &platform, &options, &|_| {}, &stop).expect("omct"))
        });
    }
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/baselines/omct.json");
    let baseline = omct::baseline::OmctBaseline::read(path.as_ref()).expect("baseline");
    let (tests, frequencies_rad_s) = baseline.cases();
    let reduced = OmctOptions {
        tests,
        frequencies_rad_s,
        controller: Some(ControllerKind::Switching),
        backend: BackendChoice::Plant,
        jobs: std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    g.bench_function("reduced OMCT, 12 runs, all cores", |b| {
        b.iter(|| omct::run_omct(&cfg, &platform, &reduced, &|_| {}, &stop).expect("omct"))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
