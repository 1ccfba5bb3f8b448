//! Live runs end to end: a flight log against the clock, FGNetFDM and X-Plane packets over UDP
//! on loopback (with a hostile stream mixed in), and the sources' bad input.

mod common;

use std::net::UdpSocket;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

use sp120::config::Config;
use sp120::cueing::{AircraftState, Protocol};
use sp120::live::SourceSpec;
use sp120::motion::FlightLog;
use sp120::platform::Platform;
use sp120::scenario::BackendChoice;
use sp120::session::{self, LiveOptions, LiveReport, SessionError};

const FLIGHT: &str = "builtin:assets/flights/c172_climbing_turn.csv";

fn config(extra: &str) -> Config {
    let overlay = format!("[plant]\nkind = \"model\"\n{extra}");
    Config::from_overlay_texts(&[("test overlay", &overlay)]).expect("config")
}

fn live(config: Config, source: SourceSpec, realtime: bool) -> Result<LiveReport, SessionError> {
    let platform = Platform::shipped(&config.platform).expect("platform");
    let options = LiveOptions {
        controller: None,
        backend: BackendChoice::Plant,
        realtime,
    };
    let out = session::live(
        config,
        platform,
        &source,
        &options,
        None,
        &mut sp120::run::NoObserver,
        &mut |_| {},
        &AtomicBool::new(false),
    )?;
    out.report
}

fn csv_run(m: usize) -> LiveReport {
    let c = config(&format!(
        "[run]\nduration_s = 20.0\n[live]\nlookahead_periods = {m}\n"
    ));
    live(c, SourceSpec::Csv(FLIGHT.into()), false).expect("live run")
}

#[test]
fn a_logged_flight_runs_live_and_the_look_ahead_adds_exactly_its_delay() {
    let r0 = csv_run(0);
    let r5 = csv_run(5);
    let t = 0.01;
    for (m, r) in [(0usize, &r0), (5, &r5)] {
        let l = &r.live;
        // 20 s of a 100 Hz log: the samples at 0, 0.01, ..., 20.00 s.
        assert_eq!(l.gate.accepted, 2001, "M = {m}");
        assert_eq!(l.feed.cues_refused, 0);
        assert!(r.run.supervisor.as_ref().unwrap().trip.is_none());
        assert!(!r.run.summary.stopped_early);
        assert!(
            (l.demanded_vs_delivered.transport_delay_s - m as f64 * t).abs() < t,
            "M = {m}: delay {} s",
            l.demanded_vs_delivered.transport_delay_s
        );
    }
    // The delay line is the only difference between them: M = 5 is 5 periods later.
    let extra = r5.live.demanded_vs_delivered.transport_delay_s
        - r0.live.demanded_vs_delivered.transport_delay_s;
    assert!((extra - 5.0 * t).abs() < 0.2 * t, "{extra} s");
    // The same log gives the same run (a live run from a log is deterministic).
    let again = csv_run(5);
    assert_eq!(
        again.run.summary.rms_attitude_error_rad,
        r5.run.summary.rms_attitude_error_rad
    );
    assert_eq!(
        again.live.demanded_vs_delivered,
        r5.live.demanded_vs_delivered
    );
    // What the pilot perceives: over the same samples as the demand's comparison, and the
    // same again from the same log.
    let (p0, p5) = (
        r0.live.perceived.as_ref().unwrap(),
        r5.live.perceived.as_ref().unwrap(),
    );
    assert_eq!(p5.samples, again.live.perceived.as_ref().unwrap().samples);
    assert_eq!(again.live.perceived.as_ref(), Some(p5));
    assert_eq!(p0.samples, r0.live.demanded_vs_delivered.samples);
    assert!(p0
        .rms_error
        .iter()
        .chain(&p5.rms_error)
        .all(|e| e.is_finite() && *e >= 0.0));
    // The climbing turn moves the platform, and the margins keep it inside its strokes.
    assert!(
        r0.live.workspace_use > 0.0 && r0.live.workspace_use < 1.0,
        "{}",
        r0.live.workspace_use
    );
}

#[test]
fn the_take_off_stays_inside_the_workspace_margins_on_the_rapier_plant() {
    // The lift-off of the shipped take-off log drives links 5 and 6 together within a few
    // cycles: a workspace limiter that only lags behind it lets the plant fault on their
    // clearance (it did, before the limiter looked ahead and cut at once).
    let c = Config::from_overlay_texts(&[("test overlay", "[plant]\nkind = \"rapier\"\n")])
        .expect("config");
    let half_margin = 0.5 * c.live.min_link_clearance_m;
    let r = live(
        c,
        SourceSpec::Csv("builtin:assets/flights/c172_takeoff_climb.csv".into()),
        false,
    )
    .expect("live run");
    let s = &r.run.summary;
    assert!(r.run.supervisor.as_ref().unwrap().trip.is_none());
    let clearance = s
        .min_clearance_m
        .expect("the rapier plant checks clearance");
    assert!(clearance >= half_margin, "{clearance} m");
    assert!(r.live.feed.workspace_limited > 0 && r.live.feed.min_workspace_scale < 1.0);
    assert_eq!(r.live.feed.cues_refused, 0);
}

fn free_port() -> u16 {
    UdpSocket::bind("127.0.0.1:0")
        .and_then(|s| s.local_addr())
        .expect("a free port")
        .port()
}

/// The log's states from `t0`, one per 10 ms, for `seconds`.
fn states(seconds: f64) -> Vec<AircraftState> {
    let log = FlightLog::from_file(FLIGHT).expect("log");
    log.samples
        .into_iter()
        .take((seconds / 0.01) as usize)
        .collect()
}

/// What the sender sent.
#[derive(Debug, Default)]
struct Sent {
    good: u64,
    malformed: u64,
    non_finite: u64,
    duplicate: u64,
}

/// Sends `states` as `protocol` packets to `port` at 100 Hz, once the receiver is bound; with
/// `hostile`, a bad packet of each kind every few good ones, and a burst.
fn send(protocol: Protocol, port: u16, states: Vec<AircraftState>, hostile: bool) -> Sent {
    common::wait_bound(port);
    let sock = UdpSocket::bind("127.0.0.1:0").expect("sender");
    let to = ("127.0.0.1", port);
    let mut sent = Sent::default();
    let mut rng = 0x2545_f491_4f6c_dd1du64;
    let start = std::time::Instant::now();
    for (k, s) in states.iter().enumerate() {
        let due = Duration::from_secs_f64(k as f64 * 0.01);
        if let Some(w) = due.checked_sub(start.elapsed()) {
            std::thread::sleep(w);
        }
        let good = protocol.encode(s);
        sock.send_to(&good, to).expect("send");
        sent.good += 1;
        if !hostile {
            continue;
        }
        match k % 10 {
            1 => {
                // Random bytes of the right length.
                let junk: Vec<u8> = (0..good.len())
                    .map(|_| {
                        rng ^= rng << 13;
                        rng ^= rng >> 7;
                        rng ^= rng << 17;
                        (rng >> 24) as u8
                    })
                    .collect();
                sock.send_to(&junk, to).expect("send");
                sent.malformed += 1;
            }
            3 => {
                sock.send_to(&good[..good.len() / 2], to).expect("send");
                sent.malformed += 1;
            }
            5 => {
                let mut nan = *s;
                nan.specific_force_frd_m_s2[0] = f64::NAN;
                sock.send_to(&protocol.encode(&nan), to).expect("send");
                sent.non_finite += 1;
            }
            7 => {
                sock.send_to(&good, to).expect("send");
                sent.duplicate += 1;
            }
            _ => {}
        }
        if k == 100 {
            // A flood: 1000 copies of the last packet at once.
            for _ in 0..1000 {
                sock.send_to(&good, to).expect("send");
            }
            sent.duplicate += 1000;
            // The socket's buffer overflows and the kernel drops what does not fit; a pause
            // lets the receiver empty it, so that what follows is not dropped with the flood
            // (on a loaded machine a receiver may not get to it within one period).
            std::thread::sleep(Duration::from_millis(100));
        }
    }
    sent
}

#[test]
fn fgnetfdm_over_udp_with_a_hostile_stream_counts_every_bad_packet_and_stops_on_silence() {
    let port = free_port();
    let sender = std::thread::spawn(move || send(Protocol::FgNetFdm, port, states(3.0), true));
    let c = config("[live]\nfirst_data_timeout_s = 5.0\n");
    let spec = SourceSpec::parse(&format!("fgnetfdm://127.0.0.1:{port}")).unwrap();
    let r = live(c, spec, true).expect("live run");
    let sent = sender.join().unwrap();
    let l = &r.live;
    let g = &l.gate;
    // Every good packet passed (the first one before the run started, the rest during it);
    // every bad one was counted where it belongs and none reached the planner.
    assert_eq!(g.accepted, sent.good, "{g:?} {sent:?}");
    assert_eq!(g.malformed, sent.malformed, "{g:?}");
    // FGNetFDM checks the field: a NaN force is refused before anything else.
    assert_eq!(g.non_finite, sent.non_finite, "{g:?}");
    // The flood overflows the socket's buffer, which drops what does not fit (as it would
    // for any receiver); every single duplicate is counted.
    assert!(
        g.duplicate >= sent.duplicate - 1000 && g.duplicate <= sent.duplicate,
        "{g:?} {sent:?}"
    );
    // The sender stopped: the run noticed the silence and stopped and parked.
    let silence = l.silence.as_ref().expect("stopped by silence");
    assert!(silence.noticed_s - silence.last_accepted_s > 0.5);
    assert!(r.run.summary.stopped_early);
    let sup = r.run.supervisor.as_ref().unwrap();
    assert!(sup.trip.is_none() && sup.park_cycles > 0, "{sup:?}");
    let pacing = l.pacing.expect("a network source is paced");
    assert!(pacing.cycles > 250, "{pacing:?}");
}

#[test]
fn xplane_data_packets_drive_a_live_run() {
    let port = free_port();
    let sender = std::thread::spawn(move || send(Protocol::XPlane, port, states(1.5), false));
    let c = config("[live]\nfirst_data_timeout_s = 5.0\n");
    let spec = SourceSpec::parse(&format!("xplane://127.0.0.1:{port}")).unwrap();
    let r = live(c, spec, true).expect("live run");
    let sent = sender.join().unwrap();
    assert_eq!(r.live.gate.accepted, sent.good, "{:?}", r.live.gate);
    assert_eq!(r.live.gate.malformed, 0);
    assert!(r.live.silence.is_some());
}

#[test]
fn bad_sources_are_refused_with_what_was_given() {
    for bad in [
        "udp://127.0.0.1:5502",
        "csv:",
        "fgnetfdm://no-such-host.invalid:1",
    ] {
        let e = SourceSpec::parse(bad).expect_err(bad).to_string();
        assert!(e.contains(bad), "{e}");
    }
    // A source that never sends: the run does not start, and says why.
    let port = free_port();
    let c = config("[live]\nfirst_data_timeout_s = 0.3\n");
    let spec = SourceSpec::parse(&format!("fgnetfdm://127.0.0.1:{port}")).unwrap();
    let e = live(c, spec, true).expect_err("no data");
    let text = sp120::session::error_chain(&e);
    assert!(
        text.contains("no accepted aircraft state") && text.contains("0.3"),
        "{text}"
    );
}

#[test]
fn readme_lookahead_table_is_these_runs() {
    let c = Config::shipped().expect("config");
    let platform = Platform::shipped(&c.platform).expect("platform");
    let kinds = sp120::controller::ControllerKind::parse_list(
        "switching,fixed,independent,governed",
        c.controller.fixed_master,
    )
    .unwrap();
    let rows = session::lookahead_study(
        &c,
        &platform,
        "builtin:assets/flights/c172_takeoff_climb.csv",
        &[0, 2, 5, 10],
        &kinds,
        2,
        &AtomicBool::new(false),
    )
    .expect("study");
    let expected: Vec<String> = rows
        .iter()
        .map(|r| r.markdown(c.run.control_period_s))
        .collect();
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let marker = "<!-- lookahead: tests/live.rs checks these rows against the runs -->";
    let start = readme
        .find(marker)
        .expect("README.md has the look-ahead marker");
    let quoted: Vec<String> = readme[start + marker.len()..]
        .lines()
        .skip_while(|l| l.trim().is_empty())
        .take_while(|l| l.starts_with('|'))
        .skip(2)
        .map(str::to_string)
        .collect();
    assert_eq!(
        quoted,
        expected,
        "README's look-ahead table is stale; these are the rows:\n{}",
        expected.join("\n")
    );
    // What the table says in prose: the delay is M T to within a millisecond.
    for r in &rows {
        let mt = r.lookahead_periods as f64 * c.run.control_period_s;
        assert!((r.transport_delay_s - mt).abs() < 1e-3, "{r:?}");
    }
}

#[test]
fn a_recorded_live_run_holds_the_cues_and_the_counts() {
    let dir = std::env::temp_dir().join(format!("sp120-live-rec-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("live.rrd");
    let c = config("[run]\nduration_s = 3.0\n");
    let platform = Platform::shipped(&c.platform).expect("platform");
    let options = LiveOptions {
        controller: None,
        backend: BackendChoice::Plant,
        realtime: false,
    };
    let record = session::RecordOptions {
        sinks: sp120::recording::SinkOptions {
            file: Some(file.clone()),
            ..Default::default()
        },
        recorder: Default::default(),
    };
    let out = session::live(
        c,
        platform,
        &SourceSpec::Csv(FLIGHT.into()),
        &options,
        Some(&record),
        &mut sp120::run::NoObserver,
        &mut |_| {},
        &AtomicBool::new(false),
    )
    .expect("live");
    let r = out.report.expect("report");
    let rec = out.recording.expect("recording");
    assert_eq!(rec.file.as_ref().map(|f| &f.0), Some(&file));
    let summary = sp120::recording::summarize(&file).expect("readable");
    use sp120::recording::schema as path;
    for entity in [
        path::CUES_SPECIFIC_FORCE_DEMANDED,
        path::CUES_SPECIFIC_FORCE_DELIVERED,
        path::CUES_OMEGA_DEMANDED,
        path::CUES_OMEGA_DELIVERED,
        path::CUES_AIRCRAFT_ATTITUDE,
        path::CUES_TILT,
        path::CUES_POSE_ARRIVED,
        path::CUES_PERCEIVED_AIRCRAFT,
        path::CUES_PERCEIVED_PLATFORM,
    ] {
        assert!(summary.entities.contains_key(entity), "{entity} missing");
    }
    let counts: Vec<&String> = summary
        .texts
        .iter()
        .filter(|(e, _)| e == path::EVENTS_LIVE)
        .map(|(_, t)| t)
        .collect();
    assert_eq!(counts.len(), 1, "{:?}", summary.texts);
    assert!(
        counts[0].contains(&format!("\"accepted\":{}", r.live.gate.accepted)),
        "{}",
        counts[0]
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn sigint_or_sigterm_while_waiting_for_the_first_packet_ends_live_at_once() {
    // The wait used to run to live.first_data_timeout_s whatever the signal; 600 s here.
    for (signal, code) in [("-INT", 130), ("-TERM", 143)] {
        let port = free_port();
        let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_sp120"))
            .args(["live", "--source", &format!("fgnetfdm://127.0.0.1:{port}")])
            .args([
                "--set",
                "live.first_data_timeout_s=600",
                "--set",
                "plant.kind=model",
            ])
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        // Bound: the source is open and the wait for its first packet has begun.
        common::wait_bound(port);
        let kill = std::process::Command::new("kill")
            .args([signal, &child.id().to_string()])
            .status()
            .unwrap();
        assert!(kill.success());
        let status = (0..200).find_map(|_| {
            std::thread::sleep(Duration::from_millis(100));
            child.try_wait().unwrap()
        });
        if status.is_none() {
            let _ = child.kill();
        }
        assert_eq!(status.and_then(|s| s.code()), Some(code), "{signal}");
    }
}

/// `sp120 run` on a flight (`motion.source = "flight_csv"`), its pilot cues judged against the
/// log at the wall-clock time of each cycle.
fn flight_scenario() -> sp120::scenario::Scenario {
    let c = config(&format!(
        "[run]\nduration_s = 6.0\n[motion]\nsource = \"flight_csv\"\n[motion.flight_csv]\nfile = \"{FLIGHT}\"\n"
    ));
    let platform = Platform::shipped(&c.platform).expect("platform");
    sp120::scenario::Scenario::build(c, platform).expect("flight scenario")
}

#[test]
fn a_flight_run_reports_what_the_pilot_perceives_computed_here_from_the_log_and_the_poses() {
    use sp120::cueing::perception::Vestibular;
    use sp120::cueing::washout::flu;
    let scenario = flight_scenario();
    let t = scenario.config.run.control_period_s;
    let mut poses = sp120::live::DeliveredTrace::default();
    let r = session::run_on(
        &scenario,
        scenario.controller,
        scenario.backend().expect("plant"),
        session::Supervision::On,
        &mut poses,
        &AtomicBool::new(false),
    )
    .expect("flight run");
    let flight = r.flight.as_ref().expect("a flight run reports its cues");
    let p = flight.perceived.as_ref().expect("perceived");
    let n = poses.poses.len();
    assert_eq!(n, r.summary.cycles);
    assert_eq!(
        p.samples,
        n - 2,
        "central differences drop the first and last cycle"
    );
    // Independently: the log's own rows (at the control period, row k is cycle k) and the
    // cockpit's poses, each through a fresh vestibular model.
    let log = FlightLog::from_file(FLIGHT).expect("log");
    assert_eq!(log.period_s, t);
    let delivered = sp120::live::cues::delivered(&poses.poses, t);
    let (mut in_aircraft, mut on_platform) = (
        Vestibular::new(&scenario.config.perception, t).unwrap(),
        Vestibular::new(&scenario.config.perception, t).unwrap(),
    );
    let mut sq = [0.0; 6];
    for (k, (f, w)) in delivered.iter().enumerate() {
        let s = &log.samples[k + 1];
        let a = in_aircraft
            .step(flu(s.specific_force_frd_m_s2), flu(s.omega_frd_rad_s))
            .channels();
        let b = on_platform.step(*f, *w).channels();
        for c in 0..6 {
            sq[c] += (a[c] - b[c]).powi(2);
        }
    }
    for (c, (sq, reported)) in sq.iter().zip(&p.rms_error).enumerate() {
        let rms = (sq / delivered.len() as f64).sqrt();
        assert!(
            (rms - reported).abs() <= 1e-12 * rms.max(1e-9),
            "channel {c}: reported {reported} against {rms} computed here"
        );
    }
    // The climbing turn banks: the platform moves inside its strokes, and its surge percept
    // follows the aircraft's (the washout's tilt), though not exactly.
    assert!(
        flight.workspace_use > 0.01 && flight.workspace_use < 1.0,
        "{}",
        flight.workspace_use
    );
    assert!(p.correlation[0].unwrap() > 0.5, "{:?}", p.correlation);
    assert_eq!(flight.demanded_vs_delivered.samples, p.samples);
    // The summary JSON holds it under `flight`, and a run of another source has none.
    let json = serde_json::to_value(&r).unwrap();
    assert_eq!(json["flight"]["perceived"]["samples"], p.samples);
    let sine = {
        let c = config("[run]\nduration_s = 1.0\n");
        let platform = Platform::shipped(&c.platform).unwrap();
        sp120::scenario::Scenario::build(c, platform).unwrap()
    };
    assert!(sine.flight.is_none());
}

#[test]
fn a_recorded_flight_run_holds_the_perceived_cues() {
    let dir = std::env::temp_dir().join(format!("sp120-flight-rec-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("flight.rrd");
    let scenario = flight_scenario();
    let options = session::RecordOptions {
        sinks: sp120::recording::SinkOptions {
            file: Some(file.clone()),
            ..Default::default()
        },
        recorder: Default::default(),
    };
    let rec = session::record(
        &scenario,
        &session::RunRequest::new(&scenario),
        &options,
        &mut sp120::run::NoObserver,
        &mut |_| {},
        &AtomicBool::new(false),
    )
    .expect("recorded flight");
    let cycles = rec.report.expect("report").summary.cycles;
    let summary = sp120::recording::summarize(&file).expect("readable");
    use sp120::recording::schema as path;
    for entity in [
        path::CUES_SPECIFIC_FORCE_DEMANDED,
        path::CUES_SPECIFIC_FORCE_DELIVERED,
        path::CUES_PERCEIVED_AIRCRAFT,
        path::CUES_PERCEIVED_PLATFORM,
    ] {
        let e = summary
            .entities
            .get(entity)
            .unwrap_or_else(|| panic!("{entity} missing"));
        assert!(e.count(path::TIMELINE_CYCLE) >= cycles - 2, "{entity}");
    }
    // A flight run has no live source, so no live event.
    assert_eq!(summary.texts_under(path::EVENTS_LIVE).count(), 0);
    let _ = std::fs::remove_dir_all(&dir);
}
