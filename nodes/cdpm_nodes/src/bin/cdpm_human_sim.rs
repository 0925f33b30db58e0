//! `cdpm_human_sim --ros-args -r __ns:=/cdpm -p operator_file:=FILE -p format:=azure_kinect …`
//! (parameters: the node table in README.md; the command line: docs/ros2-interface.md).

use std::process::ExitCode;

use cdpm_nodes::human_sim::{HumanSimConfig, serve};
use cdpm_ros::{RosNode, run_node};

fn main() -> ExitCode {
    run_node(
        "cdpm_human_sim",
        async |node: &mut RosNode<HumanSimConfig>, _| serve(node).await,
    )
}
