//! Clean shutdown: wait for SIGINT or SIGTERM, then let the node drop so its DDS participant
//! tells its peers it left.

use tokio::signal::unix::{Signal, SignalKind, signal};

/// The signal that asked us to stop.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StopSignal {
    /// Ctrl-C.
    Interrupt,
    /// `kill`, or a launcher taking its children down.
    Terminate,
}

/// SIGINT and SIGTERM, caught from the moment this exists (a signal before that would kill the
/// process the default way, with no clean exit).
pub struct StopSignals {
    interrupt: Signal,
    terminate: Signal,
}

impl StopSignals {
    /// Starts catching SIGINT and SIGTERM.
    pub fn catch() -> std::io::Result<Self> {
        Ok(Self {
            interrupt: signal(SignalKind::interrupt())?,
            terminate: signal(SignalKind::terminate())?,
        })
    }

    /// Resolves on the first SIGINT or SIGTERM caught.
    pub async fn next(&mut self) -> StopSignal {
        tokio::select! {
            _ = self.interrupt.recv() => StopSignal::Interrupt,
            _ = self.terminate.recv() => StopSignal::Terminate,
        }
    }
}
