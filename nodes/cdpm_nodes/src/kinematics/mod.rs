//! `cdpm_kinematics`: winch lengths for the commanded pose with the carriages where they will be
//! once the tick's rail command is applied (IK; with `rail_model: second_order` predicted from
//! the measured carriages with the robot file's drive dynamics), and the platform pose
//! estimated from the plant's measured lengths (FK), with the platform's and the carriages'
//! frames on `/tf`.
//!
//! A commanded pose that fails [`cdpm_core::command_check::check`] is refused with a logged
//! reason and counted in diagnostics; the platform stays at the last good pose (its lengths with
//! this tick's carriages, or, if that fails the checks too, the last lengths).

mod config;
mod frames;
mod serve;
mod tick;

pub use config::KinematicsConfig;
pub use serve::serve;
pub use tick::{Estimate, KinematicsTick, WinchLengths, WinchOutput, Winches};
