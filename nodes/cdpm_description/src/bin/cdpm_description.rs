//! `cdpm_description --ros-args -p robot_file:=FILE [-r __ns:=/cdpm]`

use std::process::ExitCode;

use cdpm_core::robot::Robot;
use cdpm_description::{DescriptionConfig, rail_frames};
use cdpm_msgs::diagnostic_msgs::KeyValue;
use cdpm_msgs::std_msgs;
use cdpm_msgs::tf2_msgs::TFMessage;
use cdpm_ros::diagnostics::Level;
use cdpm_ros::names::{ROBOT_DESCRIPTION, TF_STATIC};
use cdpm_ros::{RosNode, run_node};

fn main() -> ExitCode {
    run_node(
        "cdpm_description",
        async |node: &mut RosNode<DescriptionConfig>, _| {
            let path = node.config().robot_file;
            let text =
                std::fs::read_to_string(&path).map_err(|e| format!("robot file {path}: {e}"))?;
            let robot = Robot::from_yaml(&text).map_err(|e| format!("robot file {path}: {e}"))?;
            let description = node
                .publisher::<std_msgs::String>(&ROBOT_DESCRIPTION)
                .map_err(|e| e.to_string())?;
            let tf_static = node
                .publisher::<TFMessage>(&TF_STATIC)
                .map_err(|e| e.to_string())?;
            description
                .publish(std_msgs::String { data: text })
                .map_err(|e| format!("robot_description: {e}"))?;
            tf_static
                .publish(rail_frames(&robot, node.clock().now()))
                .map_err(|e| format!("/tf_static: {e}"))?;
            node.diagnostics().update(
                Level::Ok,
                format!("publishing {}", robot.name),
                vec![
                    KeyValue::new("robot_file", &path),
                    KeyValue::new("cables", robot.cable_count()),
                    KeyValue::new("rails", robot.rails.len()),
                ],
            );
            node.log().info(format!(
                "published {} ({} cables, {} rails)",
                robot.name,
                robot.cable_count(),
                robot.rails.len()
            ));
            // Transient-local samples stay available to late joiners while the node lives.
            std::future::pending::<()>().await;
            Ok(())
        },
    )
}
