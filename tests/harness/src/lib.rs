//! What the tests of several crates share, and nothing a node uses: running a DDS test inside a
//! private network namespace ([`isolation`]), the Python interpreter that runs the independent
//! peers and readers ([`python`]), what a participant offers as an independent peer discovers it
//! ([`discovery`]), a client of a node's parameter services ([`parameters`]), and a check that the node binaries a launcher starts are
//! built from today's sources ([`binaries`]).

pub mod binaries;
pub mod discovery;
pub mod isolation;
pub mod parameters;
pub mod python;

/// The async runtime of a test that runs nodes in its own process: two workers, as a node
/// process has (the machine has two cores and DDS has its own threads).
pub fn runtime() -> tokio::runtime::Runtime {
    tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .expect("a tokio runtime")
}
