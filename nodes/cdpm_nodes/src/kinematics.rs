//! `cdpm_kinematics`: winch lengths for the commanded pose with the carriages where they will
//! be once the tick's rail command is applied (IK; with `rail_model: second_order` predicted
//! from the measured carriages with the robot file's drive dynamics), and the platform pose
//! estimated from the plant's measured lengths (FK).
//!
//! A commanded pose that fails [`validation::check`](crate::validation::check) is refused with
//! a logged reason and counted in diagnostics; the platform stays at the last good pose (its
//! lengths with this tick's carriages, or, if that fails the checks too, the last lengths).

use cdpm_core::fk::{FkOptions, FkSolution, ForwardKinematics};
use cdpm_core::tension::{Objective, TensionAllocator};
use cdpm_core::{CableGeometry, Pose, Robot};
use cdpm_msgs::builtin_interfaces::Time;
use cdpm_msgs::cdpm::{CableTensions, Clearance, RailCommand, WinchCommand};
use cdpm_msgs::diagnostic_msgs::KeyValue;
use cdpm_msgs::geometry_msgs::PoseStamped;
use cdpm_msgs::sensor_msgs::JointState;
use cdpm_msgs::std_msgs::Header;
use cdpm_ros::RosNode;
use cdpm_ros::Subscription;
use cdpm_ros::diagnostics::Level;
use cdpm_ros::logging::NodeLog;
use cdpm_ros::names;
use cdpm_ros::params::{NodeConfig, ParamError, ParamSpec, Parameters};
use futures::{Stream, StreamExt};

use crate::pairing;

use crate::rails::{CarriagePrediction, RailModel};
use crate::validation::{self, Accepted};

/// Winch commands from commanded poses.
#[derive(Debug)]
pub struct Winches {
    geometry: CableGeometry,
    allocator: TensionAllocator,
    last: Option<Accepted>,
    /// The last pose that passed the checks.
    last_pose: Option<Pose>,
    refused: u64,
}

/// Rates from `last` to `lengths` at `t_ns` (m/s).
fn rates_since(last: &Accepted, t_ns: i64, lengths: &[f64]) -> Vec<f64> {
    let dt = (t_ns - last.t_ns) as f64 / 1e9;
    lengths
        .iter()
        .zip(&last.lengths)
        .map(|(now, before)| (now - before) / dt)
        .collect()
}

/// One tick's winch command: lengths (m) and rates (m/s).
#[derive(Debug, Clone, PartialEq)]
pub struct Command {
    /// Lengths, m.
    pub lengths: Vec<f64>,
    /// Rates, m/s.
    pub rates: Vec<f64>,
    /// Why the commanded pose was refused (the platform stays at the last good pose), if it was.
    pub refused: Option<String>,
}

impl Winches {
    /// For `robot`.
    pub fn new(robot: &Robot) -> Self {
        Self {
            geometry: CableGeometry::new(robot),
            allocator: TensionAllocator::new(robot, Objective::MinimumNorm),
            last: None,
            last_pose: None,
            refused: 0,
        }
    }

    /// The command at `t_ns` for `pose` with carriages `heights`; `None` when the very first
    /// pose is refused (there is no good command yet).
    pub fn tick(
        &mut self,
        robot: &Robot,
        t_ns: i64,
        pose: &Pose,
        heights: &[f64],
    ) -> Option<Command> {
        let checked = validation::check(
            robot,
            &mut self.geometry,
            &mut self.allocator,
            t_ns,
            pose,
            heights,
            self.last.as_ref(),
        );
        match checked {
            Ok(()) => {
                let lengths = self.geometry.lengths.clone();
                let rates = match &self.last {
                    Some(last) => rates_since(last, t_ns, &lengths),
                    None => vec![0.0; lengths.len()],
                };
                self.last_pose = Some(*pose);
                self.last = Some(Accepted {
                    t_ns,
                    lengths: lengths.clone(),
                    heights: heights.to_vec(),
                });
                Some(Command {
                    lengths,
                    rates,
                    refused: None,
                })
            }
            Err(reason) => {
                self.refused += 1;
                let (last, last_pose) = (self.last.as_ref()?, self.last_pose?);
                if t_ns <= last.t_ns {
                    // A repeated or earlier stamp: the last command stands as it is.
                    return Some(Command {
                        lengths: last.lengths.clone(),
                        rates: vec![0.0; last.lengths.len()],
                        refused: Some(reason),
                    });
                }
                // The platform stays at the last good pose, with this tick's carriages (they may
                // move meanwhile): the lengths for that, if they pass the same checks.
                let stand = validation::check(
                    robot,
                    &mut self.geometry,
                    &mut self.allocator,
                    t_ns,
                    &last_pose,
                    heights,
                    Some(last),
                );
                let (lengths, stood_heights, refused) = match stand {
                    Ok(()) => (self.geometry.lengths.clone(), heights.to_vec(), reason),
                    Err(also) => (
                        last.lengths.clone(),
                        last.heights.clone(),
                        format!(
                            "{reason}; the last good pose with these carriages fails too \
                             ({also}), so the last lengths stand"
                        ),
                    ),
                };
                let command = Command {
                    rates: rates_since(last, t_ns, &lengths),
                    lengths,
                    refused: Some(refused),
                };
                // Commanded now: the next pose must be reachable from it within one tick.
                self.last = Some(Accepted {
                    t_ns,
                    lengths: command.lengths.clone(),
                    heights: stood_heights,
                });
                Some(command)
            }
        }
    }

    /// Poses refused so far.
    pub fn refused(&self) -> u64 {
        self.refused
    }
}

/// Parameters of `cdpm_kinematics`.
#[derive(Clone, Debug, PartialEq)]
pub struct KinematicsConfig {
    /// Robot file.
    pub robot_file: String,
    /// World frame.
    pub frame_id: String,
    /// How the plant's carriages follow their set-points (`ideal` or `second_order`).
    pub rail_model: String,
    /// The plant's tick rate, Hz.
    pub rate_hz: f64,
}

impl Default for KinematicsConfig {
    fn default() -> Self {
        Self {
            robot_file: String::new(),
            frame_id: "world".into(),
            rail_model: "ideal".into(),
            rate_hz: 10.0,
        }
    }
}

impl NodeConfig for KinematicsConfig {
    fn declare(&self) -> Vec<ParamSpec> {
        vec![
            crate::robot_file_spec(&self.robot_file),
            crate::frame_id_spec(&self.frame_id),
            crate::rail_model_spec(&self.rail_model, PREDICTED_CARRIAGES),
            crate::rate_hz_spec(self.rate_hz, PLANT_RATE),
        ]
    }

    fn from_parameters(p: &Parameters) -> Result<Self, ParamError> {
        Ok(Self {
            robot_file: crate::robot_file_param(p)?,
            frame_id: p.string("frame_id")?,
            rail_model: p.string("rail_model")?,
            rate_hz: p.double("rate_hz")?,
        })
    }
}

/// What `rail_model` means to a controller.
pub const PREDICTED_CARRIAGES: &str =
    "the plant's carriages, predicted one tick ahead from joint_states: ideal or second_order";

/// What `rate_hz` means to a controller.
pub const PLANT_RATE: &str = "the plant's tick rate, Hz (the carriage prediction's horizon)";

fn fk_values(solution: &FkSolution, refused: u64) -> Vec<KeyValue> {
    vec![
        KeyValue::new("fk_residual_m", solution.residual_norm),
        KeyValue::new("fk_iterations", solution.iterations),
        KeyValue::new("fk_converged", solution.converged),
        KeyValue::new("refused_poses", refused),
    ]
}

/// A tick's commands and state, matched with the verdicts that gate them.
fn tick_inputs<'a>(
    poses: &'a Subscription<PoseStamped>,
    rails: &'a Subscription<RailCommand>,
    states: &'a Subscription<JointState>,
    clearances: &'a Subscription<Clearance>,
    allocations: &'a Subscription<CableTensions>,
    log: &NodeLog,
) -> impl Stream<
    Item = (
        Time,
        (PoseStamped, RailCommand, JointState),
        (Clearance, CableTensions),
    ),
> + 'a {
    let commands = pairing::matched3(poses, rails, states, log.clone())
        .map(|(stamp, pose, rail, state)| (stamp, (pose, rail, state)));
    let verdicts = pairing::matched(clearances, allocations, log.clone())
        .map(|(stamp, clearance, allocation)| (stamp, (clearance, allocation)));
    pairing::pair(commands, verdicts)
}

/// Runs the node: `winch_cmd(k)` from `pose_cmd(k)`, `rail_cmd(k)` and `joint_states(k)`, once
/// `clearance(k)` and `tensions(k)` are in too, and `pose` from each
/// `joint_states`.
pub async fn serve(node: &mut RosNode<KinematicsConfig>) -> Result<(), String> {
    let config = node.config();
    let robot = crate::load_robot(&config.robot_file)?;
    let log = node.log().clone();
    let winch_cmd = node.publisher::<WinchCommand>(&names::WINCH_CMD)?;
    let estimate = node.publisher::<PoseStamped>(&names::POSE)?;
    node.publishers_ready().await?;
    let poses = node.subscription::<PoseStamped>(&names::POSE_CMD)?;
    let rails = node.subscription::<RailCommand>(&names::RAIL_CMD)?;
    // Twice: once matched with each tick's commands, once for the pose estimate of every state.
    let tick_states = node.subscription::<JointState>(&names::JOINT_STATES)?;
    let states = node.subscription::<JointState>(&names::JOINT_STATES)?;
    // The interlock: no winch command for a tick without the collision monitor's and the
    // tension allocation's output for it, so the plant holds when either of them is gone.
    let clearances = node.subscription::<Clearance>(&names::CLEARANCE)?;
    let allocations = node.subscription::<CableTensions>(&names::TENSIONS)?;
    let prediction =
        CarriagePrediction::new(RailModel::named(&config.rail_model, &robot), config.rate_hz);
    let cable_names: Vec<String> = robot.cables.iter().map(|c| c.name.clone()).collect();
    let mut winches = Winches::new(&robot);
    let mut fk = ForwardKinematics::new(&robot);
    let fk_options = FkOptions::new(&robot);
    let mut warm_start = Pose::from_position(robot.workspace_box.center());
    let mut commands = std::pin::pin!(
        tick_inputs(
            &poses,
            &rails,
            &tick_states,
            &clearances,
            &allocations,
            &log
        )
        .fuse()
    );
    let mut measurements = std::pin::pin!(states.async_stream());
    loop {
        futures::select! {
            tick = commands.next() => {
                let Some((stamp, (pose, rail, state), _verdicts)) = tick else { return Ok(()) };
                let t = crate::stamp::seconds(stamp);
                let pose = match crate::pose_from_msg(&pose.pose) {
                    Ok(pose) => pose,
                    Err(e) => {
                        log.warn(format!("pose_cmd at {t} s refused: {e}"));
                        continue;
                    }
                };
                let heights = match prediction.for_tick(&robot, &rail, &state) {
                    Ok(heights) => heights,
                    Err(e) => {
                        log.warn(format!("tick at {t} s skipped: {e}"));
                        continue;
                    }
                };
                let Some(command) = winches.tick(&robot, stamp.to_nanos(), &pose, &heights) else {
                    log.warn(format!("pose_cmd at {t} s refused and no earlier command stands"));
                    continue;
                };
                if let Some(reason) = &command.refused {
                    log.warn(format!("pose_cmd at {t} s refused: {reason}; the platform stays at the last good pose"));
                }
                let header = Header::new(stamp, config.frame_id.clone());
                let message = WinchCommand { header, name: cable_names.clone(), length: command.lengths, velocity: command.rates };
                crate::publish(&winch_cmd, "winch_cmd", message, &log);
            }
            measured = measurements.next() => {
                let Some(measured) = measured else { return Ok(()) };
                let state = match measured {
                    Ok((state, _)) => state,
                    Err(e) => {
                        log.warn(format!("joint_states: dropped a sample that does not decode: {e}"));
                        continue;
                    }
                };
                let measured = match crate::joints::measured(&robot, &state) {
                    Ok(measured) => measured,
                    Err(e) => {
                        log.warn(e);
                        continue;
                    }
                };
                let solution = fk.solve(&robot, &measured.lengths, &measured.heights, &warm_start, &fk_options);
                let level = if solution.converged { Level::Ok } else { Level::Warn };
                let message = if solution.converged { "forward kinematics converged" } else { "forward kinematics did not converge" };
                node.diagnostics().update(level, message, fk_values(&solution, winches.refused()));
                if solution.converged {
                    warm_start = solution.pose;
                }
                let header = Header::new(state.header.stamp, config.frame_id.clone());
                crate::publish(&estimate, "pose", PoseStamped { header, pose: crate::pose_to_msg(&solution.pose) }, &log);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_files::thesis;

    #[test]
    fn lengths_are_the_ik_and_a_refused_pose_leaves_the_last_good_lengths() {
        let robot = thesis();
        let heights = robot.home_heights();
        let mut winches = Winches::new(&robot);
        let first = Pose::from_xyz_rpy([3.5, 3.5, 4.0], [0.0; 3]);
        let command = winches.tick(&robot, 0, &first, &heights).unwrap();
        assert_eq!(
            command.lengths,
            CableGeometry::compute(&robot, &first, &heights).lengths
        );
        assert!(command.rates.iter().all(|r| *r == 0.0) && command.refused.is_none());

        let second = Pose::from_xyz_rpy([3.55, 3.5, 4.0], [0.0; 3]);
        let command = winches
            .tick(&robot, 100_000_000, &second, &heights)
            .unwrap();
        let expected = CableGeometry::compute(&robot, &second, &heights).lengths;
        assert_eq!(command.lengths, expected);
        let before = CableGeometry::compute(&robot, &first, &heights).lengths;
        for ((rate, now), was) in command.rates.iter().zip(&expected).zip(&before) {
            assert!((rate - (now - was) / 0.1).abs() < 1e-12);
        }

        let nan = Pose::from_xyz_rpy([f64::NAN, 3.5, 4.0], [0.0; 3]);
        let refused = winches.tick(&robot, 200_000_000, &nan, &heights).unwrap();
        assert_eq!(refused.lengths, expected, "the last good lengths stand");
        assert!(refused.rates.iter().all(|r| *r == 0.0));
        assert!(refused.refused.unwrap().starts_with("pose is not finite"));
        assert_eq!(winches.refused(), 1);
        // The robot keeps serving: the next good pose is accepted, checked against the last good one.
        assert!(
            winches
                .tick(&robot, 300_000_000, &second, &heights)
                .unwrap()
                .refused
                .is_none()
        );

        // A jump the winches make in two ticks but not in one (5 m/s, 0.1 s ticks) stays
        // refused after a refused tick: the stood lengths were commanded again at that tick.
        let far = Pose::from_xyz_rpy([3.55 + 1.0, 3.5, 4.0], [0.0; 3]);
        assert!(
            winches
                .tick(&robot, 400_000_000, &nan, &heights)
                .unwrap()
                .refused
                .is_some()
        );
        let jump = winches.tick(&robot, 500_000_000, &far, &heights).unwrap();
        assert!(
            jump.refused
                .as_deref()
                .is_some_and(|r| r.contains("faster than winch_max_speed")),
            "{jump:?}"
        );
    }

    #[test]
    fn a_repeated_stamp_is_refused_with_finite_rates_and_the_clock_kept() {
        let robot = thesis();
        let heights = robot.home_heights();
        let mut winches = Winches::new(&robot);
        let pose = Pose::from_xyz_rpy([3.5, 3.5, 4.0], [0.0; 3]);
        let first = winches.tick(&robot, 100_000_000, &pose, &heights).unwrap();
        for t_ns in [100_000_000, 50_000_000] {
            let again = winches.tick(&robot, t_ns, &pose, &heights).unwrap();
            assert!(again.refused.is_some());
            assert_eq!(again.lengths, first.lengths);
            assert!(again.rates.iter().all(|r| *r == 0.0), "{:?}", again.rates);
        }
        // The next tick is checked against 0.1 s, not the earlier stamp.
        let next = winches.tick(&robot, 200_000_000, &pose, &heights).unwrap();
        assert!(next.refused.is_none() && next.rates.iter().all(|r| r.is_finite()));
    }

    #[test]
    fn a_first_pose_refused_gives_no_command() {
        let robot = thesis();
        let mut winches = Winches::new(&robot);
        let outside = Pose::from_xyz_rpy([3.5, 3.5, 7.9], [0.0; 3]);
        assert_eq!(
            winches.tick(&robot, 0, &outside, &robot.home_heights()),
            None
        );
    }
}
