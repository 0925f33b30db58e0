//! Parameters of `cdpm_collision_monitor`.

use cdpm_core::Pose;
use cdpm_ros::params::{NodeConfig, ParamError, ParamSpec, ParamValue, Parameters};

use super::skeletons::{Frames, SkeletonInput};
use crate::params;

/// Parameters of `cdpm_collision_monitor`.
#[derive(Clone, Debug, PartialEq)]
pub struct CollisionConfig {
    /// Robot file.
    pub robot_file: String,
    /// Pairs closer than this are too close (m); reported with each pair. Live.
    pub threshold_m: f64,
    /// Cables closer than this to a limb are too close (m). Live.
    pub human_threshold_m: f64,
    /// Which tracker's skeletons are read.
    pub skeleton_input: SkeletonInput,
    /// A skeleton older than this at a tick leaves the people unknown (s). Live.
    pub skeleton_timeout_s: f64,
    /// Added to every limb's radius (m). Live.
    pub tracker_uncertainty_m: f64,
    /// The tracker's frame, placed in the world by `tracker_pose` (empty: skeletons come in
    /// the world frame).
    pub tracker_frame: String,
    /// Where `tracker_frame` is in the world.
    pub tracker_pose: Pose,
    /// World frame.
    pub frame_id: String,
}

impl CollisionConfig {
    /// The frames skeletons may come in.
    pub fn frames(&self) -> Frames {
        Frames {
            world: self.frame_id.clone(),
            tracker: (self.tracker_frame.clone(), self.tracker_pose),
        }
    }
}

impl Default for CollisionConfig {
    fn default() -> Self {
        Self {
            robot_file: String::new(),
            threshold_m: 0.132,
            human_threshold_m: 0.35,
            skeleton_input: SkeletonInput::None,
            skeleton_timeout_s: 0.5,
            tracker_uncertainty_m: 0.05,
            tracker_frame: String::new(),
            tracker_pose: Pose::from_xyz_rpy([0.0; 3], [0.0; 3]),
            frame_id: "world".into(),
        }
    }
}

impl NodeConfig for CollisionConfig {
    fn declare(&self) -> Vec<ParamSpec> {
        vec![
            params::robot_file_spec(&self.robot_file),
            ParamSpec::new(
                "threshold_m",
                ParamValue::Double(self.threshold_m),
                "pair distance below which cables are too close, m (safety: live only when named in live_parameters)",
            )
            .double_range(0.01, 2.0)
            .safety(),
            params::human_threshold_spec(self.human_threshold_m),
            params::choice_spec(
                "skeleton_input",
                self.skeleton_input,
                "skeleton tracker read: none, native (cdpm_msgs/HumanSkeletonArray on \
                 tracker/skeletons), azure_kinect (visualization_msgs/MarkerArray on \
                 /body_tracking_data), zed and zed_interfaces (ObjectsStamped on \
                 /zed/zed_node/body_trk/skeletons), ros4hri (hri_msgs/IdsList on \
                 /humans/bodies/tracked, joints on /tf)",
            ),
            ParamSpec::new(
                "skeleton_timeout_s",
                ParamValue::Double(self.skeleton_timeout_s),
                "a skeleton older than this at a tick holds the motion, s (safety)",
            )
            .double_range(0.01, 5.0)
            .safety(),
            ParamSpec::new(
                "tracker_uncertainty_m",
                ParamValue::Double(self.tracker_uncertainty_m),
                "added to every limb's radius: how far the tracker may misplace a joint, m \
                 (safety)",
            )
            .double_range(0.0, 0.5)
            .safety(),
            ParamSpec::new(
                "tracker_frame",
                ParamValue::String(self.tracker_frame.clone()),
                "frame of a tracker without TF, placed by tracker_pose (empty: skeletons in \
                 frame_id)",
            ),
            ParamSpec::new(
                "tracker_pose",
                ParamValue::DoubleArray(params::pose_values(&self.tracker_pose)),
                "pose of tracker_frame in frame_id: x, y, z (m), roll, pitch, yaw (rad)",
            )
            .double_range(-1e4, 1e4),
            params::frame_id_spec(&self.frame_id),
        ]
    }

    fn from_parameters(p: &Parameters) -> Result<Self, ParamError> {
        Ok(Self {
            robot_file: params::robot_file_param(p)?,
            threshold_m: p.double("threshold_m")?,
            human_threshold_m: p.double("human_threshold_m")?,
            skeleton_input: params::choice_param(p, "skeleton_input")?,
            skeleton_timeout_s: p.double("skeleton_timeout_s")?,
            tracker_uncertainty_m: p.double("tracker_uncertainty_m")?,
            tracker_frame: p.string("tracker_frame")?,
            tracker_pose: params::pose_param(p, "tracker_pose")?,
            frame_id: p.string("frame_id")?,
        })
    }
}
