//! The `rapier` plant: the SP-120's sliders, links and cockpit as a closed-chain rigid-body model
//! in rapier3d, driven through the [`ServoBackend`] interface.
//!
//! - [`build`]: the world built from `urdf/sp120.urdf` with rapier3d-urdf plus the six
//!   `<loop_closure>` ball joints, in one of three [`Formulation`]s;
//! - [`world`]: the mechanism's read-back (slider states, cockpit pose, closure error) and
//!   placing it at a pose;
//! - [`clearance`]: link-to-link and link-to-cockpit clearance with parry3d;
//! - [`settings`]: the `[plant.rapier]` section.
//!
//! # The actuator mapping
//!
//! Each slider is driven by an explicit force along its rail, `u - b_rail p_dot`, where `u` is
//! the [`ServoLaw`] of the `servo` module (the code the model plant uses) evaluated once per
//! physics step from the slider's simulated position and velocity, with the setpoint
//! interpolated linearly across the control period at the step's midpoint as a CSP drive does.
//! A rapier joint motor cannot reproduce the law: its force `k (x_r - x) + c (v_r - v)` is
//! clamped as a whole, whereas the drive clamps the command voltage before adding the motor's own
//! back-EMF damping and then clamps the force. The explicit force is exact up to the zero-order
//! hold over one physics step, works with both formulations, and is known exactly, so the force
//! read back in [`AxisState::force_n`] is the force the actuator applied during the last physics
//! step of the period (the rail damping is friction, not actuator force, and is not included).
//! In the `lumped` formulation, where the slider is part of its link, the force acts at the
//! link's lower joint centre, the point that carries the slider's mass, and the slider's position
//! and velocity are that point's along the rail.
//!
//! # Start
//!
//! The URDF is assembled at home. The plant starts at rest at the given pose by placing every
//! body there directly (sliders by inverse kinematics, links along the line between their
//! joint centres, the cockpit at the pose); the multibody formulation starts at home only.

mod build;
mod clearance;
mod settings;
mod world;

pub use settings::{Formulation, RapierPlantSettings};

use super::axes::AxisBank;
use super::simulated::PlantStep;
use crate::axis::{AxisCommands, AxisFlags};
use crate::backend::{BackendError, PlantTruth};
use crate::kinematics::KinematicsSettings;
use crate::kinematics::{inverse, InverseJacobian, Pose};
use crate::platform::{Platform, AXES};
use crate::servo::{ServoLaw, ServoParams};
use world::Mechanism;

const NAME: &str = "rapier";

/// The rapier plant as a [`ServoBackend`].
pub struct RapierPlant {
    settings: RapierPlantSettings,
    servo: ServoLaw,
    axes: AxisBank,
    mech: Mechanism,
    pose: Pose,
    closure_m: f64,
    clearance_m: f64,
}

impl std::fmt::Debug for RapierPlant {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RapierPlant")
            .field("settings", &self.settings)
            .field("lifecycle", &self.axes.lifecycle())
            .field("position_m", &self.axes.position_m)
            .field("pose", &self.pose)
            .finish_non_exhaustive()
    }
}

fn fault(reason: String) -> BackendError {
    BackendError::Fault {
        backend: NAME.into(),
        reason,
    }
}

impl RapierPlant {
    /// A plant at rest at `start`, with the servo law and control period given.
    pub fn new(
        platform: &Platform,
        kinematics: &KinematicsSettings,
        settings: RapierPlantSettings,
        servo: ServoParams,
        period_s: f64,
        start: &Pose,
    ) -> Result<Self, BackendError> {
        settings.validate().map_err(|e| fault(e.to_string()))?;
        let ik = inverse(platform, start).map_err(|e| fault(format!("start pose: {e}")))?;
        // A near-singular start could let the closed chain assemble in another mode while every
        // joint holds; refuse it as the kinematics would.
        InverseJacobian::new(platform, &ik)
            .and_then(|j| j.invert(kinematics.max_condition_number))
            .map_err(|e| fault(format!("start pose: {e}")))?;
        let mut mech = Mechanism::build(platform, &settings).map_err(fault)?;
        mech.place(platform, &ik).map_err(fault)?;
        let axes = AxisBank::new(
            NAME,
            platform,
            period_s,
            settings.step_s,
            "plant.rapier.step_s",
            ik.sliders_m,
        )?;
        let mut plant = Self {
            settings,
            servo: ServoLaw::new(servo),
            axes,
            mech,
            pose: *start,
            closure_m: 0.0,
            clearance_m: f64::INFINITY,
        };
        plant.sample().map_err(fault)?;
        // rapier stores f32: until the first step, report the exact start rather than its
        // rounding (about 3e-8 m at 1 m).
        plant.axes.position_m = ik.sliders_m;
        plant.pose = *start;
        Ok(plant)
    }

    /// The settings the plant runs with.
    pub fn settings(&self) -> &RapierPlantSettings {
        &self.settings
    }

    /// The largest ball-joint separation now (m).
    pub fn closure_error_m(&self) -> f64 {
        self.closure_m
    }

    /// The smallest link-to-link or link-to-cockpit clearance now (m).
    pub fn clearance_m(&self) -> f64 {
        self.clearance_m
    }

    /// Advances the physics by one step with the held setpoints (for benches: a control period
    /// is `write`, which also checks the commands and samples the state).
    pub fn physics_step(&mut self) {
        let held = self.axes.held;
        self.step(&held, 0.5);
    }

    /// One physics step with the setpoint interpolated at `frac` from the held setpoints to
    /// `target`; returns the flags of the servo evaluations.
    fn step(&mut self, target: &AxisCommands, frac: f64) -> [AxisFlags; AXES] {
        let mut flags = [AxisFlags::default(); AXES];
        let damping = self.settings.rail_damping_n_s_per_m;
        for (i, flag) in flags.iter_mut().enumerate() {
            let cmd = self.axes.setpoint(target, i, frac);
            let p = self.mech.slider_position(i);
            let v = self.mech.slider_velocity(i);
            let out = self.servo.force(&cmd, p, v);
            self.axes.force_n[i] = out.force_n;
            flag.force_saturated = out.force_saturated;
            flag.command_saturated = out.command_saturated;
            self.mech.set_slider_force(i, out.force_n - damping * v);
        }
        self.mech.world.step();
        flags
    }

    /// Reads the state back from the world and checks it.
    fn sample(&mut self) -> Result<(), String> {
        let axes = &mut self.axes;
        for i in 0..AXES {
            axes.position_m[i] = self.mech.slider_position(i);
            axes.velocity_m_s[i] = self.mech.slider_velocity(i);
        }
        if !(axes.position_m.iter().chain(axes.velocity_m_s.iter())).all(|v| v.is_finite()) {
            return Err("the simulation diverged (non-finite slider state)".into());
        }
        self.pose = self
            .mech
            .cockpit_pose()
            .ok_or("the cockpit reached the Euler-angle singularity (pitch = 90 deg)")?;
        self.closure_m = self.mech.closure_error_m();
        if self.closure_m > self.settings.max_closure_error_m {
            return Err(format!(
                "a ball joint opened by {:.3e} m, more than plant.rapier.max_closure_error_m = {:.3e} m",
                self.closure_m, self.settings.max_closure_error_m
            ));
        }
        let c = clearance::min_clearance(&self.mech);
        self.clearance_m = c.distance_m;
        if c.distance_m < self.settings.min_clearance_m {
            return Err(format!(
                "interference: {} are {:.4} m apart, less than plant.rapier.min_clearance_m = {:.4} m",
                c.pair, c.distance_m, self.settings.min_clearance_m
            ));
        }
        Ok(())
    }
}

impl PlantStep for RapierPlant {
    fn axes(&self) -> &AxisBank {
        &self.axes
    }

    fn axes_mut(&mut self) -> &mut AxisBank {
        &mut self.axes
    }

    fn advance(&mut self, target: &AxisCommands) -> Result<(), String> {
        let n = self.axes.substeps;
        let mut flags = [AxisFlags::default(); AXES];
        for k in 0..n {
            let f = self.step(target, (k as f64 + 0.5) / n as f64);
            for (acc, f) in flags.iter_mut().zip(f) {
                acc.force_saturated |= f.force_saturated;
                acc.command_saturated |= f.command_saturated;
            }
        }
        self.sample()?;
        self.axes.finish_period(target, flags)
    }

    fn plant_truth(&self) -> PlantTruth {
        PlantTruth {
            cockpit: self.pose,
            max_closure_error_m: self.closure_m,
            min_clearance_m: Some(self.clearance_m),
        }
    }
}
