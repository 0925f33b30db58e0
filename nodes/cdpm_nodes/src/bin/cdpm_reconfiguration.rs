//! `cdpm_reconfiguration --ros-args -r __ns:=/cdpm -p robot_file:=FILE …` (parameters: the node table in README.md; the command line: docs/ros2-interface.md).

use std::process::ExitCode;

use cdpm_nodes::reconfiguration::{ReconfigurationConfig, serve};
use cdpm_ros::{RosNode, run_node};

fn main() -> ExitCode {
    run_node(
        "cdpm_reconfiguration",
        async |node: &mut RosNode<ReconfigurationConfig>, _| serve(node).await,
    )
}
