//! Parameters of `cdpm_kinematics`.

use cdpm_ros::params::{NodeConfig, ParamError, ParamSpec, Parameters};

use crate::carriages::PlantCarriages;
use crate::params;

/// Parameters of `cdpm_kinematics`.
#[derive(Clone, Debug, PartialEq)]
pub struct KinematicsConfig {
    /// Robot file.
    pub robot_file: String,
    /// World frame.
    pub frame_id: String,
    /// The plant's carriages, for their prediction.
    pub carriages: PlantCarriages,
}

impl Default for KinematicsConfig {
    fn default() -> Self {
        Self {
            robot_file: String::new(),
            frame_id: "world".into(),
            carriages: PlantCarriages::default(),
        }
    }
}

impl NodeConfig for KinematicsConfig {
    fn declare(&self) -> Vec<ParamSpec> {
        [
            params::robot_file_spec(&self.robot_file),
            params::frame_id_spec(&self.frame_id),
        ]
        .into_iter()
        .chain(self.carriages.declare())
        .collect()
    }

    fn from_parameters(p: &Parameters) -> Result<Self, ParamError> {
        Ok(Self {
            robot_file: params::robot_file_param(p)?,
            frame_id: p.string("frame_id")?,
            carriages: PlantCarriages::from_parameters(p)?,
        })
    }
}
