//! The slider servo (Eq. 30-32), shared by every simulated plant.
//!
//! The drive turns a command voltage `E_c = K_a (x_r - x)` (limited to the drive's command range)
//! into motor torque `tau = K_c E_c - K_n theta_dot`, and the lead screw turns torque into force
//! along the rail. The paper writes `tau = u 2 pi / s_p`, which inverts the lead-screw relation:
//! by power balance `tau theta_dot = u x_dot` with `x_dot = theta_dot s_p / 2 pi`, so
//! `u = K_f tau` with `K_f = 2 pi / s_p` (a 10 mm screw turns 1 N m into 628 N). Hence
//!
//! ```text
//! u = K_f K_c E_c - K_f^2 K_n x_dot,   limited to |u| <= F_max (the drive's current limit).
//! ```
//!
//! The paper's drive is a pure position loop, `E_c = K_a (x_r - x)`; the motor's own damping
//! `K_f^2 K_n` is far too small to damp a 300 kg cockpit at a useful stiffness (the loop rings at
//! zeta = 0.05 here), so the drive also has the velocity loop every servo drive has:
//! `E_c = K_a (x_r - x) + K_v (v_r - x_dot)`. With `K_v = 0` the law is exactly Eq. 31.
//!
//! Drives in cyclic synchronous position mode also take a velocity and a torque offset (CiA 402
//! objects 0x60B1, 0x60B2); when enabled, the offsets are added as the command voltage that
//! would produce the planned force at the planned velocity, so an exact plan needs no error.

use serde::Deserialize;

use crate::axis::AxisCommand;
use crate::settings::{positive, InvalidSetting};

/// Servo parameters of one axis (the `[servo]` section of the config).
#[derive(Debug, Clone, Copy, Deserialize, serde::Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ServoParams {
    /// K_a: proportional position gain (V/m).
    pub position_gain_v_per_m: f64,
    /// K_v: the drive's velocity-loop gain (V s/m); 0 gives the paper's pure position loop.
    pub velocity_gain_v_s_per_m: f64,
    /// K_c: motor torque per command volt (N m/V).
    pub torque_constant_nm_per_v: f64,
    /// K_n: motor velocity damping (N m s/rad).
    pub velocity_damping_nm_s_per_rad: f64,
    /// s_p: lead-screw pitch (m per revolution).
    pub lead_screw_pitch_m: f64,
    /// The drive's command range |E_c| <= this (V).
    pub command_limit_v: f64,
    /// F_max: the force (current) limit of the axis (N).
    pub force_limit_n: f64,
    /// When above 0, F_max is this fraction of the plan's peak predicted axis load on the
    /// nominal platform, resolved into `force_limit_n` when the scenario is built.
    pub force_limit_fraction: f64,
    /// Add the velocity offset to the command (CSP velocity feed-forward).
    pub velocity_feedforward: bool,
    /// Add the force offset to the command (CSP torque feed-forward).
    pub force_feedforward: bool,
}

impl ServoParams {
    /// K_f = 2 pi / s_p: force per unit motor torque (N per N m).
    pub fn k_f(&self) -> f64 {
        std::f64::consts::TAU / self.lead_screw_pitch_m
    }

    /// The position-loop stiffness K_f K_c K_a (N/m).
    pub fn stiffness_n_per_m(&self) -> f64 {
        self.k_f() * self.torque_constant_nm_per_v * self.position_gain_v_per_m
    }

    /// The viscous damping the motor adds at the slider, K_f^2 K_n (N s/m).
    pub fn damping_n_s_per_m(&self) -> f64 {
        self.k_f() * self.k_f() * self.velocity_damping_nm_s_per_rad
    }

    /// The damping of the closed velocity loop plus the motor's, K_f K_c K_v + K_f^2 K_n (N s/m).
    pub fn loop_damping_n_s_per_m(&self) -> f64 {
        self.k_f() * self.torque_constant_nm_per_v * self.velocity_gain_v_s_per_m
            + self.damping_n_s_per_m()
    }

    /// Range checks.
    pub fn validate(&self) -> Result<(), InvalidSetting> {
        positive(
            "servo.position_gain_v_per_m",
            self.position_gain_v_per_m,
            false,
        )?;
        positive(
            "servo.velocity_gain_v_s_per_m",
            self.velocity_gain_v_s_per_m,
            true,
        )?;
        positive(
            "servo.torque_constant_nm_per_v",
            self.torque_constant_nm_per_v,
            false,
        )?;
        positive(
            "servo.velocity_damping_nm_s_per_rad",
            self.velocity_damping_nm_s_per_rad,
            true,
        )?;
        positive("servo.lead_screw_pitch_m", self.lead_screw_pitch_m, false)?;
        positive("servo.command_limit_v", self.command_limit_v, false)?;
        positive("servo.force_limit_n", self.force_limit_n, false)?;
        positive(
            "servo.force_limit_fraction",
            self.force_limit_fraction,
            true,
        )?;
        if self.force_limit_fraction > 100.0 {
            return Err(crate::settings::invalid(
                "servo.force_limit_fraction",
                "must be at most 100 (a limit 100 times the peak load never binds)",
            ));
        }
        Ok(())
    }
}

/// What the servo law produced in one evaluation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ServoOutput {
    /// The force applied along the rail after the limit (N).
    pub force_n: f64,
    /// Whether the force limit was reached.
    pub force_saturated: bool,
    /// Whether the command voltage limit was reached.
    pub command_saturated: bool,
}

/// The servo law of one axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ServoLaw {
    params: ServoParams,
    k_f: f64,
    damping: f64,
}

impl ServoLaw {
    /// A law with the given parameters (checked by [`ServoParams::validate`] on load).
    pub fn new(params: ServoParams) -> Self {
        Self {
            params,
            k_f: params.k_f(),
            damping: params.damping_n_s_per_m(),
        }
    }

    /// The parameters.
    pub fn params(&self) -> &ServoParams {
        &self.params
    }

    /// The force for a command and the measured position and velocity.
    pub fn force(&self, cmd: &AxisCommand, position_m: f64, velocity_m_s: f64) -> ServoOutput {
        let p = &self.params;
        let volts_per_newton = 1.0 / (self.k_f * p.torque_constant_nm_per_v);
        let v_ref = if p.velocity_feedforward {
            cmd.velocity_m_s
        } else {
            0.0
        };
        let mut e_c = p.position_gain_v_per_m * (cmd.position_m - position_m)
            + p.velocity_gain_v_s_per_m * (v_ref - velocity_m_s);
        if p.velocity_feedforward {
            // The voltage that cancels the motor's own damping at the planned velocity.
            e_c += self.damping * v_ref * volts_per_newton;
        }
        if p.force_feedforward {
            e_c += cmd.force_n * volts_per_newton;
        }
        let command_saturated = e_c.abs() > p.command_limit_v;
        let e_c = e_c.clamp(-p.command_limit_v, p.command_limit_v);
        let u = self.k_f * p.torque_constant_nm_per_v * e_c - self.damping * velocity_m_s;
        let force_saturated = u.abs() >= p.force_limit_n;
        ServoOutput {
            force_n: u.clamp(-p.force_limit_n, p.force_limit_n),
            force_saturated,
            command_saturated,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> ServoParams {
        ServoParams {
            position_gain_v_per_m: 2000.0,
            velocity_gain_v_s_per_m: 40.0,
            torque_constant_nm_per_v: 0.5,
            velocity_damping_nm_s_per_rad: 0.03,
            lead_screw_pitch_m: 0.01,
            command_limit_v: 10.0,
            force_limit_n: 2000.0,
            force_limit_fraction: 0.0,
            velocity_feedforward: true,
            force_feedforward: true,
        }
    }

    #[test]
    fn law_is_eq_31_with_the_lead_screw_factor() {
        let law = ServoLaw::new(ServoParams {
            force_feedforward: false,
            velocity_feedforward: false,
            velocity_gain_v_s_per_m: 0.0,
            ..params()
        });
        let out = law.force(
            &AxisCommand {
                position_m: 0.001,
                ..Default::default()
            },
            0.0,
            0.01,
        );
        // K_f = 628.32; E_c = 2 V; u = 628.32 * 0.5 * 2 - 628.32^2 * 0.03 * 0.01
        let k_f = std::f64::consts::TAU / 0.01;
        let expect = k_f * 0.5 * 2.0 - k_f * k_f * 0.03 * 0.01;
        assert!((out.force_n - expect).abs() < 1e-9);
        assert!(!out.force_saturated && !out.command_saturated);
    }

    #[test]
    fn feedforward_reproduces_the_planned_force_with_no_error() {
        let law = ServoLaw::new(params());
        let cmd = AxisCommand {
            position_m: 0.2,
            velocity_m_s: 0.15,
            force_n: 750.0,
        };
        let out = law.force(&cmd, 0.2, 0.15);
        assert!((out.force_n - 750.0).abs() < 1e-9);
    }

    #[test]
    fn force_and_command_limits_hold() {
        let law = ServoLaw::new(params());
        let out = law.force(
            &AxisCommand {
                position_m: 1.0,
                ..Default::default()
            },
            0.0,
            0.0,
        );
        // 10 V * 0.5 N m/V * 628 = 3142 N, limited to 2000 N.
        assert!(out.command_saturated && out.force_saturated);
        assert_eq!(out.force_n, 2000.0);
    }
}
