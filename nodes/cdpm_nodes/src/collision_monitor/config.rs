//! Parameters of `cdpm_collision_monitor`.

use cdpm_ros::params::{NodeConfig, ParamError, ParamSpec, ParamValue, Parameters};

use crate::params;

/// Parameters of `cdpm_collision_monitor`.
#[derive(Clone, Debug, PartialEq)]
pub struct CollisionConfig {
    /// Robot file.
    pub robot_file: String,
    /// Pairs closer than this are too close (m); reported with each pair. Live.
    pub threshold_m: f64,
    /// World frame.
    pub frame_id: String,
}

impl Default for CollisionConfig {
    fn default() -> Self {
        Self {
            robot_file: String::new(),
            threshold_m: 0.132,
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
            params::frame_id_spec(&self.frame_id),
        ]
    }

    fn from_parameters(p: &Parameters) -> Result<Self, ParamError> {
        Ok(Self {
            robot_file: params::robot_file_param(p)?,
            threshold_m: p.double("threshold_m")?,
            frame_id: p.string("frame_id")?,
        })
    }
}
