//! The real EtherCAT path end to end: the `sp120` binary's raw socket on one end of a veth
//! pair, the SubDevice emulator (`sp120::ecat_sim`) on the other, inside a network namespace
//! the test creates and removes. Needs root (CAP_NET_ADMIN for the namespace and the pair,
//! CAP_NET_RAW for the sockets): elsewhere each test says why it is skipped and passes.

use std::process::{Command, Output};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use sp120::ecat_sim::socket::Served;
use sp120::ecat_sim::Chain;

/// A network namespace with one end of a veth pair in it; the other end, `master`, stays
/// here. Dropping it removes both.
struct Veth {
    netns: String,
    master: String,
    sub: String,
}

fn ip(args: &[&str]) -> Result<(), String> {
    let out = Command::new("ip")
        .args(args)
        .output()
        .map_err(|e| format!("ip: {e}"))?;
    if out.status.success() {
        Ok(())
    } else {
        Err(format!(
            "ip {}: {}",
            args.join(" "),
            String::from_utf8_lossy(&out.stderr)
        ))
    }
}

impl Veth {
    /// A pair tagged `tag` (one letter), or why it cannot be made here.
    fn new(tag: &str) -> Result<Self, String> {
        // SAFETY: geteuid has no preconditions.
        if unsafe { libc::geteuid() } != 0 {
            return Err(
                "not root: creating a network namespace and a veth pair needs CAP_NET_ADMIN".into(),
            );
        }
        let id = std::process::id() % 100_000;
        let v = Self {
            netns: format!("sp120-ecat-{id}-{tag}"),
            master: format!("ecm{id}{tag}"),
            sub: format!("ecs{id}{tag}"),
        };
        let _ = ip(&["netns", "del", &v.netns]);
        ip(&["netns", "add", &v.netns])?;
        ip(&[
            "link", "add", &v.master, "type", "veth", "peer", "name", &v.sub, "netns", &v.netns,
        ])?;
        ip(&["link", "set", &v.master, "up"])?;
        ip(&["netns", "exec", &v.netns, "ip", "link", "set", &v.sub, "up"])?;
        Ok(v)
    }

    fn netns_path(&self) -> String {
        format!("/run/netns/{}", self.netns)
    }
}

impl Drop for Veth {
    fn drop(&mut self) {
        let _ = ip(&["link", "del", &self.master]);
        let _ = ip(&["netns", "del", &self.netns]);
    }
}

mod common;

fn chain() -> Arc<Mutex<Chain>> {
    common::sim_chain(|_, _| {})
}

/// One test at a time: each runs the master and the emulator in real time, and on two cores a
/// second one's load would delay frames past the master's PDU timeout (two periods).
static SERIAL: Mutex<()> = Mutex::new(());

/// The emulator on `veth`'s far end, or the reason the test is skipped.
fn bus(tag: &str) -> Option<(Veth, Arc<Mutex<Chain>>, Served)> {
    let veth = match Veth::new(tag) {
        Ok(v) => v,
        Err(why) => {
            eprintln!("skipped: {why}");
            return None;
        }
    };
    let c = chain();
    let served = Served::start(c.clone(), &veth.sub, Some(&veth.netns_path())).expect("emulator");
    Some((veth, c, served))
}

fn sp120(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sp120"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("sp120")
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

#[test]
fn sp120_drives_lists_the_six_emulated_drives_over_a_veth_pair() {
    let _one = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let Some((veth, _c, _served)) = bus("d") else {
        return;
    };
    let out = sp120(&["drives", "--interface", &veth.master, "--json"]);
    assert!(out.status.success(), "{}", text(&out));
    let list: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let list = list.as_array().unwrap();
    assert_eq!(list.len(), 6, "{list:?}");
    for (i, s) in list.iter().enumerate() {
        assert_eq!(s["name"], format!("SP120-SIM-{}", i + 1));
        assert_eq!(s["vendor_id"], 0x5350_3132);
        assert_eq!(s["serial"], 1001 + i as u64);
        assert_eq!(s["dc"], true);
        assert!(
            s["state"].as_str().unwrap().contains("Pre-Operational"),
            "{s}"
        );
    }
}

fn rms_roll_pitch(summary: &serde_json::Value) -> [f64; 2] {
    let r = &summary["rms_attitude_error_rad"];
    [r["roll"].as_f64().unwrap(), r["pitch"].as_f64().unwrap()]
}

#[test]
fn a_ten_second_run_over_a_veth_pair_matches_the_emulated_drives() {
    let _one = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let Some((veth, c, _served)) = bus("r") else {
        return;
    };
    let dir = std::env::temp_dir().join(format!("sp120-veth-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (bus_json, emu_json) = (dir.join("bus.json"), dir.join("emu.json"));
    let common = [
        "run",
        "--scenario",
        "assets/scenarios/sinusoid.toml",
        "--duration",
        "10",
        "--no-record",
        "--summary",
    ];
    let mut args = common.to_vec();
    let bus_path = bus_json.to_str().unwrap();
    args.extend([
        bus_path,
        "--backend",
        "ethercat",
        "--interface",
        &veth.master,
    ]);
    let out = sp120(&args);
    assert!(out.status.success(), "{}", text(&out));
    let mut args = common.to_vec();
    let emu_path = emu_json.to_str().unwrap();
    args.extend([emu_path, "--backend", "emulated"]);
    let out = sp120(&args);
    assert!(out.status.success(), "{}", text(&out));
    let read = |p: &std::path::Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
    };
    let (b, e) = (read(&bus_json), read(&emu_json));
    let timing = &b["supervisor"]["timing"];
    assert_eq!(timing["working_counter_errors"], 0, "{timing}");
    assert_eq!(timing["distributed_clocks"], true, "{timing}");
    assert!(b["supervisor"]["trip"].is_null(), "{}", b["supervisor"]);
    let (rb, re) = (rms_roll_pitch(&b), rms_roll_pitch(&e));
    for k in 0..2 {
        assert!(
            (rb[k] / re[k] - 1.0).abs() < 0.01,
            "bus {rb:?} emulated {re:?}"
        );
    }
    eprintln!("veth timing: {timing}");
    let ch = c.lock().unwrap();
    assert_eq!(ch.counts().malformed, 0);
    assert_eq!(ch.counts().lost, 0);
    for i in 0..6 {
        assert_eq!(
            ch.device(i).unwrap().al_status(),
            (1, false, 0),
            "back in INIT"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// `sp120 run` of the sinusoid for `seconds` over `veth`, unrecorded, with `extra` flags, in
/// the background (for a test that acts on the bus meanwhile).
fn spawn_run(veth: &Veth, seconds: u32, extra: &[&str]) -> std::process::Child {
    Command::new(env!("CARGO_BIN_EXE_sp120"))
        .args([
            "run",
            "--scenario",
            "assets/scenarios/sinusoid.toml",
            "--no-record",
        ])
        .args(["--duration", &seconds.to_string()])
        .args(["--backend", "ethercat", "--interface", &veth.master])
        .args(extra)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("sp120")
}

#[test]
fn the_link_going_down_mid_run_stops_it_by_the_watchdog() {
    let _one = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let Some((veth, _c, _served)) = bus("l") else {
        return;
    };
    let child = spawn_run(&veth, 10, &[]);
    // Bring-up takes well under a second; the run lasts ten.
    std::thread::sleep(Duration::from_secs(4));
    ip(&["link", "set", &veth.master, "down"]).unwrap();
    let out = child.wait_with_output().unwrap();
    let t = text(&out);
    assert!(!out.status.success(), "{t}");
    assert!(
        t.contains("safety stop (Watchdog)")
            && t.contains("3 consecutive cycles late or with stale feedback"),
        "{t}"
    );
}

#[test]
fn a_frame_later_than_the_pdu_timeout_is_stale_feedback_and_the_run_goes_on() {
    let _one = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let Some((veth, c, _served)) = bus("t") else {
        return;
    };
    let dir = std::env::temp_dir().join(format!("sp120-veth-late-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let summary = dir.join("late.json");
    let child = spawn_run(&veth, 8, &["--summary", summary.to_str().unwrap()]);
    // Mid-run, the emulator holds the frame it is given for 25 ms, past the master's PDU
    // timeout (two 10 ms periods): its reply comes back after the master gave up on it.
    // One frame exactly: the emulator reads the delay under the same lock as it counts the
    // frame, so the first frame counted after the delay is set is the one held.
    std::thread::sleep(Duration::from_secs(4));
    let before = {
        let mut ch = c.lock().unwrap();
        ch.faults.delay = Duration::from_millis(25);
        ch.counts().frames
    };
    while c.lock().unwrap().counts().frames == before {
        std::thread::sleep(Duration::from_micros(200));
    }
    c.lock().unwrap().faults.delay = Duration::ZERO;
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success(), "{}", text(&out));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&summary).unwrap()).unwrap();
    let sup = &s["supervisor"];
    assert!(sup["trip"].is_null(), "{sup}");
    // The held frame and some after it come back stale (4 and 16 cycles in two runs on a
    // loaded machine), never three in a row: the bus recovers and the watchdog holds.
    let w = &sup["watchdog"];
    assert!(w["stale_feedback"].as_u64().unwrap() >= 1, "{sup}");
    assert!(w["max_consecutive"].as_u64().unwrap() < 3, "{sup}");
    // Predicted over, the stale cycles do not shake the ECAM (the run's own peak is 8.7).
    let peak = sup["peaks"]["setpoint_acceleration_m_s2"]["value"]
        .as_f64()
        .unwrap();
    assert!(peak < 9.0, "{sup}");
    // The master gave up on the held frame at its PDU timeout (20 ms).
    let rt = sup["timing"]["round_trip_max_ns"].as_f64().unwrap();
    assert!(rt >= 19.5e6, "{sup}");
    let _ = std::fs::remove_dir_all(&dir);
}
