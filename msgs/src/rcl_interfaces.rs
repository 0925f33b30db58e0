//! `rcl_interfaces`: Log, a node's log line on `/rosout`.

use serde::{Deserialize, Serialize};

use crate::builtin_interfaces::Time;
use crate::ros_message;

/// `rcl_interfaces/msg/Log`.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Log {
    /// When the line was logged (the node's clock).
    pub stamp: Time,
    /// Severity: [`Log::DEBUG`] … [`Log::FATAL`].
    pub level: u8,
    /// The logger, e.g. `cdpm.cdpm_plant`.
    pub name: String,
    /// The text.
    pub msg: String,
    /// Source file.
    pub file: String,
    /// Function (empty where unknown).
    pub function: String,
    /// Source line.
    pub line: u32,
}

impl Log {
    /// Severity constants, as in the `.msg` file.
    pub const DEBUG: u8 = 10;
    /// Information.
    pub const INFO: u8 = 20;
    /// A warning.
    pub const WARN: u8 = 30;
    /// An error.
    pub const ERROR: u8 = 40;
    /// A fatal error.
    pub const FATAL: u8 = 50;
}

ros_message!(Log, "rcl_interfaces", "Log");
