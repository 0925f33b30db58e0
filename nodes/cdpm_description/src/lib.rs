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
        .publish(fixed_frames(&robot, node.clock().now()))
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

/// The fixed joints of both descriptions, as `robot_state_publisher` would put them on
/// `/tf_static`, so that RViz places every link without it: one transform per rail, its foot
/// (x, y, 0) in the robot's world frame, axes parallel to the world's (the rail runs along z);
/// then one per anchor, at the anchor in the platform's frame.
pub fn fixed_frames(robot: &Robot, stamp: Time) -> TFMessage {
    let fixed = |parent: &str, child: String, x: f64, y: f64, z: f64| TransformStamped {
        header: Header::new(stamp, parent),
        child_frame_id: child,
        transform: Transform::from(Isometry3::from_parts(
            Translation3::new(x, y, z),
            UnitQuaternion::identity(),
        )),
    };
    let rails = robot.rails.iter().enumerate().map(|(index, rail)| {
        let child = cdpm_ros::frames::rail(index);
        fixed(&robot.frame_id, child, rail.xy.x, rail.xy.y, 0.0)
    });
    let anchors = robot.cables.iter().enumerate().map(|(index, cable)| {
        let (child, at) = (cdpm_ros::frames::anchor(index), cable.anchor);
        fixed(cdpm_ros::frames::PLATFORM, child, at.x, at.y, at.z)
    });
    TFMessage {
        transforms: rails.chain(anchors).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thesis_robot_has_four_rail_frames_at_the_frame_corners_and_eight_anchors() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../params/robots/thesis_8cable.yaml"
        );
        let robot = Robot::load(path).unwrap();
        let tf = fixed_frames(&robot, Time { sec: 1, nanosec: 2 });
        let (rails, anchors) = tf.transforms.split_at(4);
        let feet: Vec<(String, f64, f64)> = rails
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
            rails
                .iter()
                .all(|t| t.header.frame_id == "world" && t.transform.rotation.w == 1.0)
        );
        assert_eq!(anchors.len(), 8);
        // Anchor 6 (cable_6) at (0.25, 0.15, 0.25) on the platform.
        let sixth = &anchors[5];
        assert_eq!(
            (
                sixth.header.frame_id.as_str(),
                sixth.child_frame_id.as_str()
            ),
            ("platform", "anchor_6")
        );
        let at = sixth.transform.translation;
        assert_eq!([at.x, at.y, at.z], [0.25, 0.15, 0.25]);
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
