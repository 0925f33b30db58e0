//! Parameters of `cdpm_kinematics`.

use cdpm_core::carriages::RailModelKind;
use cdpm_ros::params::{NodeConfig, ParamError, ParamSpec, Parameters};

use crate::params;

/// Parameters of `cdpm_kinematics`.
#[derive(Clone, Debug, PartialEq)]
pub struct KinematicsConfig {
    /// Robot file.
    pub robot_file: String,
    /// World frame.
    pub frame_id: String,
    /// How the plant's carriages follow their set-points.
    pub rail_model: RailModelKind,
    /// The plant's tick rate, Hz.
    pub rate_hz: f64,
}

impl Default for KinematicsConfig {
    fn default() -> Self {
        Self {
            robot_file: String::new(),
            frame_id: "world".into(),
            rail_model: RailModelKind::Ideal,
            rate_hz: 10.0,
        }
    }
}

impl NodeConfig for KinematicsConfig {
    fn declare(&self) -> Vec<ParamSpec> {
        vec![
            params::robot_file_spec(&self.robot_file),
            params::frame_id_spec(&self.frame_id),
            params::rail_model_spec(self.rail_model, PREDICTED_CARRIAGES),
            params::rate_hz_spec(self.rate_hz, PLANT_RATE),
        ]
    }

    fn from_parameters(p: &Parameters) -> Result<Self, ParamError> {
        Ok(Self {
            robot_file: params::robot_file_param(p)?,
            frame_id: p.string("frame_id")?,
            rail_model: params::choice_param(p, "rail_model")?,
            rate_hz: p.double("rate_hz")?,
        })
    }
}

/// What `rail_model` means to a controller.
pub const PREDICTED_CARRIAGES: &str =
    "the plant's carriages, predicted one tick ahead from joint_states: ideal or second_order";

/// What `rate_hz` means to a controller.
pub const PLANT_RATE: &str = "the plant's tick rate, Hz (the carriage prediction's horizon)";
