//! The paper's experiment (Section 5): Chi-Chi replayed as pure translation.
//!
//! The claims run the default scenario in full on the rapier plant; the scenario checks use a
//! shorter cut, the first 45 s on the model plant: it holds the strong motion (5-95 % of the
//! energy arrives between 28 and 52 s) and both saturation bursts (37 s and 42 s).

mod common;

use std::process::Command;

use sp120::baseline::{measure, Baseline, BaselineRun};
use sp120::config::Config;
use sp120::controller::ControllerKind;
use sp120::platform::Platform;
use sp120::scenario::Scenario;

/// The built-in default scenario (the shipped chichi.toml, its records built in) with overlays.
fn chichi_with(overlays: &[(&str, &str)]) -> Result<Config, sp120::config::ConfigError> {
    let mut s = sp120::scenario::default_scenario(sp120::config::ConfigSources::new())?;
    for (name, text) in overlays {
        s = s.overlay_text(name, text)?;
    }
    s.resolve()
}
const CUT: &str = "[run]\nduration_s = 45.0\n[plant]\nkind = \"model\"\n";

fn chichi() -> Scenario {
    let config = chichi_with(&[("the 45 s cut", CUT)]).expect("config");
    let platform = Platform::shipped(&config.platform).expect("platform");
    Scenario::build(config, platform).expect("scenario")
}

#[test]
fn the_paper_picks_piecewise_linear_for_chichi_at_100_hz() {
    let s = chichi();
    assert_eq!(s.cam.method, sp120::cam::CamMethod::PiecewiseLinear);
    assert!(s.cam.occupied_bandwidth_hz > s.cam.threshold_hz);
    assert!((s.cam.threshold_hz - 5.0).abs() < 1e-12);
    let g = s.ground_motion.as_ref().unwrap();
    // The scale keeps every slider 5 cm inside its switches; the record needs less than 1.
    assert!(
        g.scale_factor > 0.5 && g.scale_factor < 1.0,
        "{}",
        g.scale_factor
    );
    // Pure translation: the plan has no attitude at all.
    for k in 0..s.plan.read().len() {
        assert_eq!(s.plan.read().motion(k).pose.angles.to_array(), [0.0; 3]);
    }
}

#[test]
fn regress_passes_on_its_own_baseline_and_names_a_regressed_metric() {
    let bin = env!("CARGO_BIN_EXE_sp120");
    let dir = std::env::temp_dir().join(format!("sp120-regress-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cut = dir.join("cut.toml");
    std::fs::write(&cut, "[plant]\nkind = \"model\"\n").unwrap();
    let baseline = dir.join("baseline.json");
    let cargo_dir = env!("CARGO_MANIFEST_DIR");
    let base = |extra: &[&str]| {
        let mut c = Command::new(bin);
        c.current_dir(cargo_dir)
            .args(["regress", "--baseline"])
            .arg(&baseline);
        c.arg("--config").arg(&cut).args(extra);
        c.output().unwrap()
    };
    let out = base(&[
        "--update",
        "--scenario",
        "assets/scenarios/chichi.toml",
        "--duration",
        "40",
        "--controllers",
        "switching,fixed",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = base(&[]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // Deterministic: the rerun reproduces every metric to the last digit.
    let table = String::from_utf8_lossy(&out.stdout);
    let rows: Vec<&str> = table.lines().filter(|l| l.contains(" | RMS ")).collect();
    assert_eq!(rows.len(), 6, "{table}");
    assert!(rows.iter().all(|r| r.ends_with("| +0.00 % |")), "{table}");
    // From another directory too: the baseline names the shipped scenario from the repository
    // root, and its records are built in.
    let elsewhere = Command::new(bin)
        .current_dir(&dir)
        .args(["regress", "--baseline"])
        .arg(&baseline)
        .arg("--config")
        .arg(&cut)
        .output()
        .unwrap();
    assert_eq!(
        String::from_utf8_lossy(&elsewhere.stdout),
        table,
        "{}",
        String::from_utf8_lossy(&elsewhere.stderr)
    );
    // Pretend the baseline was 10 % better on switching's pitch: now it is a regression.
    let mut b: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&baseline).unwrap()).unwrap();
    let v = b["runs"][0]["rms_attitude_error_rad"][1].as_f64().unwrap();
    b["runs"][0]["rms_attitude_error_rad"][1] = serde_json::json!(v / 1.1);
    std::fs::write(&baseline, serde_json::to_string(&b).unwrap()).unwrap();
    let out = base(&[]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("switching: RMS pitch"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_committed_chichi_baseline_holds_and_so_do_the_claims_it_was_written_for() {
    // The user's regression test of attitude error: the full 90 s experiment on the default
    // (rapier) plant, every controller of tests/baselines/chichi.json, measured once; the
    // baseline must hold at 5 % and the paper's claim is asserted on the same runs.
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/baselines/chichi.json");
    let baseline = Baseline::read(&path).expect("baseline");
    let config = baseline
        .sources(sp120::config::ConfigSources::new())
        .unwrap()
        .resolve()
        .unwrap();
    let platform = Platform::shipped(&config.platform).unwrap();
    let s = Scenario::build(config, platform).unwrap();
    assert_eq!(s.config.plant.kind, sp120::plant::PlantKind::Rapier);
    let kinds = baseline.controllers(&path).unwrap();
    let reports = measure(&s, &kinds).expect("every baseline run completes");
    let now: Vec<BaselineRun> = kinds
        .iter()
        .zip(&reports)
        .map(|(&k, r)| BaselineRun::of(k, r))
        .collect();
    let regressed: Vec<_> = baseline
        .compare(&now, 0.05)
        .into_iter()
        .filter(|c| c.regressed)
        .collect();
    assert!(regressed.is_empty(), "{regressed:#?}");
    readme_table3_is_these_runs(&reports);

    let row = |label: &str| {
        now.iter()
            .find(|r| r.controller == label)
            .unwrap_or_else(|| panic!("{label} in the baseline"))
    };
    let (switching, independent) = (row("switching"), row("independent"));
    let fixed = row(&format!("fixed:{}", s.config.controller.fixed_master));
    let ratio: Vec<f64> = (0..3)
        .map(|c| switching.rms_attitude_error_rad[c] / fixed.rms_attitude_error_rad[c])
        .collect();
    println!("switching / configured fixed master {ratio:?} (paper 0.49, 0.58, 0.35)");
    assert!(
        switching.saturated_fraction > 0.0,
        "the scenario must saturate"
    );
    // The claim against the configured fixed master, and the baseline the paper did not run.
    for (c, r) in ratio.iter().enumerate() {
        assert!(*r < 1.0, "component {c}: switching/fixed = {r}");
        assert!(switching.rms_attitude_error_rad[c] < independent.rms_attitude_error_rad[c]);
    }
}

#[test]
fn a_rerun_reproduces_every_metric_of_every_controller() {
    // Determinism on the 45 s cut: every field of every summary, bar the wall-clock timing.
    let s = chichi();
    let kinds = [
        ControllerKind::Switching,
        ControllerKind::Fixed(3),
        ControllerKind::Governed,
    ];
    let untimed = |r: &sp120::session::RunReport| {
        let mut summary = r.summary.clone();
        summary.controller_cycle_ns = Default::default();
        (
            summary,
            r.supervisor.clone().map(|mut v| {
                v.timing = None;
                v
            }),
        )
    };
    let first: Vec<_> = measure(&s, &kinds).unwrap().iter().map(untimed).collect();
    let again: Vec<_> = measure(&s, &kinds).unwrap().iter().map(untimed).collect();
    assert_eq!(first, again);
}

#[test]
fn the_scaling_keeps_links_apart_and_says_which_margin_cannot_be_kept() {
    // The default scale is set by the link clearance: every planned pose keeps 2 cm.
    let s = chichi();
    let mut worst = f64::INFINITY;
    for k in 0..s.plan.read().len() {
        let ik = sp120::kinematics::inverse(&s.platform, &s.plan.read().motion(k).pose).unwrap();
        worst =
            worst.min(sp120::kinematics::interference::link_clearance(&s.platform, &ik).distance_m);
    }
    let want = s.config.motion.ground_motion.min_link_clearance_m;
    assert!(
        worst >= want - 1e-9 && worst < want + 2e-3,
        "closest links {worst} m"
    );
    // More clearance than the links have even at home: no scale can give it.
    let config = chichi_with(&[(
        "tight",
        "[motion.ground_motion]\nmin_link_clearance_m = 0.5\n",
    )])
    .unwrap();
    let platform = Platform::shipped(&config.platform).unwrap();
    let e = Scenario::build(config, platform).unwrap_err().to_string();
    assert!(e.contains("min_link_clearance_m = 0.5"), "{e}");
    assert!(e.contains("at home are 0.126 m apart"), "{e}");
}

#[test]
fn a_scale_fraction_replays_that_share_of_the_largest_admissible_amplitude() {
    let full = chichi();
    let config = chichi_with(&[
        ("the 45 s cut", CUT),
        ("60 %", "[motion.ground_motion]\nscale_fraction = 0.6\n"),
    ])
    .unwrap();
    let platform = Platform::shipped(&config.platform).unwrap();
    let part = Scenario::build(config, platform).unwrap();
    let (f, p) = (
        full.ground_motion.as_ref().unwrap(),
        part.ground_motion.as_ref().unwrap(),
    );
    assert_eq!(f.admissible_scale, f.scale_factor);
    assert_eq!(p.admissible_scale, f.admissible_scale);
    assert!((p.scale_factor - 0.6 * f.admissible_scale).abs() < 1e-15);
    // Amplitude scaling: every planned displacement is 0.6 of the full one.
    let home = full.platform.cockpit.home.position_base;
    for k in (0..full.plan.read().len()).step_by(97) {
        let a = full.plan.read().motion(k).pose.position_base - home;
        let b = part.plan.read().motion(k).pose.position_base - home;
        assert!((b - a * 0.6).norm() < 1e-12, "sample {k}: {a:?} vs {b:?}");
    }
    for bad in ["0.0", "1.5", "nan"] {
        let config = chichi_with(&[(
            "bad",
            &format!("[motion.ground_motion]\nscale_fraction = {bad}\n"),
        )])
        .unwrap();
        let platform = Platform::shipped(&config.platform).unwrap();
        let e = Scenario::build(config, platform).unwrap_err();
        let text = format!(
            "{e}: {}",
            std::error::Error::source(&e)
                .map(|s| s.to_string())
                .unwrap_or_default()
        );
        assert!(text.contains("scale_fraction"), "{bad}: {text}");
    }
}

/// README.md's Table 3 quotes these runs (they are deterministic): a stale figure there fails
/// here, and the message holds the rows to paste.
fn readme_table3_is_these_runs(reports: &[sp120::session::RunReport]) {
    let expected: Vec<String> = reports
        .iter()
        .map(|r| {
            let m = &r.summary;
            let a = m.rms_attitude_error_rad;
            format!(
                "| {} | {:.3e} | {:.3e} | {:.3e} | {:.3} | {:.2} % | {:.1} |",
                m.controller,
                a.roll,
                a.pitch,
                a.yaw,
                m.max_time_index_lag_s,
                100.0 * m.saturated_fraction,
                m.max_setpoint_acceleration_m_s2
            )
        })
        .collect();
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let marker = "<!-- table3: tests/experiment.rs checks these rows against the runs -->";
    let start = readme
        .find(marker)
        .expect("README.md has the Table 3 marker");
    let quoted: Vec<String> = readme[start + marker.len()..]
        .lines()
        .skip_while(|l| l.trim().is_empty())
        .take_while(|l| l.starts_with('|'))
        .filter(|l| !l.starts_with("| controller") && !l.starts_with("|---"))
        .filter(|l| !l.starts_with("| paper:"))
        .map(str::to_owned)
        .collect();
    assert_eq!(
        quoted,
        expected,
        "README.md's Table 3 is stale; the runs give:\n{}",
        expected.join("\n")
    );
}

/// The 45 s cut at 1000 N with 100 kg on the simulated cockpit, the controller believing
/// `model` (`payload_model_kg` and `payload_estimate`). On the rapier plant: the model plant's
/// links are massless, unlike the prediction's, which would bias any estimate by their weight.
fn with_payload(model: &str) -> Scenario {
    let overlay = format!(
        "[plant]\nkind = \"rapier\"\npayload_kg = 100.0\n[servo]\nforce_limit_n = 1000.0\n\
         [controller]\n{model}\n"
    );
    let config = chichi_with(&[("the 45 s cut", CUT), ("the payload", &overlay)]).expect("config");
    let platform = Platform::shipped(&config.platform).expect("platform");
    Scenario::build(config, platform).expect("scenario")
}

#[test]
fn the_online_payload_estimate_finds_the_plants_payload_and_tracks_as_if_known() {
    let known = common::run_summary(
        &with_payload("payload_model_kg = 100.0"),
        ControllerKind::Switching,
    );
    assert_eq!(known.payload_estimate_kg, None);
    for start in ["0.0", "200.0"] {
        let online = common::run_summary(
            &with_payload(&format!(
                "payload_model_kg = {start}\npayload_estimate = \"online\""
            )),
            ControllerKind::Switching,
        );
        // The truth is the plant's 100 kg, which the estimate never sees.
        let kg = online.payload_estimate_kg.expect("an online estimate");
        assert!((kg - 100.0).abs() < 5.0, "from {start} kg: {kg} kg");
        let (a, b) = (online.rms_attitude_error_rad, known.rms_attitude_error_rad);
        for (x, y) in [(a.roll, b.roll), (a.pitch, b.pitch), (a.yaw, b.yaw)] {
            assert!(
                (x / y - 1.0).abs() < 0.05,
                "from {start} kg: {x:e} vs known {y:e}"
            );
        }
    }
}
