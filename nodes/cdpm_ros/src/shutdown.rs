//! Clean shutdown: wait for SIGINT or SIGTERM, then let the node drop so its DDS participant
//! tells its peers it left.

use tokio::signal::unix::{SignalKind, signal};

/// The signal that asked us to stop.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StopSignal {
    /// Ctrl-C.
    Interrupt,
    /// `kill`, or a launcher taking its children down.
    Terminate,
}

/// Resolves on the first SIGINT or SIGTERM.
pub async fn stop_signal() -> std::io::Result<StopSignal> {
    let mut interrupt = signal(SignalKind::interrupt())?;
    let mut terminate = signal(SignalKind::terminate())?;
    Ok(tokio::select! {
        _ = interrupt.recv() => StopSignal::Interrupt,
        _ = terminate.recv() => StopSignal::Terminate,
    })
}
