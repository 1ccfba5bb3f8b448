//! The motion-system tests: on an ideal backend every figure is the plan's own (an
//! independent calculation: the sliders are where they were commanded), and on the rapier
//! plant the figures are within the limits the README quotes.

use std::sync::atomic::AtomicBool;

use sp120::config::Config;
use sp120::controller::ControllerKind;
use sp120::motion_tests::{run_motion_tests, MotionTestOptions};
use sp120::platform::Platform;
use sp120::scenario::BackendChoice;

fn run(
    backend: BackendChoice,
    controller: ControllerKind,
) -> sp120::motion_tests::MotionTestsReport {
    let c = Config::shipped().unwrap();
    let p = Platform::shipped(&c.platform).unwrap();
    let options = MotionTestOptions {
        controller: Some(controller),
        bump_controllers: vec![controller],
        frequencies_hz: vec![0.5, 4.0],
        backend,
        jobs: 2,
    };
    run_motion_tests(&c, &p, &options, &AtomicBool::new(false)).expect("motion tests")
}

#[test]
fn on_an_ideal_backend_the_platform_is_its_plan() {
    let r = run(BackendChoice::Ideal, ControllerKind::Independent);
    assert_eq!(r.frequency_response.len(), 12);
    for d in &r.frequency_response {
        assert!(
            (d.amplitude_ratio - 1.0).abs() < 1e-6 && d.phase_deg.abs() < 1e-4,
            "{d:?}"
        );
    }
    assert!(r.turn_around[0].bump_m_s2 < 1e-6, "{:?}", r.turn_around);
    assert!(r.leg_balance.amplitude_spread_percent < 1e-6);
    assert!(r.leg_balance.phase_spread_deg < 1e-4);
    assert_eq!(r.repeatability_g.value, 0.0);
    assert!(
        r.transport_delay_s.value.abs() < 1e-4,
        "{:?}",
        r.transport_delay_s
    );
}

#[test]
fn the_rapier_plant_meets_the_limits_with_the_switching_ecam() {
    let r = run(BackendChoice::Plant, ControllerKind::Switching);
    for d in &r.frequency_response {
        assert!(
            (d.amplitude_ratio - 1.0).abs() < 0.02 && d.phase_deg.abs() < 2.0,
            "{d:?}"
        );
    }
    assert!(r.repeatability_g.pass && r.transport_delay_s.pass, "{r:?}");
    assert!(
        r.transport_delay_s.value < 0.01,
        "{:?}",
        r.transport_delay_s
    );
    // Heave moves the six sliders alike.
    assert!(
        r.leg_balance.amplitude_spread_percent < 0.1,
        "{:?}",
        r.leg_balance
    );
}
