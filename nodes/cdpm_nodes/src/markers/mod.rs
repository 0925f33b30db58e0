//! `cdpm_markers`: the robot as RViz and Foxglove draw it, one `visualization_msgs/MarkerArray`
//! on `markers` per tick: rails, carriages, cables coloured by tension (warm near a limit), the
//! closest segment of every pair below its threshold, the people's limbs, the platform. At the
//! commanded pose `pose_cmd(k)` with the measured carriages of `joint_states(k)`, as the
//! collision monitor measures them, so the closest segments lie on the drawn cables.

mod config;
mod serve;
mod tick;

pub use config::MarkersConfig;
pub use serve::serve;
pub use tick::MarkersTick;
