//! What the tests of several crates share, and nothing a node uses: running a DDS test inside a
//! private network namespace ([`isolation`]), and the Python interpreter that runs the
//! independent peers and readers ([`python`]).

pub mod isolation;
pub mod python;
