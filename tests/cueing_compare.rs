//! `sp120 cueing-compare`: a small comparison is the same whatever the threads, its paired
//! table is what an independent count of its CSV gives, a run that tripped is a loss and
//! never a tie, its report regenerates from its CSV files, and bad input is refused naming
//! it, with nothing written.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const CHANNELS: [&str; 6] = ["fx", "fy", "fz", "p", "q", "r"];

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("sp120-cc-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn sp120(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sp120"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run sp120")
}

/// The gentle preset's values as a preset file, labelled `gentle-file`.
const GENTLE_FILE: &str = "[cueing]\ntranslation_scale = [0.25, 0.25, 0.25]\n\
    translation_hp_rad_s = 1.5\nrotation_scale = [0.25, 0.25, 0.25]\nrotation_hp_rad_s = 0.7\n";

/// Gentle (from a file) against classical on the first 5 s of a training and a held-out
/// flight, with a supervisor limit of 3 m/s^2 that classical's brake release on the take-off
/// passes (at 4.57 s) and gentle's does not; the OMCT's surge at two frequencies.
fn small(out: &Path, preset_file: &Path, jobs: &str, force: bool) -> Output {
    let presets = format!("{},classical", preset_file.display());
    let out = out.display().to_string();
    let mut args = vec![
        "cueing-compare",
        "--presets",
        &presets,
        "--flights",
        "builtin:assets/flights/c172_takeoff_climb.csv,builtin:assets/flights/c172_climbing_turn.csv",
        "--duration",
        "5",
        "--omct-tests",
        "surge",
        "--omct-frequencies",
        "1,6.31",
        "--set",
        "supervisor.max_acceleration_m_s2=3",
        "--jobs",
        jobs,
        "--out",
        &out,
    ];
    if force {
        args.push("--force");
    }
    sp120(&args)
}

/// The CSV's rows as column -> cell.
fn csv(path: &Path) -> Vec<HashMap<String, String>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    lines
        .map(|l| {
            head.iter()
                .zip(l.split(','))
                .map(|(h, c)| (h.to_string(), c.to_string()))
                .collect()
        })
        .collect()
}

/// Two-sided exact sign test of `w` against `l`, summed in integers.
fn sign_p(w: usize, l: usize) -> f64 {
    let n = w + l;
    if n == 0 {
        return 1.0;
    }
    let c = |k: usize| (0..k).fold(1u128, |a, i| a * (n - i) as u128 / (i + 1) as u128);
    let tail: u128 = (0..=w.min(l)).map(c).sum();
    (2.0 * tail as f64 / 2f64.powi(n as i32)).min(1.0)
}

/// The paired rows of `md` for classical against gentle-file, counted again from `rows`: a
/// trip on the take-off is a loss on every channel.
fn check_paired(rows: &[HashMap<String, String>], md: &str) {
    let row = |p: &str, f: &str| {
        rows.iter()
            .find(|r| r["preset"] == p && r["flight"] == f)
            .unwrap_or_else(|| panic!("no row {p} {f}"))
    };
    for (i, c) in CHANNELS.iter().enumerate() {
        let mut per_set = Vec::new();
        let (mut w_all, mut l_all, mut t_all) = (0, 0, 0);
        for f in ["c172_takeoff_climb", "c172_climbing_turn"] {
            let (x, y) = (row("classical", f), row("gentle-file", f));
            let done = |r: &HashMap<String, String>| r["outcome"] == "completed";
            let key = format!("perceived_rms_{c}");
            let (w, l, t) = match (done(x), done(y)) {
                (false, true) => (0, 1, 0),
                (true, false) => (1, 0, 0),
                (false, false) => (0, 0, 1),
                (true, true) => {
                    let (a, b): (f64, f64) = (x[&key].parse().unwrap(), y[&key].parse().unwrap());
                    ((a < b) as usize, (a > b) as usize, (a == b) as usize)
                }
            };
            if f == "c172_takeoff_climb" {
                // A trip is a loss on every channel, never a tie.
                assert_eq!((w, l, t), (0, 1, 0), "{c}");
            }
            per_set.push(format!("{w}/{l}/{t}"));
            (w_all, l_all, t_all) = (w_all + w, l_all + l, t_all + t);
        }
        let line = format!(
            "| classical | {c} | {} | {} | {w_all}/{l_all}/{t_all} | {:.3} |",
            per_set[0],
            per_set[1],
            sign_p(w_all, l_all)
        );
        assert!(md.contains(&line), "channel {i}: no `{line}` in\n{md}");
    }
}

#[test]
fn a_small_comparison_is_deterministic_counted_right_and_a_trip_is_a_loss() {
    let dir = scratch("small");
    let file = dir.join("gentle-file.toml");
    std::fs::write(&file, GENTLE_FILE).unwrap();
    let (a, b) = (dir.join("one"), dir.join("two"));
    let out = small(&a, &file, "1", false);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // A directory with something in it takes --force, which keeps what is not its own.
    std::fs::create_dir_all(&b).unwrap();
    std::fs::write(b.join("notes.txt"), "mine").unwrap();
    let refused = small(&b, &file, "2", false);
    assert!(!refused.status.success());
    assert!(String::from_utf8_lossy(&refused.stderr).contains("not empty"));
    let out = small(&b, &file, "2", true);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        std::fs::read_to_string(b.join("notes.txt")).unwrap(),
        "mine"
    );
    for f in [
        "comparison.csv",
        "omct.csv",
        "comparison.md",
        "presets.toml",
    ] {
        assert_eq!(
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
            "{f} differs between --jobs 1 and 2"
        );
    }
    for f in ["perceived_rms.png", "omct_surge.png"] {
        assert_eq!(&std::fs::read(a.join(f)).unwrap()[..4], b"\x89PNG", "{f}");
    }
    // The file preset is the named one it copies.
    let presets: toml::Table =
        toml::from_str(&std::fs::read_to_string(a.join("presets.toml")).unwrap()).unwrap();
    let gentle = toml::Value::try_from(sp120::cueing::CueingSettings::preset("gentle").unwrap());
    assert_eq!(presets["gentle-file"]["cueing"], gentle.unwrap());

    let rows = csv(&a.join("comparison.csv"));
    assert_eq!(rows.len(), 4);
    let row = |p: &str, f: &str| {
        rows.iter()
            .find(|r| r["preset"] == p && r["flight"] == f)
            .unwrap_or_else(|| panic!("no row {p} {f}"))
    };
    let tripped = row("classical", "c172_takeoff_climb");
    assert_eq!(tripped["outcome"], "tripped");
    let t: f64 = tripped["trip_time_s"].parse().unwrap();
    assert!((4.0..5.0).contains(&t), "{t}");
    assert_eq!(tripped["trip_kind"], "Acceleration");
    assert_eq!(
        tripped["rms_roll_rad"], "",
        "a tripped run has no attitude error"
    );
    assert!(
        !tripped["perceived_rms_fx"].is_empty(),
        "its metrics until the trip"
    );
    assert_eq!(
        row("gentle-file", "c172_takeoff_climb")["outcome"],
        "completed"
    );

    // The paired table against an independent count of the CSV.
    let md = std::fs::read_to_string(a.join("comparison.md")).unwrap();
    check_paired(&rows, &md);
    assert!(
        md.contains("| classical | 0 | 1 | 0 | 1 | 1.000 |"),
        "the trips' McNemar row:\n{md}"
    );
    // The report regenerates from the CSV files alone, by the library and by the command.
    assert_eq!(sp120::cueing_compare::report_markdown(&a).unwrap(), md);
    std::fs::remove_file(a.join("comparison.md")).unwrap();
    let regen = sp120(&[
        "cueing-compare",
        "--regenerate",
        "--out",
        &a.display().to_string(),
    ]);
    assert!(
        regen.status.success(),
        "{}",
        String::from_utf8_lossy(&regen.stderr)
    );
    assert_eq!(
        std::fs::read_to_string(a.join("comparison.md")).unwrap(),
        md
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_input_is_refused_naming_it_with_nothing_written() {
    let dir = scratch("bad");
    let live = dir.join("with-live.toml");
    std::fs::write(
        &live,
        "[cueing]\ntranslation_hp_rad_s = 2.0\n[live]\nlookahead_periods = 5\n",
    )
    .unwrap();
    let unknown_key = dir.join("unknown-key.toml");
    std::fs::write(&unknown_key, "[cueing]\ntranslation_hpf = 2.0\n").unwrap();
    let live = format!("classical,{}", live.display());
    let unknown_key = format!("classical,{}", unknown_key.display());
    let flight = "builtin:assets/flights/c172_climbing_turn.csv";
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["--presets", "classical,nosuch"], "nosuch"),
        (
            vec!["--presets", "classical,/no/such/preset.toml"],
            "preset.toml",
        ),
        (vec!["--presets", &live], "live"),
        (vec!["--presets", &unknown_key], "translation_hpf"),
        (vec!["--presets", "classical,classical"], "twice"),
        (
            vec!["--flights", "builtin:assets/flights/nope.csv"],
            "nope.csv",
        ),
        (vec!["--flights", "/no/such/flight.csv"], "flight.csv"),
        (vec!["--omct-frequencies", "1,abc"], "abc"),
        (vec!["--omct-frequencies", "1,-2"], "-2"),
        (vec!["--omct-frequencies", "1,400"], "400"),
        (vec!["--duration=-1"], "duration"),
        (vec!["--controller", "sideways"], "sideways"),
        (vec!["--omct-tests", "wobble"], "wobble"),
    ];
    for (i, (extra, named)) in cases.iter().enumerate() {
        let out_dir = dir.join(format!("out{i}"));
        let out_s = out_dir.display().to_string();
        let mut args = vec!["cueing-compare"];
        for (flag, default) in [("--presets", "classical,gentle"), ("--flights", flight)] {
            if !extra.contains(&flag) {
                args.extend([flag, default]);
            }
        }
        args.extend(extra.iter().copied());
        args.extend(["--out", out_s.as_str()]);
        let out = sp120(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{extra:?} was accepted");
        assert!(
            err.contains(named),
            "{extra:?}: the error does not name `{named}`: {err}"
        );
        assert!(!err.contains("panicked"), "{extra:?}: {err}");
        assert!(!out_dir.exists(), "{extra:?} wrote {}", out_dir.display());
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_training_and_held_out_flights_are_those_of_the_flights_readme() {
    let readme = include_str!("../assets/flights/README.md");
    let names = |set: &str| -> Vec<String> {
        let row = readme
            .lines()
            .find(|l| l.starts_with(&format!("| {set} |")))
            .unwrap_or_else(|| panic!("no `{set}` row"));
        row.split('|')
            .nth(2)
            .unwrap()
            .split(',')
            .map(|s| s.trim().trim_matches('`').to_string())
            .collect()
    };
    assert_eq!(names("training"), sp120::cueing_compare::TRAINING);
    assert_eq!(names("held out"), sp120::cueing_compare::HELD_OUT);
    let builtin: Vec<&str> = sp120::motion::flight::BUILTIN
        .iter()
        .map(|(n, _)| *n)
        .collect();
    for f in sp120::cueing_compare::default_flights() {
        assert!(builtin.contains(&f.as_str()), "{f} is not built in");
    }
}
