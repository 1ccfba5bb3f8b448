//! The three controllers in closed loop on the model plant and on an ideal backend.

mod common;

use sp120::backend::ideal::IdealBackend;
use sp120::config::Config;
use sp120::controller::ControllerKind;
use sp120::kinematics::SliderVector;
use sp120::platform::{Platform, AXES};
use sp120::run::{NoObserver, RunSummary};
use sp120::scenario::Scenario;

fn scenario(overlay: &str) -> Scenario {
    let config = Config::from_overlay_texts(&[("test overlay", overlay)]).expect("config");
    let platform = Platform::shipped(&config.platform).expect("platform");
    Scenario::build(config, platform).expect("scenario")
}

fn run(s: &Scenario, kind: ControllerKind) -> RunSummary {
    common::run_summary(s, kind)
}

fn rpy(s: &RunSummary) -> [f64; 3] {
    let a = s.rms_attitude_error_rad;
    [a.roll, a.pitch, a.yaw]
}

const MODEL: &str = "[plant]\nkind = \"model\"\n";

#[test]
fn unsaturated_all_three_controllers_track_the_sinusoid() {
    let s = scenario(MODEL);
    for kind in [
        ControllerKind::Switching,
        ControllerKind::Fixed(0),
        ControllerKind::Independent,
    ] {
        let r = run(&s, kind);
        assert_eq!(r.saturated_fraction, 0.0, "{kind:?} saturated");
        for (e, name) in rpy(&r).iter().zip(["roll", "pitch", "yaw"]) {
            assert!(*e < 1e-4, "{kind:?}: RMS {name} error {e:e} rad");
        }
    }
}

#[test]
fn ecam_on_an_ideal_plant_reproduces_the_plan() {
    // Positions that follow their commands exactly leave the time index on wall-clock time,
    // so the ECAM's only error is the cam interpolation between planned points: none at them.
    let s = scenario(MODEL);
    for kind in [ControllerKind::Switching, ControllerKind::Fixed(2)] {
        let start = s.plan.read().sliders_at(0);
        let b = IdealBackend::new(
            &s.platform,
            s.plan.read().period_s(),
            std::array::from_fn(|i| start[i]),
        );
        let r = common::run_bare(&s, kind, Box::new(b), &mut NoObserver).summary;
        assert!(
            r.max_time_index_lag_s < 1e-9,
            "{kind:?} lag {}",
            r.max_time_index_lag_s
        );
        assert!(
            r.rms_translation_error_m < 1e-9,
            "{kind:?}: {}",
            r.rms_translation_error_m
        );
        assert!(rpy(&r).iter().all(|e| *e < 1e-9), "{kind:?}: {:?}", rpy(&r));
        // The setpoints are the plan's points (cycle k commands point k + 1), so their peak
        // acceleration is the plan's second difference: no command jitter.
        let t = s.plan.read().period_s();
        let expect = (2..s.plan.read().len() - 1)
            .flat_map(|k| {
                let (a, b, c) = (
                    s.plan.read().sliders_at(k + 1),
                    s.plan.read().sliders_at(k),
                    s.plan.read().sliders_at(k - 1),
                );
                (0..6).map(move |i| ((a[i] - 2.0 * b[i] + c[i]) / (t * t)).abs())
            })
            .fold(0.0, f64::max);
        assert!(
            (r.max_setpoint_acceleration_m_s2 - expect).abs() < 1e-6 * expect,
            "{kind:?}: {} vs the plan's {expect}",
            r.max_setpoint_acceleration_m_s2
        );
    }
}

/// The axis with the smallest RMS predicted load over the plan.
fn least_loaded_axis(s: &Scenario) -> usize {
    let predictor = sp120::controller::LoadPredictor::new(
        s.platform.clone(),
        s.plan.clone(),
        &s.config.kinematics,
        s.config.controller.load_model,
    );
    let mut sq = SliderVector::zeros();
    for k in 0..s.plan.read().len() {
        let l = predictor
            .loads_at(k as f64 * s.plan.read().period_s())
            .unwrap();
        sq += l.component_mul(&l);
    }
    (0..AXES).min_by(|&a, &b| sq[a].total_cmp(&sq[b])).unwrap()
}

#[test]
fn with_saturation_switching_beats_a_lightly_loaded_fixed_master() {
    // 600 N is below the peak loads of the default sinusoid (about 700 N), so the most
    // heavily loaded axes saturate for several per cent of the cycles.
    let s = scenario(&format!("{MODEL}[servo]\nforce_limit_n = 600.0\n"));
    let light = least_loaded_axis(&s);
    let switching = run(&s, ControllerKind::Switching);
    let fixed = run(&s, ControllerKind::Fixed(light));
    let independent = run(&s, ControllerKind::Independent);
    println!(
        "light master {}: switching {:?}, fixed {:?}, independent {:?}",
        light + 1,
        rpy(&switching),
        rpy(&fixed),
        rpy(&independent)
    );
    assert!(switching.saturated_fraction > 0.01 && fixed.saturated_fraction > 0.01);
    for (c, name) in ["roll", "pitch", "yaw"].iter().enumerate() {
        assert!(
            rpy(&switching)[c] < rpy(&fixed)[c],
            "{name}: switching {} vs fixed:{} {}",
            rpy(&switching)[c],
            light + 1,
            rpy(&fixed)[c]
        );
    }
    assert!(switching.master_switches > 0);
}

#[test]
fn the_literal_time_index_rule_stalls_and_the_fallbacks_bound_the_lag() {
    // Eq. 3 with the instantaneous planned velocity, "hold" when no root has the right slope,
    // and a nominal advance only when the master is exactly still (as at the start, where a
    // literal hold would never start): the index stalls at the master's velocity reversals.
    let literal = scenario(&format!(
        "{MODEL}[controller]\nmaster_velocity = \"planned_instant\"\ncatch_up_gain_per_s = 0.0\n\
         [controller.time_index]\nflat_velocity_m_s = 0.0\nno_root_fallback = \"hold\"\nflat_fallback = \"nominal\"\n"
    ));
    let stalled = run(&literal, ControllerKind::Fixed(0));
    let bounded = run(&scenario(MODEL), ControllerKind::Fixed(0));
    println!(
        "literal: lag {} s, fallbacks {:?}; default: lag {} s, fallbacks {:?}",
        stalled.max_time_index_lag_s,
        stalled.fallbacks,
        bounded.max_time_index_lag_s,
        bounded.fallbacks
    );
    assert!(stalled.max_time_index_lag_s > 0.5);
    assert!(stalled.fallbacks.no_root > 0);
    assert!(bounded.max_time_index_lag_s < 0.05);
    assert!(bounded.fallbacks.flat > 0);
}

#[test]
fn runs_are_deterministic() {
    let s = scenario(&format!("{MODEL}[servo]\nforce_limit_n = 600.0\n"));
    let mut a = run(&s, ControllerKind::Switching);
    let mut b = run(&s, ControllerKind::Switching);
    // Wall-clock timings are the one thing that may differ.
    a.controller_cycle_ns = Default::default();
    b.controller_cycle_ns = Default::default();
    assert_eq!(a, b);
}

#[test]
fn with_saturation_the_governed_index_beats_all_three() {
    // The load-governed controller slows the time index before an axis runs out of force, so
    // every axis stays on the path: lower attitude error than switching, fixed and independent.
    let s = scenario(&format!("{MODEL}[servo]\nforce_limit_n = 600.0\n"));
    let governed = run(&s, ControllerKind::Governed);
    for kind in [
        ControllerKind::Switching,
        ControllerKind::Fixed(0),
        ControllerKind::Independent,
    ] {
        let other = run(&s, kind);
        for c in 0..3 {
            assert!(
                rpy(&governed)[c] < rpy(&other)[c],
                "component {c}: governed {:?} vs {kind:?} {:?}",
                rpy(&governed),
                rpy(&other)
            );
        }
        assert!(governed.saturated_fraction < other.saturated_fraction);
    }
    // It pays with lag, which it recovers: bounded well below a second here.
    assert!(governed.max_time_index_lag_s < 0.2);
}

#[test]
fn controller_lists_expand_fixed_all_and_name_a_bad_entry() {
    let kinds = ControllerKind::parse_list("switching,fixed:all,independent", 1).unwrap();
    let labels: Vec<String> = kinds.iter().map(|k| k.label()).collect();
    assert_eq!(
        labels,
        [
            "switching",
            "fixed:1",
            "fixed:2",
            "fixed:3",
            "fixed:4",
            "fixed:5",
            "fixed:6",
            "independent"
        ]
    );
    let e = ControllerKind::parse_list("switching,fixed:7", 1).unwrap_err();
    assert!(e.to_string().contains("fixed master axis 7"), "{e}");
}

/// Collects the time index of every cycle.
struct Indices(Vec<f64>);

impl sp120::run::RunObserver for Indices {
    fn on_cycle(
        &mut self,
        f: &sp120::run::CycleFrame<'_>,
    ) -> Result<(), sp120::run::ObserverError> {
        self.0.push(f.report.time_index_s);
        Ok(())
    }
}

#[test]
fn the_index_rate_changes_by_at_most_its_step_and_the_jitter_goes_with_it() {
    // Saturated, so the ECAM's index jumps (the saturated sinusoid of the tests above).
    let base = format!("{MODEL}[servo]\nforce_limit_n = 600.0\n");
    let run_with = |per_s: f64, period_s: f64| {
        let s = scenario(&format!(
            "{base}[run]\ncontrol_period_s = {period_s}\n\
             [controller]\nkind = \"switching\"\nmax_index_rate_change_per_s = {per_s}\n"
        ));
        let mut obs = Indices(Vec::new());
        let out = common::run_bare(
            &s,
            ControllerKind::Switching,
            s.backend().unwrap(),
            &mut obs,
        );
        let t = s.plan.read().period_s();
        // The first cycle starts from rate 1 at index 0.
        let mut idx = vec![0.0];
        idx.extend(obs.0);
        let worst_step = idx
            .windows(3)
            .map(|w| ((w[2] - w[1]) - (w[1] - w[0])).abs() / t)
            .fold(0.0, f64::max);
        (worst_step, out.summary)
    };
    let (free_step, free) = run_with(0.0, 0.01);
    let (bounded_step, bounded) = run_with(20.0, 0.01);
    // Without the bound the rate changes by more than the bound allows, so the bound acts:
    // 20 /s is 0.2 per cycle at 100 Hz.
    assert!(free_step > 0.3, "the unbounded index jumps: {free_step}");
    assert!(bounded_step <= 0.2 + 1e-9, "{bounded_step}");
    assert!(
        bounded.max_setpoint_acceleration_m_s2 < free.max_setpoint_acceleration_m_s2,
        "{} vs {}",
        bounded.max_setpoint_acceleration_m_s2,
        free.max_setpoint_acceleration_m_s2
    );
    // At 500 Hz the same bound is 0.04 per cycle, the same rate of change per second. The
    // old per-cycle bound of 0.2 (100 /s at 500 Hz) let the index jumps take the setpoints to
    // 116 m/s^2 there (the rate study's trips); 20 /s keeps them at a quarter of that.
    let (fast_step, fast) = run_with(20.0, 0.002);
    let (_, per_cycle) = run_with(100.0, 0.002);
    assert!(fast_step <= 0.04 + 1e-9, "{fast_step}");
    let (a_fast, a_old) = (
        fast.max_setpoint_acceleration_m_s2,
        per_cycle.max_setpoint_acceleration_m_s2,
    );
    eprintln!(
        "max setpoint acceleration at 500 Hz: {a_fast:.2} m/s^2 with 20 /s, {a_old:.2} with 100 /s (0.2 per cycle); at 100 Hz {:.2}",
        bounded.max_setpoint_acceleration_m_s2
    );
    assert!(a_fast < 0.5 * a_old, "{a_fast} vs {a_old}");
}
