//! `cdpm_workspace --ros-args -r __ns:=/cdpm -p robot_file:=FILE` (the node table in README.md).

use std::process::ExitCode;

use cdpm_nodes::workspace::{WorkspaceConfig, serve};
use cdpm_ros::{RosNode, run_node};

fn main() -> ExitCode {
    run_node(
        "cdpm_workspace",
        async |node: &mut RosNode<WorkspaceConfig>, _| serve(node).await,
    )
}
