//! The platform and the carriages on `/tf`, for RViz and every TF reader: `world` → `platform`
//! at the pose the kinematics estimates from a measured state, and each `rail_<i>` →
//! `<cable>_carriage` at that state's carriage height (unless `robot_state_publisher` does it
//! from `joint_states` and the URDF). No DDS.

use cdpm_core::Robot;
use cdpm_msgs::geometry_msgs::PoseStamped;
use cdpm_msgs::geometry_msgs::{Quaternion, Transform, TransformStamped, Vector3};
use cdpm_msgs::std_msgs::Header;
use cdpm_msgs::tf2_msgs::TFMessage;
use cdpm_ros::frames;

/// The frames of one measured state: the platform at `pose` (its header's stamp and frame),
/// and with `heights` each carriage at its height on its rail.
pub fn frames(robot: &Robot, pose: &PoseStamped, heights: Option<&[f64]>) -> TFMessage {
    let (p, q) = (pose.pose.position, pose.pose.orientation);
    let platform = TransformStamped {
        header: pose.header.clone(),
        child_frame_id: frames::PLATFORM.to_owned(),
        transform: Transform {
            translation: Vector3 {
                x: p.x,
                y: p.y,
                z: p.z,
            },
            rotation: q,
        },
    };
    let carriages = heights.into_iter().flat_map(|heights| {
        robot
            .cables
            .iter()
            .zip(heights)
            .map(|(cable, &z)| TransformStamped {
                header: Header::new(pose.header.stamp, frames::rail(cable.rail)),
                child_frame_id: frames::carriage(&cable.name),
                transform: Transform {
                    translation: Vector3 { x: 0.0, y: 0.0, z },
                    rotation: Quaternion::default(),
                },
            })
    });
    TFMessage {
        transforms: std::iter::once(platform).chain(carriages).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_files::thesis;
    use cdpm_core::Pose;

    #[test]
    fn the_platform_is_at_the_pose_and_each_carriage_at_its_height_on_its_rail() {
        let robot = thesis();
        let at = Pose::from_xyz_rpy([3.1, 3.4, 4.2], [0.05, -0.1, 0.3]);
        let pose = PoseStamped {
            header: Header::new(cdpm_msgs::builtin_interfaces::Time::from_nanos(7), "world"),
            pose: crate::pose_to_msg(&at),
        };
        let heights: Vec<f64> = (0..8).map(|k| 0.5 + k as f64).collect();
        let message = frames(&robot, &pose, Some(&heights));
        assert_eq!(message.transforms.len(), 9);
        let platform = &message.transforms[0];
        assert_eq!(
            (
                platform.header.frame_id.as_str(),
                platform.child_frame_id.as_str()
            ),
            ("world", "platform")
        );
        assert_eq!(platform.header.stamp, pose.header.stamp);
        let t = platform.transform.translation;
        assert_eq!([t.x, t.y, t.z], [3.1, 3.4, 4.2]);
        assert_eq!(platform.transform.rotation, pose.pose.orientation);
        // Cable 5 (index 4) rides rail 3.
        let carriage = &message.transforms[5];
        assert_eq!(
            (
                carriage.header.frame_id.as_str(),
                carriage.child_frame_id.as_str()
            ),
            ("rail_3", "cable_5_carriage")
        );
        assert_eq!(carriage.transform.translation.z, 4.5);
        assert_eq!(carriage.transform.rotation.w, 1.0);
        assert_eq!(frames(&robot, &pose, None).transforms.len(), 1);
    }
}
