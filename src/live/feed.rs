//! The live feed: before every cycle, the states that arrived pass the gate, the cueing (the
//! classical washout or the MPC, [`crate::mca`]) takes one step on the newest, the workspace limiter scales the cue into the workspace, and the
//! result becomes the plan's sample k + M; the plan past it is extrapolated.
//!
//! Sample indices: the first cue (the washout started in its steady state) fills samples 0 to
//! M, the delay line; cycle k (k >= 1) writes sample k + M. Samples past the last arrived one
//! are extrapolated from its velocity and acceleration at constant acceleration, up to
//! `max(k + 2, N - 1)` (N the cam window), so the ECAM's window and its index one period ahead
//! always have points; each cycle drops that tail and writes it again.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use nalgebra::Vector6;

use super::cues::CueTrace;
use super::source::{AircraftSource, SourceError};
use super::LiveSettings;
use crate::cueing::perception::VestibularSettings;
use crate::cueing::{AircraftState, CueingSettings, Gate, GateCounts};
use crate::loads::CockpitMotion;
use crate::mca::{Deadline, Margins, Mca, McaContext, MpcReport};
use crate::motion::sinusoid::euler_motion;
use crate::plan::{Plan, PlanError, SharedPlan};
use crate::platform::Platform;
use crate::pose::Pose;
use crate::run::{FeedStep, ObserverError, PlanFeed};
use crate::settings::InvalidSetting;

/// Errors of starting a feed.
#[derive(Debug, thiserror::Error)]
pub enum LiveFeedError {
    /// A setting is out of range.
    #[error(transparent)]
    Setting(#[from] InvalidSetting),
    /// The source failed.
    #[error(transparent)]
    Source(#[from] SourceError),
    /// Nothing arrived in time.
    #[error("no accepted aircraft state from {source_name} within {timeout_s} s (live.first_data_timeout_s); gate counts {counts:?}")]
    NoData {
        /// The source.
        source_name: String,
        /// How long it waited (s).
        timeout_s: f64,
        /// What the gate saw meanwhile.
        counts: GateCounts,
    },
    /// A stop was asked for (a signal) while waiting for the first state.
    #[error(
        "stopped while waiting for the first aircraft state from {source_name} ({waited_s:.1} s)"
    )]
    Stopped {
        /// The source.
        source_name: String,
        /// How long it had waited (s).
        waited_s: f64,
    },
    /// The home pose itself is outside the margins.
    #[error("the home pose is outside the [live] workspace margins: loosen them")]
    Home,
    /// The first cue could not be planned.
    #[error("the first cue")]
    Plan(#[from] PlanError),
}

/// What the feed did besides passing cues on.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct FeedCounts {
    /// Cycles in which no new state was accepted (the washout stepped on the last one).
    pub cycles_without_data: u64,
    /// Cycles whose cue the workspace limiter scaled down.
    pub workspace_limited: u64,
    /// Cycles in which the lag had fallen behind and the scale was cut at once to what half
    /// the margins allow.
    pub workspace_cut: u64,
    /// The smallest workspace scale applied (1: none).
    pub min_workspace_scale: f64,
    /// Cues the plan refused even so (held at the last planned pose instead).
    pub cues_refused: u64,
    /// Extrapolated samples the plan refused (held instead).
    pub extrapolation_held: u64,
}

/// Why a live run stopped early, if it did.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Silence {
    /// The source's time of the last accepted state (s).
    pub last_accepted_s: f64,
    /// The source's time when the silence was noticed (s).
    pub noticed_s: f64,
}

/// What a feed is started with.
#[derive(Clone)]
pub struct FeedSetup<'a> {
    /// The platform.
    pub platform: Arc<Platform>,
    /// `[cueing]`: which algorithm and its parameters.
    pub cueing: &'a CueingSettings,
    /// `[perception]`, which the MPC minimises the error of.
    pub perception: &'a VestibularSettings,
    /// `[live]`.
    pub live: &'a LiveSettings,
    /// The control period (s).
    pub period_s: f64,
    /// The cam window (points).
    pub window_points: usize,
    /// Whether the MPC's time budget is a deadline (a paced run) or only counted.
    pub deadline: Deadline,
    /// The supervisor's setpoint acceleration limit (m/s^2), which the MPC plans within.
    pub max_slider_acceleration_m_s2: f64,
}

/// The feed: a [`PlanFeed`] for [`crate::run::run_fed_loop`].
pub struct LiveFeed {
    platform: Arc<Platform>,
    settings: LiveSettings,
    source: Box<dyn AircraftSource>,
    gate: Gate,
    mca: Mca,
    window_points: usize,
    period_s: f64,
    home: [f64; 6],
    last: AircraftState,
    scale: f64,
    scale_rate: f64,
    last_offset: Vector6<f64>,
    /// The last three arrived poses, newest first, for their derivatives.
    poses: [Vector6<f64>; 3],
    /// The last arrived sample's motion, extrapolated from ...
    arrived: CockpitMotion,
    /// ... with its pose's first and second derivatives (Euler-angle rates for the angles).
    arrived_rates: (Vector6<f64>, Vector6<f64>),
    /// The derivatives of the last cue made.
    cue_rates: (Vector6<f64>, Vector6<f64>),
    /// When the log ends, the plan has this many more cycles to run (the delay line).
    drain: Option<usize>,
    /// The run ends at this cycle at the latest.
    last_cycle: usize,
    /// What the pilot was asked to feel, per cycle.
    pub trace: CueTrace,
    /// What the feed did.
    pub counts: FeedCounts,
    /// Set when the source fell silent.
    pub silence: Option<Silence>,
}

impl LiveFeed {
    /// Waits for the first accepted state (up to `live.first_data_timeout_s`, polling every
    /// period, until `stop` is set), starts the washout in its steady state, and returns the
    /// feed with the plan of its first cue: the delay line of M + 1 samples and the
    /// extrapolated tail to N.
    pub fn start(
        setup: FeedSetup<'_>,
        mut source: Box<dyn AircraftSource>,
        stop: &AtomicBool,
    ) -> Result<(Self, Plan), LiveFeedError> {
        let FeedSetup {
            platform,
            cueing,
            perception,
            live: settings,
            period_s,
            window_points,
            deadline,
            max_slider_acceleration_m_s2,
        } = setup;
        settings.validate()?;
        let mut gate = Gate::new(settings.gate());
        let waited = std::time::Instant::now();
        let first = loop {
            let poll = source.poll(0.0, &mut gate)?;
            if let Some(s) = poll.latest {
                break s;
            }
            if stop.load(Ordering::SeqCst) {
                return Err(LiveFeedError::Stopped {
                    source_name: source.describe(),
                    waited_s: waited.elapsed().as_secs_f64(),
                });
            }
            if source.finished() || waited.elapsed().as_secs_f64() > settings.first_data_timeout_s {
                return Err(LiveFeedError::NoData {
                    source_name: source.describe(),
                    timeout_s: settings.first_data_timeout_s,
                    counts: gate.counts,
                });
            }
            std::thread::sleep(std::time::Duration::from_secs_f64(period_s));
        };
        let mut mca = Mca::new(&McaContext {
            cueing,
            perception,
            platform: &platform,
            period_s,
            margins: Margins {
                stroke_margin_m: settings.stroke_margin_m,
                gap_margin_m: settings.gap_margin_m,
                min_link_clearance_m: settings.min_link_clearance_m,
                max_slider_acceleration_m_s2,
            },
            deadline,
        })?;
        mca.start(&first);
        let home = platform.cockpit.home.to_array();
        let mut feed = Self {
            platform,
            settings: settings.clone(),
            source,
            gate,
            mca,
            window_points,
            period_s,
            home,
            last: first,
            scale: 1.0,
            scale_rate: 0.0,
            last_offset: Vector6::zeros(),
            poses: [Vector6::from(home); 3],
            arrived: CockpitMotion::at_rest(Pose::from_array(home)),
            arrived_rates: (Vector6::zeros(), Vector6::zeros()),
            cue_rates: (Vector6::zeros(), Vector6::zeros()),
            drain: None,
            last_cycle: usize::MAX,
            trace: CueTrace::default(),
            counts: FeedCounts {
                min_workspace_scale: 1.0,
                ..Default::default()
            },
            silence: None,
        };
        if !feed.admissible(&feed.home, feed.margins()) {
            return Err(LiveFeedError::Home);
        }
        let first_motion = feed.cue_motion(&first, true);
        let mut plan = Plan::starting_at(&feed.platform, first_motion, period_s)?;
        for _ in 0..feed.settings.lookahead_periods {
            plan.push(&feed.platform, first_motion)?;
        }
        feed.arrived = first_motion;
        feed.arrived_rates = feed.cue_rates;
        feed.extrapolate(&mut plan, 0);
        Ok((feed, plan))
    }

    /// Ends the run after `duration_s` (0: when the source ends or falls silent), and in any
    /// case after `max_cycles` cycles (`run.duration_s`, `run.max_cycles`).
    pub fn until(mut self, duration_s: f64, max_cycles: u64) -> Self {
        let cap = usize::try_from(max_cycles).unwrap_or(usize::MAX);
        self.last_cycle = if duration_s > 0.0 {
            ((duration_s / self.period_s).round() as usize).min(cap)
        } else {
            cap
        };
        self
    }

    /// The gate's counts.
    pub fn gate_counts(&self) -> GateCounts {
        self.gate.counts
    }

    /// What the MPC did, `None` for the classical washout.
    pub fn mpc_report(&self) -> Option<MpcReport> {
        self.mca.report()
    }

    /// The source, for reports.
    pub fn source_name(&self) -> String {
        self.source.describe()
    }

    /// The stroke, gap and link margins of `[live]`.
    fn margins(&self) -> [f64; 3] {
        [
            self.settings.stroke_margin_m,
            self.settings.gap_margin_m,
            self.settings.min_link_clearance_m,
        ]
    }

    fn admissible(&self, pose: &[f64; 6], margins: [f64; 3]) -> bool {
        crate::motion::within_margins(
            &self.platform,
            &Pose::from_array(*pose),
            margins[0],
            margins[1],
            margins[2],
        )
    }

    /// The largest `s` in [0, 1] (to 1e-3) with home + s `offset` inside `margins`; home
    /// itself is (checked when the feed starts).
    fn largest_scale(&self, offset: &Vector6<f64>, margins: [f64; 3]) -> f64 {
        let at = |s: f64| -> [f64; 6] { (Vector6::from(self.home) + offset * s).into() };
        crate::kinematics::largest_scale(|s| self.admissible(&at(s), margins), 1e-3)
    }

    /// One washout step on `a`, scaled into the workspace, with the derivatives of the last
    /// three poses; `first` settles the derivatives (the washout starts at rest).
    fn cue_motion(&mut self, a: &AircraftState, first: bool) -> CockpitMotion {
        let cue = self.mca.step(a);
        // The scale follows what the pose needs through a critically damped second-order lag,
        // fast down and slow up: a scale that jumped would make the pose jump (a step of 1 %
        // at 0.15 m is 1.5 mm in one period, 15 m/s^2). So that the lag does not fall behind
        // a cue heading for the edge, the need is also taken where the cue is heading (its
        // rate held for twice the attack time). Should the lag still fall behind, the scale is
        // cut at once to what half the margins allow, so the margins are never used up.
        let offset = Vector6::from(cue.pose_offset);
        if first {
            self.last_offset = offset;
        }
        // The MPC's cue already looks ahead and keeps the margins along its horizon: a lead
        // would only shave the poses it places on a bound while it slows down along it.
        let lead = if self.mca.plans_ahead() {
            0.0
        } else {
            2.0 * self.settings.workspace_attack_s
        };
        let heading = offset + (offset - self.last_offset) * (lead / self.period_s);
        self.last_offset = offset;
        let margins = self.margins();
        let need = self
            .largest_scale(&offset, margins)
            .min(self.largest_scale(&heading, margins));
        if first {
            self.scale = need;
        }
        let tau = if need < self.scale {
            self.settings.workspace_attack_s
        } else {
            self.settings.workspace_release_s
        };
        let (w, t) = (1.0 / tau, self.period_s);
        // Semi-implicit Euler of s'' = w^2 (need - s) - 2 w s'.
        self.scale_rate += t * (w * w * (need - self.scale) - 2.0 * w * self.scale_rate);
        self.scale = (self.scale + t * self.scale_rate).clamp(0.0, 1.0);
        if self.scale == 1.0 && self.scale_rate > 0.0 {
            self.scale_rate = 0.0;
        }
        let floor = self.largest_scale(&offset, margins.map(|m| 0.5 * m));
        if self.scale > floor {
            self.scale = floor;
            self.scale_rate = self.scale_rate.min(0.0);
            self.counts.workspace_cut += 1;
        }
        if self.scale < 1.0 {
            self.counts.workspace_limited += 1;
            self.counts.min_workspace_scale = self.counts.min_workspace_scale.min(self.scale);
        }
        let pose = Vector6::from(self.home) + offset * self.scale;
        self.poses = if first {
            [pose; 3]
        } else {
            [pose, self.poses[0], self.poses[1]]
        };
        let t = self.period_s;
        let xd = (self.poses[0] - self.poses[1]) / t;
        let xdd = (self.poses[0] - 2.0 * self.poses[1] + self.poses[2]) / (t * t);
        self.trace.push(&cue, a, pose.into());
        self.cue_rates = (xd, xdd);
        euler_motion(&pose, &xd, &xdd)
    }

    /// Extends `plan` past its last arrived sample to `max(k + 2, N - 1)`, at constant
    /// acceleration from `self.arrived`; a refused sample is held at the arrived pose.
    fn extrapolate(&mut self, plan: &mut Plan, k: usize) {
        let last = (k + 2).max(self.window_points.saturating_sub(1));
        let m = self.arrived;
        let x = Vector6::from(m.pose.to_array());
        let (xd, xdd) = self.arrived_rates;
        let mut j = 1.0;
        while plan.len() <= last {
            let dt = j * self.period_s;
            let e = euler_motion(
                &(x + xd * dt + xdd * (0.5 * dt * dt)),
                &(xd + xdd * dt),
                &xdd,
            );
            if plan.push(&self.platform, e).is_err() {
                self.counts.extrapolation_held += 1;
                let held = CockpitMotion::at_rest(m.pose);
                if plan.push(&self.platform, held).is_err() {
                    // The arrived pose was planned already, so holding it cannot fail;
                    // should it, the window simply ends at the arrived sample.
                    break;
                }
            }
            j += 1.0;
        }
    }
}

impl PlanFeed for LiveFeed {
    fn before_cycle(&mut self, k: usize, plan: &SharedPlan) -> Result<FeedStep, ObserverError> {
        let t_s = k as f64 * self.period_s;
        let poll = self
            .source
            .poll(t_s, &mut self.gate)
            .map_err(ObserverError::new)?;
        if k >= self.last_cycle {
            return Ok(FeedStep::End);
        }
        if let Some(drain) = self.drain {
            if k >= drain {
                return Ok(FeedStep::End);
            }
        } else if self.source.finished() {
            // Run out the delay line: the last cue reaches the plan's time M periods on.
            self.drain = Some(k + self.settings.lookahead_periods);
        }
        match poll.latest {
            Some(a) => self.last = a,
            None => {
                self.counts.cycles_without_data += 1;
                if self.drain.is_none() && self.gate.is_stale(poll.now_s) {
                    self.silence = Some(Silence {
                        last_accepted_s: self.last.t_s,
                        noticed_s: poll.now_s,
                    });
                    return Ok(FeedStep::Stop);
                }
            }
        }
        if k == 0 {
            // Cycle 0's cue is the first one, planned when the feed started.
            return Ok(FeedStep::Run);
        }
        let last = self.last;
        let motion = self.cue_motion(&last, false);
        let mut plan = plan.write();
        let index = k + self.settings.lookahead_periods;
        plan.truncate(index);
        if plan.push(&self.platform, motion).is_ok() {
            self.arrived = motion;
            self.arrived_rates = self.cue_rates;
        } else {
            self.counts.cues_refused += 1;
            let held = CockpitMotion::at_rest(self.arrived.pose);
            plan.push(&self.platform, held)
                .map_err(ObserverError::new)?;
            self.arrived = held;
            self.arrived_rates = (Vector6::zeros(), Vector6::zeros());
        }
        self.extrapolate(&mut plan, k);
        Ok(FeedStep::Run)
    }
}
