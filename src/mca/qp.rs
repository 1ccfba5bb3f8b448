//! The condensed quadratic programme of one MPC period and the Clarabel solver it is kept in.
//!
//! Decision variables: the pose accelerations of each control block ([`Horizon`], 6 each) and
//! two slacks, one in metres (strokes, gaps, clearance) and one in m/s (slider velocities). The
//! states are eliminated (`X_j = x̄_j + G_j U`), which leaves 6 B + 2 variables and a dense
//! Hessian. The constraints hold at the end of every block.
//!
//! Most periods the platform is far from every bound; then the unconstrained minimum (one
//! Cholesky factorisation) already satisfies every row and is the constrained minimum too (the
//! problem is convex), and the interior-point solver is not called.
//!
//! Otherwise the interior-point solver sees only the rows that matter (see [`Qp::solve`]): a
//! dozen instead of a hundred and fifty, which is what keeps a constrained period within its
//! budget.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use nalgebra::{DMatrix, DVector};

use super::model::{NU, NX};

/// One period's problem in dense form: minimise `z^T P z / 2 + q^T z` subject to `A z <= b`.
#[derive(Debug, Clone)]
pub struct Dense {
    /// Upper triangle used.
    pub p: DMatrix<f64>,
    /// Linear cost.
    pub q: DVector<f64>,
    /// Constraint rows.
    pub a: DMatrix<f64>,
    /// Their bounds.
    pub b: DVector<f64>,
}

/// Why a solve gave no usable answer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SolveFailure {
    /// The solver could not be built (bad data).
    Setup,
    /// The iteration budget ran out.
    Iterations,
    /// The wall-clock budget ran out.
    Time,
    /// Infeasible, numerical trouble or no progress.
    Numerical,
    /// The answer holds a NaN or an infinity.
    NotFinite,
    /// Constraint generation did not settle on a working set within its rounds.
    WorkingSet,
}

/// The prediction grid: N steps, the first one control period long and every later one the
/// prediction step, with the acceleration held over blocks of 1 (the first period), 1, 2, 4,
/// 8, ... steps (move blocking: the far future needs less detail, and every block costs six
/// variables).
#[derive(Debug, Clone, PartialEq)]
pub struct Horizon {
    /// The block of each step.
    pub block_of_step: Vec<usize>,
    /// The blocks.
    pub blocks: usize,
}

impl Horizon {
    /// The grid of `steps` steps.
    pub fn new(steps: usize) -> Self {
        let mut block_of_step = vec![0];
        let (mut block, mut size, mut filled) = (1, 1, 0);
        while block_of_step.len() < steps {
            block_of_step.push(block);
            filled += 1;
            if filled == size {
                block += 1;
                size *= 2;
                filled = 0;
            }
        }
        let blocks = block_of_step.last().map_or(1, |b| b + 1);
        Self {
            block_of_step,
            blocks,
        }
    }

    /// The decision variables for the accelerations.
    pub fn variables(&self) -> usize {
        NU * self.blocks
    }

    /// The states (1-based, after step j - 1) where the constraints hold: each block's end.
    pub fn points(&self) -> Vec<usize> {
        let n = self.block_of_step.len();
        (1..=n)
            .filter(|&j| j == n || self.block_of_step[j] != self.block_of_step[j - 1])
            .collect()
    }
}

/// The layout of one horizon's constraint rows.
#[derive(Debug, Clone)]
pub struct Rows {
    /// The states constrained (1-based, so that `X_j` is the state after step j - 1).
    pub points: Vec<usize>,
    /// Rows per point.
    pub per_point: usize,
    /// Rows on the accelerations alone, after the points' (two per slider and block).
    pub acceleration_rows: usize,
}

impl Rows {
    /// All rows: the points', the accelerations', then the two slacks' bounds.
    pub fn total(&self) -> usize {
        self.points.len() * self.per_point + self.acceleration_rows + 2
    }
}

/// The solver's settings and the working set it carries from one period to the next.
pub struct Qp {
    horizon: Horizon,
    rows: Rows,
    settings: DefaultSettings<f64>,
    /// Which slack column each row uses.
    slack_of_row: Vec<usize>,
    /// The rows active at the last period's answer, where this period's search starts.
    working: Vec<usize>,
    max_rounds: usize,
}

/// A solve's answer.
#[derive(Debug, Clone)]
pub struct Answer {
    /// The decision variables.
    pub z: Vec<f64>,
    /// Interior-point iterations, all rounds.
    pub iterations: u32,
    /// Interior-point solves (0: the unconstrained minimum held).
    pub rounds: u32,
}

/// How far a row may be past its bound and still count as met.
const ROW_TOLERANCE: f64 = 1e-9;
/// A row this close to its bound at the answer stays in the working set (m, m/s): an
/// interior-point answer approaches its active rows from inside, by about the square root of
/// its last barrier parameter, so the band is wider than the solver's tolerance.
const ACTIVE_TOLERANCE: f64 = 1e-3;

/// `m` in compressed columns: the rows `rows` (all columns), or the upper triangle.
fn csc(m: &DMatrix<f64>, rows: Option<&[usize]>) -> CscMatrix<f64> {
    let picked: Vec<usize> = rows.map_or_else(|| (0..m.nrows()).collect(), <[usize]>::to_vec);
    let (mut colptr, mut rowval, mut nzval) = (vec![0], Vec::new(), Vec::new());
    for c in 0..m.ncols() {
        for (r, &source) in picked.iter().enumerate() {
            let v = m[(source, c)];
            if v != 0.0 && (rows.is_some() || r <= c) {
                rowval.push(r);
                nzval.push(v);
            }
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(picked.len(), m.ncols(), colptr, rowval, nzval)
}

impl Qp {
    /// A solver for horizons on `horizon` with the constraint `rows`, whose rows use the
    /// slack column `slack_of_row[r]`, each interior-point solve within `max_iter`
    /// iterations.
    ///
    /// No time limit is given to Clarabel: its clock adds the setup of a solver to every
    /// later solve (0.11.1), so the caller measures the time itself.
    pub fn new(horizon: Horizon, rows: Rows, slack_of_row: Vec<usize>, max_iter: u32) -> Self {
        // 1e-7 on gap and feasibility: accelerations in m/s^2 and rad/s^2 need no more, and
        // each decade costs an iteration or two.
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .max_iter(max_iter)
            .tol_gap_abs(1e-7)
            .tol_gap_rel(1e-7)
            .tol_feas(1e-7)
            .build()
            .unwrap_or_else(|_| DefaultSettings::default());
        Self {
            horizon,
            rows,
            settings,
            slack_of_row,
            working: Vec::new(),
            max_rounds: 6,
        }
    }

    /// The rows of the problem.
    pub fn rows(&self) -> &Rows {
        &self.rows
    }

    /// The grid.
    pub fn horizon(&self) -> &Horizon {
        &self.horizon
    }

    /// The slack column of each row.
    pub fn slack_of_row(&self) -> &[usize] {
        &self.slack_of_row
    }

    /// Solves `problem` by constraint generation: the unconstrained minimum if it meets every
    /// row; otherwise Clarabel on the working set (last period's active rows and the ones
    /// violated), growing it by the rows its answer violates until the answer meets them
    /// all, which makes it the minimum of the whole problem. The working set is this
    /// solver's warm start: an interior-point method cannot start from the last answer,
    /// but the last period's active rows are most of this period's.
    pub fn solve(&mut self, problem: &Dense) -> Result<Answer, SolveFailure> {
        let n = self.horizon.variables();
        if let Some(z) = unconstrained(problem, n) {
            self.working.clear();
            return Ok(Answer {
                z,
                iterations: 0,
                rounds: 0,
            });
        }
        let slack_bounds = self.rows.total() - 2..self.rows.total();
        let mut set: Vec<usize> = self.working.clone();
        set.extend(slack_bounds);
        let (mut iterations, mut rounds) = (0, 0);
        let mut z = vec![0.0; n + 2];
        loop {
            let violated = violated(problem, &z, &set);
            if rounds > 0 && violated.is_empty() {
                break;
            }
            if rounds as usize >= self.max_rounds {
                return Err(SolveFailure::WorkingSet);
            }
            set.extend(violated);
            set.sort_unstable();
            set.dedup();
            let (x, it) = self.interior_point(problem, &set)?;
            z = x;
            iterations += it;
            rounds += 1;
        }
        let lhs = &problem.a * DVector::from_column_slice(&z);
        self.working = set
            .into_iter()
            .filter(|&r| r < self.rows.total() - 2 && lhs[r] >= problem.b[r] - ACTIVE_TOLERANCE)
            .collect();
        Ok(Answer {
            z,
            iterations,
            rounds,
        })
    }

    /// Clarabel on the rows `set` of `problem`.
    fn interior_point(
        &self,
        problem: &Dense,
        set: &[usize],
    ) -> Result<(Vec<f64>, u32), SolveFailure> {
        let p = csc(&problem.p, None);
        let a = csc(&problem.a, Some(set));
        let q: Vec<f64> = problem.q.iter().copied().collect();
        let b: Vec<f64> = set.iter().map(|&r| problem.b[r]).collect();
        let cones = [SupportedConeT::NonnegativeConeT(set.len())];
        let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, self.settings.clone())
            .map_err(|_| SolveFailure::Setup)?;
        solver.solve();
        let sol = &solver.solution;
        match sol.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => {}
            SolverStatus::MaxIterations => return Err(SolveFailure::Iterations),
            SolverStatus::MaxTime => return Err(SolveFailure::Time),
            _ => return Err(SolveFailure::Numerical),
        }
        if sol.x.iter().any(|v| !v.is_finite()) {
            return Err(SolveFailure::NotFinite);
        }
        Ok((sol.x.clone(), sol.iterations))
    }
}

/// The rows of `problem` outside `set` that `z` violates.
fn violated(problem: &Dense, z: &[f64], set: &[usize]) -> Vec<usize> {
    let lhs = &problem.a * DVector::from_column_slice(z);
    (0..problem.b.len())
        .filter(|r| set.binary_search(r).is_err() && lhs[*r] > problem.b[*r] + ROW_TOLERANCE)
        .collect()
}

/// The minimiser with both slacks zero when it satisfies every row of `problem`.
fn unconstrained(problem: &Dense, n: usize) -> Option<Vec<f64>> {
    let p = problem.p.view((0, 0), (n, n)).into_owned();
    let p = DMatrix::from_fn(n, n, |r, c| if r <= c { p[(r, c)] } else { p[(c, r)] });
    let u = p.cholesky()?.solve(&(-problem.q.rows(0, n)));
    let mut z = u.iter().copied().collect::<Vec<_>>();
    z.extend([0.0, 0.0]);
    let a = problem.a.columns(0, n) * &u;
    let feasible = a
        .iter()
        .zip(problem.b.iter())
        .all(|(lhs, rhs)| lhs.is_finite() && lhs <= rhs);
    feasible.then_some(z)
}

/// The horizon's states in condensed form: `X_j = xbar[j-1] + g[j-1] U`, j = 1..N.
pub struct Condensed {
    /// Free responses (25 each).
    pub xbar: Vec<DVector<f64>>,
    /// Forced responses (25 x 6N each; columns past 6j are zero).
    pub g: Vec<DMatrix<f64>>,
}

impl Condensed {
    /// The horizon from `x0`: the first step over one period (`first`), the rest over the
    /// prediction step (`later`), each a `(Phi, Gamma)` pair, the input of each step its
    /// block's.
    pub fn new(
        x0: &DVector<f64>,
        first: &(DMatrix<f64>, DMatrix<f64>),
        later: &(DMatrix<f64>, DMatrix<f64>),
        horizon: &Horizon,
    ) -> Self {
        let n = horizon.variables();
        let steps = horizon.block_of_step.len();
        let mut xbar = Vec::with_capacity(steps);
        let mut g = Vec::with_capacity(steps);
        let mut x = x0.clone();
        let mut gj = DMatrix::zeros(NX, n);
        for (i, &block) in horizon.block_of_step.iter().enumerate() {
            let (phi, gamma) = if i == 0 { first } else { later };
            x = phi * &x;
            let mut next = phi * &gj;
            let mut cols = next.view_mut((0, NU * block), (NX, NU));
            cols += gamma;
            xbar.push(x.clone());
            g.push(next.clone());
            gj = next;
        }
        Self { xbar, g }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A problem of 3 blocks (18 accelerations and 2 slacks) with 40 random rows, seeded.
    fn problem(seed: u64, tight: f64) -> (Qp, Dense) {
        let mut state = seed;
        let mut rand = move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        let horizon = Horizon::new(4);
        let n = horizon.variables();
        let rows = Rows {
            points: horizon.points(),
            per_point: 10,
            acceleration_rows: 0,
        };
        let m = rows.total();
        let slack_of_row: Vec<usize> = (0..m)
            .map(|r| {
                if r >= m - 2 {
                    n + r - (m - 2)
                } else {
                    n + r % 2
                }
            })
            .collect();
        let l = DMatrix::from_fn(n, n, |_, _| rand());
        let mut p = DMatrix::zeros(n + 2, n + 2);
        p.view_mut((0, 0), (n, n))
            .copy_from(&(&l * l.transpose() + DMatrix::identity(n, n)));
        p[(n, n)] = 2e4;
        p[(n + 1, n + 1)] = 2e4;
        let mut q = DVector::from_fn(n + 2, |_, _| 10.0 * rand());
        q[n] = 1e4;
        q[n + 1] = 1e4;
        let mut a = DMatrix::from_fn(m, n + 2, |_, _| rand());
        let mut b = DVector::from_fn(m, |_, _| tight + rand().abs());
        for (r, &col) in slack_of_row.iter().enumerate() {
            a[(r, n)] = 0.0;
            a[(r, n + 1)] = 0.0;
            a[(r, col)] = -1.0;
        }
        for r in m - 2..m {
            a.row_mut(r).fill(0.0);
            a[(r, slack_of_row[r])] = -1.0;
            b[r] = 0.0;
        }
        (
            Qp::new(horizon, rows, slack_of_row, 100),
            Dense { p, q, a, b },
        )
    }

    #[test]
    fn constraint_generation_finds_the_minimum_of_the_whole_problem() {
        let (mut warm_rounds, mut cold_rounds) = (0, 0);
        for seed in 0..20 {
            let (mut qp, d) = problem(seed, 0.1);
            let all: Vec<usize> = (0..d.b.len()).collect();
            let (full, _) = qp.interior_point(&d, &all).unwrap();
            let got = qp.solve(&d).unwrap();
            assert!(got.rounds >= 1, "seed {seed}: the bounds bind");
            // Both answers are interior-point ones to 1e-7 of the gap: the objectives agree
            // to that, the points to what the conditioning allows.
            let cost = |z: &[f64]| {
                let z = DVector::from_column_slice(z);
                let p = DMatrix::from_fn(z.len(), z.len(), |r, c| d.p[(r.min(c), r.max(c))]);
                0.5 * (z.transpose() * p * &z)[0] + d.q.dot(&z)
            };
            let (a, b) = (cost(&got.z), cost(&full));
            assert!(
                (a - b).abs() <= 1e-6 * b.abs().max(1.0),
                "seed {seed}: {a} vs {b}"
            );
            for (x, y) in got.z.iter().zip(&full) {
                assert!((x - y).abs() < 1e-3, "seed {seed}: {x} vs {y}");
            }
            let lhs = &d.a * DVector::from_column_slice(&got.z);
            assert!(lhs
                .iter()
                .zip(d.b.iter())
                .all(|(l, b)| *l <= b + ROW_TOLERANCE));
            // Warm: the same problem again starts from the rows active last time, so it
            // takes no more rounds than the cold start did.
            let again = qp.solve(&d).unwrap();
            assert!(
                again.rounds <= got.rounds,
                "seed {seed}: {} then {}",
                got.rounds,
                again.rounds
            );
            warm_rounds += again.rounds;
            cold_rounds += got.rounds;
        }
        assert!(
            warm_rounds < cold_rounds,
            "warm {warm_rounds}, cold {cold_rounds}"
        );
    }

    #[test]
    fn an_unconstrained_minimum_that_meets_every_row_is_the_answer() {
        let (mut qp, d) = problem(7, 1e6);
        let got = qp.solve(&d).unwrap();
        assert_eq!(got.rounds, 0);
        let all: Vec<usize> = (0..d.b.len()).collect();
        let (full, _) = qp.interior_point(&d, &all).unwrap();
        for (x, y) in got.z.iter().zip(&full) {
            assert!((x - y).abs() < 1e-5, "{x} vs {y}");
        }
    }
}
