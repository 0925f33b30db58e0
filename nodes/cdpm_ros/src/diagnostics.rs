//! A node's `/diagnostics` status: the latest level, message and key values, published once a
//! second and at once when the level changes.

use std::sync::{Arc, Mutex};

use cdpm_msgs::diagnostic_msgs::{DiagnosticStatus, KeyValue};

/// Hardware id on every status of ours.
pub const HARDWARE_ID: &str = "cdpm";

/// Diagnostic levels.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Level {
    /// Working.
    Ok,
    /// Working, worth a look.
    Warn,
    /// Not working.
    Error,
}

impl Level {
    fn code(self) -> u8 {
        match self {
            Self::Ok => DiagnosticStatus::OK,
            Self::Warn => DiagnosticStatus::WARN,
            Self::Error => DiagnosticStatus::ERROR,
        }
    }
}

/// What a node reports of itself: a level, a line and key values. A node's tick makes it; the
/// node publishes it.
#[derive(Clone, Debug, PartialEq)]
pub struct Status {
    /// How the node is.
    pub level: Level,
    /// One line on it.
    pub message: String,
    /// Its counters and measurements.
    pub values: Vec<KeyValue>,
}

impl Status {
    /// A status of `level`.
    pub fn new(level: Level, message: impl Into<String>, values: Vec<KeyValue>) -> Self {
        Self {
            level,
            message: message.into(),
            values,
        }
    }
}

/// The shared latest status; cloning shares it.
#[derive(Clone, Debug)]
pub struct Diagnostics {
    status: Arc<Mutex<DiagnosticStatus>>,
    changed: Arc<tokio::sync::Notify>,
}

impl Diagnostics {
    /// An OK status named after the node.
    pub fn new(node_fqn: &str) -> Self {
        let status = DiagnosticStatus {
            level: DiagnosticStatus::OK,
            name: node_fqn.trim_start_matches('/').to_owned(),
            message: "started".to_owned(),
            hardware_id: HARDWARE_ID.to_owned(),
            values: Vec::new(),
        };
        Self {
            status: Arc::new(Mutex::new(status)),
            changed: Arc::new(tokio::sync::Notify::new()),
        }
    }

    /// Replaces the status; a level change is published at once.
    pub fn update(&self, new: Status) {
        let mut status = self.status.lock().unwrap_or_else(|e| e.into_inner());
        let level_changed = status.level != new.level.code();
        status.level = new.level.code();
        status.message = new.message;
        status.values = new.values;
        if level_changed {
            self.changed.notify_one();
        }
    }

    /// The current status.
    pub fn snapshot(&self) -> DiagnosticStatus {
        self.status
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clone()
    }

    /// Resolves when the level changes.
    pub async fn level_changed(&self) {
        self.changed.notified().await;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn update_replaces_level_message_and_values() {
        let d = Diagnostics::new("/cdpm/kinematics");
        assert_eq!(d.snapshot().name, "cdpm/kinematics");
        d.update(Status::new(
            Level::Warn,
            "fk slow",
            vec![KeyValue::new("iterations", 42)],
        ));
        let s = d.snapshot();
        assert_eq!(
            (s.level, s.message.as_str()),
            (DiagnosticStatus::WARN, "fk slow")
        );
        assert_eq!(
            s.values,
            [KeyValue {
                key: "iterations".into(),
                value: "42".into()
            }]
        );
        assert_eq!(s.hardware_id, "cdpm");
    }
}
