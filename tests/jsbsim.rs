//! A real flight model end to end: JSBSim (PyPI `jsbsim` 1.3.3) flies its shipped Cessna 172
//! script `c1723` in real time and sends FlightGear native FDM packets from its own
//! `FLIGHTGEAR` output over UDP on loopback (`scripts/flight/jsbsim_fgnetfdm.py`) to
//! `sp120 live`, for 30 s of the take-off roll (a ground turn of about 200 degrees), the
//! rotation and the climb-out.
//!
//! It needs a Python with `jsbsim`: `SP120_JSBSIM_PYTHON` names it (`.ci/run` installs the
//! package into its venv and sets it). Without it the test says so and passes, except under CI,
//! where it fails.

mod common;

use std::process::{Command, Stdio};

#[test]
fn jsbsim_flies_a_c172_live_through_the_washout_over_fgnetfdm() {
    let Some(py) = common::jsbsim_python() else {
        return;
    };
    let port = std::net::UdpSocket::bind("127.0.0.1:0")
        .and_then(|s| s.local_addr())
        .unwrap()
        .port();
    let dir = std::env::temp_dir().join(format!("sp120-jsbsim-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let summary = dir.join("live.json");
    let live = Command::new(env!("CARGO_BIN_EXE_sp120"))
        .args(["live", "--source", &format!("fgnetfdm://127.0.0.1:{port}")])
        .args(["--duration", "30", "--no-record", "--summary"])
        .arg(&summary)
        .current_dir(&dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("sp120 live");
    // The sender starts once the receiver is bound and flies for longer than the run takes.
    common::wait_bound(port);
    let script = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scripts/flight/jsbsim_fgnetfdm.py"
    );
    let sender = Command::new(&py)
        .args([script, "--port", &port.to_string(), "--seconds", "36"])
        .output()
        .expect("the JSBSim sender");
    let out = live.wait_with_output().expect("sp120 live");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    eprintln!("{stdout}{stderr}");
    assert!(
        sender.status.success(),
        "JSBSim: {}",
        String::from_utf8_lossy(&sender.stderr)
    );
    assert!(out.status.success(), "sp120 live failed");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&summary).unwrap()).unwrap();
    let live = &v["live"];
    let gate = &live["gate"];
    // 30 s of cycles at JSBSim's 60 packets/s: every packet reached the planner.
    let accepted = gate["accepted"].as_u64().unwrap();
    assert!(accepted >= 30 * 60, "{gate}");
    for bad in [
        "malformed",
        "non_finite",
        "implausible",
        "late",
        "duplicate",
    ] {
        assert_eq!(gate[bad], 0, "{bad}: {gate}");
    }
    assert!(v["supervisor"]["trip"].is_null(), "{}", v["supervisor"]);
    assert_eq!(v["stopped_early"], false);
    assert!(live["silence"].is_null());
    let delay = live["demanded_vs_delivered"]["transport_delay_s"]
        .as_f64()
        .unwrap();
    assert!(
        (0.0..0.1).contains(&delay),
        "transport delay {delay} s is past the 100 ms of 14 CFR 60"
    );
    let channels = live["demanded_vs_delivered"]["channels"]
        .as_array()
        .unwrap();
    assert_eq!(channels.len(), 6);
    // The take-off roll's sustained surge and the ground turn's sway are rendered by tilt
    // coordination: the delivered specific force follows the demand's shape. (The yaw rate of
    // the ground turn is washed out, as the washout means it to be: its delivery correlates
    // negatively, below the 3 deg/s false-cue threshold.)
    for (c, name) in [(0, "fx"), (1, "fy")] {
        let r = channels[c]["correlation"].as_f64().unwrap();
        assert!(r > 0.8, "{name} correlation {r}: {channels:?}");
    }
    for c in channels {
        assert!(c["false_cue_fraction"].as_f64().unwrap() < 0.05, "{c}");
    }
    assert!(stdout.contains("transport delay"), "{stdout}");
    let _ = std::fs::remove_dir_all(&dir);
}
