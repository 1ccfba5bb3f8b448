//! Recordings: a short run written to an .rrd and decoded with rerun's own decoder; a run
//! interrupted by SIGINT still leaves a complete, valid file.

mod common;

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::AtomicBool;

use sp120::config::Config;
use sp120::platform::{Platform, AXES};
use sp120::recording::{self, schema, RecorderOptions, RunEnd, Scene, Session, SinkOptions};
use sp120::scenario::Scenario;

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("sp120-rec-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

const SCENARIO: &str = include_str!("../assets/scenarios/sinusoid.toml");

fn scenario(duration_s: f64) -> Scenario {
    let cli = format!("[run]\nduration_s = {duration_s}\n");
    let config = Config::from_overlay_texts(&[("sinusoid", SCENARIO), ("test", &cli)]).unwrap();
    let platform = Platform::shipped(&config.platform).unwrap();
    Scenario::build(config, platform).unwrap()
}

#[test]
fn a_short_run_decodes_with_every_entity_cycle_and_switch() {
    let dir = scratch("short");
    let file = dir.join("short.rrd");
    let sc = scenario(6.0);
    let sinks = SinkOptions {
        file: Some(file.clone()),
        ..Default::default()
    };
    let session = Session::open(&sinks, "test").unwrap();
    recording::blueprint::send(session.stream()).unwrap();
    let scene = Scene::from_platform(&sc.platform).unwrap();
    scene.log(session.stream(), &sc.platform, "# test").unwrap();
    let mut recorder = recording::Recorder::new(
        session.stream().clone(),
        &sc.platform,
        scene,
        sc.force_limits_n(),
        // A batch size that does not divide the cycle count, so the last partial batch counts.
        RecorderOptions {
            batch_cycles: 37,
            max_latency_s: 60.0,
        },
    )
    .unwrap();
    let out = sp120::session::run_on(
        &sc,
        sc.controller,
        sc.backend().unwrap(),
        sp120::session::Supervision::Off,
        &mut recorder,
        &AtomicBool::new(false),
    )
    .unwrap();
    recorder.finish(&RunEnd::Completed).unwrap();
    drop(recorder);
    let finished = session.finish().unwrap();
    let (path, messages) = finished.file.unwrap();
    assert_eq!(messages, recording::summarize(&file).unwrap().messages);
    assert_eq!(path, file);
    // Only the final file is left: the temporary one was renamed.
    let names: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
    assert_eq!(names.len(), 1);

    let s = recording::summarize(&file).unwrap();
    let cycles = out.summary.cycles;
    assert_eq!(cycles, 600, "6 s at 100 Hz");
    let expected_cycles: Vec<i64> = (0..cycles as i64).collect();
    // sim_time is a duration timeline in nanoseconds: kT exactly (to the nanosecond).
    let period_ns = (sc.plan.read().period_s() * 1e9).round() as i64;
    for p in schema::per_cycle_paths(AXES) {
        let e = s.entities.get(&p).unwrap_or_else(|| panic!("{p} missing"));
        let on_cycle: Vec<i64> = e.times[schema::TIMELINE_CYCLE].iter().copied().collect();
        assert_eq!(on_cycle, expected_cycles, "{p} on `cycle`");
        assert_eq!(
            e.count(schema::TIMELINE_SIM_TIME),
            cycles,
            "{p} on `sim_time`"
        );
        let last = *e.times[schema::TIMELINE_SIM_TIME].iter().last().unwrap();
        assert!(
            (last - (cycles as i64 - 1) * period_ns).abs() <= 1,
            "{p}: last {last} ns"
        );
    }
    for p in [
        schema::WORLD,
        schema::BASE_FRAME,
        schema::BASE,
        schema::COCKPIT_SHAPE,
        schema::COCKPIT_JOINTS,
        schema::COCKPIT_PLANNED_SHAPE,
        schema::PLATFORM_INFO,
    ] {
        assert!(s.entities[p].has_static, "{p} not static");
    }
    for k in 0..3 {
        assert!(s.entities[&schema::guideway(k)].has_static);
        assert!(s.entities[&schema::guideway_shape(k)].has_static);
    }
    for i in 0..AXES {
        assert!(s.entities[&schema::slider_shape(i)].has_static);
        assert!(s.entities[&schema::link_shape(i)].has_static);
    }
    assert!(
        s.blueprint_messages > 0,
        "the blueprint travels with the file"
    );
    // The layout as written: ten views (seven of them time series) under three containers, each series with its
    // whole-run time axis, the events with their level filter, the panels' states.
    let bp = &s.blueprint_entities;
    let under = |prefix: &str, leaf: Option<&str>| {
        bp.iter()
            .filter(|e| e.starts_with(prefix))
            .filter(|e| match leaf {
                Some(l) => e.ends_with(&format!("/{l}")),
                None => e.matches('/').count() == 1,
            })
            .count()
    };
    assert_eq!(under("view/", None), 11, "{bp:#?}");
    assert_eq!(under("container/", None), 3, "{bp:#?}");
    assert_eq!(under("view/", Some("ViewContents")), 11);
    assert_eq!(under("view/", Some("TimeAxis")), 8);
    assert_eq!(under("view/", Some("TextLogRows")), 1);
    assert_eq!(under("view/", Some("ScalarAxis")), 1);
    for e in [
        "viewport",
        "time_panel",
        "blueprint_panel",
        "selection_panel",
    ] {
        assert!(bp.contains(e), "{e} missing: {bp:#?}");
    }

    // One event per master switch, in order, naming from and to (1-based) and the time.
    assert!(!out.switches.is_empty(), "the scenario switches the master");
    let texts: Vec<&str> = s.texts_under(schema::EVENTS_SWITCHES).collect();
    assert_eq!(texts.len(), out.switches.len());
    for (t, sw) in texts.iter().zip(&out.switches) {
        let expect = format!(
            "t = {:.3} s: master switch {} -> {};",
            sw.t_s,
            sw.from + 1,
            sw.to + 1
        );
        assert!(t.starts_with(&expect), "`{t}` vs `{expect}`");
    }
    // One fallback event per fallback cycle counted by the run summary.
    let f = out.summary.fallbacks;
    assert_eq!(
        s.texts_under(schema::EVENTS_FALLBACKS).count(),
        f.no_root + f.flat + f.chosen_of_many
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_failed_sink_leaves_no_file() {
    let dir = scratch("nodir");
    let file = dir.join("missing").join("x.rrd");
    let sinks = SinkOptions {
        file: Some(file.clone()),
        ..Default::default()
    };
    let err = Session::open(&sinks, "test").err().unwrap().to_string();
    assert!(err.contains("does not exist"), "{err}");
    assert!(!file.exists());
    let bad = SinkOptions {
        file: Some(dir.join("y.rrd")),
        connect: Some("http://nowhere".into()),
        ..Default::default()
    };
    assert!(Session::open(&bad, "test").is_err());
    // The file sink opened before the bad URL was refused is removed again.
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
    let _ = std::fs::remove_dir_all(&dir);
}

/// `rerun` from the PATH (the pip package rerun-sdk==0.36.3), if there is one.
fn rerun_cli() -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|d| d.join("rerun"))
        .find(|p| p.is_file())
}

fn verify_with_cli(file: &Path) {
    match rerun_cli() {
        Some(cli) => {
            let out = Command::new(cli)
                .args(["rrd", "verify"])
                .arg(file)
                .output()
                .unwrap();
            assert!(
                out.status.success(),
                "rerun rrd verify: {}{}",
                String::from_utf8_lossy(&out.stdout),
                String::from_utf8_lossy(&out.stderr)
            );
        }
        None if std::env::var_os("CI").is_some() => {
            panic!("CI must have the `rerun` CLI (pip install rerun-sdk==0.36.3) on the PATH")
        }
        None => {
            // libtest captures `eprintln!` and shows it only for a failing test; a write to the
            // stderr handle itself is not captured, so the skip is seen in a plain `cargo test`.
            let _ = writeln!(
                std::io::stderr(),
                "NOTICE: `rerun` is not on the PATH: skipping `rerun rrd verify` \
                 (pip install rerun-sdk==0.36.3)"
            );
        }
    }
}

#[test]
fn sigint_ends_the_run_and_leaves_a_valid_recording() {
    let dir = scratch("sigint");
    let file = dir.join("interrupted.rrd");
    // The default scenario stretched to a 10-minute plan: far longer than the test waits.
    let long = dir.join("long.toml");
    assert!(SCENARIO.contains("duration_s = 20.0"));
    std::fs::write(
        &long,
        SCENARIO.replace("duration_s = 20.0", "duration_s = 600.0"),
    )
    .unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_sp120"))
        .args(["run", "--scenario"])
        .arg(&long)
        .args(["--duration", "600", "--out"])
        .arg(&file)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // The temporary file appears once the recording is open, after the handler is installed.
    let started = std::time::Instant::now();
    let prefix = format!(".interrupted.rrd.{}-", child.id());
    let temporary = || {
        std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .find(|p| {
                p.file_name()
                    .unwrap()
                    .to_string_lossy()
                    .starts_with(&prefix)
            })
    };
    let tmp = loop {
        if let Some(tmp) = temporary() {
            break tmp;
        }
        assert!(
            started.elapsed().as_secs() < 120,
            "the run never started recording"
        );
        if let Some(status) = child.try_wait().unwrap() {
            panic!("sp120 exited early: {status}");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    };
    std::thread::sleep(std::time::Duration::from_millis(500));
    common::interrupt(child.id());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    // A clean stop, and then the conventional status of a process ended by SIGINT (128 + 2).
    assert_eq!(out.status.code(), Some(130), "{stderr}");
    assert!(!stderr.contains("error:"), "{stderr}");
    assert!(!tmp.exists(), "the temporary file was renamed");
    let s = recording::summarize(&file).unwrap();
    let n = s.entities[schema::COCKPIT].count(schema::TIMELINE_CYCLE);
    assert!(n > 0 && n < 60_000, "{n} cycles recorded of 60000");
    // Every per-cycle entity has the same cycles: the last batch was flushed for all of them.
    for p in schema::per_cycle_paths(AXES) {
        assert_eq!(s.entities[&p].count(schema::TIMELINE_CYCLE), n, "{p}");
    }
    let stop: Vec<&str> = s.texts_under(schema::EVENTS_FAULTS).collect();
    assert!(
        stop.iter()
            .any(|t| t.contains(&format!("stopped early on request after {n} cycles"))),
        "{stop:?}"
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains(&format!("| {n} cycles at 100 Hz")),
        "{stdout}"
    );
    verify_with_cli(&file);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_readme_lists_every_entity_of_the_schema() {
    let readme = include_str!("../README.md");
    let section = readme
        .split("\n## Recording")
        .nth(1)
        .expect("README has a ## Recording section");
    let section = section.split("\n## ").next().unwrap();
    for e in schema::TABLE {
        assert!(
            section.contains(&format!("| `{}` |", e.path)),
            "README ## Recording does not list `{}`",
            e.path
        );
    }
    assert!(section.contains("pip install rerun-sdk==0.36.3"));
}

/// Runs sp120 with every write past `limit` bytes of one file failing (RLIMIT_FSIZE, SIGXFSZ
/// ignored: the write returns EFBIG), as writes to a full disk fail with ENOSPC.
fn sp120_with_file_size_limit(args: &[&str], limit: u64) -> std::process::Output {
    use std::os::unix::process::CommandExt as _;

    let mut cmd = Command::new(env!("CARGO_BIN_EXE_sp120"));
    cmd.args(args).current_dir(env!("CARGO_MANIFEST_DIR"));
    // SAFETY: between fork and exec only async-signal-safe calls (signal, setrlimit).
    unsafe {
        cmd.pre_exec(move || {
            libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
            let lim = libc::rlimit {
                rlim_cur: limit,
                rlim_max: limit,
            };
            if libc::setrlimit(libc::RLIMIT_FSIZE, &lim) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            Ok(())
        });
    }
    cmd.output().unwrap()
}

#[test]
fn a_write_that_fails_mid_recording_fails_the_run_after_its_summary_and_leaves_nothing() {
    let dir = scratch("full");
    let rrd = dir.join("r.rrd");
    let summary = dir.join("s.json");
    // The 20 s sinusoid writes about 2 MB; the writes fail from 512 kB on.
    let out = sp120_with_file_size_limit(
        &[
            "run",
            "--scenario",
            "assets/scenarios/sinusoid.toml",
            "--plant",
            "model",
            "--out",
            rrd.to_str().unwrap(),
            "--summary",
            summary.to_str().unwrap(),
        ],
        512 * 1024,
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("r.rrd"), "the error names the file: {err}");
    assert!(err.contains("nothing was left at its name"), "{err}");
    // The run completed, and its summary is out.
    assert!(String::from_utf8_lossy(&out.stdout).contains("RMS error (rad)"));
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&summary).unwrap()).unwrap();
    assert_eq!(v["cycles"], 2000);
    // No recording and no temporary: only the summary.
    let names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names, ["s.json"], "{names:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_recording_cut_short_is_refused_by_the_footer_check() {
    // Every message of a file cut between two messages decodes; only the footer says that
    // the writer finished.
    let dir = scratch("cut");
    let file = dir.join("whole.rrd");
    common::short_recording(env!("CARGO_BIN_EXE_sp120"), &file, 2.0);
    recording::read::check_footer(&file).unwrap();
    let bytes = std::fs::read(&file).unwrap();
    let cut = dir.join("cut.rrd");
    std::fs::write(&cut, &bytes[..bytes.len() - 40]).unwrap();
    let e = recording::read::check_footer(&cut).unwrap_err().to_string();
    assert!(e.contains("cut.rrd") && e.contains("no footer"), "{e}");
    // One flipped byte in the footer's payload fails its checksum.
    let mut flipped = bytes.clone();
    let at = bytes.len() - 60;
    flipped[at] ^= 0xff;
    std::fs::write(&cut, &flipped).unwrap();
    assert!(recording::read::check_footer(&cut).is_err());
    let _ = std::fs::remove_dir_all(&dir);
}
