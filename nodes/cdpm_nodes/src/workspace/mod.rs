//! `cdpm_workspace`: the constant-orientation wrench-feasible workspace of the carriages as
//! they stand (thesis 6.3), on start and after every rail change, as the boundary shell of the
//! feasible set in a `sensor_msgs/PointCloud2` on `workspace` (x, y, z and the tension margin),
//! its volume and mean margin on `/diagnostics`. A coarse map first, then the fine one unless
//! the carriages moved meanwhile: moves that come while a map is made are coalesced into the
//! newest. The maps are made on one thread at the lowest priority, beside the realtime graph.

mod config;
mod schedule;
mod serve;
mod tick;

pub use config::WorkspaceConfig;
pub use schedule::{Job, Resolution, Schedule};
pub use serve::{MAP_NICE, MAP_THREAD, serve};
pub use tick::{Mapped, WorkspaceTick};
