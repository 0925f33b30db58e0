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
