//! The safety supervisor and the CiA 402 drives, without hardware.
#![allow(clippy::needless_range_loop)] // axis loops index several arrays at once

mod common;

use std::cell::RefCell;
use std::rc::Rc;
use std::sync::atomic::AtomicBool;

use common::{shipped, Rng};
use sp120::axis::{AxisCommand, AxisCommands, AxisStates};
use sp120::backend::drives::DriveDescription;
use sp120::backend::emulated::{emulated_drives, EmulatedDrives};
use sp120::backend::ideal::IdealBackend;
use sp120::backend::{BackendError, Lifecycle, ServoBackend};
use sp120::cia402::{DriveState, InjectedFault};
use sp120::kinematics::inverse;
use sp120::platform::{Platform, AXES};
use sp120::supervisor::{Supervised, TripKind};

/// An ideal backend that logs every setpoint that reaches it.
struct Logged {
    inner: IdealBackend,
    log: Rc<RefCell<Vec<AxisCommands>>>,
}

impl ServoBackend for Logged {
    fn name(&self) -> &str {
        "logged"
    }
    fn period_s(&self) -> f64 {
        self.inner.period_s()
    }
    fn lifecycle(&self) -> Lifecycle {
        self.inner.lifecycle()
    }
    fn configure(&mut self) -> Result<(), BackendError> {
        self.inner.configure()
    }
    fn enable(&mut self) -> Result<(), BackendError> {
        self.inner.enable()
    }
    fn disable(&mut self) -> Result<(), BackendError> {
        self.inner.disable()
    }
    fn reset_fault(&mut self) -> Result<(), BackendError> {
        self.inner.reset_fault()
    }
    fn read(&mut self) -> Result<AxisStates, BackendError> {
        self.inner.read()
    }
    fn write(&mut self, c: &AxisCommands) -> Result<(), BackendError> {
        self.log.borrow_mut().push(*c);
        self.inner.write(c)
    }
}

fn home(p: &Platform) -> [f64; AXES] {
    let h = inverse(p, &p.cockpit.home).unwrap().sliders_m;
    std::array::from_fn(|i| h[i])
}

fn supervised_ideal() -> (Supervised, Rc<RefCell<Vec<AxisCommands>>>, Platform) {
    let (cfg, p) = shipped();
    let log = Rc::new(RefCell::new(Vec::new()));
    let inner = Logged {
        inner: IdealBackend::new(&p, cfg.run.control_period_s, home(&p)),
        log: log.clone(),
    };
    let mut s = Supervised::new(Box::new(inner), &p, cfg.supervisor).unwrap();
    s.configure().unwrap();
    s.enable().unwrap();
    (s, log, p)
}

fn at(p: &[f64; AXES]) -> AxisCommands {
    std::array::from_fn(|i| AxisCommand {
        position_m: p[i],
        ..Default::default()
    })
}

/// Every setpoint that reached the backend is inside the limits, and after a trip the only
/// setpoint sent is the hold of the last accepted one, on all axes at once.
fn assert_safe(s: &Supervised, log: &[AxisCommands], before_trip: usize) {
    let lim = s.limits();
    for c in log {
        let p: [f64; AXES] = std::array::from_fn(|i| c[i].position_m);
        lim.check_positions(&p).unwrap();
    }
    if s.trip().is_some() {
        assert_eq!(
            log.len(),
            before_trip + 1,
            "exactly one stop setpoint after the trip"
        );
        let last_ok = if before_trip > 0 {
            Some(log[before_trip - 1])
        } else {
            None
        };
        let stop = log[before_trip];
        for i in 0..AXES {
            assert_eq!(stop[i].velocity_m_s, 0.0);
            if let Some(l) = last_ok {
                assert_eq!(
                    stop[i].position_m,
                    l[i].position_m,
                    "axis {} moved on stop",
                    i + 1
                );
            }
        }
    }
}

#[test]
fn each_breach_stops_all_axes_within_one_cycle_and_is_never_sent() {
    let t = 0.01;
    type Make = fn(&Platform, [f64; AXES]) -> [f64; AXES];
    let cases: Vec<(TripKind, Make)> = vec![
        (TripKind::NonFinite, |_, mut h| {
            h[2] = f64::NAN;
            h
        }),
        (TripKind::Stroke, |p, mut h| {
            // The lower slider of a guideway 0.5 mm past its stroke less the 5 mm margin (moving
            // down keeps its gap), a 1 mm step from 0.5 mm inside: 0.1 m/s, 10 m/s^2, allowed.
            let l = p.gap_pairs[0].0;
            h[l] = p.sliders[l].stroke_m[0] + 0.005 - 0.0005;
            h
        }),
        (TripKind::Velocity, |_, mut h| {
            // 2 cm in 10 ms is 2 m/s, above the URDF's 1.5 m/s.
            h[0] += 0.02;
            h
        }),
        (TripKind::Acceleration, |_, mut h| {
            // 5 mm from rest in one period: 0.5 m/s (allowed), 50 m/s^2 (above 20).
            h[1] += 0.005;
            h
        }),
    ];
    for (kind, make) in cases {
        let (mut s, log, p) = supervised_ideal();
        let mut start = home(&p);
        if kind == TripKind::Stroke {
            // Walk that slider to 0.5 mm inside the margin at 1 cm/s first, then rest there.
            let l = p.gap_pairs[0].0;
            let target = p.sliders[l].stroke_m[0] + 0.005 + 0.0005;
            while (start[l] - target).abs() > 1e-12 {
                start[l] += (target - start[l]).clamp(-1e-4, 1e-4);
                s.write(&at(&start)).unwrap();
            }
            s.write(&at(&start)).unwrap();
        }
        let n = log.borrow().len();
        let bad = make(&p, start);
        let e = s.write(&at(&bad)).unwrap_err();
        assert!(matches!(e, BackendError::Fault { .. }), "{kind:?}: {e}");
        let trip = s.trip().unwrap().clone();
        assert_eq!(trip.kind, kind, "{e}");
        assert_eq!(s.lifecycle(), Lifecycle::Fault);
        assert_safe(&s, &log.borrow(), n);
        // Nothing more goes out until a reset.
        assert!(s.write(&at(&start)).is_err());
        assert_eq!(log.borrow().len(), n + 1);
        s.reset_fault().unwrap();
        assert_eq!(s.lifecycle(), Lifecycle::Inactive);
        let _ = t;
    }
}

#[test]
fn gap_breach_is_refused() {
    let (mut s, log, p) = supervised_ideal();
    let (l, u) = p.gap_pairs[0];
    let lim = s.limits().clone();
    let mut h = home(&p);
    // Close the gap at 0.5 m/s under 0.5 m/s^2 ... simply check positions: the pair's gap below
    // the minimum is refused whatever the pace.
    h[u] = h[l] + lim.min_gap_m * 0.5;
    assert_eq!(lim.check_positions(&h).unwrap_err().kind, TripKind::Gap);
    let n = log.borrow().len();
    let _ = s.write(&at(&h)).unwrap_err();
    assert!(matches!(
        s.trip().unwrap().kind,
        TripKind::Gap | TripKind::Velocity | TripKind::Acceleration
    ));
    assert_safe(&s, &log.borrow(), n);
}

#[test]
fn random_plans_never_send_an_out_of_range_setpoint() {
    // Property: over random walks that wander out of the limits, every setpoint that reaches
    // the backend passes the limits, and a trip sends exactly one hold of the last good setpoint.
    let mut rng = Rng::new(0x5eed_1234);
    let mut trips = 0;
    for _ in 0..200 {
        let (mut s, log, p) = supervised_ideal();
        let mut x = home(&p);
        let mut v = [0.0; AXES];
        let mut sent_before_trip = 0;
        for _ in 0..300 {
            for i in 0..AXES {
                // Random accelerations of +/- 1 m/s^2, with rare spikes to 60 m/s^2 (three
                // times the limit), so the walks drift into every limit now and then.
                let spike = if rng.unit() < 0.0005 { 60.0 } else { 1.0 };
                v[i] += rng.sym(spike) * 0.01;
                x[i] += v[i] * 0.01;
            }
            if rng.unit() < 0.002 {
                x[(rng.unit() * 6.0) as usize] = f64::INFINITY;
            }
            let n = log.borrow().len();
            if s.write(&at(&x)).is_err() {
                sent_before_trip = n;
                break;
            }
        }
        if s.trip().is_some() {
            trips += 1;
        }
        assert_safe(&s, &log.borrow(), sent_before_trip);
    }
    // The walks are wild enough that most trip, and some do not.
    assert!(trips > 20 && trips < 200, "{trips} of 200 tripped");
}

#[test]
fn soft_start_ramps_within_limits_then_parks_home() {
    let (cfg, p) = shipped();
    let log = Rc::new(RefCell::new(Vec::new()));
    // Start 5 cm away from home on every axis (inside the strokes, gaps kept).
    let mut start = home(&p);
    for s in start.iter_mut() {
        *s += 0.05;
    }
    let inner = Logged {
        inner: IdealBackend::new(&p, cfg.run.control_period_s, start),
        log: log.clone(),
    };
    let mut s = Supervised::new(Box::new(inner), &p, cfg.supervisor).unwrap();
    s.configure().unwrap();
    s.enable().unwrap();
    let stop = AtomicBool::new(false);
    s.soft_start(&at(&home(&p)), &stop).unwrap();
    let sv = cfg.supervisor;
    let vmax = 1.5 * sv.velocity_fraction * sv.soft_start_velocity_fraction;
    let amax = sv.soft_start_acceleration_m_s2;
    let l = log.borrow().clone();
    let mut pts = vec![start, start];
    pts.extend(l.iter().map(|c| std::array::from_fn(|i| c[i].position_m)));
    for w in pts.windows(3) {
        for i in 0..AXES {
            assert!(((w[2][i] - w[1][i]) / 0.01).abs() <= vmax + 1e-9);
            assert!(((w[2][i] - 2.0 * w[1][i] + w[0][i]) / 1e-4).abs() <= amax + 1e-6);
        }
    }
    // 5 cm at 0.15 m/s and 0.5 m/s^2: t_a = 0.3 s covers 2.25 cm each way, cruise 0.5 cm in
    // 0.033 s; 0.633 s in all, 64 cycles; the ideal backend is there at once, so no settling.
    assert_eq!(s.report().soft_start_cycles, 64);
    let end = pts.last().unwrap();
    for i in 0..AXES {
        assert!((end[i] - home(&p)[i]).abs() < 1e-12);
    }
    s.stop_and_park().unwrap();
}

fn emulated() -> (EmulatedDrives, Platform) {
    let (cfg, p) = shipped();
    let b = emulated_drives(
        &p,
        DriveDescription::shipped().unwrap(),
        cfg.run.control_period_s,
        &p.cockpit.home,
    )
    .unwrap();
    (b, p)
}

fn hold_states(s: &AxisStates) -> AxisCommands {
    std::array::from_fn(|i| AxisCommand {
        position_m: s[i].position_m,
        ..Default::default()
    })
}

#[test]
fn cia402_enable_run_quick_stop_fault_and_reset() {
    let (mut b, _) = emulated();
    b.configure().unwrap();
    assert!(b
        .drive_states()
        .iter()
        .all(|s| *s == Some(DriveState::SwitchOnDisabled)));
    b.enable().unwrap();
    assert!(b
        .drive_states()
        .iter()
        .all(|s| *s == Some(DriveState::OperationEnabled)));
    // Run: a 1 cm step on axis 1, reached through the packed PDOs and the 40 Hz loop.
    let s0 = b.read().unwrap();
    let mut c = hold_states(&s0);
    c[0].position_m += 0.01;
    for _ in 0..50 {
        b.write(&c).unwrap();
    }
    let s = b.read().unwrap();
    assert!(
        (s[0].position_m - c[0].position_m).abs() < 1e-6,
        "{}",
        s[0].position_m
    );
    // Quick stop: every drive in quick stop active, and the backend faulted until a reset.
    b.quick_stop(&c).unwrap();
    assert!(b
        .drive_states()
        .iter()
        .all(|s| *s == Some(DriveState::QuickStopActive)));
    assert_eq!(b.lifecycle(), Lifecycle::Fault);
    b.reset_fault().unwrap();
    assert_eq!(b.lifecycle(), Lifecycle::Inactive);
    // Fault on enable: the enable fails naming the axis and the error code, reset recovers.
    b.bus_mut().inject(3, InjectedFault::FaultOnEnable);
    let e = b.enable().unwrap_err().to_string();
    assert!(e.contains("axis 3") && e.contains("0x2310"), "{e}");
    assert_eq!(b.lifecycle(), Lifecycle::Fault);
    b.reset_fault().unwrap();
    b.enable().unwrap();
    // Following error: axis 2 jams; the drive faults with 0x8611 once the 3 cm window is
    // exceeded for 20 ms.
    b.bus_mut().inject(2, InjectedFault::FollowingError);
    let s = b.read().unwrap();
    let mut c = hold_states(&s);
    let mut err = None;
    for _ in 0..200 {
        c[1].position_m += 0.001;
        if let Err(e) = b.write(&c) {
            err = Some(e.to_string());
            break;
        }
    }
    let e = err.expect("a jammed axis must fault");
    assert!(e.contains("axis 2") && e.contains("0x8611"), "{e}");
    b.reset_fault().unwrap();
    // Limit switch: the drive faults with the limit-switch code and the state flags it.
    b.enable().unwrap();
    b.bus_mut().inject(6, InjectedFault::LimitSwitch);
    let s = b.read().unwrap();
    let e = b.write(&hold_states(&s)).unwrap_err().to_string();
    assert!(e.contains("axis 6") && e.contains("0xff01"), "{e}");
}

#[test]
fn a_quick_stop_a_drive_does_not_honour_falls_back_to_disable_operation_and_switch_off() {
    let (mut b, _) = emulated();
    b.bus_mut().inject(5, InjectedFault::IgnoreQuickStop);
    b.configure().unwrap();
    b.enable().unwrap();
    let s = b.read().unwrap();
    let e = b.quick_stop(&hold_states(&s)).unwrap_err().to_string();
    assert!(
        e.contains("axis 5: drive stayed in OperationEnabled")
            && e.contains("on the way to QuickStop")
            && e.contains(
                "fell back on axis 5: disable operation, then switch off (axis 5 SwitchOnDisabled)"
            ),
        "{e}"
    );
    // The drives that stopped stay stopped; the one that did not has no torque.
    for (i, st) in b.drive_states().iter().enumerate() {
        let want = if i == 4 {
            DriveState::SwitchOnDisabled
        } else {
            DriveState::QuickStopActive
        };
        assert_eq!(*st, Some(want), "axis {}", i + 1);
    }
    assert_eq!(b.lifecycle(), Lifecycle::Fault);
    b.reset_fault().unwrap();
    assert_eq!(b.lifecycle(), Lifecycle::Inactive);
}

#[test]
fn lost_frames_are_counted_and_too_many_stop_the_run() {
    let (cfg, p) = shipped();
    let (mut b, _) = emulated();
    b.bus_mut().inject(4, InjectedFault::LostFrames(2));
    let mut s = Supervised::new(Box::new(b), &p, cfg.supervisor).unwrap();
    s.configure().unwrap();
    s.enable().unwrap();
    let st = s.read().unwrap();
    let c = hold_states(&st);
    // Two lost frames are counted but tolerated (limit 3 in a row) ...
    for _ in 0..5 {
        s.write(&c).unwrap();
        s.read().unwrap();
    }
    assert_eq!(s.report().watchdog.stale_feedback, 2);
    assert_eq!(s.report().watchdog.max_consecutive, 2);
    // ... a third in a row is not.
    let (mut b, _) = emulated();
    b.bus_mut().inject(4, InjectedFault::LostFrames(3));
    let mut s = Supervised::new(Box::new(b), &p, cfg.supervisor).unwrap();
    s.configure().unwrap();
    s.enable().unwrap();
    let mut tripped = false;
    for _ in 0..5 {
        if s.write(&c).is_err() || s.read().is_err() {
            tripped = true;
            break;
        }
    }
    assert!(tripped);
    assert_eq!(s.trip().unwrap().kind, TripKind::Watchdog);
}

#[test]
fn peaks_are_the_controller_s_setpoints_not_the_supervisor_s_own_ramps() {
    let (mut s, _log, p) = supervised_ideal();
    let h = home(&p);
    s.soft_start(&at(&h), &AtomicBool::new(false)).unwrap();
    // Axis 2 follows 1 cm (1 - cos) at 2 Hz from rest at home; the run ends at full speed, so
    // the controlled stop decelerates at the supervisor's limit (20 m/s^2), far above the
    // motion's 1.6 m/s^2.
    let t = 0.01;
    let w = std::f64::consts::TAU * 2.0;
    let mut sent = vec![h, h];
    for k in 1..=62 {
        let mut x = h;
        x[1] += 0.01 * (1.0 - (w * k as f64 * t).cos());
        s.write(&at(&x)).unwrap();
        s.read().unwrap();
        sent.push(x);
    }
    s.stop_and_park().unwrap();
    let expect = sent
        .windows(3)
        .map(|w| ((w[2][1] - 2.0 * w[1][1] + w[0][1]) / (t * t)).abs())
        .fold(0.0, f64::max);
    let peaks = s.report().peaks;
    assert!(expect > 1.0 && expect < 2.0, "{expect}");
    assert!((peaks.setpoint_acceleration_m_s2.value - expect).abs() < 1e-9);
    assert_eq!(peaks.setpoint_acceleration_m_s2.axis, 2);
    let v_expect = sent
        .windows(2)
        .map(|w| ((w[1][1] - w[0][1]) / t).abs())
        .fold(0.0, f64::max);
    assert!((peaks.setpoint_velocity_m_s.value - v_expect).abs() < 1e-9);
    // The ideal backend is exactly where it was told to be.
    assert_eq!(peaks.following_error_m.value, 0.0);
    assert!(s.report().stop_cycles > 1);
}

/// Raises the stop flag (as the Ctrl-C and SIGTERM handlers do) at a given cycle.
struct StopAt<'a> {
    cycle: usize,
    flag: &'a AtomicBool,
    last_commands: Vec<[f64; AXES]>,
}

impl sp120::run::RunObserver for StopAt<'_> {
    fn on_cycle(
        &mut self,
        f: &sp120::run::CycleFrame<'_>,
    ) -> Result<(), sp120::run::ObserverError> {
        self.last_commands
            .push(std::array::from_fn(|i| f.commands[i].position_m));
        if f.cycle == self.cycle {
            self.flag.store(true, std::sync::atomic::Ordering::Relaxed);
        }
        Ok(())
    }
}

#[test]
fn the_stop_flag_brings_every_axis_to_rest_within_the_limits_then_parks_home() {
    // The default sinusoid on the model plant, stopped mid-motion at 5 s.
    let cfg = sp120::config::Config::from_overlay_texts(&[
        (
            "sinusoid.toml",
            include_str!("../assets/scenarios/sinusoid.toml"),
        ),
        ("test", "[plant]\nkind = \"model\"\n"),
    ])
    .unwrap();
    let p = Platform::shipped(&cfg.platform).unwrap();
    let s = sp120::scenario::Scenario::build(cfg, p).unwrap();
    let log = Rc::new(RefCell::new(Vec::new()));
    let inner = Logged {
        inner: IdealBackend::new(&s.platform, s.plan.read().period_s(), {
            let x = s.plan.read().sliders_at(0);
            std::array::from_fn(|i| x[i])
        }),
        log: log.clone(),
    };
    let flag = AtomicBool::new(false);
    let mut obs = StopAt {
        cycle: 500,
        flag: &flag,
        last_commands: Vec::new(),
    };
    let out = sp120::session::run_on(
        &s,
        s.controller,
        Box::new(inner),
        sp120::session::Supervision::On,
        &mut obs,
        &flag,
    )
    .unwrap();
    assert!(out.summary.stopped_early);
    assert_eq!(out.summary.cycles, 501);
    let r = out.supervisor.expect("supervised");
    assert!(r.trip.is_none(), "{:?}", r.trip);
    // Moving at 5 s, so the stop takes several cycles; parking follows.
    assert!(r.stop_cycles > 2, "stop {} cycles", r.stop_cycles);
    assert!(r.park_cycles > 0);
    let sent: Vec<[f64; AXES]> = log
        .borrow()
        .iter()
        .map(|c| std::array::from_fn(|i| c[i].position_m))
        .collect();
    // Everything after the controller's last setpoint is the supervisor's: within its
    // acceleration limit, ending at rest at home.
    let controlled = r.soft_start_cycles as usize + obs.last_commands.len();
    assert_eq!(
        sent.len() as u64,
        controlled as u64 + r.stop_cycles + r.park_cycles
    );
    let lim =
        sp120::supervisor::Limits::new(&s.platform, &s.config.supervisor, s.plan.read().period_s())
            .unwrap();
    let t = s.plan.read().period_s();
    for w in sent[controlled - 2..].windows(3) {
        for i in 0..AXES {
            let a = (w[2][i] - 2.0 * w[1][i] + w[0][i]) / (t * t);
            assert!(a.abs() <= lim.acceleration_m_s2 * (1.0 + 1e-9), "{a} m/s^2");
        }
    }
    let end = sent.last().unwrap();
    let h = home(&s.platform);
    for i in 0..AXES {
        assert!(
            (end[i] - h[i]).abs() < 1e-9,
            "axis {} ends at {}",
            i + 1,
            end[i]
        );
        // The park ramp decelerates to rest: its last step is below a T.
        let v = (end[i] - sent[sent.len() - 2][i]).abs() / t;
        let a = s.config.supervisor.soft_start_acceleration_m_s2;
        assert!(v <= a * t + 1e-12, "axis {} still moving at {v} m/s", i + 1);
    }
}
