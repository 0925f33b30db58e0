//! Parameters of `cdpm_kinematics`.

use cdpm_ros::params::{NodeConfig, ParamError, ParamSpec, ParamValue, Parameters};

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
    /// The interlock's hard limit: no winch motion for a tick whose `clearance` has a person
    /// this close to a cable, m (below the collision monitor's threshold, where the rule acts).
    pub human_hard_limit_m: f64,
    /// Whether each carriage's frame goes on `/tf` (not where `robot_state_publisher` puts
    /// it there from `joint_states`).
    pub carriage_tf: bool,
    /// Configure and activate at start, instead of waiting unconfigured for a lifecycle
    /// manager (cdpm_launch is one).
    pub autostart: bool,
}

impl Default for KinematicsConfig {
    fn default() -> Self {
        Self {
            robot_file: String::new(),
            frame_id: "world".into(),
            carriages: PlantCarriages::default(),
            human_hard_limit_m: 0.05,
            carriage_tf: true,
            autostart: false,
        }
    }
}

impl NodeConfig for KinematicsConfig {
    fn declare(&self) -> Vec<ParamSpec> {
        [
            params::robot_file_spec(&self.robot_file),
            params::frame_id_spec(&self.frame_id),
            ParamSpec::new(
                "human_hard_limit_m",
                ParamValue::Double(self.human_hard_limit_m),
                "interlock: no winch motion for a tick whose clearance has a person this close to a cable, m (below the collision monitor's threshold_m; safety: live only when named in live_parameters)",
            )
            .double_range(0.0, 2.0)
            .safety(),
            ParamSpec::new(
                "carriage_tf",
                ParamValue::Bool(self.carriage_tf),
                "publish rail_<i> -> <cable>_carriage on /tf at the measured heights (false where \
                 robot_state_publisher does it from joint_states and robot_description)",
            ),
            cdpm_ros::lifecycle::autostart_spec(self.autostart),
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
            human_hard_limit_m: p.double("human_hard_limit_m")?,
            carriage_tf: p.bool("carriage_tf")?,
            autostart: p.bool(cdpm_ros::lifecycle::AUTOSTART)?,
        })
    }
}
