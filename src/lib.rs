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
//! The modules are layered (README.md, "How it is built", holds the table and
//! `tests/layers.rs` enforces it): leaves first ([`settings`], [`pose`], [`cam`], [`signal`]),
//! then [`platform`], [`kinematics`], [`loads`], [`motion`], [`plan`], [`controller`],
//! [`backend`], [`supervisor`], [`plant`], [`run`], [`config`] (which only composes each
//! module's settings section), [`scenario`], [`recording`] and [`report`], and last
//! [`session`], the one entry point of a closed-loop run:
//!
//! ```no_run
//! use std::sync::atomic::AtomicBool;
//! use sp120::config::ConfigSources;
//! use sp120::platform::Platform;
//! use sp120::run::NoObserver;
//! use sp120::scenario::Scenario;
//! use sp120::session::{self, RunRequest};
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let config = ConfigSources::new()
//!     .scenario_file("assets/scenarios/sinusoid.toml".as_ref())?
//!     .set("servo.force_limit_n=750")?
//!     .resolve()?;
//! let platform = Platform::shipped(&config.platform)?;
//! let scenario = Scenario::build(config, platform)?;
//! let stop = AtomicBool::new(false);
//! let report = session::run(&scenario, &RunRequest::new(&scenario), &mut NoObserver, &stop)?;
//! println!("RMS roll {:.3e} rad", report.summary.rms_attitude_error_rad.roll);
//! # Ok(())
//! # }
//! ```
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
pub mod cueing;
pub mod cueing_compare;
pub mod ecat_sim;
pub mod fidelity;
pub mod input;
pub mod kinematics;
pub mod live;
pub mod loads;
pub mod mca;
pub mod motion;
pub mod motion_tests;
pub mod omct;
pub mod outdir;
pub mod par;
pub mod plan;
pub mod plant;
pub mod platform;
pub mod pose;
pub mod rawsock;
pub mod recording;
pub mod report;
pub mod robust;
pub mod run;
pub mod scenario;
pub mod servo;
pub mod session;
pub mod settings;
pub mod signal;
pub mod stats;
pub mod study;
pub mod supervisor;
pub mod tune;
