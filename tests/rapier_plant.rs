//! Validation of the rapier plant against independent numbers: the loop closure, the loads by
//! J^T F plus the links' and sliders' terms by virtual work, saturation, and the consistency of
//! forward kinematics with the simulated cockpit.

mod common;

use common::{shipped, Rng};
use sp120::axis::{AxisCommand, AxisStates};
use sp120::backend::ServoBackend;
use sp120::config::Config;
use sp120::kinematics::{inverse, InverseJacobian, Pose, SliderVector};
use sp120::loads::{link_loads, CockpitMotion};
use sp120::plant::RapierPlant;
use sp120::platform::Platform;
use sp120::run::{CycleFrame, NoObserver, RunObserver, RunSummary};
use sp120::scenario::Scenario;

/// tau = J^T F for the cockpit plus the sliders' and the links' terms, for a cockpit motion.
fn predicted_loads(p: &Platform, motion: &CockpitMotion) -> SliderVector {
    common::loads(p, motion).total()
}

fn scenario(overlay: &str) -> Scenario {
    let cfg = Config::from_overlay_texts(&[("test overlay", overlay)]).unwrap();
    let p = Platform::shipped(&cfg.platform).unwrap();
    Scenario::build(cfg, p).unwrap()
}

fn run(s: &Scenario, observer: &mut dyn RunObserver) -> RunSummary {
    let backend = s.backend().unwrap();
    assert_eq!(backend.name(), "rapier");
    common::run_bare(s, s.controller, backend, observer).summary
}

#[test]
fn rapier_is_the_default_plant() {
    let (cfg, _) = shipped();
    assert_eq!(cfg.plant.kind, sp120::plant::PlantKind::Rapier);
}

#[test]
fn home_is_well_conditioned() {
    // A near-singular home could let the closed chain assemble in another mode.
    let (_, p) = shipped();
    let ik = inverse(&p, &p.cockpit.home).unwrap();
    let c = InverseJacobian::new(&p, &ik).unwrap().condition_number();
    assert!(c < 10.0, "cond(J^-1) at home = {c}");
}

/// The `[plant.rapier]` overlay selecting a formulation. The 13-body `impulse` formulation
/// needs twice the default solver substeps to hold the closure bounds (see the README's table).
fn formulation(name: &str) -> String {
    let substeps = if name == "impulse" {
        "solver_iterations = 4\n"
    } else {
        ""
    };
    format!("[plant]\nkind = \"rapier\"\n[plant.rapier]\nformulation = \"{name}\"\n{substeps}")
}

fn loops_stay_closed_over_a_60_s_sinusoid(name: &str) {
    let s = scenario(&format!(
        "{}[motion.sinusoid]\nduration_s = 60.0\n",
        formulation(name)
    ));
    let summary = run(&s, &mut NoObserver);
    assert_eq!(summary.cycles, 6000);
    eprintln!(
        "{name}: closure {:.3e} m, FK vs body {:.3e} m over 60 s",
        summary.max_closure_error_m, summary.fk_vs_body_pose_m
    );
    assert!(
        summary.max_closure_error_m < 1e-4,
        "largest ball-joint separation {:.3e} m",
        summary.max_closure_error_m
    );
    // Forward kinematics of the measured sliders agrees with the simulated cockpit to within
    // what the closure error allows.
    assert!(
        summary.fk_vs_body_pose_m < 2e-4,
        "FK vs body pose {:.3e} m",
        summary.fk_vs_body_pose_m
    );
    let c = summary.min_clearance_m.expect("rapier reports clearance");
    assert!(c > 0.005 && c < 0.2, "min clearance {c} m");
}

#[test]
fn loops_stay_closed_lumped() {
    loops_stay_closed_over_a_60_s_sinusoid("lumped");
}

#[test]
fn loops_stay_closed_impulse() {
    loops_stay_closed_over_a_60_s_sinusoid("impulse");
}

#[test]
fn loops_stay_closed_multibody() {
    loops_stay_closed_over_a_60_s_sinusoid("multibody");
}

#[test]
fn quasi_static_loads_lumped() {
    quasi_static_loads_match_virtual_work_at_20_poses("lumped");
}

#[test]
fn quasi_static_loads_impulse() {
    quasi_static_loads_match_virtual_work_at_20_poses("impulse");
}

/// (The multibody formulation starts at home only.)
fn quasi_static_loads_match_virtual_work_at_20_poses(name: &str) {
    let (_, p) = shipped();
    let cfg = Config::from_overlay_texts(&[("test overlay", &formulation(name))]).unwrap();
    let mut worst: f64 = 0.0;
    let mut rng = Rng::new(42);
    let mut tested = 0;
    while tested < 20 {
        let pose = rng.pose_near(&p.cockpit.home, [0.12, 0.12, 0.08, 0.12, 0.12, 0.15]);
        if inverse(&p, &pose).is_err() {
            continue;
        }
        // The inverse kinematics admits poses where two links of a guideway cross: the plant
        // rightly refuses to start there, so such poses are not load tests.
        let mut b = match RapierPlant::new(
            &p,
            &cfg.kinematics,
            cfg.plant.rapier,
            cfg.servo,
            cfg.run.control_period_s,
            &pose,
        ) {
            Ok(b) if b.clearance_m() >= 2.0 * cfg.plant.rapier.min_clearance_m => b,
            Ok(_) => continue,
            Err(sp120::backend::BackendError::Fault { reason, .. })
                if reason.contains("interference") =>
            {
                continue
            }
            Err(e) => panic!("{e}"),
        };
        tested += 1;
        b.configure().unwrap();
        b.enable().unwrap();
        let start = b.read().unwrap();
        let hold: [AxisCommand; 6] = std::array::from_fn(|i| AxisCommand {
            position_m: start[i].position_m,
            ..Default::default()
        });
        // Settle for 0.4 s, then average the read-back over 0.2 s (the solver's joint error
        // times the servo stiffness is a few newtons of noise per step).
        let mut mean = SliderVector::zeros();
        for k in 0..60 {
            b.write(&hold).unwrap();
            if k >= 40 {
                let s = b.read().unwrap();
                mean += SliderVector::from_fn(|i, _| s[i].force_n) / 20.0;
            }
        }
        let actual = b.truth().unwrap().cockpit;
        let expect = predicted_loads(&p, &CockpitMotion::at_rest(actual));
        let scale = expect.amax();
        let err = (mean - expect).amax();
        worst = worst.max(err / scale);
        assert!(
            err < 0.02 * scale,
            "pose {:?}: read back {mean:?}, J^T F + links + sliders {expect:?}",
            pose.to_array()
        );
        // The links' weight matters: without it the check would fail.
        let without = expect - link_loads_static(&p, &actual);
        assert!((mean - without).amax() > 0.02 * scale);
    }
    eprintln!(
        "{name}: worst quasi-static load error {:.3} % of the largest load",
        100.0 * worst
    );
}

fn link_loads_static(p: &Platform, pose: &Pose) -> SliderVector {
    let ik = inverse(p, pose).unwrap();
    let j = InverseJacobian::new(p, &ik).unwrap().invert(1e6).unwrap();
    link_loads(
        p,
        &ik,
        &j,
        &CockpitMotion::at_rest(*pose),
        &SliderVector::zeros(),
    )
}

/// Collects the read-back forces and the planned motion of each cycle.
struct Forces {
    read: Vec<SliderVector>,
    saturated: Vec<bool>,
    max_abs: f64,
}

impl RunObserver for Forces {
    fn on_cycle(&mut self, f: &CycleFrame<'_>) -> Result<(), sp120::run::ObserverError> {
        let s: &AxisStates = f.states;
        self.read.push(SliderVector::from_fn(|i, _| s[i].force_n));
        self.saturated
            .push(s.iter().any(|a| a.flags.force_saturated));
        self.max_abs = s.iter().fold(self.max_abs, |m, a| m.max(a.force_n.abs()));
        Ok(())
    }
}

#[test]
fn dynamic_loads_lumped() {
    dynamic_loads_match_the_prediction_within_5_percent_rms("lumped");
}

#[test]
fn dynamic_loads_impulse() {
    dynamic_loads_match_the_prediction_within_5_percent_rms("impulse");
}

#[test]
fn dynamic_loads_multibody() {
    dynamic_loads_match_the_prediction_within_5_percent_rms("multibody");
}

fn dynamic_loads_match_the_prediction_within_5_percent_rms(name: &str) {
    let s = scenario(&format!(
        "{}[motion.sinusoid]\nduration_s = 6.0\nramp_s = 1.0\n\
         components = [{{ axis = \"x\", amplitude = 0.1, frequency_hz = 0.5, phase_rad = 0.0 }}]\n",
        formulation(name)
    ));
    let mut obs = Forces {
        read: Vec::new(),
        saturated: Vec::new(),
        max_abs: 0.0,
    };
    let summary = run(&s, &mut obs);
    assert_eq!(summary.saturated_fraction, 0.0);
    let (mut sq_err, mut sq) = (0.0, 0.0);
    // Skip the first 0.5 s: the servos take up the static load from the start at rest.
    for k in 50..obs.read.len() {
        // The force read at kT was applied over the last physics step before kT.
        let t = k as f64 * s.plan.read().period_s() - 0.5 * s.config.plant.rapier.step_s;
        let expect = predicted_loads(&s.platform, &s.plan.read().motion_at(t));
        sq_err += (obs.read[k] - expect).norm_squared();
        sq += expect.norm_squared();
    }
    let rel = (sq_err / sq).sqrt();
    eprintln!(
        "{name}: RMS load error {:.3} % of the RMS load",
        100.0 * rel
    );
    assert!(rel < 0.05, "RMS error {:.2} % of the RMS load", 100.0 * rel);
}

#[test]
fn saturation_holds_the_limit_and_is_reported() {
    // The static load is 270 N per axis; the vertical motion adds about 120 N peaks. A limit
    // 10 % below the predicted peak saturates the heaviest moments without throwing the
    // cockpit into the links.
    let motion = "[plant]\nkind = \"rapier\"\n[motion.sinusoid]\n\
         duration_s = 4.0\nramp_s = 0.5\n\
         components = [{ axis = \"z\", amplitude = 0.05, frequency_hz = 1.5, phase_rad = 0.0 }]\n";
    let unlimited = scenario(motion);
    let peak = (0..unlimited.plan.read().len())
        .map(|k| predicted_loads(&unlimited.platform, unlimited.plan.read().motion(k)).amax())
        .fold(0.0, f64::max);
    let limit = 0.9 * peak;
    let s = scenario(&format!("{motion}[servo]\nforce_limit_n = {limit}\n"));
    let mut obs = Forces {
        read: Vec::new(),
        saturated: Vec::new(),
        max_abs: 0.0,
    };
    let summary = run(&s, &mut obs);
    assert!(obs.max_abs <= limit, "read back {} N", obs.max_abs);
    assert!(summary.saturated_fraction > 0.0);
    assert!(obs.saturated.iter().any(|&x| x));
}
