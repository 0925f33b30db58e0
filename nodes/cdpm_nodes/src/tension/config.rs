//! Parameters of `cdpm_tension`.

use cdpm_core::tension::{Method, Objective};
use cdpm_ros::params::{NodeConfig, ParamError, ParamSpec, Parameters};

use crate::carriages::PlantCarriages;
use crate::params;

/// Parameters of `cdpm_tension`.
#[derive(Clone, Debug, PartialEq)]
pub struct TensionConfig {
    /// Robot file.
    pub robot_file: String,
    /// How the tensions are found. Live.
    pub method: Method,
    /// Which tensions among the feasible ones.
    pub objective: Objective,
    /// World frame.
    pub frame_id: String,
    /// The plant's carriages, for their prediction.
    pub carriages: PlantCarriages,
}

impl Default for TensionConfig {
    fn default() -> Self {
        Self {
            robot_file: String::new(),
            method: Method::Fast,
            objective: Objective::MinimumNorm,
            frame_id: "world".into(),
            carriages: PlantCarriages::default(),
        }
    }
}

impl NodeConfig for TensionConfig {
    fn declare(&self) -> Vec<ParamSpec> {
        vec![
            params::robot_file_spec(&self.robot_file),
            params::choice_spec(
                "method",
                self.method,
                "fast (exact, 8 cables), qp or lp (clarabel)",
            )
            .live(),
            params::choice_spec(
                "objective",
                self.objective,
                "minimum-norm tensions, or centred between the limits",
            ),
            params::frame_id_spec(&self.frame_id),
        ]
        .into_iter()
        .chain(self.carriages.declare())
        .collect()
    }

    fn from_parameters(p: &Parameters) -> Result<Self, ParamError> {
        Ok(Self {
            robot_file: params::robot_file_param(p)?,
            method: params::choice_param(p, "method")?,
            objective: params::choice_param(p, "objective")?,
            frame_id: p.string("frame_id")?,
            carriages: PlantCarriages::from_parameters(p)?,
        })
    }
}
