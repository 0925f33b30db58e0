//! `cdpm_reconfiguration --ros-args -r __ns:=/cdpm -p robot_file:=FILE …` (parameters: README).

use std::process::ExitCode;

use cdpm_nodes::reconfiguration::{ReconfigurationConfig, serve};
use cdpm_ros::{RosNode, run_node};

fn main() -> ExitCode {
    run_node(
        "cdpm_reconfiguration",
        async |node: &mut RosNode<ReconfigurationConfig>, _| serve(node).await,
    )
}
