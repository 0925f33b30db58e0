//! Parameters of `cdpm_plant`.

use cdpm_core::Pose;
use cdpm_core::carriages::RailModelKind;
use cdpm_core::choice::Choice;
use cdpm_ros::params::{NodeConfig, ParamError, ParamSpec, ParamValue, Parameters};

use crate::params;

/// How the plant ticks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlantMode {
    /// Each tick waits for its commands: a run does not depend on timing.
    Lockstep,
    /// Ticks on the wall clock, with or without commands.
    Realtime,
}

impl Choice for PlantMode {
    const ALL: &'static [Self] = &[Self::Lockstep, Self::Realtime];

    fn name(self) -> &'static str {
        match self {
            Self::Lockstep => "lockstep",
            Self::Realtime => "realtime",
        }
    }
}

/// Parameters of `cdpm_plant`.
#[derive(Clone, Debug, PartialEq)]
pub struct PlantConfig {
    /// Robot file.
    pub robot_file: String,
    /// Lockstep or realtime ticks.
    pub mode: PlantMode,
    /// Tick rate, Hz.
    pub rate_hz: f64,
    /// Ticks to run, then stop (0: until stopped).
    pub ticks: i64,
    /// Lockstep: longest wait for a tick's commands before the run aborts, s (wall clock).
    pub lockstep_timeout_s: f64,
    /// Realtime: winch commands older than this stop the plant, s (wall clock); in both modes,
    /// after a stop, how long of refused steps commands from elsewhere are refused.
    pub command_timeout_s: f64,
    /// How the carriages follow their set-points.
    pub rail_model: RailModelKind,
    /// Initial pose: x, y, z (m), roll, pitch, yaw (rad).
    pub initial_pose: Pose,
    /// Initial carriage heights, m (empty: the robot file's home heights).
    pub initial_heights: Vec<f64>,
    /// Realtime: how many readers in other processes `joint_states` waits for before the
    /// first tick (at most [`super::READERS_WAIT`]), so that the graph and a recorder hear every
    /// tick when it happens.
    pub wait_for_readers: i64,
    /// The e-stop's dead-man: with it > 0 the plant stops when no `estop` false has come
    /// within this long, s (0: none).
    pub estop_heartbeat_s: f64,
    /// After start, how long the plant listens for a standing e-stop (published before it
    /// started, transient-local) before it accepts a reset, s.
    pub estop_listen_s: f64,
    /// Commanded lengths whose forward kinematics leaves a larger residual fit no pose with
    /// the carriages the plant has, and are refused, m.
    pub fk_residual_tolerance_m: f64,
    /// Configure and activate at start, instead of waiting unconfigured for a lifecycle
    /// manager (cdpm_launch is one).
    pub autostart: bool,
}

impl Default for PlantConfig {
    fn default() -> Self {
        Self {
            robot_file: String::new(),
            mode: PlantMode::Lockstep,
            rate_hz: 10.0,
            ticks: 0,
            lockstep_timeout_s: 10.0,
            command_timeout_s: 0.5,
            rail_model: RailModelKind::Ideal,
            initial_pose: Pose::from_xyz_rpy([3.5, 3.5, 4.0], [0.0; 3]),
            initial_heights: Vec::new(),
            wait_for_readers: 0,
            estop_heartbeat_s: 0.0,
            estop_listen_s: 1.0,
            fk_residual_tolerance_m: cdpm_core::plant::FK_RESIDUAL_TOLERANCE_M,
            autostart: false,
        }
    }
}

impl PlantConfig {
    /// The parameters a command guard shares with the plant: the robot, its tick rate and
    /// carriages, and every check of the fail-safe chain.
    pub fn shared_specs(&self) -> Vec<ParamSpec> {
        vec![
            params::robot_file_spec(&self.robot_file),
            params::rate_hz_spec(self.rate_hz, "tick rate, Hz"),
            ParamSpec::new(
                "command_timeout_s",
                ParamValue::Double(self.command_timeout_s),
                "realtime: winch commands older than this stop the plant; after a stop, how long commands from elsewhere are refused, s (safety: live only when named in live_parameters)",
            )
            .double_range(0.001, 2.0)
            .safety(),
            params::rail_model_spec(
                self.rail_model,
                "ideal carriages, or second-order drives with the robot file's dynamics and limits",
            ),
            ParamSpec::new(
                "estop_heartbeat_s",
                ParamValue::Double(self.estop_heartbeat_s),
                "the e-stop's dead-man: with it > 0, the plant stops when no estop false has come within this long, s (0: none; safety: live only when named in live_parameters)",
            )
            .double_range(0.0, 10.0)
            .safety(),
            ParamSpec::new(
                "estop_listen_s",
                ParamValue::Double(self.estop_listen_s),
                "after start, how long the plant listens for a standing e-stop (published before it started) before it accepts a reset, s",
            )
            .double_range(0.0, 10.0),
            ParamSpec::new(
                "fk_residual_tolerance_m",
                ParamValue::Double(self.fk_residual_tolerance_m),
                "commanded lengths whose forward kinematics leaves a larger residual are refused, m (legitimate runs need far less: docs/graph.md)",
            )
            .double_range(1e-9, 0.05)
            .safety(),
            cdpm_ros::lifecycle::autostart_spec(self.autostart),
        ]
    }

    /// The shared parameters' values, the others at their defaults.
    pub fn shared_from_parameters(p: &Parameters) -> Result<Self, ParamError> {
        Ok(Self {
            robot_file: params::robot_file_param(p)?,
            rate_hz: p.double("rate_hz")?,
            command_timeout_s: p.double("command_timeout_s")?,
            rail_model: params::choice_param(p, "rail_model")?,
            estop_heartbeat_s: p.double("estop_heartbeat_s")?,
            estop_listen_s: p.double("estop_listen_s")?,
            fk_residual_tolerance_m: p.double("fk_residual_tolerance_m")?,
            autostart: p.bool(cdpm_ros::lifecycle::AUTOSTART)?,
            ..Self::default()
        })
    }
}

impl NodeConfig for PlantConfig {
    fn declare(&self) -> Vec<ParamSpec> {
        let mut specs = self.shared_specs();
        specs.extend([
            params::choice_spec(
                "mode",
                self.mode,
                "lockstep: wait for each tick's commands; realtime: wall-clock ticks",
            ),
            ParamSpec::new(
                "ticks",
                ParamValue::Integer(self.ticks),
                "ticks to run, then stop (0: until stopped)",
            )
            .integer_range(0, i64::from(i32::MAX)),
            ParamSpec::new(
                "lockstep_timeout_s",
                ParamValue::Double(self.lockstep_timeout_s),
                "lockstep: longest wait for a tick's commands, s",
            )
            .double_range(0.001, 3600.0),
            ParamSpec::new(
                "initial_pose",
                ParamValue::DoubleArray(params::pose_values(&self.initial_pose)),
                "initial pose: x, y, z (m), roll, pitch, yaw (rad)",
            )
            .double_range(-1e7, 1e7),
            ParamSpec::new(
                "initial_heights",
                ParamValue::DoubleArray(self.initial_heights.clone()),
                "initial carriage heights, m (empty: home heights)",
            )
            .double_range(-1e7, 1e7),
            ParamSpec::new(
                "wait_for_readers",
                ParamValue::Integer(self.wait_for_readers),
                "realtime: readers of joint_states in other processes to wait for before the first tick (at most 10 s; cdpm_launch sets it)",
            )
            .integer_range(0, 1000),
        ]);
        specs
    }

    fn from_parameters(p: &Parameters) -> Result<Self, ParamError> {
        Ok(Self {
            mode: params::choice_param(p, "mode")?,
            ticks: p.integer("ticks")?,
            lockstep_timeout_s: p.double("lockstep_timeout_s")?,
            initial_pose: params::pose_param(p, "initial_pose")?,
            initial_heights: p.doubles("initial_heights")?,
            wait_for_readers: p.integer("wait_for_readers")?,
            ..Self::shared_from_parameters(p)?
        })
    }

    /// In realtime a winch command is one tick old when the next comes: a timeout shorter than
    /// a tick would stop the plant at every tick. (Checked at start and on every live change.)
    fn validate(&self) -> Result<(), ParamError> {
        let tick_s = crate::stamp::tick_nanos(self.rate_hz) as f64 / 1e9;
        if self.mode == PlantMode::Realtime && self.command_timeout_s < tick_s {
            return Err(ParamError::Invalid {
                origin: "config".into(),
                name: "command_timeout_s".into(),
                reason: format!(
                    "{} s is shorter than a tick at rate_hz {} ({tick_s} s): every tick would stop the plant",
                    self.command_timeout_s, self.rate_hz
                ),
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_realtime_command_timeout_shorter_than_a_tick_is_refused_at_start_and_live() {
        let realtime = PlantConfig {
            mode: PlantMode::Realtime,
            rate_hz: 10.0,
            command_timeout_s: 0.5,
            ..PlantConfig::default()
        };
        assert_eq!(realtime.validate(), Ok(()));
        let short = PlantConfig {
            command_timeout_s: 0.05,
            ..realtime.clone()
        };
        let refused = short.validate_as_update(&realtime).unwrap_err().to_string();
        assert_eq!(
            refused,
            "config: parameter 'command_timeout_s': 0.05 s is shorter than a tick at rate_hz 10 \
             (0.1 s): every tick would stop the plant"
        );
        // In lockstep a tick waits for its commands: no such relation.
        let lockstep = PlantConfig {
            mode: PlantMode::Lockstep,
            ..short
        };
        assert_eq!(lockstep.validate(), Ok(()));
    }
}
