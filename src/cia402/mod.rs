//! CiA 402 (IEC 61800-7-201) drive profile, independent of the transport.
//!
//! - [`words`]: the controlword and statusword, and the drive states they encode;
//! - [`master`]: the master's side of one drive: which controlword moves it towards the state
//!   wanted, with a timeout on every transition and fault reset;
//! - [`pdo`]: the process data of cyclic synchronous position mode (CSP) and its packing;
//! - [`emulated`]: an in-process drive (the state machine, a position loop and injectable faults)
//!   that speaks the same process data, for tests and `--backend emulated`.
//!
//! The EtherCAT backend carries these bytes over CoE; nothing here knows about EtherCAT.

pub mod emulated;
pub mod master;
pub mod pdo;
pub mod words;

pub use emulated::{EmulatedDrive, EmulatedDriveParams, InjectedFault, SdoAbort};
pub use master::{AxisDriver, Cia402Error, Target};
pub use pdo::{Inputs, Outputs, PdoEntry, PdoError, PdoMapping};
pub use words::{decode_state, DriveState};

/// The object dictionary entries this crate uses.
pub mod objects {
    /// Error code (u16).
    pub const ERROR_CODE: u16 = 0x603F;
    /// Controlword (u16).
    pub const CONTROLWORD: u16 = 0x6040;
    /// Statusword (u16).
    pub const STATUSWORD: u16 = 0x6041;
    /// Quick stop option code (i16).
    pub const QUICK_STOP_OPTION: u16 = 0x605A;
    /// Modes of operation (i8).
    pub const MODES_OF_OPERATION: u16 = 0x6060;
    /// Modes of operation display (i8).
    pub const MODES_DISPLAY: u16 = 0x6061;
    /// Position actual value (i32, counts).
    pub const POSITION_ACTUAL: u16 = 0x6064;
    /// Following error window (u32, counts).
    pub const FOLLOWING_ERROR_WINDOW: u16 = 0x6065;
    /// Following error time out (u16, ms).
    pub const FOLLOWING_ERROR_TIMEOUT: u16 = 0x6066;
    /// Velocity actual value (i32, counts/s).
    pub const VELOCITY_ACTUAL: u16 = 0x606C;
    /// Torque actual value (i16, per mille of rated torque).
    pub const TORQUE_ACTUAL: u16 = 0x6077;
    /// Target position (i32, counts).
    pub const TARGET_POSITION: u16 = 0x607A;
    /// Velocity offset (i32, counts/s).
    pub const VELOCITY_OFFSET: u16 = 0x60B1;
    /// Torque offset (i16, per mille).
    pub const TORQUE_OFFSET: u16 = 0x60B2;
    /// Interpolation time period (u8 value, i8 index: 0x60C2:1 and :2).
    pub const INTERPOLATION_PERIOD: u16 = 0x60C2;
    /// Digital inputs (u32; bit 0 negative limit switch, bit 1 positive).
    pub const DIGITAL_INPUTS: u16 = 0x60FD;
    /// The first RxPDO mapping object.
    pub const RXPDO_MAPPING: u16 = 0x1600;
    /// The first TxPDO mapping object.
    pub const TXPDO_MAPPING: u16 = 0x1A00;
    /// Sync manager 2 (outputs) PDO assignment.
    pub const SM2_ASSIGN: u16 = 0x1C12;
    /// Sync manager 3 (inputs) PDO assignment.
    pub const SM3_ASSIGN: u16 = 0x1C13;
    /// Cyclic synchronous position mode, the value of 0x6060.
    pub const MODE_CSP: i8 = 8;
}
