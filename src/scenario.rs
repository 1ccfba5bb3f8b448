//! A scenario: the config (shipped defaults plus overlays) turned into the objects of a run:
//! platform, plan, cam method, controller and plant.

use std::sync::Arc;

use serde::Serialize;

use crate::backend::{BackendError, ServoBackend};
use crate::cam::{select_method, CamError, MethodDecision};
use crate::config::{Config, ConfigError, ConfigSources};
use crate::controller::{
    Controller, ControllerError, ControllerKind, EcamController, EcamMaster, EcamOptions,
    GovernedController, IndependentController, LoadPredictor, PayloadEstimate,
};
use crate::live::CueTrace;
use crate::motion::ground::ProcessingReport;
use crate::motion::{
    Earthquake, FlightLog, FlightMotion, MotionError, MotionSource, PoseCsv, Sinusoid, SourceKind,
};
use crate::plan::{Plan, PlanError, SharedPlan};
use crate::plant::{ModelPlant, PlantKind, RapierPlant};
use crate::platform::{Platform, AXES};
use crate::signal::welch_psd;

/// The scenario `sp120 run` uses when none is given: the paper's experiment.
pub const DEFAULT_SCENARIO_TOML: &str = include_str!("../assets/scenarios/chichi.toml");
/// Its name in messages and reports.
pub const DEFAULT_SCENARIO_NAME: &str = "assets/scenarios/chichi.toml (built in)";
/// Where its relative paths point: its records are built in too
/// ([`crate::motion::ground::builtin`]), so it runs from any working directory.
pub const DEFAULT_SCENARIO_BASE: &str = "builtin:assets/scenarios";

/// The built-in default scenario as the scenario layer of `sources`.
pub fn default_scenario(sources: ConfigSources) -> Result<ConfigSources, ConfigError> {
    sources.scenario_text_at(
        DEFAULT_SCENARIO_NAME,
        DEFAULT_SCENARIO_TOML,
        DEFAULT_SCENARIO_BASE,
    )
}

/// The directory a scenario named `source` resolves its paths against: the built-in one's
/// location for the default, and for a shipped scenario named from the repository root
/// (`assets/scenarios/chichi.toml`, as a baseline records it) when that file is not there,
/// since its records are built in; else the file's directory.
pub fn scenario_base(source: &str) -> String {
    let path = std::path::Path::new(source);
    let shipped_elsewhere = path.is_relative()
        && path.parent() == Some(std::path::Path::new("assets/scenarios"))
        && !path.exists();
    if source == DEFAULT_SCENARIO_NAME || shipped_elsewhere {
        DEFAULT_SCENARIO_BASE.to_string()
    } else {
        crate::config::paths::base_of(path)
    }
}

/// Errors of building a scenario.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The configuration is invalid.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// A setting is out of range.
    #[error(transparent)]
    Setting(#[from] crate::settings::InvalidSetting),
    /// The motion source failed.
    #[error(transparent)]
    Motion(#[from] MotionError),
    /// The plan is infeasible.
    #[error(transparent)]
    Plan(#[from] PlanError),
    /// The cam method could not be chosen.
    #[error("choosing the cam method")]
    Cam(#[from] CamError),
    /// The spectrum of the plan could not be computed.
    #[error("spectrum of the plan: {0}")]
    Spectrum(String),
    /// The controller could not be built.
    #[error(transparent)]
    Controller(#[from] ControllerError),
    /// The plant could not be built.
    #[error(transparent)]
    Backend(#[from] BackendError),
}

/// A built scenario.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// The configuration it was built from.
    pub config: Config,
    /// The platform.
    pub platform: Arc<Platform>,
    /// The plan.
    pub plan: SharedPlan,
    /// The controller named in the config.
    pub controller: ControllerKind,
    /// The cam method and the numbers that decided it.
    pub cam: MethodDecision,
    /// For a ground-motion scenario: filters, scale factors and peaks.
    pub ground_motion: Option<ProcessingReport>,
    /// For a flight scenario: the aircraft's motion and the cueing's demand, one sample per
    /// row of the log, against which a run judges what the pilot perceives.
    pub flight: Option<Arc<FlightTrace>>,
    /// What the scenario changed from what was asked, for the user to read (a duration past
    /// the end of the motion, capped).
    pub notes: Vec<String>,
}

/// A flight log as the cueing saw it: per sample, the aircraft's motion at the pilot's
/// reference point, what the cueing asked the platform for and the pose it planned (after
/// the workspace's scale).
#[derive(Debug, Clone)]
pub struct FlightTrace {
    /// The log's sample period (s).
    pub period_s: f64,
    /// One per row of the log.
    pub trace: CueTrace,
}

/// The cam decision in a serialisable form for summaries.
#[derive(Debug, Clone, Serialize)]
pub struct CamReport {
    /// `polynomial` or `piecewise_linear`.
    pub method: crate::cam::CamMethod,
    /// The frequency below which the configured share of the planned sliders' power lies (Hz).
    pub content_hz: f64,
    /// One tenth of the Nyquist frequency (Hz).
    pub threshold_hz: f64,
    /// Whether the config forced the method.
    pub forced: bool,
}

impl Scenario {
    /// Builds the scenario described by `config` on `platform`.
    pub fn build(config: Config, platform: Platform) -> Result<Self, ScenarioError> {
        let controller = config.controller.validate()?;
        let Source {
            motion: source,
            ground_motion,
            flight,
        } = motion_source(&config, &platform)?;
        let mut notes = Vec::new();
        let duration = if config.run.duration_s > 0.0 {
            if config.run.duration_s > source.duration_s() + 1e-9 {
                notes.push(format!(
                    "run.duration_s = {} s is past the end of the motion: the run stops at its end, {:.3} s",
                    config.run.duration_s,
                    source.duration_s()
                ));
            }
            config.run.duration_s.min(source.duration_s())
        } else {
            source.duration_s()
        };
        config
            .run
            .check_cycles(duration, "the planned motion")
            .map_err(ConfigError::from)?;
        let plan = Plan::build(
            &platform,
            source.as_ref(),
            config.run.control_period_s,
            duration,
        )?;
        let cam = choose_cam(&config, &plan)?;
        let (platform, plan) = (Arc::new(platform), SharedPlan::new(plan));
        let mut config = config;
        if config.servo.force_limit_fraction > 0.0 {
            let limit = force_limit_of_fraction(&config, &platform, &plan)?;
            notes.push(format!(
                "servo.force_limit_fraction = {}: F_max = {:.1} N, {:.1} N the plan's peak \
                 predicted load",
                config.servo.force_limit_fraction, limit.force_limit_n, limit.peak_load_n
            ));
            config.servo.force_limit_n = limit.force_limit_n;
        }
        Ok(Self {
            config,
            platform,
            plan,
            controller,
            cam,
            ground_motion,
            flight,
            notes,
        })
    }

    /// A scenario around a plan made elsewhere (a live run's, which grows as it runs):
    /// `config`'s motion section is not read. The cam method of `auto` is decided on the plan
    /// as it is, which for a live plan's few samples is the rule's choice for slow content
    /// (polynomial): a washout's output lies well under Nyquist/10.
    pub fn with_plan(
        config: Config,
        platform: Arc<Platform>,
        plan: Plan,
    ) -> Result<Self, ScenarioError> {
        let controller = config.controller.validate()?;
        let cam = choose_cam(&config, &plan)?;
        Ok(Self {
            config,
            platform,
            plan: SharedPlan::new(plan),
            controller,
            cam,
            ground_motion: None,
            flight: None,
            notes: Vec::new(),
        })
    }

    /// The cam decision for summaries.
    pub fn cam_report(&self) -> CamReport {
        CamReport {
            method: self.cam.method,
            content_hz: self.cam.occupied_bandwidth_hz,
            threshold_hz: self.cam.threshold_hz,
            forced: self.cam.forced,
        }
    }

    /// The force limits F_max,i (N).
    pub fn force_limits_n(&self) -> [f64; AXES] {
        [self.config.servo.force_limit_n; AXES]
    }

    /// A controller of the given kind for this scenario, its load prediction carrying
    /// `[controller] payload_model_kg`.
    pub fn controller(&self, kind: ControllerKind) -> Result<Box<dyn Controller>, ScenarioError> {
        let c = &self.config.controller;
        let mut predictor = LoadPredictor::new(
            self.platform.clone(),
            self.plan.clone(),
            &self.config.kinematics,
            c.load_model,
        )
        .with_payload_kg(c.payload_model_kg);
        if c.payload_estimate == PayloadEstimate::Online {
            predictor = predictor
                .with_online_estimate(c.payload_estimate_time_s, self.config.run.control_period_s);
        }
        Ok(match kind {
            ControllerKind::Independent => Box::new(IndependentController::new(predictor)),
            ControllerKind::Governed => Box::new(GovernedController::new(
                predictor,
                c.governor,
                self.cam.method,
                c.window_points,
                self.force_limits_n(),
            )?),
            ControllerKind::Switching => Box::new(self.ecam(EcamMaster::Switching, predictor)?),
            ControllerKind::Fixed(i) => Box::new(self.ecam(EcamMaster::Fixed(i), predictor)?),
        })
    }

    fn ecam(
        &self,
        master: EcamMaster,
        predictor: LoadPredictor,
    ) -> Result<EcamController, ScenarioError> {
        let c = &self.config.controller;
        Ok(EcamController::new(
            master,
            predictor,
            EcamOptions {
                window_points: c.window_points,
                method: self.cam.method,
                solve: c.time_index,
                master_velocity: c.master_velocity,
                catch_up_gain_per_s: c.catch_up_gain_per_s,
                max_catch_up: c.max_catch_up,
                switch_hysteresis: c.switch_hysteresis,
                min_dwell_s: c.min_dwell_s,
                max_index_rate_change_per_s: c.max_index_rate_change_per_s,
                feedback_delay_cycles: c.feedback_delay_cycles,
                deflection_time_s: c.deflection_estimate_s,
            },
            self.force_limits_n(),
        )?)
    }

    /// The configured plant, at rest at the plan's first pose, carrying `[plant] payload_kg`.
    pub fn backend(&self) -> Result<Box<dyn ServoBackend>, ScenarioError> {
        let start = self.plan.read().motion(0).pose;
        let plant_platform = self.platform.with_payload(self.config.plant.payload_kg);
        match self.config.plant.kind {
            PlantKind::Model => Ok(Box::new(ModelPlant::new(
                &plant_platform,
                &self.config.kinematics,
                self.config.plant.model,
                self.config.servo,
                self.config.run.control_period_s,
                &start,
            )?)),
            PlantKind::Rapier => Ok(Box::new(RapierPlant::new(
                &plant_platform,
                &self.config.kinematics,
                self.config.plant.rapier,
                self.config.servo,
                self.config.run.control_period_s,
                &start,
            )?)),
        }
    }
}

/// Which backend a run drives (`sp120 run --backend`).
#[derive(Debug, Clone)]
pub enum BackendChoice {
    /// The simulated plant of `[plant] kind`.
    Plant,
    /// In-process emulated CiA 402 drives, at rest at the platform's home pose.
    Emulated(crate::backend::drives::DriveDescription),
    /// Sliders exactly where commanded ([`crate::backend::ideal::IdealBackend`]), at rest at
    /// the plan's first pose.
    Ideal,
    /// CiA 402 drives on an EtherCAT bus.
    #[cfg(feature = "ethercat")]
    Ethercat {
        /// The way to the bus: a network interface, or an in-process emulator.
        link: crate::backend::ethercat::Link,
        /// The drive description.
        drives: crate::backend::drives::DriveDescription,
    },
}

impl Scenario {
    /// The backend `choice` names, not yet supervised.
    pub fn backend_of(
        &self,
        choice: &BackendChoice,
    ) -> Result<Box<dyn ServoBackend>, ScenarioError> {
        let t = self.config.run.control_period_s;
        Ok(match choice {
            BackendChoice::Plant => self.backend()?,
            BackendChoice::Ideal => Box::new(crate::backend::ideal::IdealBackend::new(
                &self.platform,
                t,
                self.plan.read().sliders_at(0).into(),
            )),
            BackendChoice::Emulated(d) => Box::new(crate::backend::emulated::emulated_drives(
                &self.platform,
                d.clone(),
                t,
                &self.platform.cockpit.home,
            )?),
            #[cfg(feature = "ethercat")]
            BackendChoice::Ethercat { link, drives } => {
                Box::new(crate::backend::cia402_drives::Cia402Drives::new(
                    crate::backend::ethercat::EthercatBus::on(link.clone()),
                    drives.clone(),
                    &self.platform,
                    t,
                ))
            }
        })
    }

    /// `backend` behind the safety supervisor, with this scenario's platform and
    /// `[supervisor]` limits: what every run drives.
    pub fn supervised(
        &self,
        backend: Box<dyn ServoBackend>,
    ) -> Result<crate::supervisor::Supervised, ScenarioError> {
        Ok(crate::supervisor::Supervised::new(
            backend,
            &self.platform,
            self.config.supervisor,
        )?)
    }
}

/// `servo.force_limit_fraction` resolved on a plan.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ResolvedForceLimit {
    /// F_max (N).
    pub force_limit_n: f64,
    /// The plan's peak predicted axis load on the nominal platform (N).
    pub peak_load_n: f64,
}

/// F_max as `servo.force_limit_fraction` of the plan's peak predicted load on the nominal
/// platform; refused when it is below what the weights alone need at some planned pose (no
/// controller could then hold the platform up).
pub fn force_limit_of_fraction(
    config: &Config,
    platform: &Arc<Platform>,
    plan: &SharedPlan,
) -> Result<ResolvedForceLimit, ScenarioError> {
    let predictor = LoadPredictor::new(
        platform.clone(),
        plan.clone(),
        &config.kinematics,
        config.controller.load_model,
    );
    let (len, period) = {
        let p = plan.read();
        (p.len(), p.period_s())
    };
    let (mut peak, mut weight) = (0.0_f64, (0.0_f64, 0, 0.0));
    for k in 0..len {
        let t = k as f64 * period;
        let (g, d) = predictor.static_and_motion_loads_at(t)?;
        for i in 0..AXES {
            peak = peak.max((g[i] + d[i]).abs());
            if g[i].abs() > weight.0 {
                weight = (g[i].abs(), i, t);
            }
        }
    }
    let fraction = config.servo.force_limit_fraction;
    let limit = fraction * peak;
    if limit <= weight.0 {
        return Err(ConfigError::from(crate::settings::InvalidSetting {
            key: "servo.force_limit_fraction".into(),
            reason: format!(
                "{fraction} of the plan's peak predicted load {peak:.1} N is {limit:.1} N, not \
                 above the {:.1} N the weights alone need on axis {} at t = {:.2} s",
                weight.0,
                weight.1 + 1,
                weight.2
            ),
        })
        .into());
    }
    Ok(ResolvedForceLimit {
        force_limit_n: limit,
        peak_load_n: peak,
    })
}

/// A scenario's motion, and what its kind of source knows besides.
struct Source {
    motion: Box<dyn MotionSource>,
    ground_motion: Option<ProcessingReport>,
    flight: Option<Arc<FlightTrace>>,
}

impl Source {
    fn plain(motion: Box<dyn MotionSource>) -> Self {
        Self {
            motion,
            ground_motion: None,
            flight: None,
        }
    }
}

fn motion_source(config: &Config, platform: &Platform) -> Result<Source, ScenarioError> {
    let m = &config.motion;
    Ok(match m.source {
        SourceKind::Sinusoid => Source::plain(Box::new(Sinusoid::new(
            platform.cockpit.home,
            m.sinusoid.clone(),
        )?)),
        SourceKind::GroundMotion => {
            let quake = Earthquake::new(
                platform,
                &m.ground_motion,
                config.run.control_period_s,
                config.run.max_cycles,
            )?;
            let report = quake.report().clone();
            Source {
                ground_motion: Some(report),
                ..Source::plain(Box::new(quake))
            }
        }
        SourceKind::FlightCsv => {
            if m.flight_csv.file.is_empty() {
                return Err(ConfigError::from(crate::settings::invalid(
                    "motion.flight_csv.file",
                    "is empty but motion.source = \"flight_csv\"",
                ))
                .into());
            }
            let log = FlightLog::from_file(&m.flight_csv.file)?;
            let motion = FlightMotion::new(
                &log,
                &config.cueing,
                &config.perception,
                &m.flight_csv,
                platform,
                config.supervisor.max_acceleration_m_s2,
            )?;
            let flight = flight_trace(&log, &motion, platform);
            Source {
                flight: Some(Arc::new(flight)),
                ..Source::plain(Box::new(motion))
            }
        }
        SourceKind::PoseCsv => {
            if m.pose_csv.file.is_empty() {
                return Err(ConfigError::from(crate::settings::invalid(
                    "motion.pose_csv.file",
                    "is empty but motion.source = \"pose_csv\"",
                ))
                .into());
            }
            Source::plain(Box::new(PoseCsv::from_file(&m.pose_csv.file)?))
        }
    })
}

/// The log's aircraft motion with the cue of each sample and the pose planned for it, home
/// plus the cue's offset at the workspace's scale.
fn flight_trace(log: &FlightLog, motion: &FlightMotion, platform: &Platform) -> FlightTrace {
    let home = platform.cockpit.home.to_array();
    let mut trace = CueTrace::default();
    for ((aircraft, cue), scale) in log
        .samples
        .iter()
        .zip(&motion.cues)
        .zip(&motion.workspace_scale)
    {
        let pose = std::array::from_fn(|i| home[i] + scale * cue.pose_offset[i]);
        trace.push(cue, aircraft, pose);
    }
    FlightTrace {
        period_s: log.period_s,
        trace,
    }
}

/// The paper's rule on the summed spectrum of the six planned slider *accelerations*.
///
/// The paper applies the rule to the spectrum of the ground motion (its Fig. 13 is of the
/// acceleration record); and how well a polynomial interpolates N samples is governed by the
/// curvature of the motion, not its displacement, whose spectrum falls as f^-4 and would call
/// almost any record smooth (Chi-Chi's planned displacements hold 99 % of their power below
/// 1.5 Hz, its accelerations below 8 Hz).
fn choose_cam(config: &Config, plan: &Plan) -> Result<MethodDecision, ScenarioError> {
    let t = plan.period_s();
    let len = plan.len();
    let seg = (len.min(4096) / 2) * 2;
    let c = &config.controller;
    if seg < 4 {
        return Ok(select_method(
            c.cam_method,
            &[0.0],
            &[0.0],
            t,
            c.auto_power_fraction,
        )?);
    }
    let mut total: Vec<f64> = Vec::new();
    let mut freqs: Vec<f64> = Vec::new();
    for i in 0..AXES {
        let psd = welch_psd(plan.axis_accels_m_s2(i), t, seg)
            .map_err(|e| ScenarioError::Spectrum(e.to_string()))?;
        if total.is_empty() {
            total = vec![0.0; psd.density.len()];
            freqs = psd.frequencies_hz();
        }
        for (acc, d) in total.iter_mut().zip(&psd.density) {
            *acc += d;
        }
    }
    Ok(select_method(
        c.cam_method,
        &freqs,
        &total,
        t,
        c.auto_power_fraction,
    )?)
}
