//! Motion cueing algorithms with the platform in the loop: the classical washout
//! ([`crate::cueing::Washout`]) and model-predictive cueing ([`mpc::Mpc`]), behind one type
//! that the live feed and the flight source step alike.
//!
//! The classical washout needs nothing of the platform: its limits are per-axis excursions.
//! The MPC plans inside the real workspace (slider strokes and velocities through the
//! Jacobian at the current pose, gaps, link clearance), so it needs the kinematics, which is
//! why it sits here, above them, rather than in [`crate::cueing`].

pub mod model;
pub mod mpc;
pub mod qp;

use serde::Serialize;

use crate::cueing::perception::VestibularSettings;
use crate::cueing::{AircraftState, Cue, CueingKind, CueingSettings, Washout};
use crate::platform::Platform;
use crate::settings::InvalidSetting;
pub use mpc::Mpc;
pub use qp::SolveFailure;

/// The margins a plan keeps inside the workspace: those of the caller's limiter (`[live]`,
/// `[motion.flight_csv]`), so that the MPC plans where the limiter has nothing to do.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Margins {
    /// Every slider this far inside its limit switches (m).
    pub stroke_margin_m: f64,
    /// Every two sliders on a guideway this much more than their smallest gap apart (m).
    pub gap_margin_m: f64,
    /// Every two links at least this far apart (m).
    pub min_link_clearance_m: f64,
    /// The supervisor's setpoint acceleration limit (m/s^2, `supervisor.max_acceleration_m_s2`),
    /// of which the MPC plans within `cueing.mpc.slider_acceleration_share`.
    pub max_slider_acceleration_m_s2: f64,
}

impl Margins {
    /// Whether the pose `home + offset` keeps these margins.
    pub fn admit(&self, platform: &Platform, offset: &[f64; 6]) -> bool {
        let home = platform.cockpit.home.to_array();
        let pose = crate::pose::Pose::from_array(std::array::from_fn(|i| home[i] + offset[i]));
        crate::kinematics::within_margins(
            platform,
            &pose,
            self.stroke_margin_m,
            self.gap_margin_m,
            self.min_link_clearance_m,
        )
    }
}

/// What the MPC did over a run: in every summary of an MPC run.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct MpcReport {
    /// Periods solved (one solve each).
    pub solves: u64,
    /// Periods that fell back to the classical washout, for any reason ...
    pub fallbacks: u64,
    /// ... because the kinematics at the current pose gave no Jacobian or the solver could
    /// not be built ...
    pub fallback_setup: u64,
    /// ... the iteration budget (`cueing.mpc.max_iterations`) ran out ...
    pub fallback_iterations: u64,
    /// ... the time budget (`cueing.mpc.time_budget_s`) ran out, in a run where it is a
    /// deadline ...
    pub fallback_time: u64,
    /// ... or the solver failed numerically, gave a non-finite answer, or its working set did
    /// not settle.
    pub fallback_numerical: u64,
    /// Periods whose answer needed slack: the linearised workspace bound was already
    /// violated (the limiter behind the MPC then keeps the pose inside).
    pub slack_used: u64,
    /// Periods whose unconstrained minimum satisfied every bound (no interior-point solve).
    pub unconstrained: u64,
    /// Periods whose assembly and solve took longer than the time budget, whether or not it
    /// was a deadline (varies run to run).
    pub over_budget: u64,
    /// Interior-point iterations, all solves.
    pub iterations: u64,
    /// Interior-point solves (constraint generation's rounds), all periods.
    pub interior_point_solves: u64,
    /// Median wall-clock time of one period's assembly and solve (s; varies run to run).
    pub solve_time_median_s: Option<f64>,
    /// Its 99th percentile (s).
    pub solve_time_p99_s: Option<f64>,
    /// Its largest (s).
    pub solve_time_max_s: Option<f64>,
}

impl MpcReport {
    fn count_fallback(&mut self, why: SolveFailure) {
        self.fallbacks += 1;
        match why {
            SolveFailure::Setup => self.fallback_setup += 1,
            SolveFailure::Iterations => self.fallback_iterations += 1,
            SolveFailure::Time => self.fallback_time += 1,
            SolveFailure::Numerical | SolveFailure::NotFinite | SolveFailure::WorkingSet => {
                self.fallback_numerical += 1
            }
        }
    }
}

/// What the wall-clock budget of a solve (`cueing.mpc.time_budget_s`) does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Deadline {
    /// A period past it falls back to the washout: a run paced by the wall clock (live, on
    /// hardware), where a late answer is no answer.
    Enforced,
    /// It is only counted: a run as fast as the machine goes has no wall-clock deadline, and
    /// its poses must not depend on how busy the machine was.
    #[default]
    Counted,
}

/// What an algorithm needs to start.
#[derive(Debug, Clone, Copy)]
pub struct McaContext<'a> {
    /// `[cueing]`.
    pub cueing: &'a CueingSettings,
    /// `[perception]`, the model the MPC minimises the error of.
    pub perception: &'a VestibularSettings,
    /// The platform.
    pub platform: &'a Platform,
    /// The control period (s).
    pub period_s: f64,
    /// The margins the caller keeps.
    pub margins: Margins,
    /// Whether the time budget is a deadline.
    pub deadline: Deadline,
}

/// A cueing algorithm, one sample at a time.
#[allow(clippy::large_enum_variant)]
pub enum Mca {
    /// The classical washout.
    Classical(Washout),
    /// Model-predictive cueing.
    Mpc(Box<Mpc>),
}

impl Mca {
    /// The algorithm `cueing.kind` names.
    pub fn new(ctx: &McaContext<'_>) -> Result<Self, InvalidSetting> {
        Ok(match ctx.cueing.kind {
            CueingKind::Classical => Self::Classical(Washout::new(ctx.cueing, ctx.period_s)?),
            CueingKind::Mpc => Self::Mpc(Box::new(Mpc::new(ctx)?)),
        })
    }

    /// Starts in the steady state of `first` held for ever.
    pub fn start(&mut self, first: &AircraftState) {
        match self {
            Self::Classical(w) => w.start(first),
            Self::Mpc(m) => m.start(first),
        }
    }

    /// One sample: the cue for `a`.
    pub fn step(&mut self, a: &AircraftState) -> Cue {
        match self {
            Self::Classical(w) => w.step(a),
            Self::Mpc(m) => m.step(a),
        }
    }

    /// Whether the cue already keeps the workspace over a horizon of its own (the MPC), so that
    /// a limiter behind it need not look where the cue is heading.
    pub fn plans_ahead(&self) -> bool {
        matches!(self, Self::Mpc(_))
    }

    /// What the MPC did, `None` for the classical washout.
    pub fn report(&self) -> Option<MpcReport> {
        match self {
            Self::Classical(_) => None,
            Self::Mpc(m) => Some(m.report()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::model::{Continuous, Present};
    use super::*;
    use crate::config::Config;
    use crate::cueing::perception::Vestibular;
    use crate::cueing::G;
    use crate::pose::{EulerAngles, Pose};
    use nalgebra::{DVector, Vector3};

    fn setup(kind: CueingKind) -> (Config, Platform) {
        let mut c = Config::shipped().unwrap();
        c.cueing.kind = kind;
        let p = Platform::shipped(&c.platform).unwrap();
        (c, p)
    }

    fn margins(c: &Config) -> Margins {
        Margins {
            stroke_margin_m: c.live.stroke_margin_m,
            gap_margin_m: c.live.gap_margin_m,
            min_link_clearance_m: c.live.min_link_clearance_m,
            max_slider_acceleration_m_s2: c.supervisor.max_acceleration_m_s2,
        }
    }

    fn mca(c: &Config, p: &Platform) -> Mca {
        Mca::new(&McaContext {
            cueing: &c.cueing,
            perception: &c.perception,
            platform: p,
            period_s: c.run.control_period_s,
            margins: margins(c),
            deadline: Deadline::Counted,
        })
        .unwrap()
    }

    fn level(t: f64) -> AircraftState {
        AircraftState {
            t_s: t,
            specific_force_frd_m_s2: [0.0, 0.0, -G],
            omega_frd_rad_s: [0.0; 3],
            attitude_rad: [0.0; 3],
        }
    }

    /// Far more than the SP-120 can render: surge and heave of several m/s^2 and body rates
    /// of half a rad/s, at frequencies the washout passes.
    fn wild(t: f64) -> AircraftState {
        AircraftState {
            specific_force_frd_m_s2: [
                6.0 * (3.0 * t).sin(),
                3.0 * (1.1 * t).cos(),
                -G + 4.0 * (2.0 * t).sin(),
            ],
            omega_frd_rad_s: [
                0.5 * (1.5 * t).sin(),
                -0.3 * (0.8 * t).sin(),
                0.4 * (0.7 * t).cos(),
            ],
            ..level(t)
        }
    }

    fn run(m: &mut Mca, n: usize, input: impl Fn(f64) -> AircraftState) -> Vec<Cue> {
        m.start(&input(0.0));
        (0..n).map(|k| m.step(&input(k as f64 * 0.01))).collect()
    }

    #[test]
    fn the_horizon_blocks_double_and_the_bounds_hold_at_each_blocks_end() {
        let h = qp::Horizon::new(10);
        assert_eq!(h.block_of_step, [0, 1, 2, 2, 3, 3, 3, 3, 4, 4]);
        assert_eq!(h.points(), [1, 2, 4, 8, 10]);
        assert_eq!(h.variables(), 30);
        let one = qp::Horizon::new(1);
        assert_eq!(
            (one.block_of_step.clone(), one.points()),
            (vec![0], vec![1])
        );
    }

    /// The model's output, the perceived error, against the full vestibular model of
    /// `cueing::perception` run on the platform's exact specific force and rate and on the
    /// aircraft's: they differ by Tustin against zero-order hold, the canal's 5 ms pole the
    /// prediction leaves out, and the linearisation over one period.
    #[test]
    fn the_model_predicts_the_perceived_error_the_full_model_computes() {
        let (c, p) = setup(CueingKind::Mpc);
        let dt = 0.01;
        let g_up = -p.gravity_base;
        let mut platform = Vestibular::new(&c.perception, dt).unwrap();
        let mut aircraft = Vestibular::new(&c.perception, dt).unwrap();
        let air = |t: f64| {
            (
                [
                    1.5 * (1.3 * t).sin(),
                    -(0.7 * t).sin(),
                    G + 0.8 * (2.0 * t).sin(),
                ],
                [
                    0.2 * t.sin(),
                    0.1 * (0.5 * t).cos() - 0.1,
                    0.15 * (0.9 * t).sin(),
                ],
            )
        };
        let accel = |t: f64| {
            [
                0.5 * (1.1 * t).sin(),
                -0.4 * (0.6 * t).cos(),
                0.3 * (1.7 * t).sin(),
                0.3 * (0.9 * t).sin(),
                -0.2 * (1.3 * t).sin(),
                0.25 * (0.4 * t).cos(),
            ]
        };
        let rest = Present {
            home_angles: p.cockpit.home.angles.to_array(),
            offset_angles: [0.0; 3],
            g_up_base: g_up,
            aircraft_specific_force: [0.0, 0.0, G],
            aircraft_omega: [0.0; 3],
        };
        let mut x = Continuous::new(&rest, &c.perception).settled_state(&[0.0; 6]);
        // Both models start at rest on 1 g, where the difference is zero.
        for _ in 0..20000 {
            platform.step([0.0, 0.0, G], [0.0; 3]);
            aircraft.step([0.0, 0.0, G], [0.0; 3]);
        }
        let (mut err, mut norm) = ([0.0; 6], [0.0; 6]);
        for k in 0..3000 {
            let t = k as f64 * dt;
            let (f_ac, w_ac) = air(t);
            let u = accel(t);
            let angles = EulerAngles::from_array(std::array::from_fn(|i| x[3 + i]));
            let rt = angles.rotation().transpose();
            let f = rt * (Vector3::new(u[0], u[1], u[2]) + g_up);
            let w = rt * angles.rate_to_omega() * Vector3::new(x[9], x[10], x[11]);
            let present = Present {
                offset_angles: angles.to_array(),
                aircraft_specific_force: f_ac,
                aircraft_omega: w_ac,
                ..rest
            };
            let model = Continuous::new(&present, &c.perception);
            let predicted = &model.c * &x;
            let want_p = platform.step(f.into(), w.into()).channels();
            let want_a = aircraft.step(f_ac, w_ac).channels();
            for i in 0..6 {
                let want = want_p[i] - want_a[i];
                err[i] += (predicted[i] - want).powi(2);
                norm[i] += want.powi(2);
            }
            let (phi, gamma) = model.discretise(dt);
            x = &phi * &x + &gamma * DVector::from_column_slice(&u);
        }
        for i in 0..6 {
            let relative = (err[i] / norm[i]).sqrt();
            assert!(relative < 0.03, "channel {i}: relative error {relative}");
        }
    }

    #[test]
    fn a_sustained_surge_is_rendered_by_tilt_and_the_platform_returns_home() {
        let surge = |t: f64| AircraftState {
            specific_force_frd_m_s2: [if t > 1.0 { 2.0 } else { 0.0 }, 0.0, -G],
            ..level(t)
        };
        let mut pitches = Vec::new();
        for scale in [1.0, 10.0] {
            let (mut c, p) = setup(CueingKind::Mpc);
            c.cueing.mpc.perceived_weight = c.cueing.mpc.perceived_weight.map(|w| w * scale);
            let mut m = mca(&c, &p);
            let cues = run(&mut m, 2000, surge);
            let last = cues.last().unwrap().pose_offset;
            // Gravity along the tilted cockpit's x axis supplies the surge: pitch down for
            // +fx, never past the tilt that would give all of it, asin(2 / g).
            assert!(
                last[4] < -0.02 && last[4] > -(2.0 / G).asin(),
                "pitch {}",
                last[4]
            );
            assert!(last[0].abs() < 0.05, "x {}", last[0]);
            let r = m.report().unwrap();
            assert_eq!(r.fallbacks, 0, "{r:?}");
            pitches.push(last[4]);
        }
        // More weight on what is felt buys more of the surge, by tilting further.
        assert!(pitches[1] < pitches[0], "{pitches:?}");
    }

    #[test]
    fn on_a_wild_input_every_pose_stays_inside_the_strokes_and_runs_repeat_exactly() {
        let (c, p) = setup(CueingKind::Mpc);
        let mut m = mca(&c, &p);
        let cues = run(&mut m, 1500, wild);
        let home = p.cockpit.home.to_array();
        let half = 0.5 * c.live.stroke_margin_m;
        for cue in &cues {
            let pose = Pose::from_array(std::array::from_fn(|i| home[i] + cue.pose_offset[i]));
            let ik = crate::kinematics::inverse_unchecked(&p, &pose).unwrap();
            for (i, sl) in p.sliders.iter().enumerate() {
                let q = ik.sliders_m[i];
                assert!(
                    q > sl.stroke_m[0] + half && q < sl.stroke_m[1] - half,
                    "slider {i} at {q} (t {})",
                    cue.t_s
                );
            }
        }
        let r = m.report().unwrap();
        assert!(
            r.interior_point_solves > 100,
            "the bounds were reached: {r:?}"
        );
        let mut again = mca(&c, &p);
        let repeat = run(&mut again, 1500, wild);
        if r.fallback_time == 0 && again.report().unwrap().fallback_time == 0 {
            assert_eq!(cues, repeat);
        }
    }

    #[test]
    fn a_solver_that_always_fails_hands_over_to_the_washout_without_a_jump() {
        let (mut c, p) = setup(CueingKind::Mpc);
        c.cueing.mpc.max_iterations = 1;
        let mut m = mca(&c, &p);
        let cues = run(&mut m, 1500, wild);
        let r = m.report().unwrap();
        assert!(r.fallback_iterations > 100, "{r:?}");
        // The fallback's target is the washout's pose scaled into the margins, so the
        // kinematics always give the next period a Jacobian.
        assert_eq!(r.fallback_setup, 0, "{r:?}");
        assert_eq!(
            r.fallbacks,
            r.fallback_iterations + r.fallback_time,
            "{r:?}"
        );
        // Continuous poses: the pull is critically damped, so no period moves the pose by
        // more than a fast platform's motion over 10 ms.
        for w in cues.windows(2) {
            for i in 0..6 {
                let step = (w[1].pose_offset[i] - w[0].pose_offset[i]).abs();
                assert!(
                    step.is_finite() && step < 0.01,
                    "axis {i} jumps {step} at {}",
                    w[1].t_s
                );
            }
        }
    }

    #[test]
    fn the_classical_kind_is_the_washout_itself() {
        let (c, p) = setup(CueingKind::Classical);
        let mut m = mca(&c, &p);
        let mut w = Washout::new(&c.cueing, c.run.control_period_s).unwrap();
        let cues = run(&mut m, 500, wild);
        w.start(&wild(0.0));
        let direct: Vec<Cue> = (0..500).map(|k| w.step(&wild(k as f64 * 0.01))).collect();
        assert_eq!(cues, direct);
        assert!(m.report().is_none());
    }
}
