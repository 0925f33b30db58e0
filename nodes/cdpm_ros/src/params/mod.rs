//! Parameters: values, their declarations, the ROS 2 params file, and a node's typed, validated
//! configuration.
//!
//! A node declares its parameters once, from its config struct's defaults ([`NodeConfig`]); the
//! command line resolves them from the defaults, then every params file (in order), then every
//! `-p` (in order), refusing unknown names, wrong types and out-of-range values with a message
//! that names the parameter and where the value came from. That resolution lives with the
//! command line (`args`), which uses this module; nothing here knows the command line.

mod declaration;
mod file;
mod store;
#[cfg(test)]
pub(crate) mod test_config;
mod value;

use thiserror::Error;

pub use declaration::{ParamSpec, Range, check_declarations, param_name_error};
pub use file::{FileParameter, node_pattern_matches, read_params_file, read_params_text};
pub use store::{NodeConfig, Parameters};
pub use value::ParamValue;

/// `use_sim_time` is on every ROS 2 node; ros2-client declares it, we read it.
pub const USE_SIM_TIME: &str = "use_sim_time";

/// On every cdpm node: the node whose `joint_states` it takes per tick, fully qualified (a
/// hardware driver's, such as ros2_control's `/cdpm/joint_state_broadcaster`), read from any
/// publisher, reliable or best effort, volatile or transient-local; empty (the default): the
/// tick contract's writer, the plant. Fixed.
pub const JOINT_STATES_WRITER: &str = "joint_states_writer";

/// The parameters every cdpm node has besides its own.
pub const BUILTIN: [&str; 3] = [USE_SIM_TIME, LIVE_PARAMETERS, JOINT_STATES_WRITER];

/// On every cdpm node: the safety parameters ([`ParamSpec::safety`]) that may change while it
/// runs, named at start. Fixed itself.
pub const LIVE_PARAMETERS: &str = "live_parameters";

/// A parameter that cannot be used, with the reason and the source of the value.
#[derive(Debug, Error, PartialEq)]
pub enum ParamError {
    /// The params file cannot be read or is not ROS 2 params YAML.
    #[error("params file {file}: {reason}")]
    File {
        /// The file.
        file: String,
        /// Why.
        reason: String,
    },
    /// A name the node does not declare.
    #[error("{origin}: unknown parameter '{name}' for node {node} (it has: {known})")]
    Unknown {
        /// Where the value came from.
        origin: String,
        /// The name.
        name: String,
        /// Node.
        node: String,
        /// The declared names.
        known: String,
    },
    /// A value of the wrong type or out of range.
    #[error("{origin}: parameter '{name}': {reason}")]
    Invalid {
        /// Where the value came from (`params file F`, `-p`, `parameter service`).
        origin: String,
        /// The name.
        name: String,
        /// Why.
        reason: String,
    },
}
