//! The cdpm graph's nodes. Each node is a folder: `config.rs` (its typed parameters), `tick.rs`
//! (a pure step: the tick's input messages in, output messages and status out; no DDS, no async,
//! time passed in; unit-tested) and `serve.rs` (read, step, write), which its binary
//! (`src/bin/`) and the launcher's `--compose` mode both run.
//!
//! What each node reads and writes, and for which tick, is the tick contract:
//! [`cdpm_ros::contract`]. Every output of tick k is stamped with tick k's time and computed only
//! from inputs stamped k (or k − 1 where the contract says so), so a lockstep run does not depend
//! on timing.

pub mod carriages;
pub mod collision_monitor;
pub mod command_guard;
pub mod human_sim;
pub mod joints;
pub mod kinematics;
pub mod markers;
pub mod pairing;
pub mod params;
pub mod plant;
pub mod reconfiguration;
pub mod stamp;
pub mod stamp_gate;
pub mod tension;
pub mod tf_buffer;
pub mod trajectory;
pub mod workspace;

pub use params::load_robot;

/// The managed (lifecycle) nodes: the two that drive the robot, and the kinematics that
/// commands it. Each declares `autostart` and moves nothing unless active.
pub const MANAGED_NODES: [&str; 3] = ["cdpm_kinematics", "cdpm_plant", "cdpm_command_guard"];

use cdpm_core::Pose;
use cdpm_msgs::geometry_msgs;
use nalgebra::Isometry3;
use tokio::sync::watch;

/// A node's pure tick, whose live parameters follow `ros2 param set`.
pub trait Reconfigure<C> {
    /// Takes the live parameters of `config`, an accepted change.
    fn reconfigure(&mut self, config: &C);
}

/// Hands `tick` the newest accepted config, if it changed since the last call.
pub fn apply_updates<C, T: Reconfigure<C>>(updates: &mut watch::Receiver<C>, tick: &mut T) -> bool {
    let changed = updates.has_changed().unwrap_or(false);
    if changed {
        tick.reconfigure(&updates.borrow_and_update());
    }
    changed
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

    /// The scripted operator of the circular cable–human run.
    pub const CIRCULAR_OPERATOR: &str = "params/operators/circular_cable_8.yaml";

    /// That operator, loaded.
    pub fn circular_operator() -> cdpm_core::human::ScriptedOperator {
        cdpm_core::human::ScriptedOperator::load(repo(CIRCULAR_OPERATOR)).unwrap()
    }

    /// The people of a checked skeleton `message` in `frames`, as the collision monitor
    /// measures them.
    pub fn people(
        message: &cdpm_msgs::cdpm::HumanSkeletonArray,
        frames: &crate::collision_monitor::skeletons::Frames,
        tf: &crate::tf_buffer::TfBuffer,
        uncertainty_m: f64,
    ) -> Result<Vec<cdpm_core::human::Person>, String> {
        crate::collision_monitor::skeletons::measure(message, frames, tf, uncertainty_m)
            .map(|(people, _)| people)
    }

    /// Skeletons in `world` only: no tracker frame.
    pub fn world_frames() -> crate::collision_monitor::skeletons::Frames {
        crate::collision_monitor::skeletons::Frames {
            world: "world".into(),
            tracker: (
                String::new(),
                cdpm_core::Pose::from_xyz_rpy([0.0; 3], [0.0; 3]),
            ),
        }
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
                collision_monitor::CollisionConfig::default().declare(),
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
        use cdpm_ros::params::{NodeConfig, Parameters};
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
