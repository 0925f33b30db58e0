//! The `cdpm_description` node: tells late joiners (RViz, `robot_state_publisher`, recorders,
//! the other nodes) which robot runs. It publishes, transient-local, once at start: the URDF of
//! the frame, rails and carriages on `robot_description` ([`urdf`]), the platform's on
//! `platform_description`, the robot file's text on `robot_config`, and one frame per rail on
//! `/tf_static`.

use cdpm_core::robot::Robot;
use cdpm_msgs::builtin_interfaces::Time;
use cdpm_msgs::diagnostic_msgs::KeyValue;
use cdpm_msgs::geometry_msgs::{Transform, TransformStamped};
use cdpm_msgs::std_msgs;
use cdpm_msgs::std_msgs::Header;
use cdpm_msgs::tf2_msgs::TFMessage;
use cdpm_ros::RosNode;
use cdpm_ros::diagnostics::{Level, Status};
use cdpm_ros::names::{PLATFORM_DESCRIPTION, ROBOT_CONFIG, ROBOT_DESCRIPTION, TF_STATIC};
use cdpm_ros::params::{NodeConfig, ParamError, ParamSpec, ParamValue, Parameters};
use nalgebra::{Isometry3, Translation3, UnitQuaternion};

pub mod urdf;

/// Parameters of `cdpm_description`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DescriptionConfig {
    /// Path of the robot file (YAML, format in the README).
    pub robot_file: String,
}

impl NodeConfig for DescriptionConfig {
    fn declare(&self) -> Vec<ParamSpec> {
        vec![ParamSpec::new(
            "robot_file",
            ParamValue::String(self.robot_file.clone()),
            "robot file (YAML) to publish, e.g. params/robots/thesis_8cable.yaml",
        )]
    }

    fn from_parameters(parameters: &Parameters) -> Result<Self, ParamError> {
        let robot_file = parameters.string("robot_file")?;
        if robot_file.is_empty() {
            return Err(ParamError::Invalid {
                origin: "config".into(),
                name: "robot_file".into(),
                reason: "not set; give the robot YAML file with -p robot_file:=FILE".into(),
            });
        }
        // Checked here, so that a bad file stops the node before it joins the graph.
        load_robot_param(&robot_file)?;
        Ok(Self { robot_file })
    }
}

/// Runs the node: publishes once, then serves late joiners until stopped.
pub async fn serve(node: &mut RosNode<DescriptionConfig>) -> Result<(), String> {
    let path = node.config().robot_file;
    let text = std::fs::read_to_string(&path).map_err(|e| format!("robot file {path}: {e}"))?;
    let robot = Robot::from_yaml(&text).map_err(|e| format!("robot file {path}: {e}"))?;
    let texts = [
        (&ROBOT_DESCRIPTION, urdf::robot_urdf(&robot)),
        (&PLATFORM_DESCRIPTION, urdf::platform_urdf(&robot)),
        (&ROBOT_CONFIG, text),
    ];
    let mut publishers = Vec::with_capacity(texts.len());
    for (spec, _) in &texts {
        publishers.push(node.publisher::<std_msgs::String>(spec)?);
    }
    let tf_static = node.publisher::<TFMessage>(&TF_STATIC)?;
    node.publishers_ready().await?;
    for (publisher, (spec, data)) in publishers.iter().zip(texts) {
        publisher
            .publish(std_msgs::String { data })
            .map_err(|e| format!("{}: {e}", spec.name))?;
    }
    tf_static
        .publish(rail_frames(&robot, node.clock().now()))
        .map_err(|e| format!("/tf_static: {e}"))?;
    node.diagnostics().update(Status::new(
        Level::Ok,
        format!("publishing {}", robot.name),
        vec![
            KeyValue::new("robot_file", &path),
            KeyValue::new("cables", robot.cable_count()),
            KeyValue::new("rails", robot.rails.len()),
        ],
    ));
    node.log().info(format!(
        "published {} ({} cables, {} rails)",
        robot.name,
        robot.cable_count(),
        robot.rails.len()
    ));
    // Transient-local samples stay available to late joiners while the node lives.
    std::future::pending::<()>().await;
    Ok(())
}

/// The robot of the `robot_file` parameter, or an error naming the parameter, the file and the
/// field at fault.
pub fn load_robot_param(path: &str) -> Result<Robot, ParamError> {
    Robot::load(path).map_err(|e| ParamError::Invalid {
        origin: "config".into(),
        name: "robot_file".into(),
        // A read error names the file already; a content error names the field.
        reason: match e {
            cdpm_core::RobotError::Io { .. } => e.to_string(),
            _ => format!("{path}: {e}"),
        },
    })
}

/// One static transform per rail: its foot (x, y, 0) in the robot's world frame, axes parallel
/// to the world's (the rail runs along z).
pub fn rail_frames(robot: &Robot, stamp: Time) -> TFMessage {
    let transforms = robot
        .rails
        .iter()
        .enumerate()
        .map(|(index, rail)| TransformStamped {
            header: Header::new(stamp, robot.frame_id.clone()),
            child_frame_id: cdpm_ros::frames::rail(index),
            transform: Transform::from(Isometry3::from_parts(
                Translation3::new(rail.xy.x, rail.xy.y, 0.0),
                UnitQuaternion::identity(),
            )),
        })
        .collect();
    TFMessage { transforms }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thesis_robot_has_four_rail_frames_at_the_frame_corners() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../params/robots/thesis_8cable.yaml"
        );
        let robot = Robot::load(path).unwrap();
        let tf = rail_frames(&robot, Time { sec: 1, nanosec: 2 });
        let feet: Vec<(String, f64, f64)> = tf
            .transforms
            .iter()
            .map(|t| {
                (
                    t.child_frame_id.clone(),
                    t.transform.translation.x,
                    t.transform.translation.y,
                )
            })
            .collect();
        let expected = [
            ("rail_1", 0.0, 0.0),
            ("rail_2", 0.0, 7.0),
            ("rail_3", 7.0, 7.0),
            ("rail_4", 7.0, 0.0),
        ];
        assert_eq!(feet.len(), 4);
        for (got, want) in feet.iter().zip(expected) {
            assert_eq!((got.0.as_str(), got.1, got.2), want);
        }
        assert!(
            tf.transforms
                .iter()
                .all(|t| t.header.frame_id == "world" && t.transform.rotation.w == 1.0)
        );
    }

    #[test]
    fn parameter_declarations_are_valid_ros_names_with_valid_defaults() {
        cdpm_ros::params::check_declarations(&DescriptionConfig::default().declare()).unwrap();
    }

    #[test]
    fn the_robot_file_must_be_given() {
        let parameters = Parameters::defaults(DescriptionConfig::default().declare());
        let err = DescriptionConfig::from_parameters(&parameters).unwrap_err();
        assert_eq!(
            err.to_string(),
            "config: parameter 'robot_file': not set; give the robot YAML file with -p robot_file:=FILE"
        );
    }
}
