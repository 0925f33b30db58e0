//! `cdpm_plant --ros-args -r __ns:=/cdpm -p robot_file:=FILE …` (parameters: the node table in README.md; the command line: docs/ros2-interface.md).

use std::process::ExitCode;

use cdpm_nodes::plant::{PlantConfig, serve};
use cdpm_ros::{RosNode, run_node};

fn main() -> ExitCode {
    run_node("cdpm_plant", async |node: &mut RosNode<PlantConfig>, _| {
        serve(node).await
    })
}
