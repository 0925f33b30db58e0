//! `cdpm_plant`: the hardware stand-in. Winches follow their length commands at up to
//! `winch_max_speed`; carriages follow their set-points ideally (`rail_model: ideal`) or as
//! second-order systems with speed, acceleration and mechanical limits, kept in order with the
//! minimum gap on a shared rail (thesis 4.3). The platform pose is the forward kinematics of
//! the actual lengths and carriages, and the tensions reported are the allocation there.
//!
//! The plant holds (brakes: nothing moves) and says why on an e-stop, on winch commands older
//! than `command_timeout_s` (realtime), when the commanded state would leave the platform
//! wrench-infeasible, and when the forward kinematics does not converge.

use cdpm_core::fk::{FkOptions, ForwardKinematics};
use cdpm_core::tension::{Method, Objective, TensionAllocator};
use cdpm_core::{CableGeometry, Pose, Robot};
use cdpm_msgs::builtin_interfaces::Time;
use cdpm_msgs::cdpm::{RailCommand, WinchCommand};
use cdpm_msgs::diagnostic_msgs::KeyValue;
use cdpm_msgs::rosgraph_msgs::Clock;
use cdpm_msgs::sensor_msgs::JointState;
use cdpm_msgs::std_msgs::{Bool, Header};
use cdpm_ros::RosNode;
use cdpm_ros::diagnostics::Level;
use cdpm_ros::names;
use cdpm_ros::params::{NodeConfig, ParamError, ParamSpec, ParamValue, Parameters};
use futures::StreamExt;

/// Largest forward-kinematics residual of a state the plant accepts (m). Commanded lengths fit
/// the actual carriages only approximately while carriages lag their set-points; the platform
/// then sits at the best fit. Beyond this the commanded lengths fit no pose at all (a fault).
pub const FK_RESIDUAL_TOLERANCE_M: f64 = 0.05;

/// Relative slack on the winch speed limit, for steps that differ from it in the last bits.
const WINCH_SPEED_SLACK: f64 = 1e-9;

/// Shrinking steps when a move is faster than the winches allow; each lands within 0.1 % of
/// the limit, so two or three suffice.
const SPEED_LIMIT_ITERATIONS: usize = 8;

/// Integration step of the carriage dynamics (s).
const CARRIAGE_SUBSTEP_S: f64 = 1e-3;

/// How carriages follow their set-points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RailModel {
    /// At the set-point at the next tick.
    Ideal,
    /// `z'' = ωn²(u − z) − 2ζωn z'`, with the robot's speed and acceleration limits.
    SecondOrder {
        /// Damping ratio ζ.
        damping: f64,
        /// Natural frequency ωn (rad/s).
        natural_frequency: f64,
    },
}

/// The plant's state.
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    /// Cable lengths, m.
    pub lengths: Vec<f64>,
    /// Their rates, m/s.
    pub length_rates: Vec<f64>,
    /// Carriage heights, m.
    pub heights: Vec<f64>,
    /// Their rates, m/s.
    pub height_rates: Vec<f64>,
    /// Platform pose (forward kinematics of the above).
    pub pose: Pose,
    /// Model tensions at that pose, N.
    pub tensions: Vec<f64>,
}

/// Why the plant holds.
#[derive(Debug, Clone, PartialEq)]
pub enum Hold {
    /// `estop` is true.
    Estop,
    /// No winch command for longer than the timeout.
    StaleCommand {
        /// Its age, s.
        age_s: f64,
    },
    /// The commanded state leaves the platform wrench-infeasible.
    Infeasible,
    /// Forward kinematics did not converge, or the commanded lengths fit no pose.
    FkDiverged {
        /// Its residual, m.
        residual_m: f64,
    },
}

impl std::fmt::Display for Hold {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Estop => write!(f, "holding: estop"),
            Self::StaleCommand { age_s } => {
                write!(f, "holding: the last winch command is {age_s:.3} s old")
            }
            Self::Infeasible => write!(f, "holding: the commanded state is not wrench-feasible"),
            Self::FkDiverged { residual_m } => {
                write!(
                    f,
                    "holding: forward kinematics did not converge (residual {residual_m:.3e} m)"
                )
            }
        }
    }
}

/// The simulated robot.
#[derive(Debug)]
pub struct Plant {
    robot: Robot,
    model: RailModel,
    state: State,
    fk: ForwardKinematics,
    fk_options: FkOptions,
    allocator: TensionAllocator,
    geometry: CableGeometry,
}

impl Plant {
    /// A plant at rest at `pose` with carriages at `heights` (checked by the caller).
    pub fn new(
        robot: &Robot,
        model: RailModel,
        pose: Pose,
        heights: &[f64],
    ) -> Result<Self, String> {
        let mut geometry = CableGeometry::new(robot);
        geometry.update(robot, &pose, heights);
        let mut allocator = TensionAllocator::new(robot, Objective::MinimumNorm);
        let allocation = allocator.solve(&geometry.structure, Method::Fast);
        if !allocation.feasible {
            return Err(format!(
                "the initial pose {:?} is not wrench-feasible",
                pose.position.as_slice()
            ));
        }
        let n = robot.cable_count();
        let state = State {
            lengths: geometry.lengths.clone(),
            length_rates: vec![0.0; n],
            heights: heights.to_vec(),
            height_rates: vec![0.0; n],
            pose,
            tensions: allocation.tensions.clone(),
        };
        Ok(Self {
            robot: robot.clone(),
            model,
            state,
            fk: ForwardKinematics::new(robot),
            fk_options: FkOptions::new(robot),
            allocator,
            geometry,
        })
    }

    /// The current state.
    pub fn state(&self) -> &State {
        &self.state
    }

    /// Holds for one tick of `dt` s: nothing moves.
    pub fn hold(&mut self) {
        self.state.length_rates.fill(0.0);
        self.state.height_rates.fill(0.0);
    }

    /// Advances `dt` s towards winch `lengths` and carriage `setpoints`, or holds and says why.
    ///
    /// The commanded lengths must fit a pose (their forward kinematics). When reaching it would
    /// take a winch past `winch_max_speed`, the platform moves along the straight line towards
    /// it as far as the fastest winch allows, so the cables stay consistent with a pose.
    pub fn step(&mut self, dt: f64, lengths: &[f64], setpoints: &[f64]) -> Result<(), Hold> {
        let robot = &self.robot;
        let (heights, height_rates) = match self.model {
            RailModel::Ideal => (setpoints.to_vec(), self.ideal_rates(setpoints, dt)),
            RailModel::SecondOrder {
                damping,
                natural_frequency,
            } => carriage_dynamics(
                robot,
                &self.state.heights,
                &self.state.height_rates,
                setpoints,
                dt,
                damping,
                natural_frequency,
            ),
        };
        let target = self
            .fk
            .solve(robot, lengths, &heights, &self.state.pose, &self.fk_options);
        if !target.converged || target.residual_norm > FK_RESIDUAL_TOLERANCE_M {
            self.hold();
            return Err(Hold::FkDiverged {
                residual_m: target.residual_norm,
            });
        }
        let max_step = robot.actuators.winch_max_speed * dt * (1.0 + WINCH_SPEED_SLACK);
        let fastest = |new: &[f64]| {
            new.iter()
                .zip(&self.state.lengths)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
        };
        let (pose, new_lengths) = if fastest(lengths) <= max_step {
            (target.pose, lengths.to_vec())
        } else {
            let mut fraction = 1.0;
            let mut pose = target.pose;
            for _ in 0..SPEED_LIMIT_ITERATIONS {
                pose = Pose {
                    position: self
                        .state
                        .pose
                        .position
                        .lerp(&target.pose.position, fraction),
                    orientation: self
                        .state
                        .pose
                        .orientation
                        .slerp(&target.pose.orientation, fraction),
                };
                self.geometry.update(robot, &pose, &heights);
                let step = fastest(&self.geometry.lengths);
                if step <= max_step {
                    break;
                }
                fraction *= max_step / step * 0.999;
            }
            (pose, self.geometry.lengths.clone())
        };
        self.geometry.update(robot, &pose, &heights);
        let allocation = self.allocator.solve(&self.geometry.structure, Method::Fast);
        if !allocation.feasible {
            self.hold();
            return Err(Hold::Infeasible);
        }
        let tensions = allocation.tensions.clone();
        let length_rates = new_lengths
            .iter()
            .zip(&self.state.lengths)
            .map(|(a, b)| (a - b) / dt)
            .collect();
        self.state = State {
            lengths: new_lengths,
            length_rates,
            heights,
            height_rates,
            pose,
            tensions,
        };
        Ok(())
    }

    fn ideal_rates(&self, setpoints: &[f64], dt: f64) -> Vec<f64> {
        setpoints
            .iter()
            .zip(&self.state.heights)
            .map(|(a, b)| (a - b) / dt)
            .collect()
    }
}

/// Carriages after `dt` s of following `setpoints` as second-order systems
/// (`z'' = ωn²(u − z) − 2ζωn z'`), integrated in 1 ms steps (semi-implicit Euler) within the
/// robot's speed, acceleration and z limits, with order and gap kept on each shared rail.
/// Returns heights and rates.
pub fn carriage_dynamics(
    robot: &Robot,
    heights: &[f64],
    rates: &[f64],
    setpoints: &[f64],
    dt: f64,
    damping: f64,
    omega: f64,
) -> (Vec<f64>, Vec<f64>) {
    let (v_max, a_max) = (
        robot.actuators.carriage_max_speed,
        robot.actuators.carriage_max_accel,
    );
    let mut z = heights.to_vec();
    let mut v = rates.to_vec();
    let substeps = (dt / CARRIAGE_SUBSTEP_S).ceil().max(1.0) as usize;
    let h = dt / substeps as f64;
    for _ in 0..substeps {
        for i in 0..z.len() {
            let limits = robot.cables[i].z_limits;
            let accel = (omega * omega * (setpoints[i] - z[i]) - 2.0 * damping * omega * v[i])
                .clamp(-a_max, a_max);
            v[i] = (v[i] + accel * h).clamp(-v_max, v_max);
            z[i] += v[i] * h;
            if z[i] <= limits.min || z[i] >= limits.max {
                z[i] = z[i].clamp(limits.min, limits.max);
                v[i] = 0.0;
            }
        }
        for rail in &robot.rails {
            for pair in rail.cables.windows(2) {
                let (lower, upper) = (pair[0], pair[1]);
                let gap = robot.actuators.carriage_min_gap;
                if z[upper] - z[lower] < gap {
                    // The carriages meet: they stop against each other, centred where they met.
                    let middle = 0.5 * (z[upper] + z[lower]);
                    z[lower] = middle - 0.5 * gap;
                    z[upper] = middle + 0.5 * gap;
                    v[lower] = v[lower].min(0.0);
                    v[upper] = v[upper].max(0.0);
                    // Against an end stop, both are pushed back inside.
                    let below = robot.cables[lower].z_limits.min - z[lower];
                    let above = z[upper] - robot.cables[upper].z_limits.max;
                    let shift = below.max(0.0) - above.max(0.0);
                    z[lower] += shift;
                    z[upper] += shift;
                }
            }
        }
    }
    (z, v)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_files::thesis;

    fn start() -> Pose {
        Pose::from_xyz_rpy([3.5, 3.5, 4.0], [0.0; 3])
    }

    #[test]
    fn ideal_plant_follows_feasible_commands_exactly() {
        let robot = thesis();
        let mut plant =
            Plant::new(&robot, RailModel::Ideal, start(), &robot.home_heights()).unwrap();
        let target = Pose::from_xyz_rpy([3.6, 3.5, 4.0], [0.0; 3]);
        let mut heights = robot.home_heights();
        heights[0] = 7.6;
        let lengths = CableGeometry::compute(&robot, &target, &heights).lengths;
        plant.step(0.1, &lengths, &heights).unwrap();
        assert_eq!(plant.state().lengths, lengths);
        assert_eq!(plant.state().heights, heights);
        assert!((plant.state().pose.position - target.position).norm() < 1e-9);
        assert!(
            plant
                .state()
                .tensions
                .iter()
                .all(|t| (20.0..=120.0).contains(t))
        );
    }

    #[test]
    fn winches_are_speed_limited() {
        let robot = thesis();
        let mut plant =
            Plant::new(&robot, RailModel::Ideal, start(), &robot.home_heights()).unwrap();
        let before = plant.state().lengths.clone();
        let far = Pose::from_xyz_rpy([4.5, 3.5, 4.0], [0.0; 3]);
        let lengths = CableGeometry::compute(&robot, &far, &robot.home_heights()).lengths;
        plant.step(0.1, &lengths, &robot.home_heights()).unwrap();
        let fastest = plant
            .state()
            .lengths
            .iter()
            .zip(&before)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(fastest <= robot.actuators.winch_max_speed * 0.1 * (1.0 + 1e-9));
        assert!(
            fastest > 0.95 * robot.actuators.winch_max_speed * 0.1,
            "about as fast as allowed: {fastest}"
        );
        // Still a pose: the platform moved along the line towards the target.
        let moved = plant.state().pose.position - start().position;
        assert!(
            moved.x > 0.0 && moved.y.abs() < 1e-9 && moved.z.abs() < 1e-9,
            "{moved:?}"
        );
    }

    #[test]
    fn second_order_carriages_settle_within_limits_and_keep_their_gap() {
        let robot = thesis();
        let omega = 2.0 * std::f64::consts::PI * 2.0;
        let (mut z, mut v) = (robot.home_heights(), vec![0.0; 8]);
        let mut setpoints = robot.home_heights();
        setpoints[0] = 8.0; // cable_1 up 0.5 m
        let mut peak_speed: f64 = 0.0;
        let mut overshoot: f64 = 0.0;
        for _ in 0..40 {
            (z, v) = carriage_dynamics(&robot, &z, &v, &setpoints, 0.1, 0.7, omega);
            peak_speed = peak_speed.max(v[0].abs());
            overshoot = overshoot.max(z[0] - 8.0);
            robot.check_heights(&z).unwrap();
        }
        assert!((z[0] - 8.0).abs() < 1e-3, "settled: {}", z[0]);
        assert!(peak_speed <= robot.actuators.carriage_max_speed + 1e-12);
        // ζ = 0.7 overshoots by about 4.6 % of the step.
        assert!(
            overshoot > 0.0 && overshoot < 0.06 * 0.5,
            "overshoot {overshoot}"
        );
        // Drive cable_2's carriage (below cable_1's on the same rail) into cable_1's.
        setpoints[1] = 9.5;
        for _ in 0..40 {
            (z, v) = carriage_dynamics(&robot, &z, &v, &setpoints, 0.1, 0.7, omega);
            assert!(
                z[0] - z[1] >= robot.actuators.carriage_min_gap - 1e-9,
                "gap kept: {z:?}"
            );
            robot.check_heights(&z).unwrap();
        }
    }

    #[test]
    fn an_infeasible_command_holds_and_says_why() {
        let robot = thesis();
        let mut plant =
            Plant::new(&robot, RailModel::Ideal, start(), &robot.home_heights()).unwrap();
        let before = plant.state().clone();
        // Turned 0.9 rad about z the platform cannot be balanced within 20–120 N.
        let turned = Pose::from_xyz_rpy([3.5, 3.5, 4.0], [0.0, 0.0, 0.9]);
        let lengths = CableGeometry::compute(&robot, &turned, &robot.home_heights()).lengths;
        let hold = plant
            .step(0.1, &lengths, &robot.home_heights())
            .unwrap_err();
        assert!(
            matches!(hold, Hold::Infeasible | Hold::FkDiverged { .. }),
            "{hold}"
        );
        assert_eq!(plant.state().lengths, before.lengths, "nothing moved");
        assert_eq!(Hold::Estop.to_string(), "holding: estop");
    }
}

/// Parameters of `cdpm_plant`.
#[derive(Clone, Debug, PartialEq)]
pub struct PlantConfig {
    /// Robot file.
    pub robot_file: String,
    /// `lockstep` (wait for every command of a tick) or `realtime` (wall-clock ticks).
    pub mode: String,
    /// Tick rate, Hz.
    pub rate_hz: f64,
    /// Ticks to run, then stop (0: until stopped).
    pub ticks: i64,
    /// Lockstep: longest wait for a tick's commands before the run aborts, s (wall clock).
    pub lockstep_timeout_s: f64,
    /// Realtime: winch commands older than this hold the plant, s (wall clock).
    pub command_timeout_s: f64,
    /// `ideal` or `second_order`.
    pub rail_model: String,
    /// Second-order carriages: damping ratio.
    pub damping: f64,
    /// Second-order carriages: natural frequency, Hz.
    pub natural_frequency_hz: f64,
    /// Initial pose: x, y, z (m), roll, pitch, yaw (rad).
    pub initial_pose: Pose,
    /// Initial carriage heights, m (empty: the robot file's home heights).
    pub initial_heights: Vec<f64>,
}

impl Default for PlantConfig {
    fn default() -> Self {
        Self {
            robot_file: String::new(),
            mode: "lockstep".into(),
            rate_hz: 10.0,
            ticks: 0,
            lockstep_timeout_s: 10.0,
            command_timeout_s: 0.5,
            rail_model: "ideal".into(),
            damping: 0.7,
            natural_frequency_hz: 2.0,
            initial_pose: Pose::from_xyz_rpy([3.5, 3.5, 4.0], [0.0; 3]),
            initial_heights: Vec::new(),
        }
    }
}

impl NodeConfig for PlantConfig {
    fn declare(&self) -> Vec<ParamSpec> {
        vec![
            crate::robot_file_spec(&self.robot_file),
            ParamSpec::new(
                "mode",
                ParamValue::String(self.mode.clone()),
                "lockstep: wait for each tick's commands; realtime: wall-clock ticks",
            )
            .choices(&["lockstep", "realtime"]),
            ParamSpec::new("rate_hz", ParamValue::Double(self.rate_hz), "tick rate, Hz")
                .double_range(0.1, 10_000.0),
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
                "command_timeout_s",
                ParamValue::Double(self.command_timeout_s),
                "realtime: winch commands older than this hold the plant, s",
            )
            .double_range(0.001, 3600.0)
            .live(),
            ParamSpec::new(
                "rail_model",
                ParamValue::String(self.rail_model.clone()),
                "ideal carriages, or second-order with the robot's limits",
            )
            .choices(&["ideal", "second_order"]),
            ParamSpec::new(
                "damping",
                ParamValue::Double(self.damping),
                "second-order carriages: damping ratio",
            )
            .double_range(0.01, 10.0),
            ParamSpec::new(
                "natural_frequency_hz",
                ParamValue::Double(self.natural_frequency_hz),
                "second-order carriages: natural frequency, Hz",
            )
            .double_range(0.01, 1000.0),
            ParamSpec::new(
                "initial_pose",
                ParamValue::DoubleArray(crate::pose_values(&self.initial_pose)),
                "initial pose: x, y, z (m), roll, pitch, yaw (rad)",
            )
            .double_range(-1e7, 1e7),
            ParamSpec::new(
                "initial_heights",
                ParamValue::DoubleArray(self.initial_heights.clone()),
                "initial carriage heights, m (empty: home heights)",
            )
            .double_range(-1e7, 1e7),
        ]
    }

    fn from_parameters(p: &Parameters) -> Result<Self, ParamError> {
        Ok(Self {
            robot_file: crate::robot_file_param(p)?,
            mode: p.string("mode")?,
            rate_hz: p.double("rate_hz")?,
            ticks: p.integer("ticks")?,
            lockstep_timeout_s: p.double("lockstep_timeout_s")?,
            command_timeout_s: p.double("command_timeout_s")?,
            rail_model: p.string("rail_model")?,
            damping: p.double("damping")?,
            natural_frequency_hz: p.double("natural_frequency_hz")?,
            initial_pose: crate::pose_param(p, "initial_pose")?,
            initial_heights: p.doubles("initial_heights")?,
        })
    }
}

/// The latest commands the plant has received.
#[derive(Default)]
struct Inputs {
    winch: Option<(WinchCommand, std::time::Instant)>,
    rail: Option<RailCommand>,
    estop: bool,
}

impl Inputs {
    fn ready_for(&self, stamp: Time) -> bool {
        self.winch
            .as_ref()
            .is_some_and(|(w, _)| w.header.stamp == stamp)
            && self.rail.as_ref().is_some_and(|r| r.header.stamp == stamp)
    }
}

/// Runs the plant: `/clock` and `joint_states` each tick, applying the tick's commands.
pub async fn serve(node: &mut RosNode<PlantConfig>) -> Result<(), String> {
    let config = node.config();
    let robot = crate::load_robot(&config.robot_file)?;
    let log = node.log().clone();
    let heights = if config.initial_heights.is_empty() {
        robot.home_heights()
    } else {
        config.initial_heights.clone()
    };
    robot
        .check_heights(&heights)
        .map_err(|e| format!("initial_heights: {e}"))?;
    let model = if config.rail_model == "ideal" {
        RailModel::Ideal
    } else {
        RailModel::SecondOrder {
            damping: config.damping,
            natural_frequency: 2.0 * std::f64::consts::PI * config.natural_frequency_hz,
        }
    };
    let mut plant = Plant::new(&robot, model, config.initial_pose, &heights)
        .map_err(|e| format!("initial_pose: {e}"))?;
    let clock = node.publisher::<Clock>(&names::CLOCK)?;
    let joint_states = node.publisher::<JointState>(&names::JOINT_STATES)?;
    let winch = node.subscription::<WinchCommand>(&names::WINCH_CMD)?;
    let rail = node.subscription::<RailCommand>(&names::RAIL_CMD)?;
    let estop = node.subscription::<Bool>(&names::ESTOP)?;
    let names_of_joints = crate::joints::joint_names(&robot);
    let lockstep = config.mode == "lockstep";
    let dt_ns = (1e9 / config.rate_hz).round() as i64;
    let dt = dt_ns as f64 / 1e9;
    let updates = node.config_updates();
    let mut inputs = Inputs::default();
    let mut winch_stream = std::pin::pin!(winch.async_stream());
    let mut rail_stream = std::pin::pin!(rail.async_stream());
    let mut estop_stream = std::pin::pin!(estop.async_stream());
    let mut pacer = tokio::time::interval(std::time::Duration::from_nanos(dt_ns as u64));
    pacer.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    let (mut holds, mut misses) = (0_u64, 0_u64);
    let mut k: i64 = 0;
    loop {
        let stamp = Time::from_nanos(k * dt_ns);
        let state = plant.state();
        let header = Header::new(stamp, "");
        crate::publish(&clock, "/clock", Clock { clock: stamp }, &log);
        let message = crate::joints::joint_state(
            header,
            &names_of_joints,
            &state.lengths,
            &state.length_rates,
            &state.tensions,
            &state.heights,
            &state.height_rates,
        );
        crate::publish(&joint_states, "joint_states", message, &log);

        // Wait for this tick's commands (lockstep) or for the next tick (realtime).
        let deadline = tokio::time::sleep(std::time::Duration::from_secs_f64(
            config.lockstep_timeout_s,
        ));
        let mut deadline = std::pin::pin!(deadline);
        loop {
            if lockstep && inputs.ready_for(stamp) {
                break;
            }
            tokio::select! {
                received = winch_stream.next() => match received {
                    Some(Ok((command, _))) => inputs.winch = Some((command, std::time::Instant::now())),
                    Some(Err(e)) => log.warn(format!("winch_cmd: dropped a sample that does not decode: {e}")),
                    None => return Err("winch_cmd subscription ended".into()),
                },
                received = rail_stream.next() => match received {
                    Some(Ok((command, _))) => inputs.rail = Some(command),
                    Some(Err(e)) => log.warn(format!("rail_cmd: dropped a sample that does not decode: {e}")),
                    None => return Err("rail_cmd subscription ended".into()),
                },
                received = estop_stream.next() => match received {
                    Some(Ok((message, _))) => inputs.estop = message.data,
                    Some(Err(e)) => log.warn(format!("estop: dropped a sample that does not decode: {e}")),
                    None => return Err("estop subscription ended".into()),
                },
                _ = pacer.tick(), if !lockstep => break,
                _ = &mut deadline, if lockstep => {
                    let missing: Vec<&str> = [
                        ("winch_cmd", inputs.winch.as_ref().is_some_and(|(w, _)| w.header.stamp == stamp)),
                        ("rail_cmd", inputs.rail.as_ref().is_some_and(|r| r.header.stamp == stamp)),
                    ]
                    .into_iter()
                    .filter(|(_, ok)| !ok)
                    .map(|(topic, _)| topic)
                    .collect();
                    return Err(format!(
                        "lockstep: no {} for tick {k} (t = {} s) within {} s; aborting the run",
                        missing.join(" or "),
                        crate::stamp::seconds(stamp),
                        config.lockstep_timeout_s
                    ));
                }
            }
        }

        if !lockstep && !inputs.ready_for(stamp) {
            misses += 1;
        }
        let command_timeout = updates.borrow().command_timeout_s;
        let outcome = match (&inputs.winch, &inputs.rail) {
            _ if inputs.estop => Err(Hold::Estop),
            (Some((_, received)), _)
                if !lockstep && received.elapsed().as_secs_f64() > command_timeout =>
            {
                Err(Hold::StaleCommand {
                    age_s: received.elapsed().as_secs_f64(),
                })
            }
            (Some((w, _)), Some(r))
                if w.length.len() == robot.cable_count()
                    && r.height.len() == robot.cable_count() =>
            {
                plant.step(dt, &w.length, &r.height)
            }
            _ => {
                // No usable commands yet (realtime start): stand still.
                plant.hold();
                Ok(())
            }
        };
        let (level, message) = match &outcome {
            Ok(()) => (Level::Ok, format!("tick {k}")),
            Err(hold) => {
                holds += 1;
                if inputs.estop {
                    plant.hold();
                }
                log.warn(format!("tick {k}: {hold}"));
                (Level::Error, hold.to_string())
            }
        };
        node.diagnostics().update(
            level,
            message,
            vec![
                KeyValue::new("tick", k),
                KeyValue::new("holds", holds),
                KeyValue::new("missed_ticks", misses),
            ],
        );
        k += 1;
        if config.ticks > 0 && k >= config.ticks {
            log.info(format!("ran {k} ticks; done"));
            return Ok(());
        }
    }
}
