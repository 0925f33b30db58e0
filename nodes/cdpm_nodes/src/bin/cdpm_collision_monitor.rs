//! `cdpm_collision_monitor --ros-args -r __ns:=/cdpm -p robot_file:=FILE …` (parameters: the node table in README.md; the command line: docs/ros2-interface.md).

use std::process::ExitCode;

use cdpm_nodes::collision_monitor::{CollisionConfig, serve};
use cdpm_ros::{RosNode, run_node};

fn main() -> ExitCode {
    run_node(
        "cdpm_collision_monitor",
        async |node: &mut RosNode<CollisionConfig>, _| serve(node).await,
    )
}
