//! Studies: a point's numbers do not depend on the parallelism, the shard or a resume after a
//! kill; a bad spec is refused before any run, naming what is wrong.

use std::path::{Path, PathBuf};
use std::process::Command;

use sp120::study::{OutMode, RunOptions, Shard, Study};

mod committed;
mod hostile;
mod integrity;
mod report;
mod tune;

pub(crate) fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("sp120-study-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The shipped smoke study with its paths made absolute, and `extra` appended to its axes.
pub(crate) fn spec(dir: &Path, plant: &str, extra_axes: &str) -> PathBuf {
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
pub(crate) fn rows(out: &Path) -> Vec<String> {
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

pub(crate) fn options(out: &Path, jobs: usize) -> RunOptions {
    RunOptions {
        out: out.to_path_buf(),
        jobs,
        mode: OutMode::Fresh,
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
    // The part's first point (cells 0 and 2 are in part 1) is the one named.
    assert!(twice.contains("point 0 is also in"), "{twice}");
    let missing = sp120::study::merge(&parts[..1], &dir.join("m3"))
        .unwrap_err()
        .to_string();
    assert!(
        // A shard holds whole cells (3 controllers each): part 1 has cells 1 and 3.
        missing.contains("6 of the 12 points are missing") && missing.contains("3, 4, 5, 9"),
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

/// Two development records replayed filling the workspace, motors sized at `fraction` of each
/// record's peak load, a following-error window of `window_m`, five controllers on the model
/// plant: the supervisor stops them at different times.
fn tripping_spec(dir: &Path, fraction: f64, window_m: f64) -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = format!(
        "scenario = \"{}\"\ncontrollers = [\"switching\", \"fixed:1\", \"fixed:2\", \
         \"independent\", \"governed\"]\n[records]\ndir = \"{}\"\nrsn = [68, 1158]\n[axes]\n\
         \"plant.kind\" = [\"model\"]\n\"run.duration_s\" = [30.0]\n\
         \"motion.ground_motion.max_scale\" = [20.0]\n\
         \"servo.force_limit_fraction\" = [{fraction:?}]\n\
         \"supervisor.following_error_m\" = [{window_m:?}]\n",
        root.join("assets/scenarios/chichi.toml").display(),
        root.join("assets/ground_motions/dev").display(),
    );
    let path = dir.join("trips.toml");
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn every_run_is_judged_over_each_shorter_run_of_its_cell_and_trips_are_paired() {
    let dir = scratch("trips");
    let study = Study::read(&tripping_spec(&dir, 0.5, 0.01)).unwrap();
    let out = dir.join("out");
    study.run(&options(&out, 2), &|_| {}).unwrap();
    let text = std::fs::read_to_string(out.join("runs.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    let (rec, outcome, cycles, horizons, scale, force) = (
        col("record"),
        col("outcome"),
        col("cycles"),
        col("horizons"),
        col("scale"),
        col("force_limit_n"),
    );
    // Quoted error texts hold commas: split on the cells before them only.
    let rows: Vec<Vec<String>> = lines
        .map(|l| {
            let mut cells = Vec::new();
            let (mut cell, mut quoted) = (String::new(), false);
            for c in l.chars() {
                match c {
                    '"' => quoted = !quoted,
                    ',' if !quoted => cells.push(std::mem::take(&mut cell)),
                    c => cell.push(c),
                }
            }
            cells.push(cell);
            cells
        })
        .collect();
    assert_eq!(rows.len(), 10);
    let tripped = rows.iter().filter(|r| r[outcome] == "tripped").count();
    assert!(tripped >= 2, "{tripped} trips: the spec must make some");
    for r in &rows {
        // Amplified records, and the force limit resolved in newtons.
        assert!(r[scale].parse::<f64>().unwrap() > 1.0, "{r:?}");
        assert!(r[force].parse::<f64>().unwrap() > 100.0, "{r:?}");
        let own: usize = r[cycles].parse().unwrap();
        let mut shorter: Vec<usize> = rows
            .iter()
            .filter(|o| o[rec] == r[rec])
            .map(|o| o[cycles].parse::<usize>().unwrap())
            .filter(|n| *n < own)
            .collect();
        shorter.sort_unstable();
        shorter.dedup();
        let listed: Vec<usize> = r[horizons]
            .split(';')
            .filter(|e| !e.is_empty())
            .map(|e| e.split(' ').next().unwrap().parse().unwrap())
            .collect();
        assert_eq!(listed, shorter, "{r:?}");
    }
    let md = sp120::study::report(&out).unwrap();
    assert!(md.contains("Trips, paired"), "{md}");
    assert!(md.contains("| switching | independent |"), "{md}");
    // A cell where every run trips has no Pareto figure (it plots completed runs' medians).
    assert!(out.join("ties.csv").exists());
}

#[test]
fn a_force_fraction_below_the_weight_is_refused_before_any_run() {
    let dir = scratch("fraction");
    let spec = tripping_spec(&dir, 0.05, 0.01);
    let out = Command::new(env!("CARGO_BIN_EXE_sp120"))
        .args(["study", "run", "--out"])
        .arg(dir.join("out"))
        .arg(&spec)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        err.contains("servo.force_limit_fraction")
            && err.contains("0.05")
            && err.contains("weights"),
        "{err}"
    );
    assert!(!dir.join("out").join("runs.csv").exists(), "a run started");
}
