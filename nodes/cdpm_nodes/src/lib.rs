//! The cdpm graph's nodes. Each module holds one node: its typed config, a pure step (no DDS,
//! tested on its own) and `serve`, the thin DDS layer its binary (`src/bin/`) and the launcher's
//! `--compose` mode both run.
//!
//! One tick (the contract that makes a run deterministic): the plant publishes `/clock` and
//! `joint_states(k)`; the trajectory publishes `pose_cmd(k)`; the collision monitor
//! `clearance(k)` and the reconfiguration node `rail_cmd(k)`, `events` and `motion_hold(k)` from
//! `pose_cmd(k)` and `joint_states(k)`; the kinematics node `winch_cmd(k)` and the tension node
//! `tensions(k)` from `pose_cmd(k)` and `rail_cmd(k)`. Every output is stamped with tick k's
//! time and computed only from inputs stamped k, so the numbers do not depend on timing.

pub mod collision;
pub mod joints;
pub mod kinematics;
pub mod pairing;
pub mod plant;
pub mod rails;
pub mod reconfiguration;
pub mod stamp;
pub mod tension;
pub mod trajectory;
pub mod validation;

use cdpm_core::{Pose, Robot};
use cdpm_msgs::geometry_msgs;
use cdpm_ros::params::{ParamError, ParamSpec, ParamValue, Parameters};
use nalgebra::Isometry3;

/// The `robot_file` parameter every node has.
pub fn robot_file_spec(value: &str) -> ParamSpec {
    ParamSpec::new(
        "robot_file",
        ParamValue::String(value.to_owned()),
        "robot file (YAML), e.g. params/robots/thesis_8cable.yaml",
    )
}

/// The `frame_id` parameter: the world frame of every pose and point published.
pub fn frame_id_spec(value: &str) -> ParamSpec {
    ParamSpec::new(
        "frame_id",
        ParamValue::String(value.to_owned()),
        "world frame of published poses",
    )
}

/// The `rail_model` parameter: how carriages follow their set-points ([`rails::RailModel`]).
pub fn rail_model_spec(value: &str, description: &'static str) -> ParamSpec {
    ParamSpec::new(
        "rail_model",
        ParamValue::String(value.to_owned()),
        description,
    )
    .choices(&rails::RAIL_MODELS)
}

/// The `rate_hz` parameter: the plant's tick rate.
pub fn rate_hz_spec(value: f64, description: &'static str) -> ParamSpec {
    ParamSpec::new("rate_hz", ParamValue::Double(value), description).double_range(0.1, 10_000.0)
}

/// A pose parameter: six values x, y, z (m), roll, pitch, yaw (rad).
pub fn pose_param(parameters: &Parameters, name: &str) -> Result<Pose, ParamError> {
    let values = parameters.doubles(name)?;
    match values[..] {
        [x, y, z, roll, pitch, yaw] => Ok(Pose::from_xyz_rpy([x, y, z], [roll, pitch, yaw])),
        _ => Err(ParamError::Invalid {
            origin: "config".into(),
            name: name.into(),
            reason: format!(
                "needs 6 values (x, y, z, roll, pitch, yaw), got {}",
                values.len()
            ),
        }),
    }
}

/// A pose as the six values of a pose parameter.
pub fn pose_values(pose: &Pose) -> Vec<f64> {
    let p = pose.position;
    let [roll, pitch, yaw] = pose.rpy();
    vec![p.x, p.y, p.z, roll, pitch, yaw]
}

/// A string parameter that must be set.
pub fn required_string(parameters: &Parameters, name: &str) -> Result<String, ParamError> {
    let value = parameters.string(name)?;
    if value.is_empty() {
        return Err(ParamError::Invalid {
            origin: "config".into(),
            name: name.into(),
            reason: format!("not set; give it with -p {name}:=…"),
        });
    }
    Ok(value)
}

/// The `robot_file` parameter, checked at start: set, and a valid robot file. A bad file stops
/// the node before it joins the graph, naming the parameter, the file and the field.
pub fn robot_file_param(parameters: &Parameters) -> Result<String, ParamError> {
    let path = required_string(parameters, "robot_file")?;
    cdpm_description::load_robot_param(&path)?;
    Ok(path)
}

/// The robot of `path`, or why not (file and field named).
pub fn load_robot(path: &str) -> Result<Robot, String> {
    Robot::load(path).map_err(|e| format!("robot file {path}: {e}"))
}

/// A message pose as the core's pose, or why it is not one (non-finite, not unit).
pub fn pose_from_msg(pose: &geometry_msgs::Pose) -> Result<Pose, String> {
    let iso = Isometry3::try_from(*pose).map_err(|e| e.to_string())?;
    Ok(Pose {
        position: iso.translation.vector,
        orientation: iso.rotation,
    })
}

/// The core's pose as a message pose.
pub fn pose_to_msg(pose: &Pose) -> geometry_msgs::Pose {
    geometry_msgs::Pose::from(Isometry3::from_parts(
        pose.position.into(),
        pose.orientation,
    ))
}

/// `publish`, logging instead of failing: a full or unmatched queue is not a reason to stop.
pub fn publish<M: cdpm_msgs::RosMessage>(
    publisher: &cdpm_ros::Publisher<M>,
    topic: &str,
    message: M,
    log: &cdpm_ros::logging::NodeLog,
) {
    if let Err(e) = publisher.publish(message) {
        log.warn(format!("{topic}: not published: {e}"));
    }
}

/// Files of the repository the unit tests read.
#[cfg(test)]
pub(crate) mod test_files {
    use cdpm_core::Robot;

    /// `path` from the repository root.
    pub fn repo(path: &str) -> String {
        format!("{}/../../{path}", env!("CARGO_MANIFEST_DIR"))
    }

    /// The thesis robot (Tables 2 and 4).
    pub fn thesis() -> Robot {
        Robot::load(repo("params/robots/thesis_8cable.yaml")).unwrap()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn poses_cross_to_messages_and_back_bit_for_bit() {
        let pose = Pose::from_xyz_rpy([3.5, 2.25, 4.0], [0.1, -0.2, 0.3]);
        assert_eq!(pose_from_msg(&pose_to_msg(&pose)).unwrap(), pose);
    }

    #[test]
    fn every_node_declares_valid_names_with_defaults_inside_their_bounds() {
        use cdpm_ros::params::{NodeConfig, check_declarations};
        let declarations = [
            ("cdpm_plant", plant::PlantConfig::default().declare()),
            (
                "cdpm_trajectory",
                trajectory::TrajectoryConfig::default().declare(),
            ),
            (
                "cdpm_collision_monitor",
                collision::CollisionConfig::default().declare(),
            ),
            (
                "cdpm_reconfiguration",
                reconfiguration::ReconfigurationConfig::default().declare(),
            ),
            (
                "cdpm_kinematics",
                kinematics::KinematicsConfig::default().declare(),
            ),
            ("cdpm_tension", tension::TensionConfig::default().declare()),
        ];
        for (node, specs) in declarations {
            check_declarations(&specs).unwrap_or_else(|e| panic!("{node}: {e}"));
        }
    }

    #[test]
    fn a_node_without_its_robot_file_names_the_parameter() {
        use cdpm_ros::params::NodeConfig;
        let parameters = Parameters::defaults(kinematics::KinematicsConfig::default().declare());
        let err = kinematics::KinematicsConfig::from_parameters(&parameters).unwrap_err();
        assert_eq!(
            err.to_string(),
            "config: parameter 'robot_file': not set; give it with -p robot_file:=…"
        );
    }

    #[test]
    fn a_bad_message_pose_says_why() {
        let mut message = pose_to_msg(&Pose::from_position([1.0, 1.0, 1.0].into()));
        message.position.x = f64::NAN;
        assert_eq!(
            pose_from_msg(&message).unwrap_err(),
            "position.x is not finite (NaN)"
        );
    }
}
