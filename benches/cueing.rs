//! The live path, per 10 ms cycle: one FGNetFDM packet parsed and gated, one washout step and
//! the inverse kinematics of its pose (the front end); and the whole live cycle as `sp120 live`
//! runs it: the feed (the log's next state through the gate, the washout, the workspace
//! limiter, the plan's new sample and its extrapolated tail) and the ECAM controller's update
//! on the grown plan. The baseline in the same run is the inverse kinematics alone, so the
//! ratios survive a noisy machine; issue 16's target for the whole live cycle is under 50 us.
//! And one cueing step, classical and MPC, over the shipped flights.

use criterion::{criterion_group, criterion_main, Criterion};
use sp120::config::Config;
use sp120::cueing::{fgnetfdm, AircraftState, Gate, Protocol, Washout};
use sp120::kinematics::{inverse, Pose};
use sp120::platform::Platform;
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let cfg = Config::shipped().expect("config");
    let p = Platform::shipped(&cfg.platform).expect("platform");
    let home = p.cockpit.home.to_array();
    let state = |t_s: f64| AircraftState {
        t_s,
        specific_force_frd_m_s2: [0.8 * (t_s).sin(), 0.3, -9.81 + 0.5 * (2.0 * t_s).cos()],
        omega_frd_rad_s: [0.05, -0.02, 0.1 * (t_s).sin()],
        attitude_rad: [0.2, 0.05, 1.0],
    };
    c.bench_function("ik", |b| {
        let pose = Pose::from_array(home);
        b.iter(|| inverse(&p, black_box(&pose)).expect("ik"))
    });
    let mut washout = Washout::new(&cfg.cueing, 0.01).expect("washout");
    washout.start(&state(0.0));
    let mut t = 0.0;
    c.bench_function("washout step", |b| {
        b.iter(|| {
            t += 0.01;
            washout.step(black_box(&state(t)))
        })
    });
    let mut gate = Gate::new(cfg.live.gate());
    let mut washout = Washout::new(&cfg.cueing, 0.01).expect("washout");
    washout.start(&state(0.0));
    let mut t = 0.0;
    c.bench_function("packet+gate+washout+ik", |b| {
        b.iter(|| {
            t += 0.01;
            let packet = fgnetfdm::encode(&state(t));
            // A packet identical to the last (it happens after long runs: the packet holds
            // no time) is dropped as a duplicate; the step then uses the state itself.
            let s = gate
                .packet(Protocol::FgNetFdm, black_box(&packet), t)
                .unwrap_or_else(|| state(t));
            let cue = washout.step(&s);
            let pose: [f64; 6] = std::array::from_fn(|i| home[i] + cue.pose_offset[i]);
            inverse(&p, &Pose::from_array(pose)).expect("ik")
        })
    });
}

/// The whole live cycle, over the shipped climbing turn (its workspace-limited stretches
/// included): a fresh feed and controller every 8000 cycles, outside the timing.
fn live_cycle(c: &mut Criterion) {
    use sp120::live::source::LogReplay;
    use sp120::live::LiveFeed;
    use sp120::motion::FlightLog;
    use sp120::run::PlanFeed;
    use std::sync::Arc;
    let cfg = Config::shipped().expect("config");
    let platform = Arc::new(Platform::shipped(&cfg.platform).expect("platform"));
    let log = FlightLog::from_file("builtin:assets/flights/c172_climbing_turn.csv").expect("log");
    let fresh = || {
        let setup = sp120::live::FeedSetup {
            platform: platform.clone(),
            cueing: &cfg.cueing,
            perception: &cfg.perception,
            live: &cfg.live,
            period_s: cfg.run.control_period_s,
            window_points: cfg.controller.window_points,
            deadline: sp120::mca::Deadline::Counted,
            max_slider_acceleration_m_s2: cfg.supervisor.max_acceleration_m_s2,
        };
        let (feed, plan) = LiveFeed::start(
            setup,
            Box::new(LogReplay::new(log.clone())),
            &std::sync::atomic::AtomicBool::new(false),
        )
        .expect("feed");
        let scenario = sp120::scenario::Scenario::with_plan(cfg.clone(), platform.clone(), plan)
            .expect("scenario");
        let controller = scenario
            .controller(scenario.controller)
            .expect("controller");
        (feed, scenario, controller)
    };
    c.bench_function("live cycle (feed + switching ECAM)", |b| {
        b.iter_custom(|iters| {
            let mut total = std::time::Duration::ZERO;
            let mut done = 0u64;
            while done < iters {
                let (mut feed, scenario, mut controller) = fresh();
                let mut commands = Default::default();
                let n = (iters - done).min(8000) as usize;
                let started = std::time::Instant::now();
                for k in 0..n {
                    black_box(feed.before_cycle(k, &scenario.plan).expect("feed"));
                    // The platform on its plan: the measured states are the planned sliders.
                    let sliders = scenario.plan.read().sliders_at(k);
                    let states = std::array::from_fn(|i| sp120::axis::AxisState {
                        position_m: sliders[i],
                        ..Default::default()
                    });
                    black_box(
                        controller
                            .update(k, &states, &mut commands)
                            .expect("update"),
                    );
                }
                total += started.elapsed();
                done += n as u64;
            }
            total
        })
    });
}

/// One cueing step over the shipped flights' states, one after another (a fresh algorithm at
/// each flight's start, outside the timing): the classical washout and the MPC at the shipped
/// horizon, on the same states in the same run. The MPC's issue-27 budget: median <= 1 ms.
fn mca_step(c: &mut Criterion) {
    use sp120::cueing::CueingKind;
    use sp120::mca::{Deadline, Margins, Mca, McaContext};
    use sp120::motion::FlightLog;
    let cfg = Config::shipped().expect("config");
    let platform = Platform::shipped(&cfg.platform).expect("platform");
    let logs: Vec<FlightLog> = sp120::motion::flight::BUILTIN
        .iter()
        .map(|(name, _)| FlightLog::from_file(name).expect("log"))
        .collect();
    let margins = Margins {
        stroke_margin_m: cfg.live.stroke_margin_m,
        gap_margin_m: cfg.live.gap_margin_m,
        min_link_clearance_m: cfg.live.min_link_clearance_m,
        max_slider_acceleration_m_s2: cfg.supervisor.max_acceleration_m_s2,
    };
    for (label, kind) in [
        ("classical washout step", CueingKind::Classical),
        ("mpc step", CueingKind::Mpc),
    ] {
        let mut cueing = cfg.cueing.clone();
        cueing.kind = kind;
        let fresh = |log: &FlightLog| {
            let mut m = Mca::new(&McaContext {
                cueing: &cueing,
                perception: &cfg.perception,
                platform: &platform,
                period_s: log.period_s,
                margins,
                deadline: Deadline::Counted,
            })
            .expect("mca");
            m.start(&log.samples[0]);
            m
        };
        // Where the walk through the flights stands, kept across criterion's samples so
        // that every stretch of every flight is timed, not only their starts.
        let (mut flight, mut next) = (0, 0);
        let mut m = fresh(&logs[0]);
        c.bench_function(label, |b| {
            b.iter_custom(|iters| {
                let mut total = std::time::Duration::ZERO;
                let mut done = 0u64;
                while done < iters {
                    let log = &logs[flight];
                    if next == log.samples.len() {
                        flight = (flight + 1) % logs.len();
                        next = 0;
                        m = fresh(&logs[flight]);
                        continue;
                    }
                    let n = ((iters - done) as usize).min(log.samples.len() - next);
                    let started = std::time::Instant::now();
                    for s in &log.samples[next..next + n] {
                        black_box(m.step(black_box(s)));
                    }
                    total += started.elapsed();
                    done += n as u64;
                    next += n;
                }
                total
            })
        });
    }
}

criterion_group!(benches, bench, live_cycle, mca_step);
criterion_main!(benches);
