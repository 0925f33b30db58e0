//! `trajectory_msgs`: JointTrajectory, JointTrajectoryPoint.

use serde::{Deserialize, Serialize};

use crate::builtin_interfaces::Duration;
use crate::ros_message;
use crate::std_msgs::Header;

/// `trajectory_msgs/msg/JointTrajectoryPoint`: one point, parallel to the trajectory's
/// `joint_names` (an empty array: not given).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct JointTrajectoryPoint {
    /// Positions (m for prismatic joints).
    pub positions: Vec<f64>,
    /// Velocities.
    pub velocities: Vec<f64>,
    /// Accelerations.
    pub accelerations: Vec<f64>,
    /// Efforts.
    pub effort: Vec<f64>,
    /// When the point is to be reached, from the header's stamp.
    pub time_from_start: Duration,
}

/// `trajectory_msgs/msg/JointTrajectory`: what ros2_control's joint_trajectory_controller takes.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct JointTrajectory {
    /// The start time (zero: now, on arrival).
    pub header: Header,
    /// The joints, as the controller names them.
    pub joint_names: Vec<String>,
    /// The points.
    pub points: Vec<JointTrajectoryPoint>,
}

ros_message!(
    JointTrajectoryPoint,
    "trajectory_msgs",
    "JointTrajectoryPoint"
);
ros_message!(JointTrajectory, "trajectory_msgs", "JointTrajectory");
