//! `cdpm_plant --ros-args -r __ns:=/cdpm -p robot_file:=FILE …` (parameters: README).

use std::process::ExitCode;

use cdpm_nodes::plant::{PlantConfig, serve};
use cdpm_ros::{RosNode, run_node};

fn main() -> ExitCode {
    run_node("cdpm_plant", async |node: &mut RosNode<PlantConfig>, _| {
        serve(node).await
    })
}
