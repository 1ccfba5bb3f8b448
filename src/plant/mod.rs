//! Simulated plants behind the [`ServoBackend`](crate::backend::ServoBackend) trait.
//!
//! - [`model`]: the joint-space dynamics of the mechanism with the cockpit as the moving mass;
//!   fast, for sweeps.
//! - [`rapier`]: the closed-chain rigid-body model in rapier3d (sliders, links, cockpit).
//!
//! Both are backends through one implementation of the interface over the plant's step
//! (`simulated::PlantStep`), so they cannot drift apart in what the interface promises.

mod axes;
pub mod model;
pub mod rapier;
mod simulated;

use serde::Deserialize;

use crate::settings::{positive, InvalidSetting};

pub use model::{ModelPlant, ModelPlantSettings};
pub use rapier::{Formulation, RapierPlant, RapierPlantSettings};

/// Which plant a run drives (`[plant] kind`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PlantKind {
    /// The joint-space model plant.
    Model,
    /// The rapier multibody plant.
    Rapier,
}

/// The `[plant]` section.
#[derive(Debug, Clone, Deserialize, serde::Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PlantSettings {
    /// The plant to simulate.
    pub kind: PlantKind,
    /// Mass added to the cockpit of the plant only, at its mass centre (kg); the controller's
    /// load prediction keeps the nominal cockpit.
    pub payload_kg: f64,
    /// Settings of the model plant.
    pub model: ModelPlantSettings,
    /// Settings of the rapier plant.
    pub rapier: RapierPlantSettings,
}

impl PlantSettings {
    /// Range checks, naming the dotted key of the first bad value.
    pub fn validate(&self) -> Result<(), InvalidSetting> {
        positive("plant.payload_kg", self.payload_kg, true)?;
        self.model.validate()?;
        self.rapier.validate()
    }
}
