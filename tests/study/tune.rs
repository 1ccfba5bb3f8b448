//! `sp120 tune`: a tiny tuning (two parameters, four candidates, two generations, 5 s of the
//! shipped take-off) is the same at any `--jobs` and across an interruption and a resume; its
//! best is the least feasible row and reproduces from `best.toml`; a bad spec is refused naming
//! the file and the key with nothing written; the CMA-ES wrapper finds a sphere's minimum.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use sp120::config::ConfigSources;
use sp120::tune::search::Search;
use sp120::tune::{CandidateScore, OutMode, Progress, TuneOptions, Tuning};

use super::scratch;

const TINY: &str = r#"base = "classical"
training = ["builtin:assets/flights/c172_takeoff_climb.csv"]
held_out = ["builtin:assets/flights/c172_climbing_turn.csv"]
duration_s = 5.0
seed = 7
population = 4
generations = 2
sigma0 = 0.3
[parameters]
"cueing.translation_scale[0]" = [0.1, 1.0]
"cueing.rotation_hp_rad_s" = [0.3, 3.0]
"#;

fn spec(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

fn tune(
    spec: &Path,
    out: &Path,
    jobs: usize,
    mode: OutMode,
    stop_after: Option<usize>,
) -> sp120::tune::TuneSummary {
    let tuning = Tuning::read(spec).unwrap();
    let stop = AtomicBool::new(false);
    let on = |p: Progress| {
        if let (Progress::Generation { generation, .. }, Some(last)) = (p, stop_after) {
            if generation == last {
                stop.store(true, Ordering::SeqCst);
            }
        }
    };
    let options = TuneOptions {
        out: out.to_path_buf(),
        jobs,
        mode,
    };
    tuning.run(&options, &stop, &on).unwrap()
}

fn read(dir: &Path, file: &str) -> String {
    std::fs::read_to_string(dir.join(file)).unwrap()
}

/// `best.toml` without its comments (which name the output directory).
fn cueing(dir: &Path) -> String {
    let text = read(dir, "best.toml");
    assert!(text.contains("[cueing]"), "{text}");
    text.lines()
        .filter(|l| !l.starts_with('#'))
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn a_tiny_tuning_is_the_same_at_any_jobs_and_across_a_resume_and_its_best_reproduces() {
    let dir = scratch("tune");
    let spec = spec(&dir, "tiny.toml", TINY);
    let (one, two, part) = (dir.join("one"), dir.join("two"), dir.join("part"));
    let whole = tune(&spec, &one, 1, OutMode::Fresh, None);
    tune(&spec, &two, 2, OutMode::Fresh, None);
    let rows = read(&one, "evaluations.csv");
    assert_eq!(rows.lines().count(), 1 + 1 + 2 * 4, "{rows}");
    assert_eq!(rows, read(&two, "evaluations.csv"), "--jobs 1 against 2");
    assert_eq!(read(&one, "scores.csv"), read(&two, "scores.csv"));
    assert_eq!(cueing(&one), cueing(&two));

    // Interrupted after generation 1, then resumed: the same rows, generation 1 replayed.
    let first = tune(&spec, &part, 2, OutMode::Fresh, Some(1));
    assert!(first.stopped && first.generations == 1, "{first:?}");
    assert!(!part.join("best.toml").exists());
    let resumed = tune(&spec, &part, 1, OutMode::Resume, None);
    assert_eq!((resumed.replayed, resumed.evaluated), (5, 4), "{resumed:?}");
    assert_eq!(read(&part, "evaluations.csv"), rows);
    assert_eq!(cueing(&part), cueing(&one));
    // Killed half-way through generation 2: its rows are run again, the rest replayed.
    let cut: Vec<&str> = rows.lines().take(rows.lines().count() - 2).collect();
    std::fs::write(part.join("evaluations.csv"), cut.join("\n") + "\n").unwrap();
    let again = tune(&spec, &part, 2, OutMode::Resume, None);
    assert_eq!(
        (again.replayed, again.evaluated, again.dropped),
        (5, 4, 2),
        "{again:?}"
    );
    assert_eq!(read(&part, "evaluations.csv"), rows);

    // The best is the least objective of the feasible rows.
    let header: Vec<&str> = rows.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let least = rows
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect::<Vec<_>>())
        .filter(|c| c[col("feasible")] == "true")
        .map(|c| c[col("objective")].parse::<f64>().unwrap())
        .fold(f64::INFINITY, f64::min);
    let best = whole.best.clone().unwrap();
    assert_eq!(best.objective, least);
    assert!(best.objective <= whole.scores[0].training.unwrap());

    // best.toml composes (as `--cueing FILE` and `--config FILE` use it) and, as the base of the
    // same spec, scores what its row says.
    let best_toml = one.join("best.toml");
    ConfigSources::new()
        .overlay_file(&best_toml)
        .unwrap()
        .resolve()
        .unwrap();
    let from_best = spec_text_with_base(&dir, &best_toml);
    let tuning = Tuning::read(&from_best).unwrap();
    let flights: Vec<_> = tuning.training.iter().collect();
    let base: Vec<f64> = tuning.params.iter().map(|p| p.start).collect();
    assert_eq!(base, best.values);
    let runs = tuning.evaluate(&[("best.toml".into(), base)], &flights, 2, &|| {});
    let names: Vec<&str> = flights.iter().map(|f| f.name.as_str()).collect();
    let score = CandidateScore::of(runs[0].clone(), &names, &tuning);
    assert_eq!(score.objective, best.objective);
    let _ = std::fs::remove_dir_all(&dir);
}

fn spec_text_with_base(dir: &Path, base: &Path) -> PathBuf {
    let text = TINY.replace(
        "base = \"classical\"",
        &format!("base = \"{}\"", base.display()),
    );
    spec(dir, "from-best.toml", &text)
}

#[test]
fn a_directory_is_refused_unless_resumed_or_forced_and_a_resume_names_what_differs() {
    let dir = scratch("tune-dir");
    let spec_a = spec(
        &dir,
        "a.toml",
        &TINY.replace("generations = 2", "generations = 1"),
    );
    let out = dir.join("out");
    tune(&spec_a, &out, 2, OutMode::Fresh, None);
    let tuning = Tuning::read(&spec_a).unwrap();
    let options = |mode| TuneOptions {
        out: out.clone(),
        jobs: 2,
        mode,
    };
    let stop = AtomicBool::new(false);
    let e = tuning
        .run(&options(OutMode::Fresh), &stop, &|_| {})
        .unwrap_err()
        .to_string();
    assert!(e.contains("is not empty") && e.contains("--resume"), "{e}");
    let spec_b = spec(&dir, "b.toml", &TINY.replace("seed = 7", "seed = 8"));
    let other = Tuning::read(&spec_b).unwrap();
    let e = other
        .run(&options(OutMode::Resume), &stop, &|_| {})
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("holds another tuning") && e.contains("seed"),
        "{e}"
    );
    // --force replaces the tuner's files only.
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    other.run(&options(OutMode::Force), &stop, &|_| {}).unwrap();
    assert_eq!(read(&out, "notes.txt"), "mine");
    // More generations extend a tuning: the first ones are replayed.
    let longer = spec(
        &dir,
        "c.toml",
        &TINY
            .replace("seed = 7", "seed = 8")
            .replace("generations = 2", "generations = 3"),
    );
    let s = Tuning::read(&longer)
        .unwrap()
        .run(&options(OutMode::Resume), &stop, &|_| {})
        .unwrap();
    assert_eq!((s.replayed, s.evaluated), (9, 4), "{s:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_bad_spec_is_refused_naming_the_file_and_the_key_with_nothing_written() {
    let dir = scratch("tune-bad");
    let takeoff = "\"builtin:assets/flights/c172_takeoff_climb.csv\"";
    let cases = [
        (
            TINY.replace("sigma0 = 0.3", "sigma0 = 0.3\npopulaton = 4"),
            "populaton",
        ),
        (
            TINY.replace("[0.3, 3.0]", "[-1.0, 3.0]"),
            "cueing.rotation_hp_rad_s",
        ),
        (
            TINY.replace("[0.3, 3.0]", "[3.0, 0.3]"),
            "cueing.rotation_hp_rad_s",
        ),
        (
            TINY.replace("[0.3, 3.0]", "[2.0, 3.0]"),
            "cueing.rotation_hp_rad_s",
        ),
        (
            TINY.replace("[0.1, 1.0]", "[0.1, 1.0]\n\"cueing.nope\" = [0.0, 1.0]"),
            "cueing.nope",
        ),
        (
            TINY.replace("[0.1, 1.0]", "[0.1, 1.0]\n\"run.duration_s\" = [1.0, 2.0]"),
            "run.duration_s",
        ),
        (
            TINY.replace("held_out = [", &format!("held_out = [{takeoff}, ")),
            "held_out[0]",
        ),
        (TINY.replace(takeoff, "\"missing.csv\""), "training[0]"),
        (
            TINY.replace("population = 4", "population = 1"),
            "population",
        ),
        (
            TINY.replace("duration_s = 5.0", "duration_s = -5.0"),
            "duration_s",
        ),
        (
            TINY.replace("base = \"classical\"", "base = \"nope\""),
            "base",
        ),
    ];
    for (text, key) in cases {
        let path = spec(&dir, "bad.toml", &text);
        let e = Tuning::read(&path).unwrap_err().to_string();
        assert!(e.contains("bad.toml") && e.contains(key), "{key}: {e}");
    }
    // Through the binary: refused, and no directory made.
    let path = spec(&dir, "bad.toml", &TINY.replace("[0.3, 3.0]", "[3.0, 0.3]"));
    let out = dir.join("out");
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_sp120"))
        .arg("tune")
        .arg(&path)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(!run.status.success() && err.contains("lo < hi"), "{err}");
    assert!(!out.exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_search_finds_a_shifted_sphere_minimum_in_three_dimensions() {
    let centre = [0.2, 0.7, 0.45];
    let search = Search {
        start: vec![0.5; 3],
        sigma0: 0.3,
        population: 8,
        seed: 3,
    };
    let sphere = |x: &[f64]| {
        x.iter()
            .zip(centre)
            .map(|(a, c)| (a - c) * (a - c))
            .sum::<f64>()
    };
    let mut history: Vec<Vec<f64>> = Vec::new();
    let mut best = (f64::INFINITY, vec![]);
    for _ in 0..60 {
        let asked = search.ask(&history).unwrap();
        let told: Vec<f64> = asked
            .iter()
            .map(|c| {
                let f = sphere(&c.point);
                if f < best.0 {
                    best = (f, c.point.clone());
                }
                c.fitness(f)
            })
            .collect();
        history.push(told);
    }
    let distance = sphere(&best.1).sqrt();
    assert!(
        distance < 1e-3,
        "best {:?} is {distance} from the minimum",
        best.1
    );
    // Seeded: the same history gives the same candidates.
    assert_eq!(
        search.ask(&history[..5]).unwrap(),
        search.ask(&history[..5]).unwrap()
    );
}

#[test]
fn the_shipped_tuned_preset_scores_on_the_held_out_flights_what_its_header_says() {
    // assets/tune/classical.toml with the tuned preset as its base: the README's held-out objective.
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = scratch("tune-shipped");
    let text = std::fs::read_to_string(root.join("assets/tune/classical.toml")).unwrap();
    let tuned = root.join("assets/cueing/classical-tuned.toml");
    let text = text.replace(
        "base = \"classical\"",
        &format!("base = \"{}\"", tuned.display()),
    );
    let tuning = Tuning::read(&spec(&dir, "shipped.toml", &text)).unwrap();
    let flights: Vec<_> = tuning.held_out.iter().collect();
    let start: Vec<f64> = tuning.params.iter().map(|p| p.start).collect();
    let runs = tuning.evaluate(&[("tuned".into(), start)], &flights, 2, &|| {});
    let all: Vec<_> = runs[0].iter().collect();
    let j = sp120::tune::score::objective(&all, &tuning.spec.weights.array(), &tuning.thresholds);
    assert_eq!(format!("{:.4}", j.unwrap()), "0.3714");
    let _ = std::fs::remove_dir_all(&dir);
}
