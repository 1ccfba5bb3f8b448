//! Controllers: the paper's master-switching ECAM, the conventional fixed-master ECAM, plain
//! independent tracking, and the governed time index (not in the paper), behind one
//! [`Controller`] trait and listed once in [`CONTROLLER_FAMILIES`].
//!
//! A controller turns the measured axis states of cycle k (time kT) into the setpoints for time
//! (k+1)T. It talks only in [`AxisState`]s and [`AxisCommand`]s, so the same code drives the
//! model plant, the rapier plant or real drives.

mod cams;
mod ecam;
mod governed;
mod independent;
mod master;
mod predict;

use serde::{Deserialize, Serialize};

pub use ecam::{EcamController, EcamMaster, EcamOptions};
pub use governed::{max_rate_for_loads, GovernedController, GovernorSettings};
pub use independent::IndependentController;
pub use master::{MasterSelector, MasterSwitch};
pub use predict::LoadPredictor;

use crate::axis::{AxisCommands, AxisStates};
use crate::cam::{CamError, CamMethodSetting, SolveOptions, SolveOutcome};
use crate::kinematics::{KinematicsError, SliderVector};
use crate::platform::AXES;
use crate::settings::{positive, InvalidSetting};

#[allow(unused_imports)]
use crate::axis::AxisCommand;
#[allow(unused_imports)]
use crate::axis::AxisState;

/// Which controller runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ControllerKind {
    /// The paper's method: the master is switched to the most heavily loaded axis.
    Switching,
    /// The conventional fixed-master ECAM, with the master axis (0-based).
    Fixed(usize),
    /// Each axis follows its own plan by wall-clock time; no ECAM.
    Independent,
    /// The time index is the master, slowed ahead of time so no axis exceeds its force limit
    /// (not in the paper; see [`GovernedController`]).
    Governed,
}

/// How a family makes its controllers.
#[derive(Debug, Clone, Copy)]
pub enum Members {
    /// One controller.
    One(ControllerKind),
    /// One per master axis, `NAME:i` (i = 1..6, 0-based here); `NAME` alone is the configured
    /// axis, `NAME:all` all six.
    PerAxis(fn(usize) -> ControllerKind),
}

/// One family of controllers as the registry lists it: what the command line, the default
/// lists, the help texts, the figures and the study reports know of it.
#[derive(Debug, Clone, Copy)]
pub struct ControllerFamily {
    /// Its name: a controller's label is this (`NAME:i` for a per-axis one).
    pub name: &'static str,
    /// Its controllers.
    pub members: Members,
    /// Whether studies compare the others against it (a fixed master, independent tracking)
    /// rather than draw its own regime map.
    pub comparator: bool,
}

impl ControllerFamily {
    /// Whether it takes a master axis.
    pub fn per_axis(&self) -> bool {
        matches!(self.members, Members::PerAxis(_))
    }

    /// Its controllers, a per-axis family's by axis.
    pub fn kinds(&self) -> Vec<ControllerKind> {
        match self.members {
            Members::One(k) => vec![k],
            Members::PerAxis(make) => (0..AXES).map(make).collect(),
        }
    }
}

/// Every family of controllers, in the order of default lists, help texts and the figures'
/// palette: the one list a new controller is added to (beside its variant and its file).
pub const CONTROLLER_FAMILIES: [ControllerFamily; 4] = [
    ControllerFamily {
        name: "switching",
        members: Members::One(ControllerKind::Switching),
        comparator: false,
    },
    ControllerFamily {
        name: "fixed",
        members: Members::PerAxis(ControllerKind::Fixed),
        comparator: true,
    },
    ControllerFamily {
        name: "independent",
        members: Members::One(ControllerKind::Independent),
        comparator: true,
    },
    ControllerFamily {
        name: "governed",
        members: Members::One(ControllerKind::Governed),
        comparator: false,
    },
];

impl ControllerKind {
    /// Every controller, family by family in [`CONTROLLER_FAMILIES`]' order, a per-axis
    /// family's by axis.
    pub fn all() -> Vec<Self> {
        CONTROLLER_FAMILIES.iter().flat_map(|f| f.kinds()).collect()
    }

    /// Its master axis (0-based), for a per-axis family's controller.
    pub fn axis(&self) -> Option<usize> {
        match self {
            Self::Fixed(i) => Some(*i),
            Self::Switching | Self::Independent | Self::Governed => None,
        }
    }

    /// Its family in [`CONTROLLER_FAMILIES`]; `None` only for a variant left out of it, which
    /// the registry's test refuses.
    pub fn family(&self) -> Option<&'static ControllerFamily> {
        CONTROLLER_FAMILIES
            .iter()
            .find(|f| f.kinds().contains(self))
    }

    /// Its place in [`Self::all`] (the figures' colour); past the end for an unregistered one.
    pub fn index(&self) -> usize {
        let all = Self::all();
        all.iter().position(|k| k == self).unwrap_or(all.len())
    }

    /// Every controller as a list [`Self::parse_list`] reads: the default of the commands that
    /// compare them all.
    pub fn all_list() -> String {
        Self::list_of(":all")
    }

    /// One of each family (a per-axis one at the configured axis): the default where a table
    /// holds one row per kind.
    pub fn one_of_each_list() -> String {
        Self::list_of("")
    }

    fn list_of(per_axis_suffix: &str) -> String {
        CONTROLLER_FAMILIES
            .iter()
            .map(|f| {
                if f.per_axis() {
                    format!("{}{per_axis_suffix}", f.name)
                } else {
                    f.name.to_string()
                }
            })
            .collect::<Vec<_>>()
            .join(",")
    }

    /// The names [`Self::parse`] takes, for help texts and errors: `switching, fixed, fixed:i
    /// (i = 1..6), independent or governed`.
    pub fn names() -> String {
        let mut names: Vec<String> = Vec::new();
        for f in &CONTROLLER_FAMILIES {
            names.push(f.name.to_string());
            if f.per_axis() {
                names.push(format!("{}:i (i = 1..{AXES})", f.name));
            }
        }
        let last = names.pop().unwrap_or_default();
        format!("{} or {last}", names.join(", "))
    }

    /// The help text of a `--controller` option: the names, and what it defaults to.
    pub fn help(default: &str) -> String {
        format!("{} (default: {default})", Self::names())
    }

    /// The help text of a `--controllers` list option.
    pub fn list_help() -> String {
        let per_axis: Vec<String> = CONTROLLER_FAMILIES
            .iter()
            .filter(|f| f.per_axis())
            .map(|f| format!("`{}:all` for all {AXES} of {}", f.name, f.name))
            .collect();
        format!(
            "Comma-separated controllers: {}; {}",
            Self::names(),
            per_axis.join(", ")
        )
    }

    /// Parses a name of [`Self::names`]; a per-axis family alone uses `default_axis`
    /// (1-based, the axis numbering of the paper).
    pub fn parse(text: &str, default_axis: usize) -> Result<Self, InvalidSetting> {
        let bad = |reason: String| InvalidSetting {
            key: "controller.kind".into(),
            reason,
        };
        let t = text.trim();
        let (name, index) = match t.split_once(':') {
            Some((name, index)) => (name, Some(index)),
            None => (t, None),
        };
        let Some(family) = CONTROLLER_FAMILIES.iter().find(|f| f.name == name) else {
            return Err(bad(format!("`{t}` is not one of {}", Self::names())));
        };
        let axis = |n: usize| {
            if (1..=AXES).contains(&n) {
                Ok(n - 1)
            } else {
                Err(bad(format!("{name} master axis {n} is not in 1..={AXES}")))
            }
        };
        match (family.members, index) {
            (Members::One(k), None) => Ok(k),
            (Members::One(_), Some(_)) => Err(bad(format!("`{t}`: {name} takes no axis"))),
            (Members::PerAxis(make), None) => Ok(make(axis(default_axis)?)),
            (Members::PerAxis(make), Some(i)) => {
                let n: usize = i.parse().map_err(|_| {
                    bad(format!(
                        "`{t}`: the axis after `{name}:` must be 1..={AXES}"
                    ))
                })?;
                Ok(make(axis(n)?))
            }
        }
    }

    /// A comma-separated list of [`Self::parse`] names, where `NAME:all` stands for the six
    /// controllers of a per-axis family (`fixed:all`: `fixed:1` to `fixed:6`).
    pub fn parse_list(text: &str, default_axis: usize) -> Result<Vec<Self>, InvalidSetting> {
        let mut kinds = Vec::new();
        for name in text.split(',') {
            let all_of = name.trim().strip_suffix(":all").and_then(|family| {
                CONTROLLER_FAMILIES
                    .iter()
                    .find(|f| f.per_axis() && f.name == family)
            });
            match all_of {
                Some(f) => kinds.extend(f.kinds()),
                None => kinds.push(Self::parse(name, default_axis)?),
            }
        }
        Ok(kinds)
    }

    /// The name used in reports: its family's, with `:i` (1-based) for a per-axis one.
    pub fn label(&self) -> String {
        let name = self.family().map_or("unregistered", |f| f.name);
        match self.axis() {
            Some(i) => format!("{name}:{}", i + 1),
            None => name.into(),
        }
    }
}

/// How the master's velocity `v_hat_k` of Eq. 3 is estimated from the plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum VelocityEstimate {
    /// The planned mean velocity over the next period, `(f(t_k + T) - f(t_k)) / T`: a master on
    /// its plan then predicts exactly the plan's next point.
    PlannedMean,
    /// The planned velocity at `t_k`: misses a curving plan by `f'' T^2 / 2` each cycle.
    PlannedInstant,
}

/// Which loads the controller predicts, for master selection and the force feed-forward.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum LoadModel {
    /// The paper's `tau = J^T F` for the cockpit (Eq. 28) plus each slider's own inertia.
    Cockpit,
    /// `Cockpit` plus the links' weight and inertia by virtual work (`loads::link_loads`).
    Full,
}

/// How the load prediction knows the payload.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PayloadEstimate {
    /// `payload_model_kg`, as configured.
    None,
    /// Estimated each cycle from the measured axis forces, starting from `payload_model_kg`.
    Online,
}

/// The most `controller.feedback_delay_cycles` allowed.
pub const MAX_FEEDBACK_DELAY_CYCLES: u32 = 10;

/// The `[controller]` section.
#[derive(Debug, Clone, Deserialize, serde::Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ControllerSettings {
    /// `switching`, `fixed`, `fixed:i` or `independent`.
    pub kind: String,
    /// The master axis of `fixed` (1-based).
    pub fixed_master: usize,
    /// The loads predicted for master selection and the force feed-forward.
    pub load_model: LoadModel,
    /// N: planned points per cam profile (t_VR = N T).
    pub window_points: usize,
    /// `auto`, `polynomial` or `piecewise_linear`.
    pub cam_method: CamMethodSetting,
    /// Share of the power below the frequency that the `auto` rule compares with Nyquist/10.
    pub auto_power_fraction: f64,
    /// A new master must exceed the current one's |tau|/F_max by this much.
    pub switch_hysteresis: f64,
    /// The master is kept at least this long after a switch (s).
    pub min_dwell_s: f64,
    /// How v_hat of Eq. 3 is estimated.
    pub master_velocity: VelocityEstimate,
    /// Estimated master velocity is raised by this gain times the time-index lag, so a lagging
    /// index catches up (1/s; 0 for the paper's literal rule).
    pub catch_up_gain_per_s: f64,
    /// ... by at most this fraction of the planned velocity.
    pub max_catch_up: f64,
    /// Largest rate of change of the ECAM's index rate, 1/s (0: no limit).
    pub max_index_rate_change_per_s: f64,
    /// Control periods by which the measured positions are older than the cycle they arrive
    /// in; the ECAM predicts its master over as many more periods (0..=10).
    pub feedback_delay_cycles: u32,
    /// The payload the load prediction believes the cockpit carries (kg, a point mass at G).
    pub payload_model_kg: f64,
    /// `none` (the belief stays) or `online` (estimated from the measured axis forces).
    pub payload_estimate: PayloadEstimate,
    /// The online estimate's forgetting time constant (s).
    pub payload_estimate_time_s: f64,
    /// Time constant (s) of the ECAM's estimate of each axis's quasi-static deflection, which
    /// corrects the master's measured position before the index is solved; 0 for none.
    pub deflection_estimate_s: f64,
    /// The time-index solver's fallbacks.
    pub time_index: SolveOptions,
    /// The load-governed controller.
    pub governor: GovernorSettings,
}

impl ControllerSettings {
    /// Range checks, and the controller kind parsed.
    pub fn validate(&self) -> Result<ControllerKind, InvalidSetting> {
        if !(2..=64).contains(&self.window_points) {
            return Err(InvalidSetting {
                key: "controller.window_points".into(),
                reason: format!("{} is not in 2..=64", self.window_points),
            });
        }
        positive(
            "controller.auto_power_fraction",
            self.auto_power_fraction,
            false,
        )?;
        if self.auto_power_fraction > 1.0 {
            return Err(InvalidSetting {
                key: "controller.auto_power_fraction".into(),
                reason: "must be at most 1".into(),
            });
        }
        positive("controller.switch_hysteresis", self.switch_hysteresis, true)?;
        positive("controller.min_dwell_s", self.min_dwell_s, true)?;
        positive(
            "controller.catch_up_gain_per_s",
            self.catch_up_gain_per_s,
            true,
        )?;
        positive("controller.max_catch_up", self.max_catch_up, true)?;
        positive(
            "controller.max_index_rate_change_per_s",
            self.max_index_rate_change_per_s,
            true,
        )?;
        if self.feedback_delay_cycles > MAX_FEEDBACK_DELAY_CYCLES {
            return Err(InvalidSetting {
                key: "controller.feedback_delay_cycles".into(),
                reason: format!(
                    "{} is more than {MAX_FEEDBACK_DELAY_CYCLES} (a bus that late is broken, not slow)",
                    self.feedback_delay_cycles
                ),
            });
        }
        positive("controller.payload_model_kg", self.payload_model_kg, true)?;
        positive(
            "controller.deflection_estimate_s",
            self.deflection_estimate_s,
            true,
        )?;
        positive(
            "controller.payload_estimate_time_s",
            self.payload_estimate_time_s,
            false,
        )?;
        if self.payload_model_kg > predict::MAX_PAYLOAD_KG {
            return Err(InvalidSetting {
                key: "controller.payload_model_kg".into(),
                reason: format!("{} kg is more than 10000 kg", self.payload_model_kg),
            });
        }
        self.time_index.validate().map_err(|e| InvalidSetting {
            key: "controller.time_index".into(),
            reason: e.to_string(),
        })?;
        self.governor.validate()?;
        ControllerKind::parse(&self.kind, self.fixed_master)
    }
}

/// What a controller did in one cycle: its telemetry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleReport {
    /// The time index the setpoints were taken at (s); wall-clock (k+1)T for `independent`.
    pub time_index_s: f64,
    /// The master axis (0-based), for the ECAM controllers.
    pub master: Option<usize>,
    /// A master switch that happened this cycle.
    pub switch: Option<MasterSwitch>,
    /// How the time index was solved, for the ECAM controllers.
    pub outcome: Option<SolveOutcome>,
    /// Predicted loads tau = J^T F (+ the sliders' inertia) at the upcoming index (N).
    pub predicted_loads_n: SliderVector,
}

/// Errors of a controller.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ControllerError {
    /// The kinematics failed on the planned motion.
    #[error("controller at t = {t_s:.3} s")]
    Kinematics {
        /// The time index (s).
        t_s: f64,
        /// Why.
        source: KinematicsError,
    },
    /// The cam module refused an input.
    #[error("controller at t = {t_s:.3} s: cam")]
    Cam {
        /// The time index (s).
        t_s: f64,
        /// Why.
        source: CamError,
    },
}

/// A controller: measured states of cycle k in, setpoints for time (k+1)T out.
pub trait Controller {
    /// The name used in reports.
    fn name(&self) -> String;

    /// Cycle k. `states` were measured at kT; `commands` receive the setpoints for (k+1)T.
    fn update(
        &mut self,
        k: usize,
        states: &AxisStates,
        commands: &mut AxisCommands,
    ) -> Result<CycleReport, ControllerError>;

    /// The payload its load prediction believes in now (kg), for a controller that estimates
    /// it online; `None` otherwise.
    fn payload_estimate_kg(&self) -> Option<f64> {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_registry_lists_every_controller_once_and_every_label_reads_back() {
        let all = ControllerKind::all();
        assert_eq!(all.len(), 3 + AXES);
        let mut labels: Vec<String> = all.iter().map(ControllerKind::label).collect();
        for (k, label) in all.iter().zip(&labels) {
            assert_eq!(ControllerKind::parse(label, 1).unwrap(), *k, "{label}");
            assert!(k.family().is_some(), "{label}");
            assert_eq!(all[k.index()], *k);
        }
        labels.sort();
        labels.dedup();
        assert_eq!(labels.len(), all.len(), "two controllers share a label");
        // The default lists are the registry's.
        assert_eq!(
            ControllerKind::parse_list(&ControllerKind::all_list(), 1).unwrap(),
            all
        );
        let one_each = ControllerKind::parse_list(&ControllerKind::one_of_each_list(), 3).unwrap();
        assert_eq!(one_each.len(), CONTROLLER_FAMILIES.len());
        assert!(one_each.contains(&ControllerKind::Fixed(2)));
        assert_eq!(
            ControllerKind::names(),
            "switching, fixed, fixed:i (i = 1..6), independent or governed"
        );
    }

    #[test]
    fn a_name_outside_the_registry_or_an_axis_where_none_is_taken_is_refused() {
        for (bad, says) in [
            ("switched", "is not one of switching, fixed"),
            ("fixed:7", "fixed master axis 7"),
            ("fixed:x", "the axis after `fixed:`"),
            ("governed:2", "governed takes no axis"),
        ] {
            let e = ControllerKind::parse(bad, 1).unwrap_err();
            assert_eq!(e.key, "controller.kind");
            assert!(e.reason.contains(says), "{bad}: {}", e.reason);
        }
        assert!(ControllerKind::parse_list("switching,independent:all", 1).is_err());
    }
}
