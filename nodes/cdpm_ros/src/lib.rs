//! The runtime every cdpm node uses, on ros2-client: the ROS 2 command line (`--ros-args`),
//! parameters from params files and `-p` into one typed config per node, the discovery range and
//! domain from the ROS 2 environment, QoS by purpose, the topic table, sim time on `/clock`,
//! rosout and stderr logging, `/diagnostics`, and clean shutdown on SIGINT/SIGTERM.
//!
//! Nothing here does robot math; `cdpm_core` does, and the nodes join the two.

pub mod args;
pub mod clock;
pub mod contract;
mod decoded;
pub mod diagnostics;
pub mod discovery;
pub mod external;
pub mod frames;
pub mod lifecycle;
pub mod local;
pub mod logging;
pub mod names;
pub mod node;
pub mod param_services;
pub mod params;
pub mod qos;
pub mod run;
pub mod shutdown;
pub mod throttle;
pub mod writers;

pub use external::ExternalSubscription;
pub use local::{Publisher, Subscription};
pub use node::{RosContext, RosNode, StartError};
pub use run::run_node;
pub use writers::TickSubscription;
