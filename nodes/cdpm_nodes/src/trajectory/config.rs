//! Parameters of `cdpm_trajectory`.

use cdpm_core::Pose;
use cdpm_ros::params::{NodeConfig, ParamError, ParamSpec, ParamValue, Parameters};

use crate::params;

/// Parameters of `cdpm_trajectory`.
#[derive(Clone, Debug, PartialEq)]
pub struct TrajectoryConfig {
    /// Trajectory CSV (`t,x,y,z,roll,pitch,yaw`); empty: forward `target_pose` instead.
    pub trajectory_file: String,
    /// Pose commanded before an operator's first `target_pose` (x, y, z m, roll, pitch, yaw rad).
    pub initial_pose: Pose,
    /// Largest change of the speed factor per second while pausing or resuming (1/s). Live.
    pub max_speed_change_per_s: f64,
    /// Wait for `motion_hold(k−1)` before commanding tick k (lockstep with a reconfiguration node).
    pub wait_for_motion_hold: bool,
    /// A `motion_hold(k−1)` still missing once ticks this much later wait (s; only a realtime
    /// plant ticks on without commands) counts as a pause, so a lost one cannot stall the run.
    pub motion_hold_timeout_s: f64,
    /// A `target_pose` older than this (s) is not commanded; the last pose stands.
    pub target_timeout_s: f64,
    /// World frame.
    pub frame_id: String,
}

impl Default for TrajectoryConfig {
    fn default() -> Self {
        Self {
            trajectory_file: String::new(),
            initial_pose: Pose::from_xyz_rpy([3.5, 3.5, 4.0], [0.0; 3]),
            max_speed_change_per_s: 2.0,
            wait_for_motion_hold: true,
            motion_hold_timeout_s: 0.5,
            target_timeout_s: 0.5,
            frame_id: "world".into(),
        }
    }
}

impl NodeConfig for TrajectoryConfig {
    fn declare(&self) -> Vec<ParamSpec> {
        vec![
            ParamSpec::new(
                "trajectory_file",
                ParamValue::String(self.trajectory_file.clone()),
                "trajectory CSV to play; empty: forward target_pose",
            ),
            ParamSpec::new(
                "initial_pose",
                ParamValue::DoubleArray(params::pose_values(&self.initial_pose)),
                "pose before the first target_pose: x, y, z (m), roll, pitch, yaw (rad)",
            )
            .double_range(-1e7, 1e7),
            ParamSpec::new(
                "max_speed_change_per_s",
                ParamValue::Double(self.max_speed_change_per_s),
                "bound on the time-scaling deceleration, 1/s",
            )
            .double_range(0.01, 1000.0)
            .live(),
            ParamSpec::new(
                "wait_for_motion_hold",
                ParamValue::Bool(self.wait_for_motion_hold),
                "wait for motion_hold(k-1) before commanding tick k",
            ),
            ParamSpec::new(
                "motion_hold_timeout_s",
                ParamValue::Double(self.motion_hold_timeout_s),
                "a motion_hold(k-1) still missing when a tick this much later waits counts as a pause, s",
            )
            .double_range(0.001, 3600.0),
            ParamSpec::new(
                "target_timeout_s",
                ParamValue::Double(self.target_timeout_s),
                "a target_pose older than this (by its stamp on the graph's clock, else since it came) is not commanded, s (safety: live only when named in live_parameters)",
            )
            .double_range(0.001, 2.0)
            .safety(),
            params::frame_id_spec(&self.frame_id),
        ]
    }

    fn from_parameters(p: &Parameters) -> Result<Self, ParamError> {
        Ok(Self {
            trajectory_file: p.string("trajectory_file")?,
            initial_pose: params::pose_param(p, "initial_pose")?,
            max_speed_change_per_s: p.double("max_speed_change_per_s")?,
            wait_for_motion_hold: p.bool("wait_for_motion_hold")?,
            motion_hold_timeout_s: p.double("motion_hold_timeout_s")?,
            target_timeout_s: p.double("target_timeout_s")?,
            frame_id: p.string("frame_id")?,
        })
    }
}
