//! `cdpm_collision_monitor`: the one place a tick's clearances are computed. Per tick, the
//! distance of every cable pair at the commanded pose `pose_cmd(k)` with the measured carriages
//! of `joint_states(k)`, published as `clearance(k)`; the reconfiguration node acts on it.

mod config;
mod serve;
mod tick;

pub use config::CollisionConfig;
pub use serve::serve;
pub use tick::CollisionTick;
