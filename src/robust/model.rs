//! The uncertain slider model (Eq. 33-35) and a general continuous-time state-space system
//! (Eq. 34b).
//!
//! With state `x1 = x`, `x2 = xdot`, inputs `[w1, w2, y_r]` and outputs `[z1, z2, y]`, the packed
//! matrix of Eq. 34a is
//!
//! ```text
//!         x1                x2                   w1         w2       y_r
//! x1dot [ 0                 1                    0          0        0               ]
//! x2dot [ -k/m_bar          -b/m_bar             -1/m_bar   -1/m_bar k/m_bar         ]
//! z1    [ -Dm k/m_bar       -Dm b/m_bar          -Dm/m_bar  -Dm/m_bar Dm k/m_bar      ]
//! z2    [ 0                 Dc                   0          0        0               ]
//! y     [ 1                 0                    0          0        0               ]
//! ```
//!
//! with `k = K_c K_a` \[N/m\], `b = c_bar + K_c K_n` \[kg/s\], `Dm = Delta_m`, `Dc = Delta_c`. Closing
//! `w1 = delta_m z1`, `w2 = delta_c z2` gives `(m_bar + Dm delta_m) xddot + (b + Dc delta_c) xdot
//! + k x = k y_r`, i.e. Eq. 32 with the interval parameters of Eq. 33.

use nalgebra::{Complex, DMatrix, SMatrix, Schur};
use serde::Serialize;

use super::params::RobustParams;
use super::{check_finite, check_positive, Result, RobustError};

/// Complex double, the scalar of frequency responses.
pub type C64 = Complex<f64>;

/// A continuous-time system `xdot = A x + B u`, `y = C x + D u`, i.e. `G(s) = D + C (sI - A)^-1 B`
/// (Eq. 34b with `M11 = A`, `M12 = B`, `M21 = C`, `M22 = D`).
#[derive(Debug, Clone, PartialEq)]
pub struct StateSpace {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    c: DMatrix<f64>,
    d: DMatrix<f64>,
}

impl StateSpace {
    /// Builds a system, checking that the shapes fit and every entry is finite.
    pub fn new(a: DMatrix<f64>, b: DMatrix<f64>, c: DMatrix<f64>, d: DMatrix<f64>) -> Result<Self> {
        let n = a.nrows();
        if a.ncols() != n {
            return Err(RobustError::Dimension(format!(
                "A must be square, is {}x{}",
                n,
                a.ncols()
            )));
        }
        if b.nrows() != n || c.ncols() != n {
            return Err(RobustError::Dimension(format!(
                "B has {} rows and C {} columns, A is {n}x{n}",
                b.nrows(),
                c.ncols()
            )));
        }
        if d.nrows() != c.nrows() || d.ncols() != b.ncols() {
            return Err(RobustError::Dimension(format!(
                "D is {}x{}, expected {}x{}",
                d.nrows(),
                d.ncols(),
                c.nrows(),
                b.ncols()
            )));
        }
        for (name, m) in [("A", &a), ("B", &b), ("C", &c), ("D", &d)] {
            if let Some(v) = m.iter().find(|v| !v.is_finite()) {
                return Err(RobustError::NonFinite {
                    field: name,
                    value: *v,
                });
            }
        }
        Ok(Self { a, b, c, d })
    }

    /// State matrix `A`.
    pub fn a(&self) -> &DMatrix<f64> {
        &self.a
    }
    /// Input matrix `B`.
    pub fn b(&self) -> &DMatrix<f64> {
        &self.b
    }
    /// Output matrix `C`.
    pub fn c(&self) -> &DMatrix<f64> {
        &self.c
    }
    /// Feedthrough matrix `D`, also `G(j infinity)`.
    pub fn d(&self) -> &DMatrix<f64> {
        &self.d
    }
    /// Number of states.
    pub fn states(&self) -> usize {
        self.a.nrows()
    }
    /// Number of inputs.
    pub fn inputs(&self) -> usize {
        self.b.ncols()
    }
    /// Number of outputs.
    pub fn outputs(&self) -> usize {
        self.c.nrows()
    }

    /// `G(j omega)` for `omega` in rad/s. Errors if a pole sits at `j omega`.
    pub fn response(&self, omega_rad_s: f64) -> Result<DMatrix<C64>> {
        check_finite("omega_rad_s", omega_rad_s)?;
        let n = self.states();
        let d = self.d.map(|v| C64::new(v, 0.0));
        if n == 0 {
            return Ok(d);
        }
        let jw_minus_a = DMatrix::from_fn(n, n, |i, k| {
            let diag = if i == k { omega_rad_s } else { 0.0 };
            C64::new(-self.a[(i, k)], diag)
        });
        let b = self.b.map(|v| C64::new(v, 0.0));
        let x = jw_minus_a
            .lu()
            .solve(&b)
            .ok_or(RobustError::Singular { omega_rad_s })?;
        if x.iter().any(|v| !v.re.is_finite() || !v.im.is_finite()) {
            return Err(RobustError::Singular { omega_rad_s });
        }
        Ok(d + self.c.map(|v| C64::new(v, 0.0)) * x)
    }

    /// `G(j infinity) = D` as a complex matrix.
    pub fn response_at_infinity(&self) -> DMatrix<C64> {
        self.d.map(|v| C64::new(v, 0.0))
    }

    /// Eigenvalues of `A` (the poles, if the realisation is minimal).
    pub fn poles(&self) -> Result<Vec<C64>> {
        if self.states() == 0 {
            return Ok(Vec::new());
        }
        let schur = Schur::try_new(self.a.clone(), f64::EPSILON, 10_000)
            .ok_or(RobustError::NoConvergence("Schur decomposition of A"))?;
        Ok(schur.complex_eigenvalues().iter().copied().collect())
    }

    /// Errors with [`RobustError::Unstable`] unless every eigenvalue of `A` has negative real part.
    pub fn check_stable(&self) -> Result<()> {
        for p in self.poles()? {
            if p.re >= 0.0 {
                return Err(RobustError::Unstable { re: p.re, im: p.im });
            }
        }
        Ok(())
    }

    /// The subsystem from the listed inputs to the listed outputs (same states).
    pub fn select(&self, outputs: &[usize], inputs: &[usize]) -> Result<Self> {
        if outputs.is_empty() || inputs.is_empty() {
            return Err(RobustError::Dimension("empty channel selection".into()));
        }
        if let Some(&i) = outputs.iter().find(|&&i| i >= self.outputs()) {
            return Err(RobustError::Dimension(format!(
                "output index {i} >= {}",
                self.outputs()
            )));
        }
        if let Some(&i) = inputs.iter().find(|&&i| i >= self.inputs()) {
            return Err(RobustError::Dimension(format!(
                "input index {i} >= {}",
                self.inputs()
            )));
        }
        let b = self.b.select_columns(inputs);
        let c = self.c.select_rows(outputs);
        let d = self.d.select_rows(outputs).select_columns(inputs);
        Self::new(self.a.clone(), b, c, d)
    }
}

/// Sub-blocks of `G1` (inputs `[w1, w2, y_r]`, outputs `[z1, z2, y]`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Channel {
    /// The whole 3x3 `G1` of Eq. 34b.
    Full,
    /// The uncertainty channel `w -> z` (2x2), on which `Delta = diag(delta_m, delta_c)` acts.
    Uncertainty,
    /// The nominal tracking loop `y_r -> y` (1x1).
    Tracking,
    /// `[w1, y_r] -> [z1, y]` (2x2): the mass channel with the tracking loop, damping channel
    /// removed. Its peak gain sampled on [`super::FrequencyGrid::paper_table1`] reproduces the
    /// `||G1||_inf` row of Table 1 to all printed digits (see the crate's `robust` tests).
    MassTracking,
}

impl Channel {
    /// Output and input indices of the channel within `G1`.
    pub fn indices(self) -> (&'static [usize], &'static [usize]) {
        match self {
            Channel::Full => (&[0, 1, 2], &[0, 1, 2]),
            Channel::Uncertainty => (&[0, 1], &[0, 1]),
            Channel::Tracking => (&[2], &[2]),
            Channel::MassTracking => (&[0, 2], &[0, 2]),
        }
    }
}

/// The slider loop of Fig. 8 for one gain, with the LFT data of Eq. 33-34a.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SliderModel {
    /// Proportional gain `K_a` \[V/m\].
    pub ka_v_per_m: f64,
    /// Nominal mass `m_bar` \[kg\].
    pub m_bar_kg: f64,
    /// Mass half-range `Delta_m` \[kg\].
    pub delta_m_kg: f64,
    /// Nominal damping `c_bar` \[kg/s\].
    pub c_bar_kg_per_s: f64,
    /// Damping half-range `Delta_c` \[kg/s\].
    pub delta_c_kg_per_s: f64,
    /// Loop stiffness `k = K_c K_a` \[N/m\].
    pub stiffness_n_per_m: f64,
    /// Total nominal damping `b = c_bar + K_c K_n` \[kg/s\].
    pub damping_kg_per_s: f64,
}

impl SliderModel {
    /// Builds the model of Eq. 34a for gain `ka_v_per_m`, validating the plant parameters.
    pub fn new(params: &RobustParams, ka_v_per_m: f64) -> Result<Self> {
        params.validate_plant()?;
        check_positive("ka_v_per_m", ka_v_per_m)?;
        Ok(Self {
            ka_v_per_m,
            m_bar_kg: params.m_bar_kg(),
            delta_m_kg: params.delta_m_kg(),
            c_bar_kg_per_s: params.c_bar_kg_per_s(),
            delta_c_kg_per_s: params.delta_c_kg_per_s(),
            stiffness_n_per_m: params.k_c_n_per_v * ka_v_per_m,
            damping_kg_per_s: params.c_bar_kg_per_s() + params.k_c_n_per_v * params.k_n_v_s_per_m,
        })
    }

    /// The packed 5x5 matrix `M` of Eq. 34a (rows `x1dot, x2dot, z1, z2, y`; columns
    /// `x1, x2, w1, w2, y_r`).
    pub fn packed_matrix(&self) -> SMatrix<f64, 5, 5> {
        let m = self.m_bar_kg;
        let k = self.stiffness_n_per_m / m;
        let b = self.damping_kg_per_s / m;
        let dm = self.delta_m_kg;
        let dc = self.delta_c_kg_per_s;
        #[rustfmt::skip]
        let packed = SMatrix::<f64, 5, 5>::from_row_slice(&[
            0.0,     1.0,     0.0,      0.0,      0.0,
            -k,      -b,      -1.0 / m, -1.0 / m, k,
            -dm * k, -dm * b, -dm / m,  -dm / m,  dm * k,
            0.0,     dc,      0.0,      0.0,      0.0,
            1.0,     0.0,     0.0,      0.0,      0.0,
        ]);
        packed
    }

    /// `G1(s)` of Eq. 34b as a state-space system (2 states, 3 inputs, 3 outputs).
    pub fn g1(&self) -> Result<StateSpace> {
        let p = self.packed_matrix();
        let block = |r0: usize, c0: usize, nr: usize, nc: usize| {
            DMatrix::from_fn(nr, nc, |i, k| p[(r0 + i, c0 + k)])
        };
        StateSpace::new(
            block(0, 0, 2, 2),
            block(0, 2, 2, 3),
            block(2, 0, 3, 2),
            block(2, 2, 3, 3),
        )
    }

    /// A sub-block of `G1`.
    pub fn channel(&self, channel: Channel) -> Result<StateSpace> {
        let (outputs, inputs) = channel.indices();
        self.g1()?.select(outputs, inputs)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper_model(ka: f64) -> SliderModel {
        SliderModel::new(&RobustParams::paper(), ka).unwrap()
    }

    #[test]
    fn closing_the_lft_gives_the_perturbed_plant() {
        // Closing w = diag(dm, dc) z must give k/(m s^2 + (b + Dc dc) s + k) with m = m_bar + Dm dm.
        let model = paper_model(5.0);
        let g = model.g1().unwrap();
        let (dm, dc) = (0.4, -0.7);
        let w = 0.05;
        let gw = g.response(w).unwrap();
        let delta = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![
            C64::new(dm, 0.0),
            C64::new(dc, 0.0),
        ]));
        let m11 = gw.view((0, 0), (2, 2)).into_owned();
        let m12 = gw.view((0, 2), (2, 1)).into_owned();
        let m21 = gw.view((2, 0), (1, 2)).into_owned();
        let m22 = gw[(2, 2)];
        let eye = DMatrix::<C64>::identity(2, 2);
        // w = Delta z, z = M11 w + M12 y_r, y = M21 w + M22 y_r.
        let inv = (eye - &m11 * &delta).try_inverse().unwrap();
        let closed = m22 + (m21 * &delta * inv * m12)[(0, 0)];
        let mass = model.m_bar_kg + model.delta_m_kg * dm;
        let damp = model.damping_kg_per_s + model.delta_c_kg_per_s * dc;
        let s = C64::new(0.0, w);
        let expected =
            model.stiffness_n_per_m / (s * s * mass + s * damp + model.stiffness_n_per_m);
        assert!((closed - expected).norm() < 1e-12 * expected.norm());
    }

    #[test]
    fn tracking_channel_is_unit_dc_second_order() {
        let g = paper_model(1.0).channel(Channel::Tracking).unwrap();
        let dc = g.response(0.0).unwrap()[(0, 0)];
        assert!((dc - C64::new(1.0, 0.0)).norm() < 1e-12);
        g.check_stable().unwrap();
    }

    #[test]
    fn bad_inputs_are_errors() {
        assert!(SliderModel::new(&RobustParams::paper(), f64::NAN).is_err());
        assert!(SliderModel::new(&RobustParams::paper(), -1.0).is_err());
        let g = paper_model(1.0).g1().unwrap();
        assert!(g.select(&[3], &[0]).is_err());
        assert!(g.response(f64::INFINITY).is_err());
        let unstable = StateSpace::new(
            DMatrix::from_element(1, 1, 1.0),
            DMatrix::from_element(1, 1, 1.0),
            DMatrix::from_element(1, 1, 1.0),
            DMatrix::zeros(1, 1),
        )
        .unwrap();
        assert!(matches!(
            unstable.check_stable(),
            Err(RobustError::Unstable { .. })
        ));
        assert!(StateSpace::new(
            DMatrix::zeros(2, 2),
            DMatrix::zeros(3, 1),
            DMatrix::zeros(1, 2),
            DMatrix::zeros(1, 1)
        )
        .is_err());
    }
}
