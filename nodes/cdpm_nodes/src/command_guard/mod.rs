//! `cdpm_command_guard`: the plant's checks in front of a real robot. With a hardware driver in
//! place of `cdpm_plant` (ros2_control's `joint_state_broadcaster` named by
//! `joint_states_writer`), each tick starts with the driver's `joint_states`; the tick's
//! `winch_cmd` and `rail_cmd` then pass every check the plant applies (limits, approach rates,
//! the e-stop latch and its dead-man, stamps, lost commands, commands from where the robot
//! stands after a stop) before they go to the hardware as ros2_control expects them
//! ([`HardwareOutput`]). A stop sends the measured positions (hold); a measured state out of
//! limits sends nothing. It says its stops on `plant_hold`, as the plant does.

mod config;
mod hardware;
mod serve;
mod tick;

pub use config::GuardConfig;
pub use hardware::{HardwareCommand, HardwareInterface, HardwareOutput};
pub use serve::serve;
pub use tick::{GuardStep, GuardTick};
