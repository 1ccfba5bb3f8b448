//! Recording overhead: one 60 s run at 100 Hz (6000 cycles, the switching controller on the
//! model plant) without a recording, and the same run recorded to an .rrd file (scene,
//! blueprint, every cycle, flush, footer, the decode check and the rename included). The
//! ratio of the medians is the overhead; the file size per simulated minute is printed.

use std::sync::atomic::AtomicBool;

use criterion::{criterion_group, criterion_main, Criterion};
use sp120::config::Config;
use sp120::platform::Platform;
use sp120::recording::{self, RecorderOptions, RunEnd, Scene, Session, SinkOptions};
use sp120::run::{NoObserver, RunObserver};
use sp120::scenario::Scenario;

const SCENARIO: &str = include_str!("../assets/scenarios/sinusoid.toml");
const MINUTE: &str = "[run]\nduration_s = 60.0\n[motion.sinusoid]\nduration_s = 60.0\n";

fn scenario() -> Scenario {
    let config =
        Config::from_overlay_texts(&[("sinusoid", SCENARIO), ("60 s", MINUTE)]).expect("config");
    let platform = Platform::shipped(&config.platform).expect("platform");
    Scenario::build(config, platform).expect("scenario")
}

fn run(sc: &Scenario, observer: &mut dyn RunObserver) -> usize {
    // Unsupervised: the bench measures the recorder's cost on the bare loop.
    sp120::session::run_on(
        sc,
        sc.controller,
        sc.backend().expect("backend"),
        sp120::session::Supervision::Off,
        observer,
        &AtomicBool::new(false),
    )
    .expect("run")
    .summary
    .cycles
}

fn recorded(sc: &Scenario, file: &std::path::Path) -> u64 {
    let sinks = SinkOptions {
        file: Some(file.to_path_buf()),
        ..Default::default()
    };
    let session = Session::open(&sinks, "bench").expect("session");
    recording::blueprint::send(session.stream()).expect("blueprint");
    let scene = Scene::from_platform(&sc.platform).expect("scene");
    scene
        .log(session.stream(), &sc.platform, "# bench")
        .expect("scene");
    let mut rec = recording::Recorder::new(
        session.stream().clone(),
        &sc.platform,
        scene,
        sc.force_limits_n(),
        RecorderOptions::default(),
    )
    .expect("recorder");
    run(sc, &mut rec);
    rec.finish(&RunEnd::Completed).expect("finish");
    drop(rec);
    session.finish().expect("file");
    std::fs::metadata(file).expect("size").len()
}

fn bench(c: &mut Criterion) {
    let sc = scenario();
    assert_eq!(sc.plan.read().len() - 1, 6000, "60 s at 100 Hz");
    let dir = std::env::temp_dir().join(format!("sp120-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let file = dir.join("bench.rrd");
    let bytes = recorded(&sc, &file);
    eprintln!(
        "recording of a 60 s run at 100 Hz: {bytes} bytes = {:.2} MB per simulated minute",
        bytes as f64 / 1e6
    );
    let mut g = c.benchmark_group("run_60s");
    g.sample_size(10);
    g.bench_function("no_recording", |b| b.iter(|| run(&sc, &mut NoObserver)));
    g.bench_function("recorded_to_rrd", |b| b.iter(|| recorded(&sc, &file)));
    g.finish();
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group!(benches, bench);
criterion_main!(benches);
