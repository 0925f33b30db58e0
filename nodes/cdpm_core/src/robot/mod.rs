//! Robot description: rails, carriages, cables, platform anchors and limits.
//!
//! Loaded from the YAML robot file (format in the README). Every value is checked once here, so
//! the rest of the library can rely on a valid model: finite numbers, ordered limits, home
//! heights inside the carriage limits, and carriages that share a rail kept apart by the minimum
//! gap.

mod file;
mod limits;
mod model;

pub use file::{MAX_MAGNITUDE, MIN_CABLES};
pub use model::{Aabb, Actuators, Cable, Interval, Rail, Robot};

/// Slack (m) allowed on the carriage gap: heights are kept on a 1 nm grid, and 10.0 − 9.9 is
/// 0.09999999999999964 in floating point.
const GAP_TOLERANCE_M: f64 = 1e-9;

/// Why a robot file was refused. `Display` names the field and the reason, e.g.
/// `cables[3].tension_limits: min 130 > max 120`.
#[derive(Debug, thiserror::Error)]
pub enum RobotError {
    /// The file could not be read.
    #[error("{path}: {source}")]
    Io {
        /// File that failed.
        path: String,
        /// Underlying error.
        source: std::io::Error,
    },
    /// YAML syntax, a wrong type, a missing or an unknown key.
    #[error("{field}: {message}")]
    Format {
        /// Path of the offending field (`.` for the document itself).
        field: String,
        /// What the YAML parser reported.
        message: String,
    },
    /// A value that parses but makes no physical sense.
    #[error("{field}: {reason}")]
    Invalid {
        /// Path of the offending field, e.g. `cables[3].tension_limits`.
        field: String,
        /// What is wrong with it.
        reason: String,
    },
}

fn invalid(field: impl Into<String>, reason: impl Into<String>) -> RobotError {
    RobotError::Invalid {
        field: field.into(),
        reason: reason.into(),
    }
}

/// The thesis robot file, which the tests start from.
#[cfg(test)]
const THESIS_YAML: &str = include_str!("../../../../params/robots/thesis_8cable.yaml");
