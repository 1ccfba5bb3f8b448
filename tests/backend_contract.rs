//! The backend contract: one suite that every `ServoBackend` must pass, run against each of them
//! (`backends()`: the ideal sliders, the model and rapier plants, the emulated CiA 402 drives).
//! A new backend adds its line there.

mod common;

use common::shipped;
use sp120::axis::{AxisCommand, AxisCommands};
use sp120::backend::drives::DriveDescription;
use sp120::backend::emulated::emulated_drives;
use sp120::backend::ideal::IdealBackend;
use sp120::backend::{BackendError, Lifecycle, ServoBackend};
use sp120::config::Config;
use sp120::kinematics::inverse;
use sp120::platform::Platform;

type Factory = Box<dyn Fn(&Config, &Platform) -> Box<dyn ServoBackend>>;

/// Every backend under test, built at rest at the home pose.
fn backends() -> Vec<(&'static str, Factory)> {
    vec![
        (
            "ideal",
            Box::new(|c: &Config, p: &Platform| {
                let home = inverse(p, &p.cockpit.home).unwrap().sliders_m;
                Box::new(IdealBackend::new(
                    p,
                    c.run.control_period_s,
                    std::array::from_fn(|i| home[i]),
                )) as Box<dyn ServoBackend>
            }),
        ),
        (
            "model",
            Box::new(|c: &Config, p: &Platform| common::simulated_plant(c, p, false)),
        ),
        (
            "rapier",
            Box::new(|c: &Config, p: &Platform| common::simulated_plant(c, p, true)),
        ),
        (
            "emulated",
            Box::new(|c: &Config, p: &Platform| {
                Box::new(
                    emulated_drives(
                        p,
                        DriveDescription::shipped().unwrap(),
                        c.run.control_period_s,
                        &p.cockpit.home,
                    )
                    .unwrap(),
                ) as Box<dyn ServoBackend>
            }),
        ),
    ]
}

/// How exactly a backend reports a position: simulators to rounding, drives to half an encoder
/// count.
fn resolution_m(name: &str) -> f64 {
    if name == "emulated" {
        0.5 / DriveDescription::shipped().unwrap().axis(0).counts_per_m
    } else {
        1e-9
    }
}

fn hold(states: &sp120::axis::AxisStates) -> AxisCommands {
    std::array::from_fn(|i| AxisCommand {
        position_m: states[i].position_m,
        ..Default::default()
    })
}

fn each_backend(check: impl Fn(&str, &mut dyn ServoBackend, &Platform)) {
    let (cfg, p) = shipped();
    for (name, make) in backends() {
        let mut b = make(&cfg, &p);
        check(name, b.as_mut(), &p);
    }
}

#[test]
fn lifecycle_transitions_are_enforced() {
    each_backend(|name, b, _| {
        assert_eq!(b.lifecycle(), Lifecycle::Unconfigured, "{name}");
        assert!(
            matches!(b.read(), Err(BackendError::Lifecycle { .. })),
            "{name}"
        );
        assert!(b.enable().is_err(), "{name}: enable before configure");
        b.configure().unwrap();
        let s = b.read().unwrap();
        assert!(
            matches!(b.write(&hold(&s)), Err(BackendError::Lifecycle { .. })),
            "{name}: write before enable"
        );
        b.enable().unwrap();
        assert_eq!(b.lifecycle(), Lifecycle::Active);
        b.write(&hold(&s)).unwrap();
        assert!(b.reset_fault().is_err(), "{name}: reset without a fault");
        b.disable().unwrap();
        assert_eq!(b.lifecycle(), Lifecycle::Inactive);
    });
}

#[test]
fn starts_at_the_home_pose_with_finite_states() {
    each_backend(|name, b, p| {
        b.configure().unwrap();
        let s = b.read().unwrap();
        let home = inverse(p, &p.cockpit.home).unwrap().sliders_m;
        for i in 0..6 {
            assert!(
                (s[i].position_m - home[i]).abs() <= resolution_m(name) + 1e-12,
                "{name} axis {}",
                i + 1
            );
            assert!(s[i].velocity_m_s.is_finite() && s[i].force_n.is_finite());
        }
        assert!(b.period_s() > 0.0);
    });
}

#[test]
fn bad_commands_are_refused_and_nothing_is_applied() {
    each_backend(|name, b, p| {
        b.configure().unwrap();
        b.enable().unwrap();
        let before = b.read().unwrap();
        let mut cmd = hold(&before);
        cmd[2].position_m = f64::NAN;
        match b.write(&cmd) {
            Err(BackendError::InvalidCommand { axis, .. }) => assert_eq!(axis, 3, "{name}"),
            other => panic!("{name}: NaN accepted: {other:?}"),
        }
        let mut cmd = hold(&before);
        cmd[4].position_m = p.sliders[4].stroke_m[1] + 0.01;
        match b.write(&cmd) {
            Err(BackendError::InvalidCommand { axis, reason, .. }) => {
                assert_eq!(axis, 5, "{name}");
                assert!(reason.contains("stroke"), "{name}: {reason}");
            }
            other => panic!("{name}: out-of-stroke accepted: {other:?}"),
        }
        let after = b.read().unwrap();
        assert_eq!(before, after, "{name}: a refused write changed the state");
    });
}

#[test]
fn holding_keeps_still_and_a_step_is_reached() {
    each_backend(|name, b, _| {
        b.configure().unwrap();
        b.enable().unwrap();
        let start = b.read().unwrap();
        let cycles = (1.0 / b.period_s()).round() as usize;
        for _ in 0..cycles {
            b.write(&hold(&start)).unwrap();
        }
        let held = b.read().unwrap();
        for i in 0..6 {
            // A pure P position loop carries the static load with an offset of load / stiffness:
            // 260 N / 6.0e5 N/m = 0.43 mm on the shipped servo.
            assert!(
                (held[i].position_m - start[i].position_m).abs() < 1e-3,
                "{name} axis {} drifted",
                i + 1
            );
        }
        let mut target = hold(&start);
        target[0].position_m += 0.005;
        for _ in 0..cycles {
            b.write(&target).unwrap();
        }
        let s = b.read().unwrap();
        assert!(
            (s[0].position_m - target[0].position_m).abs() < 1e-3,
            "{name}: step not reached: {} vs {}",
            s[0].position_m,
            target[0].position_m
        );
    });
}

#[test]
fn identical_inputs_give_identical_states() {
    let (cfg, p) = shipped();
    for (name, make) in backends() {
        let run = || {
            let mut b = make(&cfg, &p);
            b.configure().unwrap();
            b.enable().unwrap();
            let s = b.read().unwrap();
            let mut cmd = hold(&s);
            for k in 0..50 {
                cmd[1].position_m = s[1].position_m + 0.002 * (k as f64 * 0.1).sin();
                b.write(&cmd).unwrap();
            }
            b.read().unwrap()
        };
        assert_eq!(run(), run(), "{name} is not deterministic");
    }
}
