//! `diagnostic_msgs`: DiagnosticArray, DiagnosticStatus, KeyValue, as on `/diagnostics`.

use serde::{Deserialize, Serialize};

use crate::ros_message;
use crate::std_msgs::Header;

/// `diagnostic_msgs/msg/DiagnosticArray`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct DiagnosticArray {
    /// Stamp.
    pub header: Header,
    /// One status per component.
    pub status: Vec<DiagnosticStatus>,
}

/// `diagnostic_msgs/msg/DiagnosticStatus`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct DiagnosticStatus {
    /// `DiagnosticStatus::OK`, `WARN`, `ERROR` or `STALE`.
    pub level: u8,
    /// Component name, e.g. `cdpm_kinematics: forward kinematics`.
    pub name: String,
    /// Human-readable summary.
    pub message: String,
    /// Hardware the status is about.
    pub hardware_id: String,
    /// Figures behind the status.
    pub values: Vec<KeyValue>,
}

impl DiagnosticStatus {
    /// Working.
    pub const OK: u8 = 0;
    /// Working, with a problem worth a look.
    pub const WARN: u8 = 1;
    /// Not working.
    pub const ERROR: u8 = 2;
    /// No recent information.
    pub const STALE: u8 = 3;
}

/// `diagnostic_msgs/msg/KeyValue`.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct KeyValue {
    /// What is measured.
    pub key: String,
    /// Its value, as text.
    pub value: String,
}

ros_message!(DiagnosticArray, "diagnostic_msgs", "DiagnosticArray");
ros_message!(DiagnosticStatus, "diagnostic_msgs", "DiagnosticStatus");
ros_message!(KeyValue, "diagnostic_msgs", "KeyValue");

impl KeyValue {
    /// A key and a value shown with `Display`.
    pub fn new(key: impl Into<String>, value: impl std::fmt::Display) -> Self {
        Self {
            key: key.into(),
            value: value.to_string(),
        }
    }
}
