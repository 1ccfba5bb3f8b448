//! Helpers shared by the integration tests.
#![allow(dead_code)]

use sp120::config::Config;
use sp120::platform::Platform;

/// A small deterministic generator (SplitMix64), so every test run sees the same samples.
pub struct Rng(u64);

impl Rng {
    /// A generator with a fixed seed.
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }

    /// A uniform sample in [0, 1).
    pub fn unit(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }

    /// A uniform sample in [-a, a].
    pub fn sym(&mut self, a: f64) -> f64 {
        a * (2.0 * self.unit() - 1.0)
    }

    /// A pose within `amplitude` (X, Y, Z in m, then roll, pitch, yaw in rad) of `centre`,
    /// uniform in each coordinate; not necessarily reachable.
    pub fn pose_near(
        &mut self,
        centre: &sp120::kinematics::Pose,
        amplitude: [f64; 6],
    ) -> sp120::kinematics::Pose {
        let c = centre.to_array();
        sp120::kinematics::Pose::from_array(std::array::from_fn(|i| c[i] + self.sym(amplitude[i])))
    }
}

/// The predicted loads of a cockpit motion, by parts: `J^T F` for the cockpit plus the sliders'
/// own inertia, and the links' weight and inertia by virtual work; with the slider rates.
pub struct Loads {
    /// Cockpit and sliders (N).
    pub cockpit_and_sliders: sp120::kinematics::SliderVector,
    /// The links' term (N).
    pub links: sp120::kinematics::SliderVector,
    /// The slider rates of the motion (m/s).
    pub rates: sp120::kinematics::SliderVector,
}

impl Loads {
    /// All of it (N).
    pub fn total(&self) -> sp120::kinematics::SliderVector {
        self.cockpit_and_sliders + self.links
    }
}

/// [`Loads`] for `motion` on `p`.
pub fn loads(p: &Platform, motion: &sp120::loads::CockpitMotion) -> Loads {
    use sp120::kinematics::{inverse, slider_rates_and_accels, InverseJacobian};
    use sp120::loads::{cockpit_joint_loads, link_loads, slider_inertia_loads};
    let ik = inverse(p, &motion.pose).expect("reachable");
    let j = InverseJacobian::new(p, &ik).unwrap().invert(1e6).unwrap();
    let (rates, accels) = slider_rates_and_accels(
        p,
        &ik,
        &motion.velocity_base,
        &motion.omega_base,
        &motion.accel_base,
        &motion.alpha_base,
    );
    Loads {
        cockpit_and_sliders: cockpit_joint_loads(p, &j, motion) + slider_inertia_loads(p, &accels),
        links: link_loads(p, &ik, &j, motion, &accels),
        rates,
    }
}

/// The shipped config and platform.
pub fn shipped() -> (Config, Platform) {
    let config = Config::shipped().expect("shipped config");
    let platform = Platform::shipped(&config.platform).expect("shipped platform");
    (config, platform)
}

/// Runs `kind` on the scenario's own plant with no observer, to the end of the plan, without
/// the supervisor: these tests measure the controller and the plant alone.
pub fn run_summary(
    s: &sp120::scenario::Scenario,
    kind: sp120::controller::ControllerKind,
) -> sp120::run::RunSummary {
    run_bare(
        s,
        kind,
        s.backend().expect("backend"),
        &mut sp120::run::NoObserver,
    )
    .summary
}

/// Runs `kind` on `backend` with `observer`, without the supervisor.
pub fn run_bare(
    s: &sp120::scenario::Scenario,
    kind: sp120::controller::ControllerKind,
    backend: Box<dyn sp120::backend::ServoBackend>,
    observer: &mut dyn sp120::run::RunObserver,
) -> sp120::session::RunReport {
    sp120::session::run_on(
        s,
        kind,
        backend,
        sp120::session::Supervision::Off,
        observer,
        &std::sync::atomic::AtomicBool::new(false),
    )
    .expect("run")
}

/// A simulated plant of the config at rest at home: the rapier plant or the model plant.
pub fn simulated_plant(
    c: &Config,
    p: &Platform,
    rapier: bool,
) -> Box<dyn sp120::backend::ServoBackend> {
    let t = c.run.control_period_s;
    if rapier {
        Box::new(
            sp120::plant::RapierPlant::new(
                p,
                &c.kinematics,
                c.plant.rapier,
                c.servo,
                t,
                &p.cockpit.home,
            )
            .expect("rapier plant"),
        )
    } else {
        Box::new(
            sp120::plant::ModelPlant::new(
                p,
                &c.kinematics,
                c.plant.model,
                c.servo,
                t,
                &p.cockpit.home,
            )
            .expect("model plant"),
        )
    }
}

/// Sends SIGINT (what Ctrl-C sends) to the process `pid`.
pub fn interrupt(pid: u32) {
    let kill = std::process::Command::new("kill")
        .args(["-INT", &pid.to_string()])
        .status()
        .unwrap();
    assert!(kill.success(), "kill -INT {pid}");
}

/// Records `seconds` of the default sinusoid on the model plant to `out` with the `sp120`
/// binary at `bin` (a test's `env!("CARGO_BIN_EXE_sp120")`): a small, real recording.
pub fn short_recording(bin: &str, out: &std::path::Path, seconds: f64) {
    let run = std::process::Command::new(bin)
        .args([
            "run",
            "--scenario",
            "assets/scenarios/sinusoid.toml",
            "--plant",
            "model",
        ])
        .arg("--duration")
        .arg(seconds.to_string())
        .arg("--out")
        .arg(out)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run sp120");
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
}

/// Waits until something has bound UDP `port` on this machine (Linux's socket table), so that
/// a test's sender sends nothing before its receiver exists, however loaded the machine is.
pub fn wait_bound(port: u16) {
    let needle = format!(":{port:04X}");
    for _ in 0..1000 {
        let bound = ["/proc/net/udp", "/proc/net/udp6"].iter().any(|f| {
            std::fs::read_to_string(f).is_ok_and(|t| {
                t.lines().skip(1).any(|l| {
                    l.split_whitespace()
                        .nth(1)
                        .is_some_and(|a| a.ends_with(&needle))
                })
            })
        });
        if bound {
            return;
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    panic!("nothing bound UDP port {port} within 10 s");
}

/// The shipped description's six drives as emulated EtherCAT SubDevices (`SP120-SIM-1` ..
/// `-6`, vendor 0x5350_3132, serials 1001..1006, inputs of the same frame), each as `tweak`
/// leaves its configuration.
pub fn sim_chain(
    tweak: impl Fn(usize, &mut sp120::ecat_sim::EscConfig),
) -> std::sync::Arc<std::sync::Mutex<sp120::ecat_sim::Chain>> {
    let (_, p) = shipped();
    let d = sp120::backend::drives::DriveDescription::shipped().expect("shipped drives");
    sp120::backend::ethercat::sim::sp120_chain(
        &p,
        &d,
        &p.cockpit.home,
        sp120::ecat_sim::InputLatch::SameFrame,
        tweak,
    )
    .expect("emulated chain")
}

/// Runs `sp120 ARGS --plot PATH` with PATH under a regular file, so that its directory cannot be
/// made, and checks that the command fails naming PATH.
pub fn a_plot_path_under_a_file_is_refused_naming_it(name: &str, args: &[&str]) {
    let dir = std::env::temp_dir().join(format!("sp120-{name}-plot-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("a-file");
    std::fs::write(&file, "not a directory").unwrap();
    let plots = file.join("plots");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_sp120"))
        .args(args)
        .arg("--plot")
        .arg(&plots)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{name}: accepted");
    assert!(err.contains(plots.to_str().unwrap()), "{name}: {err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The Python with `jsbsim` that `SP120_JSBSIM_PYTHON` names (`.ci/run` sets it). Without one
/// the test is skipped, saying so, except under CI (`CI` set), where it fails.
pub fn jsbsim_python() -> Option<String> {
    let found = std::env::var("SP120_JSBSIM_PYTHON").ok().filter(|p| {
        std::process::Command::new(p)
            .args(["-c", "import jsbsim"])
            .status()
            .is_ok_and(|s| s.success())
    });
    if found.is_none() {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI must run the JSBSim tests: set SP120_JSBSIM_PYTHON to a Python with jsbsim"
        );
        eprintln!("skipped: SP120_JSBSIM_PYTHON does not name a Python with jsbsim");
    }
    found
}
