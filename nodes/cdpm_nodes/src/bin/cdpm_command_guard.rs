//! `cdpm_command_guard --ros-args -r __ns:=/cdpm -p robot_file:=FILE -p joint_states_writer:=/cdpm/joint_state_broadcaster …`: the plant's checks in front of a real robot (docs/ros2-interface.md).

use std::process::ExitCode;

use cdpm_nodes::command_guard::{GuardConfig, serve};
use cdpm_ros::{RosNode, run_node};

fn main() -> ExitCode {
    run_node(
        "cdpm_command_guard",
        async |node: &mut RosNode<GuardConfig>, _| serve(node).await,
    )
}
