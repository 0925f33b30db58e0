//! `cdpm_plant`: the hardware stand-in. Winches follow their length commands at up to
//! `winch_max_speed`; carriages follow their set-points ideally (`rail_model: ideal`) or as
//! second-order systems with speed, acceleration and mechanical limits, kept in order with the
//! minimum gap on a shared rail (thesis 4.3). The platform pose is the forward kinematics of
//! the actual lengths and carriages, and the tensions reported are the allocation there.
//!
//! The plant holds (brakes: nothing moves) and says why on an e-stop, on winch commands older
//! than `command_timeout_s` (realtime), when the commanded state would leave the platform
//! wrench-infeasible, and when the forward kinematics does not converge; `plant_hold` says when
//! it starts and stops, so the trajectory can pause and resume on its path.

use cdpm_core::fk::{FkOptions, ForwardKinematics};
use cdpm_core::tension::{Method, Objective, TensionAllocator};
use cdpm_core::{CableGeometry, Pose, Robot};
use cdpm_msgs::builtin_interfaces::Time;
use cdpm_msgs::cdpm::{MotionHold, RailCommand, WinchCommand};
use cdpm_msgs::diagnostic_msgs::KeyValue;
use cdpm_msgs::geometry_msgs::PoseStamped;
use cdpm_msgs::rosgraph_msgs::Clock;
use cdpm_msgs::sensor_msgs::JointState;
use cdpm_msgs::std_msgs::{Bool, Header};
use cdpm_ros::RosNode;
use cdpm_ros::diagnostics::Level;
use cdpm_ros::names;
use cdpm_ros::params::{NodeConfig, ParamError, ParamSpec, ParamValue, Parameters};

use crate::rails::RailModel;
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
    /// After a hold, a command for somewhere other than where the platform stands.
    AwayFromStand {
        /// How far, m (position plus orientation in rad).
        away_m: f64,
    },
}

impl Hold {
    /// Whether the plant stops on it until commanded from where the platform stands (and says
    /// so on `plant_hold`): an e-stop and a lost command stream stop it; an infeasible or
    /// unfittable command only holds that tick, as the kinematics node's refusals do.
    pub fn stops(&self) -> bool {
        matches!(
            self,
            Self::Estop | Self::StaleCommand { .. } | Self::AwayFromStand { .. }
        )
    }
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
            Self::AwayFromStand { away_m } => write!(
                f,
                "holding: the command is {away_m:.3} m from where the platform stands, and after a hold only one from there moves it"
            ),
        }
    }
}

/// What the carriages do during a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Carriages<'a> {
    /// Follow these set-points (m), as the rail model says.
    Follow(&'a [f64]),
    /// Stop where they are: the winch lengths applied were not computed for where the
    /// set-points would take them.
    Brake,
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
    /// Held for a reason ([`Plant::stop`]): for this much longer (s), only a command for where
    /// it stands moves it again.
    stopped_patience_s: Option<f64>,
}

/// How near where the platform stands a command must be to end a stop, m (and rad): it is the
/// standing pose's own, to the forward kinematics' precision.
const RESUME_TOLERANCE: f64 = 1e-3;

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
            stopped_patience_s: None,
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

    /// Holds for a reason (see [`Hold`]): nothing moves, and for `patience_s` of steps the
    /// next move must be commanded from where the platform stands. A command computed before
    /// the rest of the graph knew of the hold (for the pose the trajectory had reached
    /// meanwhile, or replayed by a restarted node) keeps it holding instead of moving it there
    /// in one stroke; past the patience (a graph that cannot say where the platform stands),
    /// it moves there at the winches' speed, as without a hold.
    /// A new stop (`renew`: not a step refused under this one) starts the patience afresh.
    pub fn stop(&mut self, patience_s: f64, renew: bool) {
        self.hold();
        if renew || self.stopped_patience_s.is_none() {
            self.stopped_patience_s = Some(patience_s);
        }
    }

    /// Advances `dt` s towards winch `lengths` with the carriages doing `carriages`, or holds
    /// and says why.
    ///
    /// The commanded lengths must fit a pose (their forward kinematics). When reaching it would
    /// take a winch past `winch_max_speed`, the platform moves along the straight line towards
    /// it as far as the fastest winch allows, so the cables stay consistent with a pose.
    pub fn step(&mut self, dt: f64, lengths: &[f64], carriages: Carriages<'_>) -> Result<(), Hold> {
        let robot = &self.robot;
        let (heights, height_rates) = match carriages {
            Carriages::Follow(setpoints) => self.model.advance(
                robot,
                &self.state.heights,
                &self.state.height_rates,
                setpoints,
                dt,
            ),
            Carriages::Brake => (self.state.heights.clone(), vec![0.0; robot.cable_count()]),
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
        // (Half a nanosecond of slack: 0.5 s less five steps of 0.1 s is left at 3e-17 s.)
        if let Some(patience_s) = self.stopped_patience_s.filter(|p| *p > 0.5e-9) {
            let away = target.pose.distance_to(&self.state.pose);
            if away > RESUME_TOLERANCE {
                self.hold();
                self.stopped_patience_s = Some(patience_s - dt);
                return Err(Hold::AwayFromStand { away_m: away });
            }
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
        self.stopped_patience_s = None;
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
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_files::thesis;

    fn start() -> Pose {
        Pose::from_xyz_rpy([3.5, 3.5, 4.0], [0.0; 3])
    }

    #[test]
    fn plant_hold_is_said_on_change_with_where_the_platform_stands() {
        let mut notice = HoldNotice::default();
        let tick = |k: i64| Time::from_nanos(k * 100_000_000);
        let start = notice.notice(tick(0), None, &Ok(())).unwrap();
        assert!(!start.hold, "the first tick says it moves");
        assert_eq!(notice.notice(tick(1), Some(tick(0)), &Ok(())), None);
        // An infeasible command only holds its tick: not a stop.
        assert_eq!(
            notice.notice(tick(2), Some(tick(1)), &Err(Hold::Infeasible)),
            None
        );
        let stale = Err(Hold::StaleCommand { age_s: 0.6 });
        let first = notice.notice(tick(9), Some(tick(3)), &stale).unwrap();
        assert!(first.hold);
        assert_eq!(
            first.header.stamp,
            tick(3),
            "stands where tick 3's command put it"
        );
        assert_eq!(
            first.reason,
            "holding: the last winch command is 0.600 s old"
        );
        let older = Err(Hold::StaleCommand { age_s: 0.7 });
        assert_eq!(notice.notice(tick(10), Some(tick(3)), &older), None);
        let estop = notice
            .notice(tick(11), Some(tick(3)), &Err(Hold::Estop))
            .unwrap();
        assert_eq!(
            (estop.hold, estop.reason.as_str()),
            (true, "holding: estop")
        );
        let moving = notice.notice(tick(12), Some(tick(12)), &Ok(())).unwrap();
        assert!(!moving.hold);
        assert_eq!(moving.header.stamp, tick(12));
        assert_eq!(notice.notice(tick(13), Some(tick(13)), &Ok(())), None);
        // Stopped before any command was carried out: the platform stands at the start.
        let mut at_start = HoldNotice::default();
        let held = at_start.notice(tick(0), None, &Err(Hold::Estop)).unwrap();
        assert_eq!(held.header.stamp, Time::default());
    }

    #[test]
    fn after_a_stop_only_a_command_from_where_the_platform_stands_moves_it() {
        let robot = thesis();
        let heights = robot.home_heights();
        let mut plant = Plant::new(&robot, RailModel::Ideal, start(), &heights).unwrap();
        let lengths_at = |x: f64| {
            let pose = Pose::from_xyz_rpy([x, 3.5, 4.0], [0.0; 3]);
            CableGeometry::compute(&robot, &pose, &heights).lengths
        };
        plant
            .step(0.1, &lengths_at(3.52), Carriages::Follow(&heights))
            .unwrap();
        plant.stop(0.15, true);
        // Commanded for where the trajectory got to meanwhile: still held, nothing moves.
        let before = plant.state().clone();
        let ahead = plant.step(0.1, &lengths_at(3.56), Carriages::Follow(&heights));
        match ahead {
            Err(Hold::AwayFromStand { away_m }) => assert!((away_m - 0.04).abs() < 1e-6),
            other => panic!("{other:?}"),
        }
        assert_eq!(plant.state().pose, before.pose);
        // From where it stands: it moves again, and then follows as before.
        plant
            .step(0.1, &lengths_at(3.52), Carriages::Follow(&heights))
            .unwrap();
        plant
            .step(0.1, &lengths_at(3.56), Carriages::Follow(&heights))
            .unwrap();
        assert!((plant.state().pose.position.x - 3.56).abs() < 1e-9);
        // Stopped again, and never commanded from where it stands: after 0.5 s of patience
        // (five refused steps of 0.1 s, however the subtraction rounds) it moves on.
        plant.stop(0.5, true);
        for _ in 0..5 {
            let refused = plant.step(0.1, &lengths_at(3.6), Carriages::Follow(&heights));
            assert!(
                matches!(refused, Err(Hold::AwayFromStand { .. })),
                "{refused:?}"
            );
        }
        plant
            .step(0.1, &lengths_at(3.6), Carriages::Follow(&heights))
            .unwrap();
        assert!((plant.state().pose.position.x - 3.6).abs() < 1e-9);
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
        plant
            .step(0.1, &lengths, Carriages::Follow(&heights))
            .unwrap();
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
        plant
            .step(0.1, &lengths, Carriages::Follow(&robot.home_heights()))
            .unwrap();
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

    /// Second-order carriages lag their set-points; lengths computed for the carriages the
    /// controllers predict (the same model from the measured state) keep the platform on its
    /// path exactly, where lengths for the set-points would not.
    #[test]
    fn predicted_carriages_keep_the_platform_on_its_path_while_the_carriages_lag() {
        use crate::joints::Measured;
        use crate::rails::CarriagePrediction;
        let robot = thesis();
        let model = RailModel::named("second_order", &robot);
        let prediction = CarriagePrediction::new(model, 10.0);
        let mut plant = Plant::new(&robot, model, start(), &robot.home_heights()).unwrap();
        let mut setpoints = robot.home_heights();
        setpoints[0] += 0.3; // cable_1's carriage up 0.3 m: it takes several ticks
        let mut largest_lag: f64 = 0.0;
        for k in 1..=20 {
            let pose = Pose::from_xyz_rpy([3.5 + 0.01 * f64::from(k), 3.5, 4.0], [0.0; 3]);
            let state = plant.state();
            let measured = Measured {
                lengths: state.lengths.clone(),
                heights: state.heights.clone(),
                height_rates: state.height_rates.clone(),
            };
            let heights = prediction.after(&robot, &measured, &setpoints);
            let lengths = CableGeometry::compute(&robot, &pose, &heights).lengths;
            plant
                .step(0.1, &lengths, Carriages::Follow(&setpoints))
                .unwrap();
            assert_eq!(
                plant.state().heights,
                heights,
                "tick {k}: the prediction is the plant's"
            );
            let deviation = (plant.state().pose.position - pose.position).norm();
            assert!(deviation < 1e-9, "tick {k}: {deviation} m off the path");
            largest_lag = largest_lag.max(setpoints[0] - heights[0]);
        }
        assert!(
            largest_lag > 0.05,
            "the carriage lagged by {largest_lag} m at most"
        );

        // The control: lengths for the set-points do not fit the lagging carriage.
        let mut plant = Plant::new(&robot, model, start(), &robot.home_heights()).unwrap();
        let pose = Pose::from_xyz_rpy([3.51, 3.5, 4.0], [0.0; 3]);
        let lengths = CableGeometry::compute(&robot, &pose, &setpoints).lengths;
        let outcome = plant.step(0.1, &lengths, Carriages::Follow(&setpoints));
        let off = (plant.state().pose.position - pose.position).norm();
        assert!(outcome.is_err() || off > 1e-3, "{outcome:?}, {off} m");
    }

    /// A late tick in realtime: the carriages brake where they are.
    #[test]
    fn braked_carriages_stay_where_they_are() {
        let robot = thesis();
        let model = RailModel::named("second_order", &robot);
        let mut plant = Plant::new(&robot, model, start(), &robot.home_heights()).unwrap();
        let lengths = plant.state().lengths.clone();
        plant.step(0.1, &lengths, Carriages::Brake).unwrap();
        assert_eq!(plant.state().heights, robot.home_heights());
        assert!(plant.state().height_rates.iter().all(|r| *r == 0.0));
        assert_eq!(plant.state().lengths, lengths);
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
            .step(0.1, &lengths, Carriages::Follow(&robot.home_heights()))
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
    /// Realtime: winch commands older than this hold the plant, s (wall clock); in both modes,
    /// after a stop, how long of refused steps commands from elsewhere are refused.
    pub command_timeout_s: f64,
    /// `ideal` or `second_order`.
    pub rail_model: String,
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
            crate::rate_hz_spec(self.rate_hz, "tick rate, Hz"),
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
                "realtime: winch commands older than this hold the plant; after a stop, how long commands from elsewhere are refused, s",
            )
            .double_range(0.001, 3600.0)
            .live(),
            crate::rail_model_spec(
                &self.rail_model,
                "ideal carriages, or second-order drives with the robot file's dynamics and limits",
            ),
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
            initial_pose: crate::pose_param(p, "initial_pose")?,
            initial_heights: p.doubles("initial_heights")?,
        })
    }
}

/// Rail commands kept to find the one of a winch command's tick.
const RAIL_COMMANDS_KEPT: usize = 16;

/// The latest commands the plant has received.
#[derive(Default)]
struct Inputs {
    winch: Option<(WinchCommand, std::time::Instant)>,
    /// The latest rail commands, oldest first.
    rails: std::collections::VecDeque<RailCommand>,
    estop: bool,
}

impl Inputs {
    /// For each command topic, whether its command of tick `stamp` is in.
    fn arrived(&self, stamp: Time) -> [(&'static str, bool); 2] {
        [
            (
                "winch_cmd",
                self.winch
                    .as_ref()
                    .is_some_and(|(w, _)| w.header.stamp == stamp),
            ),
            (
                "rail_cmd",
                self.rails.iter().any(|r| r.header.stamp == stamp),
            ),
        ]
    }

    fn ready_for(&self, stamp: Time) -> bool {
        self.arrived(stamp).iter().all(|(_, arrived)| *arrived)
    }

    fn add_rail(&mut self, command: RailCommand, cables: usize) -> Result<(), String> {
        if command.height.len() != cables {
            return Err(format!(
                "{} heights for {cables} cables",
                command.height.len()
            ));
        }
        if self.rails.len() == RAIL_COMMANDS_KEPT {
            self.rails.pop_front();
        }
        self.rails.push_back(command);
        Ok(())
    }

    /// Keeps `command` if it is the newest and says whether it did: one older than the last
    /// (a restarted node replaying its history, a reordered sample) is left out, and one
    /// stamped after the current tick `now` (no tick's, so nothing could ever replace it) is
    /// refused.
    fn add_winch(
        &mut self,
        command: WinchCommand,
        cables: usize,
        now: Time,
    ) -> Result<bool, String> {
        if command.length.len() != cables {
            return Err(format!(
                "{} lengths for {cables} cables",
                command.length.len()
            ));
        }
        if command.header.stamp > now {
            return Err(format!(
                "stamped {} s, after the current tick ({} s)",
                crate::stamp::seconds(command.header.stamp),
                crate::stamp::seconds(now)
            ));
        }
        if let Some((newest, _)) = &self.winch
            && command.header.stamp < newest.header.stamp
        {
            return Ok(false);
        }
        self.winch = Some((command, std::time::Instant::now()));
        Ok(true)
    }

    /// The stamp of the newest winch command.
    fn newest_winch_stamp(&self) -> Time {
        self.winch
            .as_ref()
            .map_or(Time::default(), |(w, _)| w.header.stamp)
    }

    /// The rail command of the winch command's tick: the lengths were computed for where it
    /// takes the carriages.
    fn rail_for(&self, winch: &WinchCommand) -> Option<&RailCommand> {
        self.rails
            .iter()
            .rev()
            .find(|r| r.header.stamp == winch.header.stamp)
    }
}

/// Pose commands whose publication times are kept to match their winch commands.
const POSE_COMMANDS_KEPT: usize = 64;

/// How long the graph takes for a tick: from its `pose_cmd` published (the DDS source
/// timestamp) to its `winch_cmd` received here, on the host's wall clock.
struct CommandLatency {
    /// The latest pose commands' stamps and publication times (ns since the epoch).
    published: std::collections::VecDeque<(Time, i64)>,
    /// Latencies in µs.
    histogram: hdrhistogram::Histogram<u64>,
}

impl CommandLatency {
    fn new() -> Self {
        Self {
            published: std::collections::VecDeque::new(),
            // 1 µs to 1000 s, 3 significant digits.
            histogram: hdrhistogram::Histogram::new_with_bounds(1, 1_000_000_000, 3)
                .expect("valid histogram bounds"),
        }
    }

    fn pose_published(&mut self, stamp: Time, info: &ros2_client::MessageInfo) {
        let Some(published) = info.source_timestamp() else {
            return;
        };
        if self.published.len() == POSE_COMMANDS_KEPT {
            self.published.pop_front();
        }
        self.published.push_back((stamp, published.to_nanos()));
    }

    fn winch_received(&mut self, stamp: Time) {
        if let Some(&(_, published)) = self.published.iter().find(|(s, _)| *s == stamp) {
            let micros = ((cdpm_ros::clock::wall_time().to_nanos() - published) / 1000).max(1);
            self.histogram.saturating_record(micros as u64);
        }
    }

    /// p50, p99 and max in ms, once one tick was measured.
    fn summary(&self) -> Option<[f64; 3]> {
        (!self.histogram.is_empty()).then(|| {
            [
                self.histogram.value_at_quantile(0.5),
                self.histogram.value_at_quantile(0.99),
                self.histogram.max(),
            ]
            .map(|micros| micros as f64 / 1000.0)
        })
    }
}

/// Realtime ticks from a thread of its own: tokio's timers round to whole milliseconds, too
/// coarse at 1 kHz, where `thread::sleep` keeps to tens of microseconds. The first tick comes
/// after one period, so tick 0 lasts as long as any other; a late tick delays the next ones.
/// In lockstep there is none and no tick ever ends.
struct Pacer {
    ticks: Option<tokio::sync::mpsc::Receiver<()>>,
}

/// When the period after the one that started at `start` begins, woken at `now`: one period
/// on, or, if that is already past (the thread woke late), a period from now, so that late
/// ticks are skipped rather than bunched.
pub fn next_period_start(
    start: std::time::Instant,
    period: std::time::Duration,
    now: std::time::Instant,
) -> std::time::Instant {
    if start + period < now {
        now + period
    } else {
        start + period
    }
}

impl Pacer {
    fn start(period: std::time::Duration, realtime: bool) -> Self {
        if !realtime {
            return Self { ticks: None };
        }
        let (sender, ticks) = tokio::sync::mpsc::channel(1);
        std::thread::spawn(move || {
            let mut next = std::time::Instant::now() + period;
            loop {
                std::thread::sleep(next.saturating_duration_since(std::time::Instant::now()));
                match sender.try_send(()) {
                    Err(tokio::sync::mpsc::error::TrySendError::Closed(())) => return,
                    // Full: the plant is still on the last tick; this one is merged into it.
                    Ok(()) | Err(tokio::sync::mpsc::error::TrySendError::Full(())) => {}
                }
                next = next_period_start(next, period, std::time::Instant::now());
            }
        });
        Self { ticks: Some(ticks) }
    }

    /// The end of the current tick.
    async fn tick(&mut self) {
        match &mut self.ticks {
            // The sender lives as long as this receiver.
            Some(ticks) => drop(ticks.recv().await),
            None => futures::future::pending().await,
        }
    }
}

/// When the plant starts and stops holding, for `plant_hold`: the trajectory pauses on it and
/// resumes from where the platform stands instead of cutting across to where it would be.
#[derive(Debug, Default)]
struct HoldNotice {
    /// What was last announced: nothing yet, or the kind of stop (`None`: moving).
    announced: Option<Option<std::mem::Discriminant<Hold>>>,
}

impl HoldNotice {
    /// The `plant_hold` message for tick `tick`'s `outcome` on the first tick and whenever the
    /// plant starts, ends or changes a stop ([`Hold::stops`]; other holds count as moving).
    /// While it stops, the stamp is `standing_at`: the tick of the last command it carried out,
    /// where the platform stands (none yet: the start, time zero).
    fn notice(
        &mut self,
        tick: Time,
        standing_at: Option<Time>,
        outcome: &Result<(), Hold>,
    ) -> Option<MotionHold> {
        let stop = outcome.as_ref().err().filter(|hold| hold.stops());
        let now = stop.map(std::mem::discriminant);
        if self.announced == Some(now) {
            return None;
        }
        self.announced = Some(now);
        Some(match stop {
            Some(hold) => MotionHold {
                header: Header::new(standing_at.unwrap_or_default(), ""),
                hold: true,
                reason: hold.to_string(),
            },
            None => MotionHold {
                header: Header::new(tick, ""),
                hold: false,
                reason: String::new(),
            },
        })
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
    let model = RailModel::named(&config.rail_model, &robot);
    let mut plant = Plant::new(&robot, model, config.initial_pose, &heights)
        .map_err(|e| format!("initial_pose: {e}"))?;
    let clock = node.publisher::<Clock>(&names::CLOCK)?;
    let joint_states = node.publisher::<JointState>(&names::JOINT_STATES)?;
    let plant_hold = node.publisher::<MotionHold>(&names::PLANT_HOLD)?;
    node.publishers_ready().await?;
    let winch = node.subscription::<WinchCommand>(&names::WINCH_CMD)?;
    let rail = node.subscription::<RailCommand>(&names::RAIL_CMD)?;
    let estop = node.subscription::<Bool>(&names::ESTOP)?;
    // Only for the command latency in the diagnostics.
    let pose_cmd = node.subscription::<PoseStamped>(&names::POSE_CMD)?;
    let mut latency = CommandLatency::new();
    let names_of_joints = crate::joints::joint_names(&robot);
    let lockstep = config.mode == "lockstep";
    let dt_ns = crate::stamp::tick_nanos(config.rate_hz);
    let dt = dt_ns as f64 / 1e9;
    let updates = node.config_updates();
    let mut inputs = Inputs::default();
    let mut winch_stream = std::pin::pin!(winch.async_stream());
    let mut rail_stream = std::pin::pin!(rail.async_stream());
    let mut estop_stream = std::pin::pin!(estop.async_stream());
    let mut pose_stream = std::pin::pin!(pose_cmd.async_stream());
    let mut pacer = Pacer::start(std::time::Duration::from_nanos(dt_ns as u64), !lockstep);
    let (mut holds, mut misses, mut old_commands) = (0_u64, 0_u64, 0_u64);
    // The stamp of the winch command last applied, and of the last one carried out (the
    // platform stands where it put it).
    let mut last_applied: Option<Time> = None;
    let mut carried_out: Option<Time> = None;
    let mut hold_notice = HoldNotice::default();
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
                    Some(Ok((command, _))) => match inputs.add_winch(command, robot.cable_count(), stamp) {
                        Ok(true) => latency.winch_received(inputs.newest_winch_stamp()),
                        Ok(false) => old_commands += 1,
                        Err(e) => log.warn(format!("winch_cmd dropped: {e}")),
                    },
                    Some(Err(e)) => log.warn(format!("winch_cmd: dropped a sample that does not decode: {e}")),
                    None => return Err("winch_cmd subscription ended".into()),
                },
                received = rail_stream.next() => match received {
                    Some(Ok((command, _))) => if let Err(e) = inputs.add_rail(command, robot.cable_count()) {
                        log.warn(format!("rail_cmd dropped: {e}"));
                    },
                    Some(Err(e)) => log.warn(format!("rail_cmd: dropped a sample that does not decode: {e}")),
                    None => return Err("rail_cmd subscription ended".into()),
                },
                received = pose_stream.next() => match received {
                    Some(Ok((pose, info))) => latency.pose_published(pose.header.stamp, &info),
                    Some(Err(e)) => log.warn(format!("pose_cmd: dropped a sample that does not decode: {e}")),
                    None => return Err("pose_cmd subscription ended".into()),
                },
                received = estop_stream.next() => match received {
                    Some(Ok((message, _))) => inputs.estop = message.data,
                    Some(Err(e)) => log.warn(format!("estop: dropped a sample that does not decode: {e}")),
                    None => return Err("estop subscription ended".into()),
                },
                _ = pacer.tick() => break,
                _ = &mut deadline, if lockstep => {
                    let missing: Vec<&str> = inputs
                        .arrived(stamp)
                        .into_iter()
                        .filter(|(_, arrived)| !arrived)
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
        let outcome = match &inputs.winch {
            _ if inputs.estop => Err(Hold::Estop),
            Some((command, received)) => {
                // Old by the wall clock, or by its stamp (a restarted node replaying history).
                let age_s = received.elapsed().as_secs_f64().max(
                    crate::stamp::seconds(stamp) - crate::stamp::seconds(command.header.stamp),
                );
                if !lockstep && age_s > command_timeout {
                    Err(Hold::StaleCommand { age_s })
                } else {
                    // A command applied for the first time follows its tick's rail command, even
                    // late; applied again (realtime, no newer one came), its carriages stop
                    // rather than move on past where its lengths were computed for.
                    let fresh = last_applied < Some(command.header.stamp);
                    let carriages = match inputs.rail_for(command) {
                        Some(r) if fresh => Carriages::Follow(&r.height),
                        _ => Carriages::Brake,
                    };
                    last_applied = Some(command.header.stamp);
                    let stepped = plant.step(dt, &command.length, carriages);
                    if stepped.is_ok() {
                        carried_out = Some(command.header.stamp);
                    }
                    stepped
                }
            }
            None => {
                // No command yet (realtime start): stand still.
                plant.hold();
                Ok(())
            }
        };
        if let Some(notice) = hold_notice.notice(stamp, carried_out, &outcome) {
            crate::publish(&plant_hold, "plant_hold", notice, &log);
        }
        let (level, message) = match &outcome {
            Ok(()) => (Level::Ok, format!("tick {k}")),
            Err(hold) => {
                holds += 1;
                if hold.stops() {
                    plant.stop(command_timeout, !matches!(hold, Hold::AwayFromStand { .. }));
                } else {
                    plant.hold();
                }
                log.warn(format!("tick {k}: {hold}"));
                (Level::Error, hold.to_string())
            }
        };
        let mut values = vec![
            KeyValue::new("tick", k),
            KeyValue::new("holds", holds),
            KeyValue::new("missed_ticks", misses),
            KeyValue::new("old_winch_commands_ignored", old_commands),
        ];
        let latencies = latency.summary();
        if let Some([p50, p99, max]) = latencies {
            values.extend([
                KeyValue::new("command_latency_p50_ms", p50),
                KeyValue::new("command_latency_p99_ms", p99),
                KeyValue::new("command_latency_max_ms", max),
            ]);
        }
        node.diagnostics().update(level, message, values);
        k += 1;
        if config.ticks > 0 && k >= config.ticks {
            let timing = match latencies {
                Some([p50, p99, max]) => format!(
                    "; pose_cmd to winch_cmd latency p50 {p50:.3} ms, p99 {p99:.3} ms, max {max:.3} ms"
                ),
                None => String::new(),
            };
            log.info(format!(
                "ran {k} ticks; done: {holds} held, {misses} missed{timing}"
            ));
            return Ok(());
        }
    }
}
