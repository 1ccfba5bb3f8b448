//! The fast `model` plant: the joint-space dynamics of the parallel mechanism.
//!
//! The cockpit is the moving mass; links are massless here (the rapier plant has them). With the
//! cockpit twist `x_dot = J p_dot` and `x_ddot = J (p_ddot - c)`, where `c = (dJ^-1/dt) x_dot` is
//! the slider acceleration the twist alone causes, virtual work gives
//!
//! ```text
//! (J^T M_x J + m_s I) p_ddot = u - b_rail p_dot - J^T [-m g; omega x I omega] + J^T M_x J c
//! ```
//!
//! with `M_x = diag(m I, I_base)`, `m_s` each slider's moving mass and `u` the servo force of
//! each slider after its limit. J comes from the kinematics at the pose found by forward
//! kinematics of the sliders, so saturating one axis distorts the attitude as on the real
//! platform. Integration is RK4 at a fixed step; setpoints are interpolated linearly across the
//! control period as a CSP drive does.

use nalgebra::{Matrix6, Vector3};
use serde::Deserialize;

use super::axes::AxisBank;
use super::simulated::PlantStep;
use crate::axis::AxisCommand;
use crate::axis::{AxisCommands, AxisFlags};
use crate::backend::{BackendError, PlantTruth};
use crate::kinematics::KinematicsSettings;
use crate::kinematics::{
    forward, inverse, inverse_unchecked, slider_rates_and_accels, InverseJacobian, Pose,
    SliderVector,
};
use crate::platform::{Platform, AXES};
use crate::servo::{ServoLaw, ServoParams};
use crate::settings::{positive, InvalidSetting};

/// Settings of the model plant (`[plant.model]`).
#[derive(Debug, Clone, Copy, Deserialize, serde::Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ModelPlantSettings {
    /// Integration step (s); the control period must be a whole number of steps.
    pub step_s: f64,
    /// Viscous friction of each slider on its rail (N s/m).
    pub rail_damping_n_s_per_m: f64,
}

impl ModelPlantSettings {
    /// Range checks.
    pub fn validate(&self) -> Result<(), InvalidSetting> {
        positive("plant.model.step_s", self.step_s, false)?;
        positive(
            "plant.model.rail_damping_n_s_per_m",
            self.rail_damping_n_s_per_m,
            true,
        )
    }
}

/// The model plant as a [`ServoBackend`].
#[derive(Debug, Clone)]
pub struct ModelPlant {
    platform: Platform,
    kinematics: KinematicsSettings,
    settings: ModelPlantSettings,
    servo: ServoLaw,
    axes: AxisBank,
    pose: Pose,
}

/// One evaluation of the dynamics.
struct Derivative {
    accel: SliderVector,
    force: SliderVector,
    pose: Pose,
    saturated: [bool; AXES],
    command_saturated: [bool; AXES],
}

impl ModelPlant {
    /// A plant at rest at `start`, with the servo law and control period given.
    pub fn new(
        platform: &Platform,
        kinematics: &KinematicsSettings,
        settings: ModelPlantSettings,
        servo: ServoParams,
        period_s: f64,
        start: &Pose,
    ) -> Result<Self, BackendError> {
        let fault = |reason: String| BackendError::Fault {
            backend: "model".into(),
            reason,
        };
        let ik = inverse(platform, start).map_err(|e| fault(format!("start pose: {e}")))?;
        Ok(Self {
            platform: platform.clone(),
            kinematics: kinematics.clone(),
            settings,
            servo: ServoLaw::new(servo),
            axes: AxisBank::new(
                "model",
                platform,
                period_s,
                settings.step_s,
                "plant.model.step_s",
                ik.sliders_m,
            )?,
            pose: *start,
        })
    }

    fn derivative(
        &self,
        p: &SliderVector,
        v: &SliderVector,
        seed: &Pose,
        cmd: &dyn Fn(usize) -> AxisCommand,
    ) -> Result<Derivative, String> {
        let plat = &self.platform;
        let fk = forward(plat, p, seed, &self.kinematics).map_err(|e| e.to_string())?;
        let ik = inverse_unchecked(plat, &fk.pose).map_err(|e| e.to_string())?;
        let j = InverseJacobian::new(plat, &ik)
            .and_then(|ji| ji.invert(self.kinematics.max_condition_number))
            .map_err(|e| e.to_string())?;
        let twist = j.twist(v);
        let vel = Vector3::new(twist[0], twist[1], twist[2]);
        let omega = Vector3::new(twist[3], twist[4], twist[5]);
        let zero = Vector3::zeros();
        let (_, c) = slider_rates_and_accels(plat, &ik, &vel, &omega, &zero, &zero);

        let cockpit = &plat.cockpit;
        let r = fk.pose.angles.rotation();
        let inertia = r * cockpit.inertia_cockpit * r.transpose();
        let mut m_x = Matrix6::zeros();
        m_x.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(nalgebra::Matrix3::identity() * cockpit.mass_kg));
        m_x.fixed_view_mut::<3, 3>(3, 3).copy_from(&inertia);
        let mut bias = nalgebra::Vector6::zeros();
        bias.fixed_rows_mut::<3>(0)
            .copy_from(&(-cockpit.mass_kg * plat.gravity_base));
        bias.fixed_rows_mut::<3>(3)
            .copy_from(&omega.cross(&(inertia * omega)));

        let jm = j.matrix.transpose() * m_x * j.matrix;
        let mut mass = jm;
        let mut rhs = jm * c - j.matrix.transpose() * bias;
        let mut force = SliderVector::zeros();
        let mut saturated = [false; AXES];
        let mut command_saturated = [false; AXES];
        for i in 0..AXES {
            let s = &plat.sliders[i];
            mass[(i, i)] += s.moving_mass_kg;
            let rail = plat.guideways[s.guideway].rotation_base * Vector3::y();
            let out = self.servo.force(&cmd(i), p[i], v[i]);
            force[i] = out.force_n;
            saturated[i] = out.force_saturated;
            command_saturated[i] = out.command_saturated;
            rhs[i] += out.force_n - self.settings.rail_damping_n_s_per_m * v[i]
                + s.moving_mass_kg * rail.dot(&plat.gravity_base);
        }
        let accel = mass
            .cholesky()
            .ok_or("the joint-space mass matrix is not positive definite")?
            .solve(&rhs);
        Ok(Derivative {
            accel,
            force,
            pose: fk.pose,
            saturated,
            command_saturated,
        })
    }
}

impl PlantStep for ModelPlant {
    fn axes(&self) -> &AxisBank {
        &self.axes
    }

    fn axes_mut(&mut self) -> &mut AxisBank {
        &mut self.axes
    }

    /// Advances one control period towards `target`, interpolating from the held setpoints.
    fn advance(&mut self, target: &AxisCommands) -> Result<(), String> {
        let h = self.settings.step_s;
        let substeps = self.axes.substeps;
        let n = substeps as f64;
        let mut flags = [AxisFlags::default(); AXES];
        for step in 0..substeps {
            let s0 = step as f64 / n;
            let s_half = (step as f64 + 0.5) / n;
            let s1 = (step as f64 + 1.0) / n;
            let axes = &self.axes;
            let at = |frac: f64| move |i: usize| axes.setpoint(target, i, frac);
            let (p, v) = (axes.position_m, axes.velocity_m_s);
            let k1 = self.derivative(&p, &v, &self.pose, &at(s0))?;
            let k2 = self.derivative(
                &(p + v * (h / 2.0)),
                &(v + k1.accel * (h / 2.0)),
                &k1.pose,
                &at(s_half),
            )?;
            let v2 = v + k1.accel * (h / 2.0);
            let v3 = v + k2.accel * (h / 2.0);
            let k3 = self.derivative(&(p + v2 * (h / 2.0)), &v3, &k2.pose, &at(s_half))?;
            let v4 = v + k3.accel * h;
            let k4 = self.derivative(&(p + v3 * h), &v4, &k3.pose, &at(s1))?;
            self.axes.position_m = p + (v + v2 * 2.0 + v3 * 2.0 + v4) * (h / 6.0);
            self.axes.velocity_m_s =
                v + (k1.accel + k2.accel * 2.0 + k3.accel * 2.0 + k4.accel) * (h / 6.0);
            self.pose = k4.pose;
            self.axes.force_n = k1.force;
            for (i, f) in flags.iter_mut().enumerate() {
                f.force_saturated |= k1.saturated[i];
                f.command_saturated |= k1.command_saturated[i];
            }
        }
        let fk = forward(
            &self.platform,
            &self.axes.position_m,
            &self.pose,
            &self.kinematics,
        )
        .map_err(|e| e.to_string())?;
        self.pose = fk.pose;
        self.axes.finish_period(target, flags)
    }

    fn plant_truth(&self) -> PlantTruth {
        PlantTruth {
            cockpit: self.pose,
            max_closure_error_m: 0.0,
            min_clearance_m: None,
        }
    }
}
