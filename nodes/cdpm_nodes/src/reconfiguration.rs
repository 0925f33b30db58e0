//! `cdpm_reconfiguration`: the thesis rule (Fig. 15, eq. 4-5/4-6) on the commanded pose and the
//! measured carriages, giving the carriage set-points, the rule's events and `motion_hold`.
//!
//! The rule decides from the previous set-points (the carriages it commanded), with the pair
//! distances measured at the measured heights; with ideal rails the two are the same, and the
//! run is step for step that of `cdpm simulate`. While any carriage is further than
//! `hold_tolerance_m` from its set-point, the rule asks the trajectory to hold.

use cdpm_core::reconfig::{Action, Decision, OnLimit, ThesisRule, ThesisRuleConfig};
use cdpm_core::{Pose, Robot};
use cdpm_msgs::cdpm::{MotionHold, RailCommand, ReconfigurationEvent};
use cdpm_msgs::diagnostic_msgs::KeyValue;
use cdpm_msgs::geometry_msgs::PoseStamped;
use cdpm_msgs::sensor_msgs::JointState;
use cdpm_msgs::std_msgs::Header;
use cdpm_ros::RosNode;
use cdpm_ros::diagnostics::Level;
use cdpm_ros::names;
use cdpm_ros::params::{NodeConfig, ParamError, ParamSpec, ParamValue, Parameters};
use futures::StreamExt;

use crate::collision::Monitor;

/// What the rule says at one tick.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome<'a> {
    /// Carriage set-points, m.
    pub setpoints: &'a [f64],
    /// Moves and held carriages of this tick (empty when no decision was due).
    pub actions: &'a [Action],
    /// The carriage furthest from its previous set-point, and how far (m), when past the
    /// tolerance: the trajectory should hold.
    pub lagging: Option<(usize, f64)>,
}

/// The rule with its state.
#[derive(Debug, Clone)]
pub struct Reconfigurator {
    rule: ThesisRule,
    monitor: Monitor,
    setpoints: Option<Vec<f64>>,
    decision: Decision,
    hold_tolerance_m: f64,
}

impl Reconfigurator {
    /// The rule for `robot` with `config` (validated by the caller).
    pub fn new(robot: &Robot, config: ThesisRuleConfig, hold_tolerance_m: f64) -> Self {
        Self {
            rule: ThesisRule::new(robot, config),
            monitor: Monitor::new(robot),
            setpoints: None,
            decision: Decision::default(),
            hold_tolerance_m,
        }
    }

    /// Tick at time `t` (s): the commanded `pose` and the `measured` carriage heights.
    pub fn tick(&mut self, robot: &Robot, t: f64, pose: &Pose, measured: &[f64]) -> Outcome<'_> {
        let lagging = self.setpoints.as_ref().and_then(|previous| {
            previous
                .iter()
                .zip(measured)
                .map(|(set, now)| (set - now).abs())
                .enumerate()
                .max_by(|a, b| a.1.total_cmp(&b.1))
                .filter(|(_, gap)| *gap > self.hold_tolerance_m)
        });
        let setpoints = self.setpoints.get_or_insert_with(|| measured.to_vec());
        self.decision.actions.clear();
        if self.rule.is_due(t) {
            let pairs = self.monitor.pairs(robot, pose, measured);
            self.rule
                .decide(robot, t, pairs, setpoints, &mut self.decision);
        }
        Outcome {
            setpoints,
            actions: &self.decision.actions,
            lagging,
        }
    }
}

/// Parameters of `cdpm_reconfiguration`.
#[derive(Clone, Debug, PartialEq)]
pub struct ReconfigurationConfig {
    /// Robot file.
    pub robot_file: String,
    /// The rule (`thesis`; the predictive rule is a later issue).
    pub policy: String,
    /// The rule's settings.
    pub rule: ThesisRuleConfig,
    /// Largest carriage lag behind its set-point before the trajectory is asked to hold, m.
    pub hold_tolerance_m: f64,
    /// World frame.
    pub frame_id: String,
}

impl Default for ReconfigurationConfig {
    fn default() -> Self {
        Self {
            robot_file: String::new(),
            policy: "thesis".into(),
            rule: ThesisRuleConfig::new(0.132),
            hold_tolerance_m: 0.01,
            frame_id: "world".into(),
        }
    }
}

impl NodeConfig for ReconfigurationConfig {
    fn declare(&self) -> Vec<ParamSpec> {
        vec![
            crate::robot_file_spec(&self.robot_file),
            ParamSpec::new(
                "policy",
                ParamValue::String(self.policy.clone()),
                "reconfiguration rule",
            )
            .choices(&["thesis"]),
            ParamSpec::new(
                "threshold_m",
                ParamValue::Double(self.rule.threshold_m),
                "pair distance that triggers a move, m",
            )
            .double_range(1e-6, 10.0),
            ParamSpec::new(
                "dq_m",
                ParamValue::Double(self.rule.step_m),
                "carriage step of one move (thesis Δq), m",
            )
            .double_range(1e-6, 10.0),
            ParamSpec::new(
                "decision_period_s",
                ParamValue::Double(self.rule.decision_period_s),
                "time between decisions, s",
            )
            .double_range(1e-6, 3600.0),
            ParamSpec::new(
                "hold_tolerance_m",
                ParamValue::Double(self.hold_tolerance_m),
                "carriage lag that holds the trajectory, m",
            )
            .double_range(0.0, 10.0),
            crate::frame_id_spec(&self.frame_id),
        ]
    }

    fn from_parameters(p: &Parameters) -> Result<Self, ParamError> {
        let rule = ThesisRuleConfig {
            threshold_m: p.double("threshold_m")?,
            step_m: p.double("dq_m")?,
            decision_period_s: p.double("decision_period_s")?,
            on_limit: OnLimit::Hold,
        };
        Ok(Self {
            robot_file: crate::robot_file_param(p)?,
            policy: p.string("policy")?,
            rule,
            hold_tolerance_m: p.double("hold_tolerance_m")?,
            frame_id: p.string("frame_id")?,
        })
    }
}

/// The `events` message of one action.
pub fn event_message(robot: &Robot, header: Header, action: &Action) -> ReconfigurationEvent {
    ReconfigurationEvent {
        header,
        kind: if action.moved {
            ReconfigurationEvent::MOVED
        } else {
            ReconfigurationEvent::AT_LIMIT
        },
        cable_a: robot.cables[action.pair.0].name.clone(),
        cable_b: robot.cables[action.pair.1].name.clone(),
        distance: action.distance,
        moved: robot.cables[action.cable].name.clone(),
        height: action.z,
    }
}

/// Runs the node: per tick, `rail_cmd`, the decision's `events` and `motion_hold`.
pub async fn serve(node: &mut RosNode<ReconfigurationConfig>) -> Result<(), String> {
    let config = node.config();
    let robot = crate::load_robot(&config.robot_file)?;
    let log = node.log().clone();
    let rail_cmd = node.publisher::<RailCommand>(&names::RAIL_CMD)?;
    let events = node.publisher::<ReconfigurationEvent>(&names::EVENTS)?;
    let motion_hold = node.publisher::<MotionHold>(&names::MOTION_HOLD)?;
    node.publishers_ready().await?;
    let poses = node.subscription::<PoseStamped>(&names::POSE_CMD)?;
    let states = node.subscription::<JointState>(&names::JOINT_STATES)?;
    let cable_names: Vec<String> = robot.cables.iter().map(|c| c.name.clone()).collect();
    let mut reconfigurator = Reconfigurator::new(&robot, config.rule, config.hold_tolerance_m);
    let (mut moves, mut held) = (0_u64, 0_u64);
    let mut ticks_stream = std::pin::pin!(crate::pairing::matched(&poses, &states, log.clone()));
    while let Some((stamp, pose, state)) = ticks_stream.next().await {
        let inputs = crate::pose_from_msg(&pose.pose)
            .map_err(|e| format!("pose_cmd: {e}"))
            .and_then(|pose| Ok((pose, crate::joints::measured(&robot, &state)?)));
        let (pose, measured) = match inputs {
            Ok(inputs) => inputs,
            Err(e) => {
                log.warn(format!(
                    "tick at {} s dropped: {e}",
                    crate::stamp::seconds(stamp)
                ));
                continue;
            }
        };
        let header = Header::new(stamp, config.frame_id.clone());
        let outcome = reconfigurator.tick(
            &robot,
            crate::stamp::seconds(stamp),
            &pose,
            &measured.heights,
        );
        for action in outcome.actions {
            if action.moved {
                moves += 1;
            } else {
                held += 1;
                log.warn(format!(
                    "{}–{} at {:.4} m: carriage {} is at its limit ({} m), held",
                    robot.cables[action.pair.0].name,
                    robot.cables[action.pair.1].name,
                    action.distance,
                    robot.cables[action.cable].name,
                    action.z
                ));
            }
            crate::publish(
                &events,
                "events",
                event_message(&robot, header.clone(), action),
                &log,
            );
        }
        let rail = RailCommand {
            header: header.clone(),
            name: cable_names.clone(),
            height: outcome.setpoints.to_vec(),
        };
        let (hold, reason) = match outcome.lagging {
            Some((cable, gap)) => (
                true,
                format!(
                    "carriage {} is {gap:.3} m from its set-point",
                    robot.cables[cable].name
                ),
            ),
            None => (false, String::new()),
        };
        crate::publish(&rail_cmd, "rail_cmd", rail, &log);
        crate::publish(
            &motion_hold,
            "motion_hold",
            MotionHold {
                header,
                hold,
                reason: reason.clone(),
            },
            &log,
        );
        node.diagnostics().update(
            if held > 0 { Level::Warn } else { Level::Ok },
            if hold {
                reason
            } else {
                format!("{moves} moves, {held} held at a limit")
            },
            vec![
                KeyValue::new("moves", moves),
                KeyValue::new("held_at_limit", held),
            ],
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_files::{repo, thesis};
    use cdpm_core::reconfig::ThesisRuleConfig;
    use cdpm_core::simulate::{Policy, simulate};
    use cdpm_core::trajectory::Trajectory;

    #[test]
    fn ticked_with_ideal_rails_the_node_makes_the_moves_of_the_offline_run() {
        let robot = thesis();
        let trajectory = Trajectory::load(repo("params/trajectories/circular.csv")).unwrap();
        let config = ThesisRuleConfig::new(0.132);
        let offline = simulate(
            &robot,
            &trajectory,
            &Policy::Thesis(config),
            &robot.home_heights(),
        );
        let mut node = Reconfigurator::new(&robot, config, 0.01);
        let mut measured = robot.home_heights();
        for (sample, record) in trajectory.samples.iter().zip(&offline.ticks) {
            let outcome = node.tick(&robot, sample.t, &sample.pose, &measured);
            assert_eq!(
                outcome.setpoints,
                record.heights.as_slice(),
                "t = {}",
                sample.t
            );
            assert_eq!(outcome.lagging, None, "ideal rails never lag");
            // Ideal rails: the next measurement is this set-point.
            measured = outcome.setpoints.to_vec();
        }
    }

    #[test]
    fn a_lagging_carriage_asks_for_a_hold() {
        let robot = thesis();
        let mut node = Reconfigurator::new(&robot, ThesisRuleConfig::new(0.132), 0.01);
        let pose = Pose::from_xyz_rpy([3.5, 3.5, 4.0], [0.0; 3]);
        let home = robot.home_heights();
        let commanded = node.tick(&robot, 0.0, &pose, &home).setpoints.to_vec();
        // The next measurement: every carriage at its set-point but cable_3's, 4 cm short.
        let mut lagging = commanded.clone();
        lagging[2] -= 0.04;
        let outcome = node.tick(&robot, 0.1, &pose, &lagging);
        let (cable, gap) = outcome.lagging.unwrap();
        assert_eq!(cable, 2);
        assert!((gap - 0.04).abs() < 1e-12);
    }
}
