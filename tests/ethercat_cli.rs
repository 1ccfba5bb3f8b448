//! `sp120 drives` on an interface with no EtherCAT bus: the real ethercrab path, which must fail
//! in bounded time with a message saying what was tried (or, without raw-socket rights, saying
//! that those are needed).

use std::process::Command;
use std::time::{Duration, Instant};

#[test]
fn drives_on_loopback_reports_no_devices_within_its_timeout() {
    let started = Instant::now();
    let out = Command::new(env!("CARGO_BIN_EXE_sp120"))
        .args(["drives", "--interface", "lo", "--timeout", "1"])
        .output()
        .unwrap();
    let took = started.elapsed();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{err}");
    // 1 s timeout plus the 0.5 s grace the scan allows, plus process start-up.
    assert!(took < Duration::from_secs(3), "took {took:?}");
    let no_devices = err.contains("no EtherCAT SubDevices on `lo`") && err.contains("broadcast");
    let no_rights = err.contains("raw-socket rights") && err.contains("CAP_NET_RAW");
    assert!(no_devices || no_rights, "unclear error: {err}");
}

#[test]
fn ethercat_run_without_interface_is_a_clear_error() {
    let out = Command::new(env!("CARGO_BIN_EXE_sp120"))
        .args(["run", "--backend", "ethercat", "--duration", "0.1"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--interface"));
}
