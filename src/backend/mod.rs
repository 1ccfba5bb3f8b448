//! The swap point between simulation and hardware, in the spirit of ros2_control's hardware
//! interface.
//!
//! A [`ServoBackend`] has a lifecycle (configure, enable, disable, fault and reset), `read`s the
//! six axis states and `write`s the six position setpoints (with their CSP feed-forward
//! offsets) once per control period. The controller only ever sees [`AxisState`](crate::axis::AxisState) and
//! [`AxisCommand`](crate::axis::AxisCommand): it never knows whether a simulated plant or a real drive is behind them.
//!
//! One control cycle is `read` -> controller -> `write`; a simulated backend advances its plant
//! by one period inside `write`, hardware exchanges process data at the period.

pub mod cia402_drives;
pub mod drives;
pub mod emulated;
#[cfg(feature = "ethercat")]
pub mod ethercat;
pub mod ideal;
mod lifecycle;

pub use lifecycle::{Lifecycle, LifecycleMachine};

/// Every kind of backend a run can drive, by its `--backend` name: the one list the command
/// line, the baselines and the comparison read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BackendKind {
    /// The simulated plant of `[plant] kind`.
    Plant,
    /// In-process emulated CiA 402 drives.
    Emulated,
    /// Sliders exactly where commanded: the controller and the motion alone.
    Ideal,
    /// CiA 402 drives on an EtherCAT bus: a network interface and its drives.
    Ethercat,
}

impl BackendKind {
    /// Every kind, in the order of help texts.
    pub const ALL: [Self; 4] = [Self::Plant, Self::Emulated, Self::Ideal, Self::Ethercat];

    /// Its `--backend` name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Plant => "plant",
            Self::Emulated => "emulated",
            Self::Ideal => "ideal",
            Self::Ethercat => "ethercat",
        }
    }

    /// The kind named `name`.
    pub fn parse(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }

    /// Whether a measurement on it can be rerun without hardware (an EtherCAT bus needs its
    /// drives): what the OMCT and motion-test baselines, the comparison and the many-run
    /// commands accept.
    pub fn rerunnable(self) -> bool {
        match self {
            Self::Plant | Self::Emulated | Self::Ideal => true,
            Self::Ethercat => false,
        }
    }

    /// Every name.
    pub fn names() -> Vec<&'static str> {
        Self::ALL.iter().map(|k| k.name()).collect()
    }

    /// The names of the rerunnable ones.
    pub fn rerunnable_names() -> Vec<&'static str> {
        Self::ALL
            .iter()
            .filter(|k| k.rerunnable())
            .map(|k| k.name())
            .collect()
    }
}

use crate::axis::{AxisCommands, AxisStates};
use crate::kinematics::Pose;
use crate::platform::AXES;

/// What a simulator knows beyond the axis states: ground truth for metrics and the recording.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PlantTruth {
    /// The simulated cockpit pose.
    pub cockpit: Pose,
    /// The largest separation of a loop-closing ball joint (m), where the plant has one.
    pub max_closure_error_m: f64,
    /// The smallest link-to-link or link-to-cockpit clearance (m), where the plant checks it.
    pub min_clearance_m: Option<f64>,
}

/// Errors from a backend.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BackendError {
    /// The call is not allowed in the current lifecycle state.
    #[error("backend {backend}: cannot {action} while {state:?}")]
    Lifecycle {
        /// The backend's name.
        backend: String,
        /// What was attempted.
        action: &'static str,
        /// The state it was in.
        state: Lifecycle,
    },
    /// A command was refused before it reached an actuator.
    #[error("backend {backend}: refused the command for axis {axis}: {reason}")]
    InvalidCommand {
        /// The backend's name.
        backend: String,
        /// The axis (1-based).
        axis: usize,
        /// Why.
        reason: String,
    },
    /// The plant or the drive faulted.
    #[error("backend {backend}: fault: {reason}")]
    Fault {
        /// The backend's name.
        backend: String,
        /// What happened.
        reason: String,
    },
}

/// A six-axis servo backend: a simulated plant or real drives.
pub trait ServoBackend {
    /// A short name for messages and recordings (`model`, `rapier`, `ethercat`).
    fn name(&self) -> &str;

    /// The control period the backend exchanges data at (s).
    fn period_s(&self) -> f64;

    /// The lifecycle state.
    fn lifecycle(&self) -> Lifecycle;

    /// Unconfigured -> Inactive: allocate, connect, check the drives.
    fn configure(&mut self) -> Result<(), BackendError>;

    /// Inactive -> Active: power the axes; they hold their measured positions.
    fn enable(&mut self) -> Result<(), BackendError>;

    /// Active -> Inactive: stop and remove power.
    fn disable(&mut self) -> Result<(), BackendError>;

    /// Fault -> Inactive.
    fn reset_fault(&mut self) -> Result<(), BackendError>;

    /// The axis states at the current cycle (Inactive or Active).
    fn read(&mut self) -> Result<AxisStates, BackendError>;

    /// Sends the setpoints for the next period (Active only). A non-finite command or a
    /// position outside the stroke is refused for every axis, and nothing is applied.
    fn write(&mut self, commands: &AxisCommands) -> Result<(), BackendError>;

    // Optional capabilities: a backend that has one says so; the others answer `None` (or,
    // for the quick stop, the plain hold that every backend can do).

    /// Ground truth, for simulators; hardware returns `None`.
    fn truth(&self) -> Option<PlantTruth> {
        None
    }

    /// Stops every axis at once, holding `hold` (setpoints already checked to be in range).
    /// Hardware drives use their quick stop (CiA 402); the default writes `hold`, which a
    /// simulated servo reaches at its own stiffness.
    fn quick_stop(&mut self, hold: &AxisCommands) -> Result<(), BackendError> {
        self.write(hold)
    }

    /// Whether the last exchange was late or brought stale feedback, for a backend that
    /// exchanges with hardware; `None` for one that cannot be late (a simulator).
    fn cycle_health(&self) -> Option<CycleHealth> {
        None
    }

    /// Cycle timing of a backend with its own real-time cycle (hardware); `None` otherwise.
    fn timing(&self) -> Option<CycleTiming> {
        None
    }
}

/// The health of the last exchange, for the supervisor's watchdog.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct CycleHealth {
    /// The feedback is not from this cycle (a lost frame, a wrong working counter).
    pub stale_feedback: bool,
    /// The exchange missed its cycle deadline.
    pub missed_deadline: bool,
}

/// Timing of a real-time cycle thread (ns are wall-clock nanoseconds).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct CycleTiming {
    /// Cycles exchanged.
    pub cycles: u64,
    /// Cycles that started later than one period after their scheduled time.
    pub missed_deadlines: u64,
    /// Exchanges whose working counter was not the expected one (a SubDevice missed the frame;
    /// its feedback counts as stale).
    pub working_counter_errors: u64,
    /// Frames that went out with the previous cycle's outputs because the control loop had
    /// not written this cycle's in time (counted as missed deadlines too).
    pub late_outputs: u64,
    /// Whether the cycle was locked to the distributed clocks' SYNC0.
    pub distributed_clocks: bool,
    /// Median of |actual start - scheduled start| (ns).
    pub jitter_median_ns: f64,
    /// 99th percentile of it (ns).
    pub jitter_p99_ns: f64,
    /// Its maximum (ns).
    pub jitter_max_ns: f64,
    /// Median time from sending a cycle's frame to having its answer (ns); 0 without a bus.
    pub round_trip_median_ns: f64,
    /// 99th percentile of it (ns).
    pub round_trip_p99_ns: f64,
    /// Its maximum (ns).
    pub round_trip_max_ns: f64,
}

/// Checks commands before they reach an actuator: every value finite and every position inside
/// `[lower, upper]`. Shared by all backends so none can forget it.
pub fn check_commands(
    backend: &str,
    commands: &AxisCommands,
    strokes_m: &[[f64; 2]; AXES],
) -> Result<(), BackendError> {
    for (i, c) in commands.iter().enumerate() {
        let bad = |reason: String| BackendError::InvalidCommand {
            backend: backend.to_string(),
            axis: i + 1,
            reason,
        };
        if !(c.position_m.is_finite() && c.velocity_m_s.is_finite() && c.force_n.is_finite()) {
            return Err(bad(format!("non-finite value {c:?}")));
        }
        let [lo, hi] = strokes_m[i];
        if c.position_m < lo || c.position_m > hi {
            return Err(bad(format!(
                "position {:.6} m outside the stroke [{lo:.6}, {hi:.6}] m",
                c.position_m
            )));
        }
    }
    Ok(())
}
