//! Parameters of `cdpm_workspace`.

use cdpm_ros::params::{NodeConfig, ParamError, ParamSpec, ParamValue, Parameters};

use crate::params;

/// Parameters of `cdpm_workspace`.
#[derive(Clone, Debug, PartialEq)]
pub struct WorkspaceConfig {
    /// Robot file.
    pub robot_file: String,
    /// Grid spacing of the quick map made first after a move, m.
    pub coarse_step_m: f64,
    /// Grid spacing of the map made once the carriages stand, m.
    pub step_m: f64,
    /// The platform's constant orientation: roll, pitch, yaw, rad.
    pub orientation_rpy: [f64; 3],
    /// A carriage that moved less than this since the last map has not moved, m.
    pub move_threshold_m: f64,
    /// Largest `workspace` message, bytes: a larger shell is not sent (the diagnostics say so).
    pub max_message_bytes: i64,
}

impl Default for WorkspaceConfig {
    fn default() -> Self {
        Self {
            robot_file: String::new(),
            coarse_step_m: 0.2,
            step_m: cdpm_core::workspace::SUMMARY_STEP_M,
            orientation_rpy: [0.0; 3],
            move_threshold_m: 1e-3,
            max_message_bytes: 512 * 1024,
        }
    }
}

impl NodeConfig for WorkspaceConfig {
    fn declare(&self) -> Vec<ParamSpec> {
        vec![
            params::robot_file_spec(&self.robot_file),
            ParamSpec::new(
                "coarse_step_m",
                ParamValue::Double(self.coarse_step_m),
                "grid spacing of the quick map made first after a carriage move, m",
            )
            .double_range(0.01, 10.0),
            ParamSpec::new(
                "step_m",
                ParamValue::Double(self.step_m),
                "grid spacing of the map made once the carriages stand, m",
            )
            .double_range(0.01, 10.0),
            ParamSpec::new(
                "orientation_rpy",
                ParamValue::DoubleArray(self.orientation_rpy.to_vec()),
                "the platform's constant orientation: roll, pitch, yaw, rad",
            ),
            ParamSpec::new(
                "move_threshold_m",
                ParamValue::Double(self.move_threshold_m),
                "a carriage that moved less than this since the last map has not moved, m",
            )
            .double_range(0.0, 1.0),
            ParamSpec::new(
                "max_message_bytes",
                ParamValue::Integer(self.max_message_bytes),
                "largest workspace message, bytes",
            )
            .integer_range(1024, 64 * 1024 * 1024),
        ]
    }

    fn from_parameters(p: &Parameters) -> Result<Self, ParamError> {
        let rpy = p.doubles("orientation_rpy")?;
        let orientation_rpy: [f64; 3] =
            rpy.as_slice().try_into().map_err(|_| ParamError::Invalid {
                origin: "config".into(),
                name: "orientation_rpy".into(),
                reason: format!("needs 3 values (roll, pitch, yaw), got {}", rpy.len()),
            })?;
        Ok(Self {
            robot_file: params::robot_file_param(p)?,
            coarse_step_m: p.double("coarse_step_m")?,
            step_m: p.double("step_m")?,
            orientation_rpy,
            move_threshold_m: p.double("move_threshold_m")?,
            max_message_bytes: p.integer("max_message_bytes")?,
        })
    }
}
