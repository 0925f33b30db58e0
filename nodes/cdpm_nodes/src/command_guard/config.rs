//! Parameters of `cdpm_command_guard`.

use cdpm_core::choice::Choice;
use cdpm_ros::params::{NodeConfig, ParamError, ParamSpec, ParamValue, Parameters};

use super::HardwareInterface;
use crate::params;
use crate::plant::{PlantConfig, PlantMode};

/// Parameters of `cdpm_command_guard`: the plant's checks, and what the hardware takes.
#[derive(Clone, Debug, PartialEq)]
pub struct GuardConfig {
    /// The robot, its tick rate and carriages and the checks, as the plant's (realtime).
    pub plant: PlantConfig,
    /// A measured state whose lengths fit no pose within this is out of limits, m.
    pub state_residual_tolerance_m: f64,
    /// Which ros2_control controller the set-points go to.
    pub interface: HardwareInterface,
    /// The controller's joints in its order, each one of ours (empty: ours, in plant order).
    pub joints: Vec<String>,
    /// Per hardware joint, value sent = scale · ours + offset (empty: 1 and 0).
    pub scale: Vec<f64>,
    /// See `scale`.
    pub offset: Vec<f64>,
}

impl Default for GuardConfig {
    fn default() -> Self {
        Self {
            plant: PlantConfig {
                mode: PlantMode::Realtime,
                ..PlantConfig::default()
            },
            state_residual_tolerance_m: 1e-3,
            interface: HardwareInterface::ForwardCommand,
            joints: Vec::new(),
            scale: Vec::new(),
            offset: Vec::new(),
        }
    }
}

impl Choice for HardwareInterface {
    const ALL: &'static [Self] = &[Self::ForwardCommand, Self::JointTrajectory];

    fn name(self) -> &'static str {
        match self {
            Self::ForwardCommand => "forward_command",
            Self::JointTrajectory => "joint_trajectory",
        }
    }
}

impl NodeConfig for GuardConfig {
    fn declare(&self) -> Vec<ParamSpec> {
        let mut specs = self.plant.shared_specs();
        specs.extend([
            ParamSpec::new(
                "state_residual_tolerance_m",
                ParamValue::Double(self.state_residual_tolerance_m),
                "measured joint_states whose lengths fit no pose within this are out of limits and stop the robot, m",
            )
            .double_range(1e-9, 0.05)
            .safety(),
            params::choice_spec(
                "hardware_interface",
                self.interface,
                "forward_command: std_msgs/Float64MultiArray on hardware_commands; joint_trajectory: trajectory_msgs/JointTrajectory on hardware_trajectory",
            ),
            ParamSpec::new(
                "hardware_joints",
                ParamValue::StringArray(self.joints.clone()),
                "the controller's joints in its order, each a cable or carriage joint of ours (empty: all, cables then carriages)",
            ),
            ParamSpec::new(
                "hardware_scale",
                ParamValue::DoubleArray(self.scale.clone()),
                "per hardware joint, value sent = scale * metres + offset (empty: 1 each), e.g. 1/r for a drum of radius r",
            )
            .double_range(-1e7, 1e7),
            ParamSpec::new(
                "hardware_offset",
                ParamValue::DoubleArray(self.offset.clone()),
                "per hardware joint, see hardware_scale (empty: 0 each)",
            )
            .double_range(-1e7, 1e7),
        ]);
        specs
    }

    fn from_parameters(p: &Parameters) -> Result<Self, ParamError> {
        Ok(Self {
            plant: PlantConfig {
                mode: PlantMode::Realtime,
                ..PlantConfig::shared_from_parameters(p)?
            },
            state_residual_tolerance_m: p.double("state_residual_tolerance_m")?,
            interface: params::choice_param(p, "hardware_interface")?,
            joints: p.strings("hardware_joints")?,
            scale: p.doubles("hardware_scale")?,
            offset: p.doubles("hardware_offset")?,
        })
    }

    fn validate(&self) -> Result<(), ParamError> {
        self.plant.validate()?;
        let joints = if self.joints.is_empty() {
            None
        } else {
            Some(self.joints.len())
        };
        for (name, values) in [
            ("hardware_scale", &self.scale),
            ("hardware_offset", &self.offset),
        ] {
            if let Some(joints) = joints.filter(|n| !values.is_empty() && values.len() != *n) {
                return Err(ParamError::Invalid {
                    origin: "config".into(),
                    name: name.into(),
                    reason: format!("{} values for the {joints} hardware_joints", values.len()),
                });
            }
        }
        if self.scale.contains(&0.0) {
            return Err(ParamError::Invalid {
                origin: "config".into(),
                name: "hardware_scale".into(),
                reason: "a scale of 0 sends the same set-point wherever the robot goes".into(),
            });
        }
        Ok(())
    }
}

impl crate::Reconfigure<GuardConfig> for super::GuardTick {
    fn reconfigure(&mut self, config: &GuardConfig) {
        self.reconfigure_plant(&config.plant);
        self.set_state_tolerance(config.state_residual_tolerance_m);
    }
}
