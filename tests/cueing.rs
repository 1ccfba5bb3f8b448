//! The classical washout against what it is for: level flight keeps the platform home, a
//! sustained surge ends as tilt (gravity supplying the specific force, checked through the
//! platform's own rotation), at most 3 deg/s of tilt rate, translation and rotation washed
//! back, onsets passed at high frequency, excursions never passed; the flight log's reader; and
//! the shipped flights: each loads with the rows and duration its README gives, and (with
//! JSBSim, `SP120_JSBSIM_PYTHON`) the command in its header writes it again byte for byte.

mod common;

use sp120::cueing::{AircraftState, CueingSettings, Washout, G};
use sp120::motion::FlightLog;
use sp120::pose::EulerAngles;

const T: f64 = 0.01;

fn level(t_s: f64) -> AircraftState {
    AircraftState {
        t_s,
        specific_force_frd_m_s2: [0.0, 0.0, -G],
        omega_frd_rad_s: [0.0; 3],
        attitude_rad: [0.0; 3],
    }
}

/// `n` samples of `f(t)` through a washout started in level flight.
fn run(n: usize, f: impl Fn(f64) -> AircraftState) -> Vec<sp120::cueing::Cue> {
    let mut w = Washout::new(&CueingSettings::default(), T).unwrap();
    w.start(&level(0.0));
    (0..n).map(|k| w.step(&f(k as f64 * T))).collect()
}

#[test]
fn level_flight_keeps_the_platform_at_home() {
    for c in run(2000, level) {
        assert!(c.pose_offset.iter().all(|v| v.abs() < 1e-12), "{c:?}");
    }
}

#[test]
fn a_sustained_surge_ends_as_tilt_that_gravity_turns_into_the_cue() {
    // 2 m/s^2 forward (FRD x), from t = 1 s on; scaled by 0.5 to 1 m/s^2.
    let surge = |t: f64| AircraftState {
        specific_force_frd_m_s2: [if t >= 1.0 { 2.0 } else { 0.0 }, 0.0, -G],
        ..level(t)
    };
    let cues = run(4000, surge);
    // Tilt rate at most 3 deg/s, every sample.
    let limit = 3f64.to_radians() * T * (1.0 + 1e-9);
    for w in cues.windows(2) {
        assert!((w[1].tilt_rad[1] - w[0].tilt_rad[1]).abs() <= limit);
    }
    let last = cues.last().unwrap();
    // In the cockpit frame, gravity's specific force R^T (0, 0, g) is the scaled surge.
    let r = EulerAngles::from_array([
        last.pose_offset[3],
        last.pose_offset[4],
        last.pose_offset[5],
    ])
    .rotation();
    let felt = r.transpose() * nalgebra::Vector3::new(0.0, 0.0, G);
    assert!((felt.x - 1.0).abs() < 1e-3, "felt {felt:?}");
    // The onset's translation has washed back to home (third order: no offset remains).
    assert!(last.pose_offset[0].abs() < 2e-3, "{:?}", last.pose_offset);
    // During the onset the platform moved forward first.
    let peak = cues
        .iter()
        .map(|c| c.pose_offset[0])
        .fold(f64::MIN, f64::max);
    assert!(peak > 0.01, "peak {peak}");
}

#[test]
fn a_steady_turn_rate_washes_back_and_its_onset_is_passed() {
    // A yaw rate of 0.2 rad/s (FRD r, nose right) from t = 1 s: scaled 0.1 rad/s, nose right
    // is negative yaw about z up.
    let turn = |t: f64| AircraftState {
        omega_frd_rad_s: [0.0, 0.0, if t >= 1.0 { 0.2 } else { 0.0 }],
        ..level(t)
    };
    let cues = run(3000, turn);
    let yaw: Vec<f64> = cues.iter().map(|c| c.pose_offset[5]).collect();
    let onset = yaw.iter().copied().fold(f64::MAX, f64::min);
    assert!(onset < -0.03, "onset {onset}");
    assert!(
        yaw.last().unwrap().abs() < 1e-3,
        "washed back: {}",
        yaw.last().unwrap()
    );
    // Just after the step the platform turns at the scaled rate (finite difference).
    let k = (1.0 / T) as usize + 2;
    let rate = (yaw[k + 1] - yaw[k]) / T;
    assert!((rate + 0.1).abs() < 0.01, "rate {rate}");
}

#[test]
fn a_fast_heave_is_passed_at_its_scaled_acceleration() {
    // 0.5 m/s^2 at 20 rad/s (3.2 Hz), well above the 2.5 rad/s washout: the platform's own
    // acceleration (second differences of z) carries the scaled 0.25 m/s^2 times the
    // washout's gain there (0.98 with its third-order term).
    let w = 20.0;
    let heave = |t: f64| AircraftState {
        specific_force_frd_m_s2: [0.0, 0.0, -G - 0.5 * (w * t).sin()],
        ..level(t)
    };
    let cues = run(3000, heave);
    let z: Vec<f64> = cues.iter().map(|c| c.pose_offset[2]).collect();
    let acc: Vec<f64> = z
        .windows(3)
        .map(|v| (v[2] - 2.0 * v[1] + v[0]) / (T * T))
        .collect();
    let tail = &acc[acc.len() - 1000..];
    let peak = tail.iter().map(|a| a.abs()).fold(0.0, f64::max);
    let gain = sp120::cueing::Analog::high_pass2(2.5, 1.0).response(w).0
        * sp120::cueing::Analog::high_pass1(0.25).response(w).0;
    assert!(
        (peak - 0.25 * gain).abs() < 0.02 * 0.25,
        "peak {peak} vs {}",
        0.25 * gain
    );
}

#[test]
fn no_input_drives_the_platform_past_its_excursions() {
    let s = CueingSettings::default();
    let wild = |t: f64| AircraftState {
        specific_force_frd_m_s2: [30.0 * (3.0 * t).sin(), -30.0, -G + 20.0 * (t).cos()],
        omega_frd_rad_s: [5.0, -5.0 * (t).sin(), 5.0],
        ..level(t)
    };
    for c in run(5000, wild) {
        for (v, e) in c.pose_offset.iter().zip(s.excursion) {
            assert!(v.is_finite() && v.abs() <= e, "{v} past {e}");
        }
    }
}

#[test]
fn presets_and_bad_settings() {
    for p in sp120::cueing::PRESETS {
        CueingSettings::preset(p).unwrap().validate().unwrap();
    }
    assert!(CueingSettings::preset("wild").is_none());
    let s = CueingSettings {
        tilt_rate_limit_rad_s: f64::NAN,
        ..Default::default()
    };
    let e = s.validate().unwrap_err();
    assert_eq!(e.key, "cueing.tilt_rate_limit_rad_s");
    // The MPC's settings are checked with the rest, each naming its key.
    let mpc = CueingSettings::preset("mpc").unwrap();
    assert_eq!(mpc.kind, sp120::cueing::CueingKind::Mpc);
    for (bad, key) in [
        (
            sp120::cueing::MpcSettings {
                horizon_steps: 0,
                ..Default::default()
            },
            "cueing.mpc.horizon_steps",
        ),
        (
            sp120::cueing::MpcSettings {
                step_s: f64::NAN,
                ..Default::default()
            },
            "cueing.mpc.step_s",
        ),
        (
            sp120::cueing::MpcSettings {
                perceived_weight: [1.0, 1.0, -1.0, 1.0, 1.0, 1.0],
                ..Default::default()
            },
            "cueing.mpc.perceived_weight[2]",
        ),
        (
            sp120::cueing::MpcSettings {
                acceleration_weight: [0.0; 6],
                ..Default::default()
            },
            "cueing.mpc.acceleration_weight",
        ),
        (
            sp120::cueing::MpcSettings {
                max_iterations: 0,
                ..Default::default()
            },
            "cueing.mpc.max_iterations",
        ),
        (
            sp120::cueing::MpcSettings {
                time_budget_s: 0.0,
                ..Default::default()
            },
            "cueing.mpc.time_budget_s",
        ),
    ] {
        let s = CueingSettings {
            mpc: bad,
            ..mpc.clone()
        };
        assert_eq!(s.validate().unwrap_err().key, key);
    }
}

#[test]
fn the_shipped_cueing_section_is_the_classical_preset_and_the_mpc_defaults() {
    // The code's defaults and assets/sp120.toml's are kept equal by this test alone.
    let shipped = sp120::config::Config::shipped().unwrap().cueing;
    assert_eq!(shipped, CueingSettings::default());
    assert_eq!(shipped.mpc, sp120::cueing::MpcSettings::default());
}

const HEADER: &str =
    "time_s,fx_m_s2,fy_m_s2,fz_m_s2,p_rad_s,q_rad_s,r_rad_s,roll_rad,pitch_rad,yaw_rad";

#[test]
fn the_flight_log_reader_names_the_line_and_what_is_wrong() {
    let ok = format!("# a comment\n{HEADER}\n0,0,0,-9.8,0,0,0,0,0,0\n0.01,0,0,-9.8,0,0,0,0,0,0\n");
    let log = FlightLog::parse(&ok, "f.csv").unwrap();
    assert_eq!(log.samples.len(), 2);
    assert!((log.period_s - 0.01).abs() < 1e-15);
    let bad = |body: &str| {
        FlightLog::parse(&format!("{HEADER}\n{body}"), "f.csv")
            .unwrap_err()
            .to_string()
    };
    assert!(bad("0,0,0,-9.8,0,0,0,0,0,NaN\n").contains("f.csv:2: column 10 is not finite"));
    assert!(bad("0,0,0,-9.8,0,0,0,0,0\n").contains("expected 10 values"));
    assert!(bad("0,0,0,-500,0,0,0,0,0,0\n").contains("past 10 g"));
    assert!(bad("0,0,0,-9.8,0,20,0,0,0,0\n").contains("past 10 rad/s"));
    let uneven = "0,0,0,-9.8,0,0,0,0,0,0\n0.01,0,0,-9.8,0,0,0,0,0,0\n0.03,0,0,-9.8,0,0,0,0,0,0\n";
    assert!(bad(uneven).contains("f.csv:4: sample period"));
    assert!(bad("0,0,0,-9.8,0,0,0,0,0,0\n0,0,0,-9.8,0,0,0,0,0,0\n").contains("does not increase"));
    let e = FlightLog::parse("time,a\n", "f.csv")
        .unwrap_err()
        .to_string();
    assert!(e.contains("f.csv:1: expected the header"), "{e}");
}

#[test]
fn a_log_and_a_packet_are_held_to_the_same_bounds() {
    // A roll of 1e9 rad stopped at the UDP gate but passed the CSV path.
    use sp120::cueing::{Protocol, MAX_ANGLE_RAD, MAX_RATE_RAD_S, MAX_SPECIFIC_FORCE_M_S2};
    let row = |s: &AircraftState| {
        let f = s.specific_force_frd_m_s2;
        let w = s.omega_frd_rad_s;
        let a = s.attitude_rad;
        format!(
            "{HEADER}\n0,{},{},{},{},{},{},{},{},{}\n0.01,0,0,-9.8,0,0,0,0,0,0\n",
            f[0], f[1], f[2], w[0], w[1], w[2], a[0], a[1], a[2]
        )
    };
    let past = 1.01;
    for (k, bad) in [
        (0, 1e9),
        (0, past * MAX_ANGLE_RAD),
        (1, past * MAX_RATE_RAD_S),
        (2, past * MAX_SPECIFIC_FORCE_M_S2),
    ] {
        let mut s = level(0.0);
        match k {
            0 => s.attitude_rad[0] = bad,
            1 => s.omega_frd_rad_s[0] = bad,
            _ => s.specific_force_frd_m_s2[0] = bad,
        }
        let log = FlightLog::parse(&row(&s), "f.csv");
        assert!(log.is_err(), "the log passed {s:?}");
        for protocol in [Protocol::FgNetFdm, Protocol::XPlane] {
            let packet = protocol.parse(&protocol.encode(&s), 0.0);
            assert!(packet.is_err(), "{protocol:?} passed {s:?}");
        }
    }
    let mut s = level(0.0);
    s.attitude_rad[0] = 0.99 * MAX_ANGLE_RAD;
    assert!(FlightLog::parse(&row(&s), "f.csv").is_ok());
}

fn flight(extra: &str) -> sp120::scenario::Scenario {
    let text = format!(
        "[run]\nduration_s = 60.0\n[motion]\nsource = \"flight_csv\"\n\
         [motion.flight_csv]\nfile = \"builtin:assets/flights/c172_climbing_turn.csv\"\n\
         [plant]\nkind = \"model\"\n{extra}"
    );
    let config = sp120::config::Config::from_overlay_texts(&[("flight", &text)]).unwrap();
    let platform = sp120::platform::Platform::shipped(&config.platform).unwrap();
    sp120::scenario::Scenario::build(config, platform).unwrap()
}

#[test]
fn the_shipped_flight_plans_inside_the_workspace_and_runs() {
    let s = flight("");
    // The plan builder checks every pose's strokes, gaps and link clearance: it was built.
    assert_eq!(s.plan.read().len(), 6001);
    let r = sp120::session::run(
        &s,
        &sp120::session::RunRequest::new(&s),
        &mut sp120::run::NoObserver,
        &std::sync::atomic::AtomicBool::new(false),
    )
    .unwrap();
    assert!(!r.summary.stopped_early);
    assert!(r.summary.rms_attitude_error_rad.roll < 1e-4);
}

#[test]
fn a_washout_too_strong_for_the_workspace_is_scaled_back_smoothly_and_never_past_it() {
    // Full-scale cues with generous excursions ask for more than the SP-120 has.
    let strong = "[cueing]\ntranslation_scale = [1.0, 1.0, 1.0]\nrotation_scale = [1.0, 1.0, 1.0]\n\
                  rotation_limit_rad_s = [2.0, 2.0, 2.0]\nexcursion = [0.5, 0.5, 0.4, 0.6, 0.6, 0.8]\n\
                  tilt_max_rad = 0.5\n";
    let s = flight(strong);
    let log = FlightLog::from_file("builtin:assets/flights/c172_climbing_turn.csv").unwrap();
    let m = sp120::motion::FlightMotion::new(
        &log,
        &s.config.cueing,
        &s.config.perception,
        &s.config.motion.flight_csv,
        &s.platform,
        s.config.supervisor.max_acceleration_m_s2,
    )
    .unwrap();
    let least = m.workspace_scale.iter().copied().fold(1.0, f64::min);
    assert!(
        least < 0.9,
        "the workspace should have scaled this flight: {least}"
    );
    // Smooth: the scale moves by at most a window mean's step per sample.
    let steps = m.workspace_scale.windows(2).map(|w| (w[1] - w[0]).abs());
    assert!(steps.fold(0.0, f64::max) < 0.05);
    // And the plan built on it passed every workspace check.
    assert_eq!(s.plan.read().len(), 6001);
}

const FLIGHTS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/flights");

/// The flights `assets/flights/README.md` documents: each entry's file, rows and duration (s),
/// from its opening line "**`NAME.csv`** (N rows, [script time ]A–B s, ...".
fn documented_flights() -> Vec<(String, usize, f64)> {
    let readme = std::fs::read_to_string(format!("{FLIGHTS}/README.md")).unwrap();
    let mut flights = Vec::new();
    for line in readme.lines().filter(|l| l.starts_with("**`")) {
        let (name, rest) = line[3..].split_once("`** (").expect(line);
        let (rows, rest) = rest.split_once(" rows, ").expect(line);
        let rest = rest.strip_prefix("script time ").unwrap_or(rest);
        let (a, rest) = rest.split_once('–').expect(line);
        let b = rest.split_once(" s").expect(line).0;
        let duration = b.parse::<f64>().expect(line) - a.parse::<f64>().expect(line);
        flights.push((name.to_string(), rows.parse().expect(line), duration));
    }
    flights.sort_by(|x, y| x.0.cmp(&y.0));
    flights
}

#[test]
fn every_shipped_flight_loads_with_the_rows_and_duration_its_readme_gives() {
    let documented = documented_flights();
    let names: Vec<&str> = documented.iter().map(|f| f.0.as_str()).collect();
    let builtin: Vec<&str> = sp120::motion::flight::BUILTIN
        .iter()
        .map(|(n, _)| n.strip_prefix("builtin:assets/flights/").expect(n))
        .collect();
    let mut on_disk: Vec<String> = std::fs::read_dir(FLIGHTS)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".csv"))
        .collect();
    on_disk.sort();
    assert_eq!(names, builtin, "README.md against BUILTIN");
    assert_eq!(names, on_disk, "README.md against the files");
    assert_eq!(names.len(), 6);
    for (name, rows, duration) in &documented {
        let log = FlightLog::from_file(&format!("builtin:assets/flights/{name}")).unwrap();
        assert_eq!(log.samples.len(), *rows, "{name}");
        assert!(
            (log.period_s - 0.01).abs() < 1e-12,
            "{name}: {}",
            log.period_s
        );
        let last = log.samples[rows - 1].t_s;
        assert!((last - duration).abs() < 1e-9, "{name}: {last} s");
        // The header says the same.
        let text = std::fs::read_to_string(format!("{FLIGHTS}/{name}")).unwrap();
        assert!(
            text.contains(&format!("# sampling: 100 Hz, {rows} rows, script time ")),
            "{name}"
        );
    }
}

#[test]
fn every_shipped_flight_is_written_again_byte_for_byte_by_the_command_in_its_header() {
    let Some(py) = common::jsbsim_python() else {
        return;
    };
    let root = std::fs::canonicalize(env!("CARGO_MANIFEST_DIR")).unwrap();
    let tmp = std::fs::canonicalize(std::env::temp_dir())
        .unwrap()
        .join(format!("sp120-flights-{}", std::process::id()));
    std::fs::create_dir_all(&tmp).unwrap();
    for (name, _, _) in documented_flights() {
        let shipped = std::fs::read_to_string(format!("{FLIGHTS}/{name}")).unwrap();
        let command = shipped
            .lines()
            .find_map(|l| l.strip_prefix("# generated by: python3 "))
            .expect(&name);
        let shipped_out = format!("--out assets/flights/{name}");
        assert!(command.ends_with(&shipped_out), "{name}: {command}");
        // The same command, writing elsewhere: the header then names that path instead.
        let out = tmp.join(&name);
        let shown = out
            .strip_prefix(&root)
            .unwrap_or(&out)
            .display()
            .to_string();
        let mut args: Vec<&str> = command.split(' ').collect();
        args.pop();
        let run = std::process::Command::new(&py)
            .args(&args)
            .arg(&out)
            .current_dir(&root)
            .output()
            .unwrap();
        assert!(
            run.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&run.stderr)
        );
        let expected = shipped.replace(&shipped_out, &format!("--out {shown}"));
        let written = std::fs::read_to_string(&out).unwrap();
        if written != expected {
            let (k, (a, b)) = (written.lines().zip(expected.lines()).enumerate())
                .find(|(_, (a, b))| a != b)
                .unwrap_or((0, ("(lengths differ)", "")));
            panic!("{name} differs at line {}: {a:?} against {b:?}", k + 1);
        }
    }
    let _ = std::fs::remove_dir_all(&tmp);
}
