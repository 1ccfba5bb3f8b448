//! The linear model the MPC predicts with, linearised each period about the current pose.
//!
//! State `X` (25): the pose offset about home `s` (x, y, z in the base frame, m; roll, pitch,
//! yaw, rad), its rate `s'`, two states per head axis of the otolith and two of the canal, and a
//! constant 1 that carries the affine terms. Input `u` (6): `s''`.
//!
//! The vestibular states are those of the *difference* between platform and aircraft: the
//! model is linear, so what the pilot perceives wrongly is the model run on the difference of
//! the inputs, and its output is the perceived error itself. The aircraft's input is held
//! constant over the horizon (the documented reference of `[cueing.mpc]`).
//!
//! Platform inputs, linearised about the current angles `Θ0`:
//! - specific force at G, cockpit frame: `f = R0^T a + R(Θ)^T g_up`, the second term to first
//!   order in `Θ - Θ0`;
//! - angular velocity, cockpit frame: `ω = R0^T M(Θ0) Θ'` (Eq. 20).
//!
//! The canal's short time constant (5 ms, a pole at 200 rad/s) is left out of the prediction:
//! over steps of 0.1 s its response has settled within the step, and it would only stiffen
//! the model. The evaluation ([`crate::cueing::perception`]) runs the full model.

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

use crate::cueing::perception::VestibularSettings;
use crate::pose::EulerAngles;

/// Entries of the state.
pub const NX: usize = 25;
/// Entries of the input.
pub const NU: usize = 6;
/// Where the otolith's states start (two per axis).
const OTOLITH: usize = 12;
/// Where the canal's start (two per axis).
const CANAL: usize = 18;
/// The constant 1.
pub const ONE: usize = 24;

/// What the linearisation needs of the present.
#[derive(Debug, Clone, Copy)]
pub struct Present {
    /// The home pose's angles (rad).
    pub home_angles: [f64; 3],
    /// The current pose offset's angles (rad).
    pub offset_angles: [f64; 3],
    /// Gravity's reaction, base frame (m/s^2): `-g`, (0, 0, 9.81) on a level base.
    pub g_up_base: Vector3<f64>,
    /// The aircraft's specific force, FLU (m/s^2), held over the horizon.
    pub aircraft_specific_force: [f64; 3],
    /// The aircraft's rotation rate, FLU (rad/s), held over the horizon.
    pub aircraft_omega: [f64; 3],
}

/// The continuous model `X' = A X + B u` and its output `y = C X`, the perceived error per
/// channel fx, fy, fz, p, q, r; also the platform's own specific force and rate, `P X + D u`.
#[derive(Debug, Clone)]
pub struct Continuous {
    /// 25 x 25.
    pub a: DMatrix<f64>,
    /// 25 x 6.
    pub b: DMatrix<f64>,
    /// 6 x 25.
    pub c: DMatrix<f64>,
    /// The platform's specific force and rate: 6 x 25 ...
    pub platform_x: DMatrix<f64>,
    /// ... and 6 x 6.
    pub platform_u: DMatrix<f64>,
}

/// The gravity part of the specific force, `R(Θ)^T g_up`, and its derivative in `Θ`.
fn gravity_specific_force(angles: [f64; 3], g_up: &Vector3<f64>) -> (Vector3<f64>, Matrix3<f64>) {
    let f = |a: [f64; 3]| EulerAngles::from_array(a).rotation().transpose() * g_up;
    let f0 = f(angles);
    let h = 1e-6;
    let mut d = Matrix3::zeros();
    for j in 0..3 {
        let (mut p, mut m) = (angles, angles);
        p[j] += h;
        m[j] -= h;
        d.set_column(j, &((f(p) - f(m)) / (2.0 * h)));
    }
    (f0, d)
}

impl Continuous {
    /// The model about `present` with the vestibular constants of `v`.
    pub fn new(present: &Present, v: &VestibularSettings) -> Self {
        let theta0: [f64; 3] =
            std::array::from_fn(|i| present.home_angles[i] + present.offset_angles[i]);
        let e0 = EulerAngles::from_array(theta0);
        let r0t = e0.rotation().transpose();
        let w_map = r0t * e0.rate_to_omega();
        let (f0, dfg) = gravity_specific_force(theta0, &present.g_up_base);
        let mut a = DMatrix::zeros(NX, NX);
        let mut b = DMatrix::zeros(NX, NU);
        let mut platform_x = DMatrix::zeros(6, NX);
        let mut platform_u = DMatrix::zeros(6, NU);
        for i in 0..6 {
            a[(i, 6 + i)] = 1.0;
            b[(6 + i, i)] = 1.0;
        }
        // f = R0^T u_a + f0 + dfg (s_rot - s_rot0): the platform's specific force.
        for i in 0..3 {
            let mut constant = f0[i];
            for j in 0..3 {
                platform_u[(i, j)] = r0t[(i, j)];
                platform_x[(i, 3 + j)] = dfg[(i, j)];
                constant -= dfg[(i, j)] * present.offset_angles[j];
                platform_x[(3 + i, 9 + j)] = w_map[(i, j)];
            }
            platform_x[(i, ONE)] = constant;
        }
        let mut c = DMatrix::zeros(6, NX);
        let oto = (
            v.otolith_tau_l_s * v.otolith_tau_s_s,
            v.otolith_tau_l_s + v.otolith_tau_s_s,
        );
        let can = (
            v.canal_tau_l_s * v.canal_tau_a_s,
            v.canal_tau_l_s + v.canal_tau_a_s,
        );
        let organs = [
            (OTOLITH, oto, present.aircraft_specific_force),
            (CANAL, can, present.aircraft_omega),
        ];
        for (k, (first, (den2, den1), held)) in organs.into_iter().enumerate() {
            for (i, held) in held.into_iter().enumerate() {
                let (x1, x2) = (first + 2 * i, first + 2 * i + 1);
                let row = 3 * k + i;
                // x1' = x2, x2' = (e - x1 - den1 x2) / den2, e = platform - aircraft.
                a[(x1, x2)] = 1.0;
                a[(x2, x1)] = -1.0 / den2;
                a[(x2, x2)] = -den1 / den2;
                for j in 0..NX {
                    a[(x2, j)] += platform_x[(row, j)] / den2;
                }
                a[(x2, ONE)] -= held / den2;
                for j in 0..NU {
                    b[(x2, j)] += platform_u[(row, j)] / den2;
                }
                if k == 0 {
                    // K (tau_a s + 1) / den: y = K (x1 + tau_a x2).
                    c[(row, x1)] = v.otolith_gain;
                    c[(row, x2)] = v.otolith_gain * v.otolith_tau_a_s;
                } else {
                    // tau_L tau_a s^2 / den = 1 - (den1 s + 1) / den: y = e - x1 - den1 x2.
                    for j in 0..NX {
                        c[(row, j)] = platform_x[(row, j)];
                    }
                    c[(row, ONE)] -= held;
                    c[(row, x1)] -= 1.0;
                    c[(row, x2)] -= den1;
                }
            }
        }
        Self {
            a,
            b,
            c,
            platform_x,
            platform_u,
        }
    }

    /// Exact discretisation over `h` with `u` held (zero-order hold): `X+ = Phi X + Gamma u`.
    pub fn discretise(&self, h: f64) -> (DMatrix<f64>, DMatrix<f64>) {
        let n = NX + NU;
        let mut m = DMatrix::zeros(n, n);
        m.view_mut((0, 0), (NX, NX)).copy_from(&(&self.a * h));
        m.view_mut((0, NX), (NX, NU)).copy_from(&(&self.b * h));
        let e = m.exp();
        (
            e.view((0, 0), (NX, NX)).into_owned(),
            e.view((0, NX), (NX, NU)).into_owned(),
        )
    }

    /// The vestibular states in the steady state of the present input held for ever with
    /// the platform at rest at the offset `s`: each second-order state `x1` equals its input.
    pub fn settled_state(&self, s: &[f64; 6]) -> DVector<f64> {
        let mut x = DVector::zeros(NX);
        for i in 0..6 {
            x[i] = s[i];
        }
        x[ONE] = 1.0;
        // At rest x2 = 0, and x1 = e (the DC gain of 1/den is 1), e read off the x2 row of A.
        for first in (0..3).flat_map(|i| [OTOLITH + 2 * i, CANAL + 2 * i]) {
            let x2 = first + 1;
            let den2 = -1.0 / self.a[(x2, first)];
            let e: f64 = (0..NX)
                .filter(|&j| j != first && j != x2)
                .map(|j| self.a[(x2, j)] * x[j])
                .sum();
            x[first] = e * den2;
        }
        x
    }
}
