//! The EtherCAT backend against the SubDevice emulator (`sp120::ecat_sim`), in process through
//! ethercrab's own `PduTx`/`PduRx` pair: no privileges, no network. The bring-up, the run, and
//! each fault with the reaction the README promises.

use std::sync::{Arc, Mutex};
use std::time::Duration;

use sp120::backend::drives::DriveDescription;
use sp120::backend::ethercat::{scan, Link};
use sp120::ecat_sim::{Chain, EscConfig};
use sp120::platform::Platform;

mod common;

/// The bus tests time their frames against a 20 ms PDU timeout; two at once on the two cores
/// of a loaded machine (CI runs every test binary's tests in parallel) have missed it, so they
/// run one at a time.
fn one_bus_at_a_time() -> std::sync::MutexGuard<'static, ()> {
    static BUS: std::sync::Mutex<()> = std::sync::Mutex::new(());
    BUS.lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

fn chain(tweak: impl Fn(usize, &mut EscConfig)) -> Arc<Mutex<Chain>> {
    common::sim_chain(tweak)
}

fn link(chain: &Arc<Mutex<Chain>>) -> Link {
    Link::in_process("ecat-sim", chain.clone())
}

#[test]
fn a_scan_lists_the_six_emulated_drives_with_their_identities_in_pre_op() {
    let _bus = one_bus_at_a_time();
    let c = chain(|_, _| {});
    let list = scan(&link(&c), Duration::from_secs(5)).expect("scan");
    assert_eq!(list.len(), 6, "{list:?}");
    for (i, s) in list.iter().enumerate() {
        assert_eq!(s.position, i);
        assert_eq!(s.address, 0x1000 + i as u16);
        assert_eq!(s.name, format!("SP120-SIM-{}", i + 1));
        assert_eq!(
            (s.vendor_id, s.product_id, s.revision, s.serial),
            (0x5350_3132, 0x402, 1, 1001 + i as u32)
        );
        assert!(s.dc, "{s:?}");
        assert!(
            s.state.starts_with("PRE-OP") || s.state.contains("Pre"),
            "{s:?}"
        );
    }
    let chain = c.lock().unwrap();
    for i in 0..6 {
        assert_eq!(chain.device(i).unwrap().al_status(), (2, false, 0));
    }
}

use sp120::config::Config;
use sp120::scenario::{BackendChoice, Scenario};
use sp120::session::{self, RunReport, RunRequest, SessionError, Supervision};

/// The sinusoid scenario for `seconds`, supervised, on `backend`.
fn run(seconds: f64, backend: BackendChoice) -> Result<RunReport, SessionError> {
    run_with(seconds, backend, &mut sp120::run::NoObserver)
}

/// Acts on the chain at given control cycles (a fault that starts or ends mid-run).
struct At<F: FnMut(usize, &mut Chain)> {
    chain: Arc<Mutex<Chain>>,
    act: F,
}

impl<F: FnMut(usize, &mut Chain)> sp120::run::RunObserver for At<F> {
    fn on_cycle(
        &mut self,
        f: &sp120::run::CycleFrame<'_>,
    ) -> Result<(), sp120::run::ObserverError> {
        let mut c = self.chain.lock().unwrap();
        (self.act)(f.cycle, &mut c);
        Ok(())
    }
}

fn run_with(
    seconds: f64,
    backend: BackendChoice,
    observer: &mut dyn sp120::run::RunObserver,
) -> Result<RunReport, SessionError> {
    run_tweaked(seconds, backend, observer, |_| {})
}

/// As [`run_with`], with the configuration as `tweak` leaves it.
fn run_tweaked(
    seconds: f64,
    backend: BackendChoice,
    observer: &mut dyn sp120::run::RunObserver,
    tweak: impl FnOnce(&mut Config),
) -> Result<RunReport, SessionError> {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/assets/scenarios/sinusoid.toml"
    ))
    .unwrap();
    let mut config = Config::from_overlay_texts(&[("sinusoid.toml", &text)]).unwrap();
    config.run.duration_s = seconds;
    tweak(&mut config);
    let platform = Platform::shipped(&config.platform).unwrap();
    let scenario = Scenario::build(config, platform).unwrap();
    let request = RunRequest {
        controller: sp120::controller::ControllerKind::Switching,
        backend,
        supervision: Supervision::On,
    };
    session::run(
        &scenario,
        &request,
        observer,
        &std::sync::atomic::AtomicBool::new(false),
    )
}

fn ethercat(c: &Arc<Mutex<Chain>>) -> BackendChoice {
    BackendChoice::Ethercat {
        link: link(c),
        drives: DriveDescription::shipped().unwrap(),
    }
}

#[test]
fn the_sinusoid_runs_over_the_emulated_bus_as_on_the_emulated_drives() {
    let _bus = one_bus_at_a_time();
    let c = chain(|_, _| {});
    let bus = run(10.0, ethercat(&c)).expect("run over the emulated bus");
    let direct = run(
        10.0,
        BackendChoice::Emulated(DriveDescription::shipped().unwrap()),
    )
    .expect("run on the emulated drives");
    let sup = bus.supervisor.as_ref().expect("supervised");
    assert!(sup.trip.is_none(), "{:?}", sup.trip);
    let timing = sup.timing.expect("bus timing");
    assert_eq!(timing.working_counter_errors, 0, "{timing:?}");
    assert!(timing.distributed_clocks, "{timing:?}");
    assert!(!bus.summary.stopped_early);
    let (b, e) = (
        bus.summary.rms_attitude_error_rad,
        direct.summary.rms_attitude_error_rad,
    );
    eprintln!("rms attitude error: bus {b:?}, emulated {e:?}; {timing:?}");
    for (x, y) in [(b.roll, e.roll), (b.pitch, e.pitch)] {
        assert!((x / y - 1.0).abs() < 0.01, "bus {b:?} emulated {e:?}");
    }
    let chain = c.lock().unwrap();
    for i in 0..6 {
        let d = chain.device(i).unwrap();
        // Back in INIT after the run, every drive stepped once per cycle.
        assert_eq!(d.al_status().0, 1, "drive {}", i + 1);
        assert!(
            d.cycles as usize >= bus.summary.cycles,
            "{} {}",
            d.cycles,
            bus.summary.cycles
        );
    }
}

fn error_text(e: &SessionError) -> String {
    sp120::session::error_chain(e)
}

#[test]
fn a_link_that_goes_down_mid_run_stops_the_run_by_the_watchdog_within_three_cycles() {
    let _bus = one_bus_at_a_time();
    let c = chain(|_, _| {});
    let mut down_at = None;
    let mut at = At {
        chain: c.clone(),
        act: |k: usize, ch: &mut Chain| {
            if k == 300 {
                ch.faults.link_down = true;
                down_at = Some(k);
            }
        },
    };
    let e = run_with(10.0, ethercat(&c), &mut at).expect_err("the watchdog stops it");
    let text = error_text(&e);
    let SessionError::Tripped { trip, .. } = &e else {
        panic!("{text}");
    };
    assert_eq!(trip.kind, sp120::supervisor::TripKind::Watchdog, "{text}");
    // Supervised cycles count the soft start's too; the run's cycle 300 is later than that.
    assert!(text.contains("3 consecutive cycles"), "{text}");
    assert!(c.lock().unwrap().counts().lost >= 3);
}

#[test]
fn lost_frames_are_counted_as_stale_feedback_and_the_run_goes_on() {
    let _bus = one_bus_at_a_time();
    let c = chain(|_, _| {});
    let mut at = At {
        chain: c.clone(),
        act: |k: usize, ch: &mut Chain| {
            if k == 200 || k == 400 {
                ch.faults.lose_next = 1;
            }
        },
    };
    let r = run_with(6.0, ethercat(&c), &mut at).expect("two lost frames are survivable");
    let sup = r.supervisor.unwrap();
    assert!(sup.trip.is_none());
    // A lost frame holds its bus cycle to the PDU timeout. The control cycle then gets that
    // cycle's stale inputs, or, when the bus thread has run its next cycle by the time it
    // reads, fresh ones late: either way the watchdog sees it.
    let w = &sup.watchdog;
    assert!(w.stale_feedback + w.missed_deadlines >= 2, "{w:?}");
    assert_eq!(c.lock().unwrap().counts().lost, 2);
}

#[test]
fn a_working_counter_short_by_one_drive_marks_the_feedback_stale() {
    let _bus = one_bus_at_a_time();
    let c = chain(|_, _| {});
    let mut at = At {
        chain: c.clone(),
        act: |k: usize, ch: &mut Chain| {
            let d = ch.device_mut(1).unwrap();
            d.faults.ignore_process_data = (250..252).contains(&k);
        },
    };
    let r = run_with(5.0, ethercat(&c), &mut at).expect("two stale cycles are survivable");
    let sup = r.supervisor.unwrap();
    let timing = sup.timing.unwrap();
    assert_eq!(timing.working_counter_errors, 2, "{timing:?}");
    assert_eq!(sup.watchdog.stale_feedback, 2, "{:?}", sup.watchdog);
}

/// Runs the sinusoid on `c` with drive 4 faulting (over-current) at cycle 300; the trip.
fn over_current_on_axis_4_mid_run(c: &Arc<Mutex<Chain>>) -> Box<sp120::supervisor::Trip> {
    let mut at = At {
        chain: c.clone(),
        act: |k: usize, ch: &mut Chain| {
            if k == 300 {
                ch.device_mut(3)
                    .unwrap()
                    .drive_mut()
                    .inject(sp120::cia402::InjectedFault::Fault(0x2310));
            }
        },
    };
    match run_with(10.0, ethercat(c), &mut at) {
        Err(SessionError::Tripped { trip, .. }) => trip,
        other => panic!("the fault must stop the run: {:?}", other.map(|_| ())),
    }
}

#[test]
fn a_drive_fault_mid_run_quick_stops_every_axis() {
    let _bus = one_bus_at_a_time();
    let c = chain(|_, _| {});
    let trip = over_current_on_axis_4_mid_run(&c);
    assert_eq!(
        trip.kind,
        sp120::supervisor::TripKind::DriveFault,
        "{trip:?}"
    );
    // The backend's fault names the axis and the drive's error code, and stops the others.
    assert!(
        trip.reason.contains("axis 4")
            && trip.reason.contains("0x2310")
            && trip.reason.ends_with("; the other axes quick-stopped"),
        "{trip:?}"
    );
    let ch = c.lock().unwrap();
    for i in 0..6 {
        let s = ch.device(i).unwrap().drive().state();
        let want = if i == 3 {
            sp120::cia402::DriveState::Fault
        } else {
            sp120::cia402::DriveState::QuickStopActive
        };
        assert_eq!(s, want, "drive {}", i + 1);
    }
}

#[test]
fn a_drive_that_refuses_safe_op_or_op_is_named_with_its_al_status_code() {
    let _bus = one_bus_at_a_time();
    for (which, code, says) in [
        (0u8, 0x001Eu16, "PRE-OP -> SAFE-OP"),
        (1, 0x001A, "SAFE-OP -> OP"),
    ] {
        let c = chain(|i, _| {
            let _ = i;
        });
        {
            let mut ch = c.lock().unwrap();
            let f = &mut ch.device_mut(2).unwrap().faults;
            if which == 0 {
                f.refuse_safe_op = Some(code);
            } else {
                f.refuse_op = Some(code);
            }
        }
        let e = run(2.0, ethercat(&c)).expect_err("bring-up fails");
        let text = error_text(&e);
        assert!(text.contains(says), "{text}");
        assert!(
            text.contains("slider 3 (bus position 2) refused it")
                && text.contains(&format!("AL status code {code:#06x}")),
            "{text}"
        );
    }
}

#[test]
fn a_mapping_the_drive_refuses_names_the_object_it_lacks() {
    let _bus = one_bus_at_a_time();
    // A drive without 0x60FD digital inputs, which the shipped description maps.
    let c = chain(|i, e| e.digital_inputs = i != 4);
    let e = run(2.0, ethercat(&c)).expect_err("bring-up fails");
    let text = error_text(&e);
    assert!(
        text.contains("slider 5") && text.contains("SDO write 0x1a00:0"),
        "{text}"
    );
    assert!(text.contains("0x06040041"), "{text}");
    assert!(
        text.contains("maps 0x60fd:0 (32 bits), which the drive refuses")
            && text.contains("0x06020000"),
        "{text}"
    );
}

#[test]
fn a_wrong_identity_is_named_with_what_the_bus_holds() {
    let _bus = one_bus_at_a_time();
    let c = chain(|_, _| {});
    let mut d = DriveDescription::shipped().unwrap();
    d.drive[0].vendor_id = 0x0000_0002;
    let e = run(
        2.0,
        BackendChoice::Ethercat {
            link: link(&c),
            drives: d,
        },
    )
    .expect_err("identity check");
    let text = error_text(&e);
    assert!(
        text.contains("slider 1: bus position 0 holds `SP120-SIM-1` (vendor 0x53503132"),
        "{text}"
    );
}

#[test]
fn a_drive_that_silently_shortens_the_mapping_is_caught_by_reading_it_back() {
    let _bus = one_bus_at_a_time();
    // No 0x60FD, and the mapping write is taken without an abort, the entry dropped.
    let c = chain(|i, e| {
        if i == 1 {
            e.digital_inputs = false;
            e.lenient_mapping = true;
        }
    });
    let e = run(2.0, ethercat(&c)).expect_err("bring-up fails");
    let text = error_text(&e);
    assert!(
        text.contains("slider 2: the drive did not take the PDO mapping: 0x1a00 reads back 6 entries where 7 were written, and entry 7 (0x60fd:0, 32 bits) is missing"),
        "{text}"
    );
}

#[test]
fn a_description_that_reads_an_impossible_pose_is_refused_before_any_drive_has_torque() {
    let _bus = one_bus_at_a_time();
    // The drives rest at home; the description's zero offset for slider 2 is off so that it
    // reads 25 um from slider 1 (what an independent simulator's counts gave).
    let c = chain(|_, _| {});
    let (_, p) = common::shipped();
    let (l, u) = p.gap_pairs[0];
    let home = sp120::kinematics::inverse(&p, &p.cockpit.home)
        .unwrap()
        .sliders_m;
    let mut d = DriveDescription::shipped().unwrap();
    let a = &mut d.drive[u];
    let shift = (home[u] - home[l] - 25e-6) * a.counts_per_m * f64::from(a.direction);
    a.zero_offset_counts += shift.round() as i64;
    let e = run(
        2.0,
        BackendChoice::Ethercat {
            link: link(&c),
            drives: d,
        },
    )
    .expect_err("configure refuses");
    let text = error_text(&e);
    assert!(
        text.contains(&format!("slider {} reads", l + 1))
            && text.contains(&format!("slider {} reads", u + 1))
            && text.contains("0.000025 m apart on their guideway")
            && text.contains("zero_offset_counts"),
        "{text}"
    );
    let ch = c.lock().unwrap();
    for i in 0..6 {
        let s = ch.device(i).unwrap().drive().state();
        assert_eq!(
            s,
            sp120::cia402::DriveState::SwitchOnDisabled,
            "drive {}",
            i + 1
        );
    }
}

#[test]
fn inputs_that_never_come_from_every_drive_are_not_read_as_positions() {
    let _bus = one_bus_at_a_time();
    // Drive 3 never takes part in the process data: no exchange's working counter matches.
    let c = chain(|_, _| {});
    c.lock()
        .unwrap()
        .device_mut(2)
        .unwrap()
        .faults
        .ignore_process_data = true;
    let e = run(2.0, ethercat(&c)).expect_err("configure refuses");
    let text = error_text(&e);
    assert!(
        text.contains("no exchange reached every drive in")
            && text.contains("the inputs are not the drives'"),
        "{text}"
    );
}

#[test]
fn a_drive_that_ignores_the_quick_stop_is_disabled_then_switched_off_and_the_error_says_so() {
    let _bus = one_bus_at_a_time();
    let c = chain(|_, _| {});
    c.lock()
        .unwrap()
        .device_mut(1)
        .unwrap()
        .drive_mut()
        .inject(sp120::cia402::InjectedFault::IgnoreQuickStop);
    let trip = over_current_on_axis_4_mid_run(&c);
    assert!(
        trip.reason.contains("axis 4: drive fault")
            && trip.reason.contains("0x2310")
            && trip.reason.contains("stopping the other axes: ")
            && trip
                .reason
                .contains("axis 2: drive stayed in OperationEnabled")
            && trip.reason.contains(
                "fell back on axis 2: disable operation, then switch off (axis 2 SwitchOnDisabled)"
            ),
        "{trip:?}"
    );
    let ch = c.lock().unwrap();
    for i in 0..6 {
        let s = ch.device(i).unwrap().drive().state();
        let want = match i {
            1 => sp120::cia402::DriveState::SwitchOnDisabled,
            3 => sp120::cia402::DriveState::Fault,
            _ => sp120::cia402::DriveState::QuickStopActive,
        };
        assert_eq!(s, want, "drive {}", i + 1);
    }
}

#[test]
fn late_frames_within_the_pdu_timeout_are_taken_and_later_ones_are_stale() {
    let _bus = one_bus_at_a_time();
    // Held 4 ms for ten cycles (the PDU timeout is 20 ms), then 25 ms for one.
    let hold = |ms: u64, cycles: std::ops::Range<usize>| {
        let c = chain(|_, _| {});
        let mut at = At {
            chain: c.clone(),
            act: move |k: usize, ch: &mut Chain| {
                ch.faults.delay = if cycles.contains(&k) {
                    Duration::from_millis(ms)
                } else {
                    Duration::ZERO
                };
            },
        };
        let r = run_with(4.0, ethercat(&c), &mut at).expect("late frames are survivable");
        r.supervisor.unwrap()
    };
    let sup = hold(4, 200..210);
    let timing = sup.timing.unwrap();
    assert_eq!(sup.watchdog.stale_feedback, 0, "{:?}", sup.watchdog);
    assert!(
        timing.round_trip_p99_ns >= 4e6 && timing.round_trip_max_ns < 20e6,
        "{timing:?}"
    );
    let sup = hold(25, 200..201);
    let timing = sup.timing.unwrap();
    assert!(sup.trip.is_none());
    assert!(
        (1..=3).contains(&sup.watchdog.stale_feedback) && sup.watchdog.max_consecutive < 3,
        "{:?}",
        sup.watchdog
    );
    assert!(timing.round_trip_max_ns >= 19.5e6, "{timing:?}");
}

#[test]
fn drives_that_latch_inputs_a_cycle_early_need_the_ecam_to_predict_over_that_cycle() {
    let _bus = one_bus_at_a_time();
    // Inputs latched before the frame's outputs apply, as SYNC0-synchronised drives do: the
    // feedback is one period older than on every other backend.
    let latched = || {
        let (_, p) = common::shipped();
        let d = DriveDescription::shipped().unwrap();
        sp120::backend::ethercat::sim::sp120_chain(
            &p,
            &d,
            &p.cockpit.home,
            sp120::ecat_sim::InputLatch::PreviousCycle,
            |_, _| {},
        )
        .unwrap()
    };
    let quiet = &mut sp120::run::NoObserver;
    let rms = |r: &RunReport| {
        let e = r.summary.rms_attitude_error_rad;
        [e.roll, e.pitch]
    };
    let same_frame = run_with(5.0, ethercat(&chain(|_, _| {})), quiet).expect("same frame");
    // Without the setting the index misreads the master and the setpoints jump past the
    // supervisor's acceleration limit about a second in.
    let c = latched();
    let e = run_tweaked(5.0, ethercat(&c), quiet, |_| {}).expect_err("it trips");
    let SessionError::Tripped { trip, .. } = &e else {
        panic!("{}", error_text(&e));
    };
    assert_eq!(
        trip.kind,
        sp120::supervisor::TripKind::Acceleration,
        "{trip:?}"
    );
    // With it, the run is the same-frame run to within 1 %.
    let c = latched();
    let r = run_tweaked(5.0, ethercat(&c), quiet, |cfg| {
        cfg.controller.feedback_delay_cycles = 1;
    })
    .expect("one cycle predicted");
    let (a, b) = (rms(&r), rms(&same_frame));
    for k in 0..2 {
        assert!(
            (a[k] / b[k] - 1.0).abs() < 0.01,
            "latched {a:?} same frame {b:?}"
        );
    }
    let peaks = r.supervisor.unwrap().peaks;
    assert!(peaks.setpoint_acceleration_m_s2.value < 10.0, "{peaks:?}");
}

#[test]
fn stale_feedback_is_predicted_over_and_does_not_shake_the_ecam() {
    let _bus = one_bus_at_a_time();
    // Two exchanges in a row reach no drive (working counter 0): the ECAM sees the last fresh
    // positions twice. Read as this cycle's, they made its index misread the master: at
    // cycle 180 the setpoints passed 20 m/s^2 (a trip), at 300 they reached 19.4, against the
    // run's own 8.7. With their age predicted over, the run is undisturbed.
    for at_k in [180usize, 300] {
        let c = chain(|_, _| {});
        let mut at = At {
            chain: c.clone(),
            act: move |k: usize, ch: &mut Chain| {
                for d in 0..6 {
                    ch.device_mut(d).unwrap().faults.ignore_process_data =
                        (at_k..at_k + 2).contains(&k);
                }
            },
        };
        let r = run_with(5.0, ethercat(&c), &mut at).expect("two stale cycles are survivable");
        let sup = r.supervisor.unwrap();
        assert_eq!(sup.watchdog.stale_feedback, 2, "{:?}", sup.watchdog);
        let peak = sup.peaks.setpoint_acceleration_m_s2.value;
        assert!(peak < 9.0, "stale at cycle {at_k}: peak {peak} m/s^2");
    }
}

#[test]
fn drives_without_distributed_clocks_come_up_and_run_on_the_host_clock() {
    let _bus = one_bus_at_a_time();
    let c = chain(|_, e| e.dc = false);
    let r = run(2.0, ethercat(&c)).expect("a bus without DC runs");
    let sup = r.supervisor.unwrap();
    let timing = sup.timing.unwrap();
    assert!(!timing.distributed_clocks, "{timing:?}");
    assert_eq!(timing.working_counter_errors, 0, "{timing:?}");
    assert!(sup.trip.is_none());
}
