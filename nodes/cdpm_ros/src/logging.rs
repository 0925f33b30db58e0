//! Node logging: a line on stderr in the ROS 2 console format, and the same on `/rosout`.

use std::fmt::Display;

use ros2_client::dds::{NodeLoggingHandle, RosoutRaw};
use ros2_client::ros2::LogLevel as RosoutLevel;

use crate::args::LogLevel;
use crate::clock::RosClock;

/// A node's logger; cheap to clone into tasks.
#[derive(Clone)]
pub struct NodeLog {
    /// Logger name, the node's name with `.` for `/` (`cdpm.plant`), as rcl names it.
    name: String,
    level: LogLevel,
    stderr: bool,
    rosout: Option<std::sync::Arc<NodeLoggingHandle>>,
    clock: RosClock,
}

impl std::fmt::Debug for NodeLog {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("NodeLog")
            .field("name", &self.name)
            .field("level", &self.level)
            .finish()
    }
}

impl NodeLog {
    /// A logger for the node `fully_qualified_name`.
    pub fn new(
        fully_qualified_name: &str,
        level: LogLevel,
        stderr: bool,
        rosout: Option<NodeLoggingHandle>,
        clock: RosClock,
    ) -> Self {
        let name = fully_qualified_name
            .trim_start_matches('/')
            .replace('/', ".");
        Self {
            name,
            level,
            stderr,
            rosout: rosout.map(std::sync::Arc::new),
            clock,
        }
    }

    /// Logs at `level` if the node's level lets it through; `/rosout` gets the caller's file
    /// and line.
    #[track_caller]
    pub fn log(&self, level: LogLevel, message: impl Display) {
        let caller = std::panic::Location::caller();
        if level < self.level {
            return;
        }
        let stamp = self.clock.now();
        let message = message.to_string();
        if self.stderr {
            let tag = match level {
                LogLevel::Debug => "DEBUG",
                LogLevel::Info => "INFO",
                LogLevel::Warn => "WARN",
                LogLevel::Error => "ERROR",
                LogLevel::Fatal => "FATAL",
            };
            eprintln!(
                "[{tag}] [{}.{:09}] [{}]: {message}",
                stamp.sec, stamp.nanosec, self.name
            );
        }
        if let Some(rosout) = &self.rosout {
            let level = match level {
                LogLevel::Debug => RosoutLevel::Debug,
                LogLevel::Info => RosoutLevel::Info,
                LogLevel::Warn => RosoutLevel::Warn,
                LogLevel::Error => RosoutLevel::Error,
                LogLevel::Fatal => RosoutLevel::Fatal,
            };
            let stamp = ros2_client::builtin_interfaces::Time::from_nanos(stamp.to_nanos());
            rosout.rosout_raw(
                stamp,
                level,
                &self.name,
                &message,
                caller.file(),
                "",
                caller.line(),
            );
        }
    }

    /// Debug.
    #[track_caller]
    pub fn debug(&self, message: impl Display) {
        self.log(LogLevel::Debug, message);
    }

    /// Info.
    #[track_caller]
    pub fn info(&self, message: impl Display) {
        self.log(LogLevel::Info, message);
    }

    /// Warn.
    #[track_caller]
    pub fn warn(&self, message: impl Display) {
        self.log(LogLevel::Warn, message);
    }

    /// Error.
    #[track_caller]
    pub fn error(&self, message: impl Display) {
        self.log(LogLevel::Error, message);
    }
}
