//! `cdpm_tension --ros-args -r __ns:=/cdpm -p robot_file:=FILE …` (parameters: the node table in README.md; the command line: docs/ros2-interface.md).

use std::process::ExitCode;

use cdpm_nodes::tension::{TensionConfig, serve};
use cdpm_ros::{RosNode, run_node};

fn main() -> ExitCode {
    run_node(
        "cdpm_tension",
        async |node: &mut RosNode<TensionConfig>, _| serve(node).await,
    )
}
