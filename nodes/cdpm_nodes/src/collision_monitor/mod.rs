//! `cdpm_collision_monitor`: the one place a tick's clearances are computed. Per tick, the
//! distance of every cable pair, and of every cable to every limb of the people a skeleton
//! tracker sees, at the commanded pose `pose_cmd(k)` with the measured carriages of
//! `joint_states(k)`, published as `clearance(k)`; the reconfiguration node acts on it. The
//! skeletons it reads (`skeleton_input`) go out again, on the canonical joints, on `skeletons`.

mod config;
pub mod kinect;
mod people;
pub mod ros4hri;
mod serve;
pub mod skeletons;
mod tick;
mod trackers;
pub mod zed;

pub use config::CollisionConfig;
pub use people::{PeopleAt, PeopleBuffer};
pub use serve::serve;
pub use tick::CollisionTick;
