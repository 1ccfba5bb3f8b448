//! What the controller and a backend exchange once per cycle: six axis states in, six axis
//! commands out.
//!
//! These are the state and command interfaces of ros2_control's hardware interface. They sit
//! below both the controller and the backend, so a controller never imports the backend and a
//! backend never knows which controller sends the commands.

use crate::platform::AXES;

/// A position setpoint with its feed-forward offsets, as a CSP drive receives it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AxisCommand {
    /// Target position x_r along the rail (m).
    pub position_m: f64,
    /// Velocity offset (m/s).
    pub velocity_m_s: f64,
    /// Force offset (N).
    pub force_n: f64,
}

/// The six axis commands of one cycle.
pub type AxisCommands = [AxisCommand; AXES];

/// Status flags of one axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct AxisFlags {
    /// The slider is at or past a limit switch.
    pub at_limit: bool,
    /// The drive delivered its force (current) limit during the last period.
    pub force_saturated: bool,
    /// The drive's command input was at its range limit during the last period.
    pub command_saturated: bool,
    /// The drive reports a fault.
    pub fault: bool,
}

/// The measured state of one axis.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AxisState {
    /// Slider position along its rail (m).
    pub position_m: f64,
    /// Slider velocity (m/s).
    pub velocity_m_s: f64,
    /// The force the actuator applied along +y_k during the last period (N), the "load".
    pub force_n: f64,
    /// Status flags.
    pub flags: AxisFlags,
    /// Control periods since these values were measured: 0 when they are this cycle's; n
    /// after n exchanges in a row that did not reach the drive (its last measurement is
    /// repeated), so that a controller can predict over the gap.
    pub age_cycles: u32,
}

/// The six axis states of one cycle.
pub type AxisStates = [AxisState; AXES];
