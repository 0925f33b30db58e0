//! Parameters of `cdpm_markers`.

use cdpm_ros::params::{NodeConfig, ParamError, ParamSpec, Parameters};

use crate::params;

/// Parameters of `cdpm_markers`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MarkersConfig {
    /// Robot file.
    pub robot_file: String,
}

impl NodeConfig for MarkersConfig {
    fn declare(&self) -> Vec<ParamSpec> {
        vec![params::robot_file_spec(&self.robot_file)]
    }

    fn from_parameters(p: &Parameters) -> Result<Self, ParamError> {
        Ok(Self {
            robot_file: params::robot_file_param(p)?,
        })
    }
}
