//! Studies: a point's numbers do not depend on the parallelism, the shard or a resume after a
//! kill; a bad spec is refused before any run, naming what is wrong.

use std::path::{Path, PathBuf};
use std::process::Command;

use sp120::study::{RunOptions, Shard, Study};

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("sp120-study-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The shipped smoke study with its paths made absolute, and `extra` appended to its axes.
fn spec(dir: &Path, plant: &str, extra_axes: &str) -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = format!(
        "scenario = \"{}\"\ncontrollers = [\"switching\", \"fixed:1\", \"independent\"]\n\
         [records]\ndir = \"{}\"\nrsn = [68, 1158]\n[axes]\n\"plant.kind\" = [\"{plant}\"]\n\
         \"run.duration_s\" = [20.0]\n\"servo.force_limit_n\" = [700.0, 800.0]\n{extra_axes}",
        root.join("assets/scenarios/chichi.toml").display(),
        root.join("assets/ground_motions/dev").display(),
    );
    let path = dir.join("spec.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// The rows of runs.csv sorted by point, without the wall-time column.
fn rows(out: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(out.join("runs.csv")).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    assert!(header.ends_with(",wall_s"), "{header}");
    let mut rows: Vec<(usize, String)> = lines
        .map(|l| {
            let point = l.split(',').next().unwrap().parse().unwrap();
            (point, l[..l.rfind(',').unwrap()].to_string())
        })
        .collect();
    rows.sort();
    rows.into_iter().map(|(_, l)| l).collect()
}

fn options(out: &Path, jobs: usize) -> RunOptions {
    RunOptions {
        out: out.to_path_buf(),
        jobs,
        resume: false,
        shard: None,
        record: false,
    }
}

#[test]
fn rows_do_not_depend_on_jobs_or_shards() {
    let dir = scratch("jobs");
    let study = Study::read(&spec(&dir, "model", "")).unwrap();
    assert_eq!(study.points_len(), 12);
    let (one, two) = (dir.join("one"), dir.join("two"));
    study.run(&options(&one, 1), &|_| {}).unwrap();
    study.run(&options(&two, 2), &|_| {}).unwrap();
    let reference = rows(&one);
    assert_eq!(reference.len(), 12);
    assert!(
        reference.iter().all(|r| r.contains(",completed,")),
        "{reference:#?}"
    );
    assert_eq!(rows(&two), reference);
    // Two shards together are the whole study, each point once.
    let mut joined = Vec::new();
    for i in 1..=2 {
        let out = dir.join(format!("shard{i}"));
        let o = RunOptions {
            shard: Some(Shard { index: i, count: 2 }),
            ..options(&out, 2)
        };
        assert_eq!(study.run(&o, &|_| {}).unwrap().ran, 6);
        joined.extend(rows(&out));
    }
    joined.sort_by_key(|r| r.split(',').next().unwrap().parse::<usize>().unwrap());
    assert_eq!(joined, reference);
    // merge joins them; a part twice or a part missing is refused, naming a point.
    let parts = [dir.join("shard1"), dir.join("shard2")];
    let merged = dir.join("merged");
    assert_eq!(sp120::study::merge(&parts, &merged).unwrap(), 12);
    assert_eq!(rows(&merged), reference);
    let twice = sp120::study::merge(&[parts[0].clone(), parts[0].clone()], &dir.join("m2"))
        .unwrap_err()
        .to_string();
    // The first row of the file, whichever point finished first, is the one named.
    let first = std::fs::read_to_string(parts[0].join("runs.csv")).unwrap();
    let first = first
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .to_string();
    assert!(
        twice.contains(&format!("point {first} is also in")),
        "{twice}"
    );
    let missing = sp120::study::merge(&parts[..1], &dir.join("m3"))
        .unwrap_err()
        .to_string();
    assert!(
        missing.contains("6 of 12 points are missing") && missing.contains("1, 3, 5"),
        "{missing}"
    );
    // The manifest holds the spec, the base configuration and the version.
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(one.join("study.json")).unwrap()).unwrap();
    assert_eq!(manifest["points"], 12);
    assert_eq!(manifest["base_config"]["servo"]["force_limit_n"], 800.0);
    assert_eq!(manifest["sp120_version"], env!("CARGO_PKG_VERSION"));
    // The report draws the ratio against the force limit, its one axis with two values.
    let md = sp120::study::report(&one).unwrap();
    assert!(md.contains("![ratio_vs_servo_force_limit_n.png]"), "{md}");
    let png = std::fs::read(one.join("ratio_vs_servo_force_limit_n.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
}

#[test]
fn a_killed_study_resumes_with_only_the_missing_points_and_the_same_rows() {
    let dir = scratch("resume");
    let spec = spec(&dir, "rapier", "");
    let reference = dir.join("reference");
    Study::read(&spec)
        .unwrap()
        .run(&options(&reference, 2), &|_| {})
        .unwrap();
    let out = dir.join("killed");
    let mut child = Command::new(env!("CARGO_BIN_EXE_sp120"))
        .args(["study", "run", "--jobs", "1", "--out"])
        .arg(&out)
        .arg(&spec)
        .spawn()
        .unwrap();
    let csv = out.join("runs.csv");
    let started = std::time::Instant::now();
    // Kill it once two rows are in: at most the run in flight is lost.
    loop {
        let n = std::fs::read_to_string(&csv).map_or(0, |t| t.lines().count());
        if n >= 3 {
            break;
        }
        assert!(started.elapsed().as_secs() < 120, "no rows appeared");
        assert!(
            child.try_wait().unwrap().is_none(),
            "finished before the kill"
        );
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let kept = rows(&out).len();
    assert!((2..12).contains(&kept), "{kept} rows before the resume");
    // A row cut short by the kill is dropped and run again.
    let mut text = std::fs::read_to_string(&csv).unwrap();
    text.push_str("99,RSN68,switch");
    std::fs::write(&csv, text).unwrap();
    let out_resume = Command::new(env!("CARGO_BIN_EXE_sp120"))
        .args(["study", "run", "--resume", "--out"])
        .arg(&out)
        .arg(&spec)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out_resume.stdout);
    assert!(
        out_resume.status.success(),
        "{}",
        String::from_utf8_lossy(&out_resume.stderr)
    );
    assert!(
        stdout.contains(&format!("{} run now, {kept} already in", 12 - kept)),
        "{stdout}"
    );
    assert_eq!(rows(&out), rows(&reference));
}

#[test]
fn a_bad_spec_is_refused_before_any_run_naming_what_is_wrong() {
    let dir = scratch("bad");
    let good = std::fs::read_to_string(spec(&dir, "model", "")).unwrap();
    let cases = [
        (good.replace("controllers =", "controlers ="), "controlers"),
        (
            good.replace("[axes]", "[axes]\n\"servo.force_limit\" = [1.0]"),
            "servo.force_limit",
        ),
        (
            good.replace(
                "[axes]",
                "[axes]\n\"servo.position_gain_v_per_m\" = [\"high\"]",
            ),
            "position_gain_v_per_m",
        ),
        (good.replace("rsn = [68, 1158]", "rsn = [68, 4]"), "RSN 4"),
        (
            good.replace(
                "rsn = [68, 1158]",
                "rsn = [68]\npairs = [[\"nothere_x.csv\", \"nothere_y.csv\"]]",
            ),
            "nothere_x.csv",
        ),
        (
            good.replace(
                "controllers = [\"switching\", \"fixed:1\", \"independent\"]",
                "controllers = []",
            ),
            "empty",
        ),
        (good.replace("[700.0, 800.0]", "[]"), "no values"),
    ];
    for (text, needle) in cases {
        let path = dir.join("bad.toml");
        std::fs::write(&path, &text).unwrap();
        let out = Command::new(env!("CARGO_BIN_EXE_sp120"))
            .args(["study", "run", "--out"])
            .arg(dir.join("out"))
            .arg(&path)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{needle}: accepted");
        assert!(
            err.contains(needle) && err.contains("bad.toml"),
            "{needle}: {err}"
        );
        assert!(!dir.join("out").exists(), "{needle}: a run started");
    }
    let out = Command::new(env!("CARGO_BIN_EXE_sp120"))
        .args(["study", "run", "--shard", "3/2", "--out"])
        .arg(dir.join("out"))
        .arg(dir.join("spec.toml"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("shard 3/2"));
}

#[test]
fn the_report_computes_the_ratios_by_hand_from_runs_csv_alone() {
    // Three records; fixed:1 is best on R1 and R3, fixed:2 on R2; switching trips on R3.
    let dir = scratch("report");
    let axes = vec![(
        "servo.force_limit_n".to_string(),
        vec![toml::Value::Float(700.0)],
    )];
    let header = sp120::study::header(&axes);
    let width = header.split(',').count();
    let col = |name: &str| header.split(',').position(|h| h == name).unwrap();
    let mut csv = format!("{header}\n");
    let runs = [
        ("R1", "switching", Some(1.0)),
        ("R1", "fixed:1", Some(2.0)),
        ("R1", "fixed:2", Some(4.0)),
        ("R2", "switching", Some(1.0)),
        ("R2", "fixed:1", Some(4.0)),
        ("R2", "fixed:2", Some(2.0)),
        ("R3", "switching", None),
        ("R3", "fixed:1", Some(2.0)),
        ("R3", "fixed:2", Some(2.0)),
    ];
    for (i, (record, controller, score)) in runs.iter().enumerate() {
        let mut cells = vec![String::new(); width];
        cells[0] = i.to_string();
        cells[1] = record.to_string();
        cells[2] = controller.to_string();
        cells[3] = "700.0".into();
        match score {
            Some(s) => {
                cells[col("outcome")] = "completed".into();
                cells[col("rms_roll_rad")] = format!("{s:e}");
                cells[col("rms_pitch_rad")] = "0e0".into();
                cells[col("rms_yaw_rad")] = "0e0".into();
            }
            None => {
                cells[col("outcome")] = "tripped".into();
                cells[col("error")] = "\"safety stop, axis 2\"".into();
            }
        }
        csv.push_str(&cells.join(","));
        csv.push('\n');
    }
    std::fs::write(dir.join("runs.csv"), csv).unwrap();
    let md = sp120::study::report(&dir).unwrap();
    assert_eq!(std::fs::read_to_string(dir.join("report.md")).unwrap(), md);
    let row = md.lines().find(|l| l.starts_with("| switching |")).unwrap();
    let entries: Vec<&str> = row.split(" | ").collect();
    // Oracle: 2 on every record, so 0.5, 0.5 and a loss: median 0.5, two of three won.
    assert!(
        entries[1].starts_with("0.500 [") && entries[1].ends_with("(2/3)"),
        "{row}"
    );
    // Median fixed: 3, 3, 2: ratios 1/3, 1/3, loss.
    assert!(entries[2].starts_with("0.333 ["), "{row}");
    // Leave-one-out: on R1 the others pick fixed:2 (4), on R2 fixed:1 (4): 0.25, 0.25, loss.
    assert!(entries[3].starts_with("0.250 ["), "{row}");
    assert!(md.contains("switching 1"), "{md}");
}

#[test]
fn the_slurm_scripts_run_each_shard_and_merge_to_the_local_rows() {
    // The scripts are bash with #SBATCH comments: run by hand with the task index Slurm sets,
    // they must give the local run's rows (tests/slurm/roundtrip.sh does it on a real Slurm).
    let dir = scratch("slurm");
    let spec = spec(&dir, "model", "");
    let study = Study::read(&spec).unwrap();
    let local = dir.join("local");
    study.run(&options(&local, 2), &|_| {}).unwrap();
    let out = dir.join("cluster");
    let bin = env!("CARGO_BIN_EXE_sp120");
    let status = Command::new(bin)
        .args(["study", "slurm"])
        .arg(&spec)
        .arg("--out")
        .arg(&out)
        .args(["--array", "2"])
        .status()
        .unwrap();
    assert!(status.success());
    for task in ["1", "2"] {
        let status = Command::new("bash")
            .arg(out.join("slurm/array.sbatch"))
            .env("SLURM_ARRAY_TASK_ID", task)
            .env("SLURM_CPUS_PER_TASK", "1")
            .status()
            .unwrap();
        assert!(status.success(), "task {task}");
        assert_eq!(rows(&out.join("parts").join(task)).len(), 6);
    }
    let merged = Command::new("bash")
        .arg(out.join("slurm/merge.sbatch"))
        .output()
        .unwrap();
    assert!(merged.status.success(), "{merged:?}");
    assert_eq!(rows(&out), rows(&local));
    assert!(out.join("report.md").is_file());
    // More tasks than points is refused before anything is written.
    let refused = Command::new(bin)
        .args(["study", "slurm"])
        .arg(&spec)
        .arg("--out")
        .arg(dir.join("none"))
        .args(["--array", "13"])
        .output()
        .unwrap();
    assert!(!refused.status.success());
    let err = String::from_utf8_lossy(&refused.stderr);
    assert!(
        err.contains("--array 13") && err.contains("12 points"),
        "{err}"
    );
    assert!(!dir.join("none").exists());
}

#[test]
fn the_report_draws_the_regime_map_and_the_scatter_when_force_and_amplitude_vary() {
    let dir = scratch("regime");
    let axes = vec![
        (
            "motion.ground_motion.scale_fraction".to_string(),
            vec![toml::Value::Float(1.0)],
        ),
        (
            "servo.force_limit_n".to_string(),
            vec![toml::Value::Float(600.0), toml::Value::Float(800.0)],
        ),
    ];
    let header = sp120::study::header(&axes);
    let width = header.split(',').count();
    let col = |name: &str| header.split(',').position(|h| h == name).unwrap();
    let mut csv = format!("{header}\n");
    let mut i = 0;
    for force in ["600.0", "800.0"] {
        for record in ["R1", "R2"] {
            for (controller, score) in [("switching", 1.0), ("fixed:1", 2.0), ("fixed:2", 3.0)] {
                let mut cells = vec![String::new(); width];
                cells[0] = i.to_string();
                cells[1] = record.into();
                cells[2] = controller.into();
                cells[col("motion.ground_motion.scale_fraction")] = "1.0".into();
                cells[col("servo.force_limit_n")] = force.into();
                cells[col("outcome")] = "completed".into();
                cells[col("rms_roll_rad")] = format!("{score:e}");
                cells[col("rms_pitch_rad")] = "0e0".into();
                cells[col("rms_yaw_rad")] = "0e0".into();
                csv.push_str(&cells.join(","));
                csv.push('\n');
                i += 1;
            }
        }
    }
    std::fs::write(dir.join("runs.csv"), csv).unwrap();
    let md = sp120::study::report(&dir).unwrap();
    for figure in ["regime_switching.png", "scatter_records.png"] {
        assert!(md.contains(&format!("![{figure}]")), "{md}");
        let png = std::fs::read(dir.join(figure)).unwrap();
        assert_eq!(&png[1..4], b"PNG");
    }
    // No map for a controller that is a fixed master.
    assert!(!dir.join("regime_fixed_1.png").exists());
}

#[test]
fn record_writes_one_readable_recording_per_point() {
    let dir = scratch("record");
    let text = std::fs::read_to_string(spec(&dir, "model", ""))
        .unwrap()
        .replace("rsn = [68, 1158]", "rsn = [68]")
        .replace("[700.0, 800.0]", "[800.0]")
        .replace("[20.0]", "[2.0]");
    std::fs::write(dir.join("spec.toml"), text).unwrap();
    let study = Study::read(&dir.join("spec.toml")).unwrap();
    let out = dir.join("out");
    let o = RunOptions {
        record: true,
        ..options(&out, 2)
    };
    study.run(&o, &|_| {}).unwrap();
    let mut files: Vec<String> = std::fs::read_dir(out.join("recordings"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    files.sort();
    assert_eq!(files, ["point-0.rrd", "point-1.rrd", "point-2.rrd"]);
    // The same rows as without recordings, and each file a complete Rerun recording.
    let bare = dir.join("bare");
    study.run(&options(&bare, 2), &|_| {}).unwrap();
    assert_eq!(rows(&out), rows(&bare));
    // Decoded by rerun's own decoder: every cycle of the row's run is on the cycle timeline.
    let text = std::fs::read_to_string(out.join("runs.csv")).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let cycles_col = header.iter().position(|h| *h == "cycles").unwrap();
    for line in text.lines().skip(1) {
        let cells: Vec<&str> = line.split(',').collect();
        let cycles: usize = cells[cycles_col].parse().unwrap();
        let summary = sp120::recording::read::summarize(
            &out.join("recordings")
                .join(format!("point-{}.rrd", cells[0])),
        )
        .unwrap();
        let on_cycle = summary
            .entities
            .values()
            .map(|e| e.count(sp120::recording::schema::TIMELINE_CYCLE))
            .max()
            .unwrap();
        assert!(cycles > 100 && on_cycle == cycles, "{on_cycle} of {cycles}");
    }
}

#[test]
fn the_committed_regime_report_regenerates_from_its_runs_csv_alone() {
    // What the README quotes: the report of the shipped runs.csv, rewritten by this build.
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/studies/regime");
    let dir = scratch("regime-again");
    std::fs::copy(shipped.join("runs.csv"), dir.join("runs.csv")).unwrap();
    let md = sp120::study::report(&dir).unwrap();
    assert_eq!(
        md,
        std::fs::read_to_string(shipped.join("report.md")).unwrap()
    );
    for figure in [
        "regime_switching.png",
        "regime_governed.png",
        "scatter_records.png",
    ] {
        assert!(md.contains(&format!("![{figure}]")), "{figure}");
        assert!(dir.join(figure).is_file());
    }
    assert_eq!(md.matches("\n## ").count(), 30);
}
