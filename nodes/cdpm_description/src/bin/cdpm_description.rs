//! `cdpm_description --ros-args -p robot_file:=FILE [-r __ns:=/cdpm]`

use std::process::ExitCode;

use cdpm_description::{DescriptionConfig, serve};
use cdpm_ros::{RosNode, run_node};

fn main() -> ExitCode {
    run_node(
        "cdpm_description",
        async |node: &mut RosNode<DescriptionConfig>, _| serve(node).await,
    )
}
