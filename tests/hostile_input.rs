//! A standing campaign against every reader: seeded property-based tests (proptest) feed each
//! one its valid input mutated (bytes cut, inserted, flipped; hostile tokens such as NaN,
//! 1e308, unbalanced markup and separators spliced in; lines repeated) and asserting that it
//! returns, a value or an error, and never panics. An abort (an allocation failure, a stack
//! overflow) would end the test binary, which fails the run as well. Each reader prints how
//! many cases it tried; `SP120_HOSTILE_CASES` sets that number (256 by default), the seed is
//! fixed so a failure reproduces, and proptest shrinks it to a small input. Beside them: the
//! generated Slurm scripts for arbitrary paths and options, a FIFO where a whole file is read,
//! and layer names that would break `sp120 config`'s header.

mod common;

use std::io::Write as _;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::process::Command;

use proptest::prelude::*;
use proptest::test_runner::{Config as RunnerConfig, RngAlgorithm, TestRng, TestRunner};

/// Tokens that break readers: non-numbers, huge numbers, separators, markup.
const TOKENS: &[&str] = &[
    "NaN",
    "inf",
    "-inf",
    "1e308",
    "-1e308",
    "1e-320",
    "0",
    "-0",
    "99999999999999999999",
    ",",
    ",,",
    "\n",
    "\r\n",
    "#",
    "=",
    "\"",
    "'",
    "[",
    "]",
    "{",
    "}",
    "<",
    ">",
    "</",
    "/>",
    "<a>",
    "\u{feff}",
    "\u{0}",
    "é",
    "  ",
    "\t",
    "-",
    "+",
    ".",
    "e",
    "E+999",
];

#[derive(Debug, Clone)]
enum Edit {
    Delete { at: usize, len: usize },
    Insert { at: usize, token: usize },
    Flip { at: usize, byte: u8 },
    RepeatLine { at: usize },
    Truncate { at: usize },
}

fn edit() -> impl Strategy<Value = Edit> {
    let at = 0usize..1 << 20;
    prop_oneof![
        (at.clone(), 1usize..64).prop_map(|(at, len)| Edit::Delete { at, len }),
        (at.clone(), 0..TOKENS.len()).prop_map(|(at, token)| Edit::Insert { at, token }),
        (at.clone(), any::<u8>()).prop_map(|(at, byte)| Edit::Flip { at, byte }),
        at.clone().prop_map(|at| Edit::RepeatLine { at }),
        at.prop_map(|at| Edit::Truncate { at }),
    ]
}

/// `seed` with `edits` applied, positions taken modulo its length.
fn mutate(seed: &[u8], edits: &[Edit]) -> Vec<u8> {
    let mut v = seed.to_vec();
    for e in edits {
        let n = v.len().max(1);
        match *e {
            Edit::Delete { at, len } => {
                let a = at % n;
                let b = (a + len).min(v.len());
                if a < b {
                    v.drain(a..b);
                }
            }
            Edit::Insert { at, token } => {
                let a = (at % n).min(v.len());
                v.splice(a..a, TOKENS[token].bytes());
            }
            Edit::Flip { at, byte } => {
                if !v.is_empty() {
                    let a = at % v.len();
                    v[a] = byte;
                }
            }
            Edit::RepeatLine { at } => {
                let text = String::from_utf8_lossy(&v).into_owned();
                let lines: Vec<&str> = text.lines().collect();
                if !lines.is_empty() {
                    let k = at % lines.len();
                    let mut out = lines[..=k].join("\n");
                    out.push('\n');
                    out.push_str(&lines[k..].join("\n"));
                    v = out.into_bytes();
                }
            }
            Edit::Truncate { at } => v.truncate(at % n),
        }
    }
    v
}

fn cases() -> u32 {
    std::env::var("SP120_HOSTILE_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(256)
}

/// Runs `read` on `cases()` mutations of `seed` and on as many random byte strings; fails on
/// the first panic, with the input shrunk.
fn campaign(name: &str, seed: &[u8], read: impl Fn(&[u8])) {
    let config = RunnerConfig {
        cases: cases(),
        failure_persistence: None,
        ..RunnerConfig::default()
    };
    let rng = TestRng::from_seed(RngAlgorithm::ChaCha, &[7u8; 32]);
    let mut runner = TestRunner::new_with_rng(config.clone(), rng);
    let strategy = prop_oneof![
        4 => proptest::collection::vec(edit(), 1..12).prop_map(|e| (e, Vec::new())),
        1 => proptest::collection::vec(any::<u8>(), 0..512).prop_map(|b| (Vec::new(), b)),
    ];
    let tried = std::cell::Cell::new(0u32);
    let result = runner.run(&strategy, |(edits, random)| {
        tried.set(tried.get() + 1);
        let input = if edits.is_empty() {
            random
        } else {
            mutate(seed, &edits)
        };
        let outcome = catch_unwind(AssertUnwindSafe(|| read(&input)));
        prop_assert!(
            outcome.is_ok(),
            "{name} panicked on {:?}",
            String::from_utf8_lossy(&input)
        );
        Ok(())
    });
    let _ = writeln!(
        std::io::stderr(),
        "hostile input: {name}: {} cases, no panic",
        tried.get()
    );
    if let Err(e) = result {
        panic!("{e}");
    }
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

const SHIPPED_URDF: &str = include_str!("../urdf/sp120.urdf");

#[test]
fn the_urdf_reader_never_panics() {
    let settings = sp120::config::Config::shipped().unwrap().platform;
    campaign("URDF", SHIPPED_URDF.as_bytes(), |b| {
        let _ = sp120::platform::Platform::from_urdf_str(&text(b), "x.urdf", &settings);
    });
}

#[test]
fn the_toml_overlay_reader_never_panics() {
    campaign(
        "TOML overlay",
        include_bytes!("../assets/scenarios/chichi.toml"),
        |b| {
            let _ = sp120::config::Config::from_overlay_texts(&[("x.toml", &text(b))]);
        },
    );
}

#[test]
fn the_ground_motion_readers_never_panic() {
    let csv = include_str!("../assets/ground_motions/CHICHI_TCU084_271.csv");
    let head: String = csv.lines().take(300).collect::<Vec<_>>().join("\n");
    campaign("ground-motion CSV", head.as_bytes(), |b| {
        let _ = sp120::motion::ground::parse_csv(&text(b), "x.csv");
    });
    let rec = sp120::motion::ground::parse_csv(&head, "x.csv").unwrap();
    let at2 = sp120::motion::ground::format_at2(&rec);
    campaign("ground-motion AT2", at2.as_bytes(), |b| {
        let _ = sp120::motion::ground::parse_at2(&text(b), "x.at2");
    });
}

#[test]
fn the_pose_and_flight_log_readers_never_panic() {
    let pose = "# poses\ntime_s,x_m,y_m,z_m,roll_rad,pitch_rad,yaw_rad\n0,0,0,1.3,0,0,0\n\
                0.5,0.01,0,1.3,0.01,0,0\n1,0.02,0.01,1.31,0,0.01,0\n";
    campaign("pose CSV", pose.as_bytes(), |b| {
        let _ = sp120::motion::PoseCsv::parse(&text(b), "x.csv");
    });
    let flight = include_str!("../assets/flights/c172_climbing_turn.csv");
    let head: String = flight.lines().take(60).collect::<Vec<_>>().join("\n");
    let config = sp120::config::Config::shipped().unwrap();
    let platform = sp120::platform::Platform::shipped(&config.platform).unwrap();
    let limits = &config.motion.flight_csv;
    let margins = sp120::mca::Margins {
        stroke_margin_m: limits.stroke_margin_m,
        gap_margin_m: limits.gap_margin_m,
        min_link_clearance_m: limits.min_link_clearance_m,
        max_slider_acceleration_m_s2: config.supervisor.max_acceleration_m_s2,
    };
    campaign("flight CSV", head.as_bytes(), |b| {
        if let Ok(log) = sp120::motion::FlightLog::parse(&text(b), "x.csv") {
            let _ = log.cues(&config.cueing, &config.perception, &platform, margins);
        }
    });
}

#[test]
fn the_drive_description_reader_never_panics() {
    campaign(
        "drive description",
        sp120::backend::drives::SHIPPED_DRIVES_TOML.as_bytes(),
        |b| {
            let _ = sp120::backend::drives::DriveDescription::from_str(&text(b), "x.toml");
        },
    );
}

#[test]
fn the_packet_readers_and_gate_never_panic() {
    let level = sp120::cueing::AircraftState {
        t_s: 0.0,
        specific_force_frd_m_s2: [0.0, 0.0, -9.8],
        omega_frd_rad_s: [0.0; 3],
        attitude_rad: [0.0; 3],
    };
    for protocol in [
        sp120::cueing::Protocol::FgNetFdm,
        sp120::cueing::Protocol::XPlane,
    ] {
        let packet = protocol.encode(&level);
        let gate = std::cell::RefCell::new(sp120::cueing::Gate::new(
            sp120::config::Config::shipped().unwrap().live.gate(),
        ));
        let t = std::cell::Cell::new(0.0);
        campaign(&format!("{} packet", protocol.scheme()), &packet, |b| {
            t.set(t.get() + 0.01);
            let _ = gate.borrow_mut().packet(protocol, b, t.get());
        });
    }
}

#[test]
fn the_baseline_and_recording_readers_never_panic() {
    let dir = std::env::temp_dir().join(format!("sp120-hostile-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("case");
    campaign(
        "regress baseline",
        include_bytes!("../tests/baselines/chichi.json"),
        |b| {
            std::fs::write(&file, b).unwrap();
            let _ = sp120::baseline::Baseline::read(&file);
        },
    );
    // A small recording: a one-second model-plant run.
    let rrd = dir.join("seed.rrd");
    common::short_recording(env!("CARGO_BIN_EXE_sp120"), &rrd, 1.0);
    let seed = std::fs::read(&rrd).unwrap();
    let case = dir.join("case.rrd");
    campaign("recording (.rrd) for view", &seed, |b| {
        std::fs::write(&case, b).unwrap();
        let _ = sp120::recording::summarize(&case);
        let _ = sp120::recording::read::check_footer(&case);
    });
    let _ = std::fs::remove_dir_all(&dir);
}

/// Printable characters that mean something to bash or to Slurm's directive parser.
const SHELL_SPECIAL: &[char] = &[
    ' ', '#', '\'', '"', '`', '$', '(', ')', ';', '&', '|', '\\', '*', '/', '=', '{', '}', '!',
    '~', 'é', '\u{2028}',
];
/// Control characters, which end a line or garble it.
const CONTROL: &[char] = &['\n', '\r', '\t', '\u{0}', '\u{1b}', '\u{7f}', '\u{85}'];

/// Mostly printable text full of shell syntax (which must be quoted), sometimes any text with
/// control characters (which must be refused).
fn script_text() -> impl Strategy<Value = String> {
    use proptest::sample::select;
    let printable = prop_oneof![2 => select(SHELL_SPECIAL), 3 => proptest::char::range('a', 'z')];
    let any_char = prop_oneof![
        1 => select(CONTROL),
        1 => any::<char>(),
        2 => select(SHELL_SPECIAL),
        2 => proptest::char::range('a', 'z'),
    ];
    prop_oneof![
        4 => proptest::collection::vec(printable, 0..24).prop_map(String::from_iter),
        1 => proptest::collection::vec(any_char, 0..24).prop_map(String::from_iter),
    ]
}

/// Where a script breaks: a line holding a control character, or an `#SBATCH` line after the
/// first line that is not a comment (Slurm reads none past it).
fn script_breach(script: &str) -> Option<String> {
    let mut in_header = true;
    for (i, line) in script.lines().enumerate() {
        if let Some(c) = line.chars().find(|c| c.is_control()) {
            return Some(format!("line {} holds {c:?}", i + 1));
        }
        if !line.starts_with('#') {
            in_header = false;
        } else if line.starts_with("#SBATCH") && !in_header {
            return Some(format!("line {}: #SBATCH after the header", i + 1));
        }
    }
    None
}

#[test]
fn the_slurm_scripts_refuse_or_keep_every_line_whole() {
    // Arbitrary paths, partition and time limit: either the scripts are refused, or no line
    // holds a control character, the #SBATCH block is whole at the top, and bash parses them.
    let config = RunnerConfig {
        cases: cases(),
        failure_persistence: None,
        ..RunnerConfig::default()
    };
    let rng = TestRng::from_seed(RngAlgorithm::ChaCha, &[7u8; 32]);
    let mut runner = TestRunner::new_with_rng(config, rng);
    let strategy = (
        script_text(),
        script_text(),
        script_text(),
        proptest::option::weighted(0.3, script_text()),
        proptest::option::weighted(0.3, script_text()),
    );
    let (tried, refused) = (std::cell::Cell::new(0u32), std::cell::Cell::new(0u32));
    let result = runner.run(&strategy, |(spec, out, bin, partition, time)| {
        tried.set(tried.get() + 1);
        let spec = format!("/s/{spec}.toml");
        let job = sp120::study::SlurmJob::new(
            std::path::Path::new(&spec),
            std::path::Path::new(&format!("/o/{out}")),
            3,
            std::path::Path::new(&format!("/b/{bin}")),
        );
        let Ok(mut job) = job else {
            refused.set(refused.get() + 1);
            return Ok(());
        };
        job.partition = partition;
        job.time_limit = time;
        let scripts = [job.array_script(), job.merge_script(), job.submit_script()];
        if scripts.iter().any(Result::is_err) {
            refused.set(refused.get() + 1);
            return Ok(());
        }
        for script in scripts.into_iter().flatten() {
            prop_assert!(
                script_breach(&script).is_none(),
                "{:?} in {script}",
                script_breach(&script)
            );
            prop_assert!(script.starts_with("#!/bin/bash\n"));
            let check = std::process::Command::new("bash")
                .args(["-n", "-c", &script])
                .output()
                .map_err(|e| TestCaseError::fail(e.to_string()))?;
            prop_assert!(
                check.status.success(),
                "bash -n: {} in {script}",
                String::from_utf8_lossy(&check.stderr)
            );
        }
        Ok(())
    });
    let _ = writeln!(
        std::io::stderr(),
        "hostile input: Slurm scripts: {} cases, {} refused, the rest whole and parsed by bash",
        tried.get(),
        refused.get()
    );
    assert!(
        refused.get() < tried.get(),
        "every case refused: the campaign tried nothing"
    );
    if let Err(e) = result {
        panic!("{e}");
    }
}

fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("sp120-hostile-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs sp120 with `args`, stdin closed; ends it after 20 s if it has not exited by then.
fn bounded(args: &[&str]) -> (Option<i32>, String) {
    use std::io::Read as _;
    let mut child = Command::new(env!("CARGO_BIN_EXE_sp120"))
        .args(args)
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let status = (0..200).find_map(|_| {
        std::thread::sleep(std::time::Duration::from_millis(100));
        child.try_wait().unwrap()
    });
    if status.is_none() {
        let _ = child.kill();
        let _ = child.wait();
    }
    let mut err = String::new();
    let _ = child.stderr.take().unwrap().read_to_string(&mut err);
    (status.and_then(|s| s.code()), err)
}

#[test]
fn a_fifo_where_a_whole_file_is_read_is_refused_at_once_naming_it() {
    // Opening a FIFO that nobody writes never returns (only SIGKILL ended these), so every
    // reader of a whole file looks at what the path is before opening it.
    let dir = scratch("fifo");
    let fifo = dir.join("f.csv");
    let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
    // SAFETY: a valid NUL-terminated path.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
    let f = fifo.to_str().unwrap();
    let (pair, csv) = (format!("{f},{f}"), format!("csv:{f}"));
    for args in [
        &["run", "--ground-motion", &pair, "--no-record"][..],
        &["config", "--config", f],
        &["run", "--backend", "emulated", "--drives", f, "--no-record"],
        &["live", "--source", &csv],
        &["view", f],
    ] {
        let (code, err) = bounded(args);
        assert_eq!(code, Some(1), "{args:?}: {err}");
        assert!(
            err.contains(&format!("{f} is a FIFO: it must be a regular file")),
            "{args:?}: {err}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn config_output_reads_back_whatever_its_layer_names_hold() {
    // A line break in a layer's name (a path, a --set) used to end the header's comment and
    // write live TOML; a control character in a value is refused naming the key.
    let dir = scratch("roundtrip");
    let sub = dir.join("a\n[servo]\nforce_limit_n = 1\n#");
    std::fs::create_dir_all(&sub).unwrap();
    let overlay = sub.join("o.toml");
    std::fs::write(&overlay, "[servo]\nforce_limit_n = 700.0\n").unwrap();
    let first = Command::new(env!("CARGO_BIN_EXE_sp120"))
        .arg("config")
        .arg("--config")
        .arg(&overlay)
        .output()
        .unwrap();
    assert!(first.status.success());
    let text = String::from_utf8(first.stdout).unwrap();
    let resolved = dir.join("resolved.toml");
    std::fs::write(&resolved, &text).unwrap();
    let again = Command::new(env!("CARGO_BIN_EXE_sp120"))
        .args(["config", "--no-scenario", "--config"])
        .arg(&resolved)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&again.stderr);
    assert!(again.status.success(), "{err}");
    assert!(text.contains("force_limit_n = 700.0"), "{text}");
    assert!(String::from_utf8_lossy(&again.stdout).contains("force_limit_n = 700.0"));
    let (code, err) = bounded(&["config", "--set", "run.name=a\n[servo]\nforce_limit_n=1"]);
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains("`run.name` (set by --set run.name=a\\n[servo]\\nforce_limit_n=1): the control character `\\n`"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
