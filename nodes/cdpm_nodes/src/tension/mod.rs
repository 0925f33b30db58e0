//! `cdpm_tension`: the tension allocation for the commanded pose with the carriages where they
//! will be after the tick's rail command (as `cdpm_kinematics` predicts them), margin included
//! (thesis 3.3; the fast exact method for 8 cables, clarabel otherwise).

mod config;
mod serve;
mod tick;

pub use config::TensionConfig;
pub use serve::serve;
pub use tick::TensionTick;
