//! Model-predictive cueing: each period, the pose accelerations over the horizon that
//! minimise the perceived error and the return-to-home terms inside the SP-120's workspace
//! ([`super::model`], [`super::qp`]); the first period's motion is sent, and the rest solved
//! again next period.

use std::sync::Arc;
use std::time::Instant;

use nalgebra::{DMatrix, DVector, Matrix6, Vector6};

use super::model::{Continuous, Present, NU, NX};
use super::qp::{Condensed, Dense, Horizon, Qp, Rows, SolveFailure};
use super::{Deadline, Margins, McaContext, MpcReport};
use crate::cueing::perception::VestibularSettings;
use crate::cueing::washout::flu;
use crate::cueing::{AircraftState, Cue, MpcSettings, Washout};
use crate::kinematics::interference::link_clearance;
use crate::kinematics::{inverse_unchecked, InverseJacobian, InverseSolution};
use crate::platform::{Platform, AXES};
use crate::pose::Pose;
use crate::settings::InvalidSetting;

/// Below this much more than the required clearance, the clearance's gradient is taken into
/// the problem (m): a horizon of a second moves a link by less.
const CLEARANCE_ACTIVE_M: f64 = 0.1;
/// The pose step of the clearance's central differences (m, rad).
const CLEARANCE_STEP: f64 = 1e-4;

/// The MPC and the classical washout it falls back to.
pub struct Mpc {
    platform: Arc<Platform>,
    settings: MpcSettings,
    vestibular: VestibularSettings,
    margins: Margins,
    deadline: Deadline,
    period_s: f64,
    washout: Washout,
    x: DVector<f64>,
    /// The pose accelerations applied last period.
    last_u: [f64; 6],
    qp: Qp,
    report: MpcReport,
    solve_times_s: Vec<f64>,
}

/// What the kinematics say about the present pose.
struct Workspace {
    /// Slider positions (m).
    q0: Vector6<f64>,
    /// d q / d s, the pose offset's coordinates (m per m, m per rad).
    jp: Matrix6<f64>,
    /// The link clearance (m) and its gradient in s (zero when far).
    clearance: (f64, Vector6<f64>),
    /// The sliders' accelerations at the present rates with no pose acceleration, `J' s'`
    /// (m/s^2).
    velocity_product: Vector6<f64>,
}

/// The time step of `J'`'s forward difference along the present rates (s).
const RATE_STEP_S: f64 = 1e-3;

impl Mpc {
    /// An MPC of `cueing.mpc` on the context's platform and period, planning inside its
    /// margins.
    pub fn new(ctx: &McaContext<'_>) -> Result<Self, InvalidSetting> {
        let washout = Washout::new(ctx.cueing, ctx.period_s)?;
        let settings = ctx.cueing.mpc.clone();
        let platform = Arc::new(ctx.platform.clone());
        let pairs = platform.gap_pairs.len();
        let horizon = Horizon::new(settings.horizon_steps);
        let rows = Rows {
            points: horizon.points(),
            per_point: 4 * AXES + pairs + 1,
            acceleration_rows: 2 * AXES * (horizon.blocks + 1),
        };
        let n = horizon.variables();
        let point_rows = rows.points.len() * rows.per_point;
        let bounds = point_rows + rows.acceleration_rows;
        // The first slack covers positions (m), the second the rates (m/s, m/s^2).
        let slack_of_row = (0..rows.total())
            .map(|r| {
                if r >= bounds {
                    n + (r - bounds)
                } else if r >= point_rows || (2 * AXES..4 * AXES).contains(&(r % rows.per_point)) {
                    n + 1
                } else {
                    n
                }
            })
            .collect();
        let qp = Qp::new(horizon, rows, slack_of_row, settings.max_iterations);
        Ok(Self {
            platform,
            settings,
            vestibular: ctx.perception.clone(),
            margins: ctx.margins,
            deadline: ctx.deadline,
            period_s: ctx.period_s,
            washout,
            x: DVector::zeros(NX),
            last_u: [0.0; 6],
            qp,
            report: MpcReport::default(),
            solve_times_s: Vec::new(),
        })
    }

    /// Starts at rest in the classical washout's starting tilt, with the perceived error's
    /// states settled on `first` held for ever.
    pub fn start(&mut self, first: &AircraftState) {
        self.washout.start(first);
        let tilt = self.washout.tilt_rad();
        let s = [0.0, 0.0, 0.0, tilt[0], tilt[1], 0.0];
        let model = Continuous::new(&self.present(first, &s), &self.vestibular);
        self.x = model.settled_state(&s);
    }

    /// What the MPC did so far.
    pub fn report(&self) -> MpcReport {
        let mut r = self.report.clone();
        let mut t = self.solve_times_s.clone();
        t.sort_by(f64::total_cmp);
        let at = |q: f64| {
            t.get(((t.len() as f64 - 1.0) * q).round() as usize)
                .copied()
        };
        r.solve_time_median_s = at(0.5);
        r.solve_time_p99_s = at(0.99);
        r.solve_time_max_s = t.last().copied();
        r
    }

    fn offset(&self) -> [f64; 6] {
        std::array::from_fn(|i| self.x[i])
    }

    fn present(&self, a: &AircraftState, s: &[f64; 6]) -> Present {
        Present {
            home_angles: self.platform.cockpit.home.angles.to_array(),
            offset_angles: [s[3], s[4], s[5]],
            g_up_base: -self.platform.gravity_base,
            aircraft_specific_force: flu(a.specific_force_frd_m_s2),
            aircraft_omega: flu(a.omega_frd_rad_s),
        }
    }

    /// One period: the cue for `a`.
    pub fn step(&mut self, a: &AircraftState) -> Cue {
        let fallback = self.washout.step(a);
        let s = self.offset();
        let model = Continuous::new(&self.present(a, &s), &self.vestibular);
        let first = model.discretise(self.period_s);
        let started = Instant::now();
        let solved = self.solve(&model, &first, &s);
        let elapsed = started.elapsed().as_secs_f64();
        self.report.solves += 1;
        self.solve_times_s.push(elapsed);
        let late = elapsed > self.settings.time_budget_s;
        if late {
            self.report.over_budget += 1;
        }
        let u = match solved {
            Ok((u, slack)) if !(late && self.deadline == Deadline::Enforced) => {
                if slack > 1e-6 {
                    self.report.slack_used += 1;
                }
                u
            }
            other => {
                self.report.count_fallback(match other {
                    Err(f) => f,
                    Ok(_) => SolveFailure::Time,
                });
                let target = self.admissible_part(&fallback.pose_offset);
                self.pull_towards(&target)
            }
        };
        self.last_u = u;
        let u = DVector::from_column_slice(&u);
        let felt = &model.platform_x * &self.x + &model.platform_u * &u;
        self.x = &first.0 * &self.x + &first.1 * &u;
        Cue {
            t_s: a.t_s,
            pose_offset: self.offset(),
            tilt_rad: [0.0; 2],
            demanded_specific_force_flu_m_s2: [felt[0], felt[1], felt[2]],
            demanded_omega_flu_rad_s: [felt[3], felt[4], felt[5]],
        }
    }

    /// The largest part `l offset` (l in [0, 1], to 1e-3) inside the margins, as the live
    /// limiter finds it: the washout knows only its per-axis excursions. Home itself if no
    /// part is (home is checked when a feed starts).
    fn admissible_part(&self, offset: &[f64; 6]) -> [f64; 6] {
        let at = |l: f64| offset.map(|v| v * l);
        at(crate::kinematics::largest_scale(
            |l| self.margins.admit(&self.platform, &at(l)),
            1e-3,
        ))
    }

    /// The fallback's accelerations: critically damped towards `target`.
    fn pull_towards(&self, target: &[f64; 6]) -> [f64; 6] {
        let w = self.settings.fallback_rad_s;
        std::array::from_fn(|i| w * w * (target[i] - self.x[i]) - 2.0 * w * self.x[6 + i])
    }

    /// The first period's accelerations and the largest slack, or why there are none.
    fn solve(
        &mut self,
        model: &Continuous,
        first: &(DMatrix<f64>, DMatrix<f64>),
        s: &[f64; 6],
    ) -> Result<([f64; 6], f64), SolveFailure> {
        let ws = self.workspace(s).ok_or(SolveFailure::Setup)?;
        let later = model.discretise(self.settings.step_s);
        let horizon = Condensed::new(&self.x, first, &later, self.qp.horizon());
        let mut problem = self.cost(model, &horizon);
        self.constraints(&horizon, &ws, s, &mut problem);
        let answer = self.qp.solve(&problem)?;
        self.report.iterations += u64::from(answer.iterations);
        self.report.interior_point_solves += u64::from(answer.rounds);
        if answer.rounds == 0 {
            self.report.unconstrained += 1;
        }
        let n = self.qp.horizon().variables();
        let u = std::array::from_fn(|i| answer.z[i]);
        Ok((u, answer.z[n].max(answer.z[n + 1])))
    }

    /// The slider positions, the pose Jacobian and the clearance at the offset `s`.
    fn workspace(&self, s: &[f64; 6]) -> Option<Workspace> {
        let pose = |d: &[f64; 6]| {
            let home = self.platform.cockpit.home.to_array();
            Pose::from_array(std::array::from_fn(|i| home[i] + d[i]))
        };
        let jacobian = |d: &[f64; 6]| -> Option<(InverseSolution, Matrix6<f64>)> {
            let ik = inverse_unchecked(&self.platform, &pose(d)).ok()?;
            let jinv = InverseJacobian::new(&self.platform, &ik).ok()?.matrix;
            let mut map = Matrix6::identity();
            map.view_mut((3, 3), (3, 3))
                .copy_from(&ik.pose.angles.rate_to_omega());
            Some((ik, jinv * map))
        };
        let (ik, jp) = jacobian(s)?;
        let rates = Vector6::from_fn(|i, _| self.x[6 + i]);
        let ahead: [f64; 6] = std::array::from_fn(|i| s[i] + RATE_STEP_S * rates[i]);
        let (_, jp_ahead) = jacobian(&ahead)?;
        let velocity_product = (jp_ahead - jp) * rates / RATE_STEP_S;
        let distance = |ik: &InverseSolution| link_clearance(&self.platform, ik).distance_m;
        let d0 = distance(&ik);
        let mut gradient = Vector6::zeros();
        if d0 < self.margins.min_link_clearance_m + CLEARANCE_ACTIVE_M {
            for k in 0..6 {
                let (mut p, mut n) = (*s, *s);
                p[k] += CLEARANCE_STEP;
                n[k] -= CLEARANCE_STEP;
                let dp = distance(&inverse_unchecked(&self.platform, &pose(&p)).ok()?);
                let dn = distance(&inverse_unchecked(&self.platform, &pose(&n)).ok()?);
                gradient[k] = (dp - dn) / (2.0 * CLEARANCE_STEP);
            }
        }
        Some(Workspace {
            q0: ik.sliders_m,
            jp,
            clearance: (d0, gradient),
            velocity_product,
        })
    }

    /// The cost: the perceived error and the return-to-home terms of every step, weighted by
    /// the step's length, and the slacks'.
    fn cost(&self, model: &Continuous, h: &Condensed) -> Dense {
        let st = &self.settings;
        let grid = self.qp.horizon();
        let n = grid.variables();
        let nz = n + 2;
        let weights = DMatrix::from_diagonal(&DVector::from_row_slice(&st.perceived_weight));
        let mut q_state = model.c.transpose() * weights * &model.c;
        for i in 0..6 {
            q_state[(i, i)] += st.position_weight[i];
            q_state[(6 + i, 6 + i)] += st.velocity_weight[i];
        }
        let mut p = DMatrix::zeros(nz, nz);
        let mut q = DVector::zeros(nz);
        for (j, &block) in grid.block_of_step.iter().enumerate() {
            let w = if j == 0 { self.period_s } else { st.step_s };
            let used = NU * (block + 1);
            let g = h.g[j].view((0, 0), (NX, used));
            let qg = &q_state * g;
            let mut pv = p.view_mut((0, 0), (used, used));
            pv += g.transpose() * &qg * (2.0 * w);
            let mut qv = q.rows_mut(0, used);
            qv += g.transpose() * (&q_state * &h.xbar[j]) * (2.0 * w);
            for i in 0..NU {
                p[(NU * block + i, NU * block + i)] += 2.0 * w * st.acceleration_weight[i];
            }
        }
        for k in [n, n + 1] {
            p[(k, k)] = 2.0 * st.slack_weight;
            q[k] = st.slack_weight;
        }
        let m = self.qp.rows().total();
        Dense {
            p,
            q,
            a: DMatrix::zeros(m, nz),
            b: DVector::zeros(m),
        }
    }

    /// The rows `A z <= b` of every step: slider strokes (both ends), velocities (both
    /// signs), gaps, the clearance, then the slacks' `-e <= 0`.
    fn constraints(&self, h: &Condensed, ws: &Workspace, s: &[f64; 6], out: &mut Dense) {
        let rows = self.qp.rows();
        let n = self.qp.horizon().variables();
        let s0 = Vector6::from_column_slice(s);
        let m = &self.margins;
        let share = self.settings.slider_velocity_share;
        for (point, &state) in rows.points.iter().enumerate() {
            let j = state - 1;
            let r0 = point * rows.per_point;
            let pos_u = ws.jp * h.g[j].rows(0, 6);
            let vel_u = ws.jp * h.g[j].rows(6, 6);
            let pos_x = ws.jp * (h.xbar[j].rows(0, 6) - s0);
            let vel_x = ws.jp * h.xbar[j].rows(6, 6);
            for i in 0..AXES {
                let sl = &self.platform.sliders[i];
                let vmax = share * sl.velocity_rating_m_s;
                let rowsets = [
                    (
                        i,
                        1.0,
                        &pos_u,
                        sl.stroke_m[1] - m.stroke_margin_m - ws.q0[i] - pos_x[i],
                    ),
                    (
                        AXES + i,
                        -1.0,
                        &pos_u,
                        -(sl.stroke_m[0] + m.stroke_margin_m) + ws.q0[i] + pos_x[i],
                    ),
                    (2 * AXES + i, 1.0, &vel_u, vmax - vel_x[i]),
                    (3 * AXES + i, -1.0, &vel_u, vmax + vel_x[i]),
                ];
                for (row, sign, coeff, bound) in rowsets {
                    for c in 0..n {
                        out.a[(r0 + row, c)] = sign * coeff[(i, c)];
                    }
                    out.b[r0 + row] = bound;
                }
            }
            for (k, &(lo, hi)) in self.platform.gap_pairs.iter().enumerate() {
                let row = r0 + 4 * AXES + k;
                for c in 0..n {
                    out.a[(row, c)] = pos_u[(lo, c)] - pos_u[(hi, c)];
                }
                out.b[row] = ws.q0[hi]
                    - ws.q0[lo]
                    - (self.platform.min_slider_gap_m + m.gap_margin_m)
                    - (pos_x[lo] - pos_x[hi]);
            }
            let row = r0 + rows.per_point - 1;
            let (d0, grad) = ws.clearance;
            let gs = grad.transpose() * h.g[j].rows(0, 6);
            for c in 0..n {
                out.a[(row, c)] = -gs[c];
            }
            out.b[row] =
                d0 - m.min_link_clearance_m + (grad.transpose() * (h.xbar[j].rows(0, 6) - s0))[0];
        }
        // Each block's slider accelerations, J u + J' s' (the second term known only now, so
        // the first block's alone).
        let limit = self.settings.slider_acceleration_share * m.max_slider_acceleration_m_s2;
        let first = rows.points.len() * rows.per_point;
        for block in 0..self.qp.horizon().blocks {
            let r0 = first + 2 * AXES * block;
            let now = if block == 0 {
                ws.velocity_product
            } else {
                Vector6::zeros()
            };
            for i in 0..AXES {
                for c in 0..NU {
                    out.a[(r0 + i, NU * block + c)] = ws.jp[(i, c)];
                    out.a[(r0 + AXES + i, NU * block + c)] = -ws.jp[(i, c)];
                }
                out.b[r0 + i] = limit - now[i];
                out.b[r0 + AXES + i] = limit + now[i];
            }
        }
        // The first block's change from the acceleration applied last period.
        let r0 = first + 2 * AXES * self.qp.horizon().blocks;
        let step = self.settings.slider_jerk_m_s3 * self.period_s;
        let last = ws.jp * Vector6::from_column_slice(&self.last_u);
        for i in 0..AXES {
            for c in 0..NU {
                out.a[(r0 + i, c)] = ws.jp[(i, c)];
                out.a[(r0 + AXES + i, c)] = -ws.jp[(i, c)];
            }
            out.b[r0 + i] = last[i] + step;
            out.b[r0 + AXES + i] = step - last[i];
        }
        for (r, &col) in self.qp.slack_of_row().iter().enumerate() {
            out.a[(r, col)] = -1.0;
        }
    }
}
