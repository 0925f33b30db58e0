//! `cdpm_trajectory --ros-args -r __ns:=/cdpm -p trajectory_file:=CSV …` (parameters: the node table in README.md; the command line: docs/ros2-interface.md).

use std::process::ExitCode;

use cdpm_nodes::trajectory::{TrajectoryConfig, serve};
use cdpm_ros::{RosNode, run_node};

fn main() -> ExitCode {
    run_node(
        "cdpm_trajectory",
        async |node: &mut RosNode<TrajectoryConfig>, _| serve(node).await,
    )
}
