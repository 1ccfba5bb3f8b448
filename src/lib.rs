//! # sp120: a testbed for the SP-120 master-switching ECAM controller
//!
//! An implementation of Chang, Chieng, Liao and Jeng, "A novel master switching method for
//! electronic cam control with special reference to multi-axis coordinated trajectory following",
//! *Control Engineering Practice* 14 (2006) 107-120, on a six-slider motion platform.
//!
//! One pose travels one way through the crate:
//!
//! ```text
//! scenario -> motion source -> planner (IK, cam profiles) -> controller (master selection,
//! time index, setpoints) -> backend (model, rapier, hardware) -> axis states -> controller, recorder
//! ```
//!
//! Nothing flows backwards except axis states.
//!
//! - [`platform`]: geometry and inertia loaded from `urdf/sp120.urdf` and the config: the one
//!   source of truth.
//! - [`kinematics`]: inverse kinematics (Eq. 13-15), the Jacobian (Eq. 16-27), forward kinematics.
//! - [`loads`]: joint loads `tau = J^T F` (Eq. 28).
//! - [`config`]: the one parameter file, `assets/sp120.toml`, and overlays on it.
//!
//! Units are SI and radians throughout. Vectors name their frame: `_base` for the base frame O,
//! `_cockpit` for the cockpit frame G, `_guideway` for a guideway frame S_k.

// `!(x > 0.0)` is how this crate rejects NaN along with out-of-range values; the lint's
// suggested `partial_cmp` form hides that intent.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod atomic;
pub mod axis;
pub mod backend;
pub mod baseline;
pub mod cam;
pub mod cia402;
pub mod config;
pub mod controller;
pub mod kinematics;
pub mod loads;
pub mod motion;
pub mod plan;
pub mod plant;
pub mod platform;
pub mod pose;
pub mod recording;
pub mod report;
pub mod robust;
pub mod run;
pub mod scenario;
pub mod servo;
pub mod session;
pub mod settings;
pub mod signal;
pub mod supervisor;
