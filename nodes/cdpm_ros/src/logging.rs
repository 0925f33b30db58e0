//! Node logging: a line on stderr in the ROS 2 console format, and the same on `/rosout`.

use std::fmt::Display;

use cdpm_msgs::rcl_interfaces::Log;

use crate::args::LogLevel;
use crate::clock::RosClock;
use crate::local::Publisher;

/// A node's logger; cheap to clone into tasks.
#[derive(Clone)]
pub struct NodeLog {
    /// Logger name, the node's name with `.` for `/` (`cdpm.plant`), as rcl names it.
    name: String,
    level: LogLevel,
    stderr: bool,
    rosout: Option<std::sync::Arc<Publisher<Log>>>,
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
        rosout: Option<Publisher<Log>>,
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
            let line = format!(
                "[{tag}] [{}.{:09}] [{}]: {message}\n",
                stamp.sec, stamp.nanosec, self.name
            );
            // One write: the nodes of a launch share one stderr pipe, and a line written in
            // pieces (as `eprintln!` does) interleaves with another process's. A write of up to
            // PIPE_BUF (4 KiB) bytes to a pipe is atomic.
            std::io::Write::write_all(&mut std::io::stderr(), line.as_bytes()).ok();
        }
        if let Some(rosout) = &self.rosout {
            let level = match level {
                LogLevel::Debug => Log::DEBUG,
                LogLevel::Info => Log::INFO,
                LogLevel::Warn => Log::WARN,
                LogLevel::Error => Log::ERROR,
                LogLevel::Fatal => Log::FATAL,
            };
            // A line that cannot go out is still on stderr; nothing else to do with it.
            rosout
                .publish(Log {
                    stamp,
                    level,
                    name: self.name.clone(),
                    msg: message,
                    file: caller.file().to_owned(),
                    function: String::new(),
                    line: caller.line(),
                })
                .ok();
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
