//! `cdpm_markers --ros-args -r __ns:=/cdpm -p robot_file:=FILE` (the node table in README.md).

use std::process::ExitCode;

use cdpm_nodes::markers::{MarkersConfig, serve};
use cdpm_ros::{RosNode, run_node};

fn main() -> ExitCode {
    run_node(
        "cdpm_markers",
        async |node: &mut RosNode<MarkersConfig>, _| serve(node).await,
    )
}
