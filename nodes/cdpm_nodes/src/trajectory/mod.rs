//! `cdpm_trajectory`: the commanded pose of each tick, from a trajectory file played on the
//! run's clock ([`cdpm_core::player`]), or an operator's latest `target_pose`.
//!
//! `motion_hold` asks the motion to pause, by time scaling (thesis 5.3): the path is always the
//! file's and only the timing changes. When the plant stops (`plant_hold`: lost commands, an
//! e-stop), the node commands the pose of the tick the platform stands at, the one command that
//! moves a stopped plant again, until the plant moves; a played file then goes on from that
//! point of it, so the platform resumes along its path.

mod config;
mod operator;
mod pause;
mod plant_stop;
mod serve;
mod tick;

pub use config::TrajectoryConfig;
pub use operator::{OperatorCommand, OperatorTarget};
pub use serve::serve;
pub use tick::{Commanded, Source, TrajectoryTick};
