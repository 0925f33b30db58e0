//! `cdpm_reconfiguration`: a reconfiguration rule on the commanded pose and the measured
//! carriages, giving the carriage set-points, the rule's events and `motion_hold`. The rule is
//! the `policy` parameter: `thesis` (Fig. 15, eq. 4-5/4-6) or `predictive`
//! ([`cdpm_core::predictive`]).
//!
//! The rule decides from the previous set-points (the carriages it commanded), with the pair
//! distances measured at the measured heights; with ideal rails the two are the same, and the
//! run is step for step that of `cdpm simulate`. While any carriage is further than
//! `hold_tolerance_m` from its set-point, the rule asks the trajectory to hold; so it does on
//! the first tick when the predictive rule pre-positions the carriages.
//!
//! The predictive rule looks ahead along `trajectory_file` when one is given, else along the
//! commanded velocity. Along the file it looks from where the file passes through this tick's
//! commanded pose: the tick's time while unhindered (a file whose first sample is at 0 s),
//! behind it after holds, and back again after the trajectory rewinds to where a holding plant
//! stands. The lookahead is then the file's own timing, at least as far along the path as the
//! platform gets while the trajectory time-scales.

use cdpm_core::predictive::{Lookahead, PredictiveConfig};
use cdpm_core::reconfig::{Action, Decision, OnLimit, ThesisRuleConfig};
use cdpm_core::simulate::{Policy, Rule, TickInput};
use cdpm_core::trajectory::Trajectory;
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
use crate::trajectory::{HISTORY_NS, Player};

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
    /// The carriages were just placed for the start: the trajectory should hold.
    pub positioning: bool,
}

/// Where the commanded motion ahead comes from.
#[derive(Debug, Clone)]
pub enum MotionAhead {
    /// The trajectory file being played, and where along it (file time) and when (tick time)
    /// the last commanded pose was, ns.
    File(Player, Option<(i64, i64)>),
    /// The commanded velocity: the last tick's time and pose.
    Velocity(Option<(f64, Pose)>),
}

impl MotionAhead {
    /// Looking along `player`'s file.
    pub fn file(player: Player) -> Self {
        Self::File(player, None)
    }

    /// The poses from `pose`, commanded at `t` (s), on: `count` of them, `spacing_s` apart.
    fn fill(&mut self, t: f64, pose: &Pose, count: usize, spacing_s: f64, out: &mut Vec<Pose>) {
        out.clear();
        out.push(*pose);
        match self {
            Self::File(player, last) => {
                // Where the file passes through this pose: unhindered, the tick time; after a
                // hold or a plant's rewind, behind it. Searched from where the last pose was,
                // back as far as the trajectory rewinds; first, over the whole file.
                let now = crate::stamp::nanos(t);
                let (expected, from, to) = match *last {
                    Some((at, when)) => {
                        let expected = at + (now - when).max(0);
                        (expected, at - HISTORY_NS, expected)
                    }
                    None => (now, i64::MIN, i64::MAX),
                };
                // Not near the last place (a clock that jumped): anywhere on the file.
                let at = player
                    .locate(pose, expected, from, to)
                    .or_else(|| player.locate(pose, expected, i64::MIN, i64::MAX))
                    .unwrap_or(expected);
                *last = Some((at, now));
                // In seconds and back, as the offline run reads the file: the same poses.
                let at_s = at as f64 / 1e9;
                out.extend(
                    (1..count)
                        .map(|k| player.pose_at(crate::stamp::nanos(at_s + k as f64 * spacing_s))),
                );
            }
            Self::Velocity(last) => {
                let velocity = match last {
                    Some((t0, p0)) if t > *t0 => (pose.position - p0.position) / (t - *t0),
                    _ => nalgebra::Vector3::zeros(),
                };
                out.extend((1..count).map(|k| Pose {
                    position: pose.position + velocity * (k as f64 * spacing_s),
                    orientation: pose.orientation,
                }));
                *last = Some((t, *pose));
            }
        }
    }
}

/// The rule with its state.
#[derive(Debug)]
pub struct Reconfigurator {
    policy: Policy,
    /// Made on the first tick, from the carriages where they are then.
    rule: Option<Rule>,
    monitor: Monitor,
    setpoints: Option<Vec<f64>>,
    decision: Decision,
    actions: Vec<Action>,
    hold_tolerance_m: f64,
    motion: MotionAhead,
    lookahead_step_s: f64,
    ahead: Vec<Pose>,
    last_t: Option<f64>,
}

impl Reconfigurator {
    /// The rule of `policy` (validated by the caller) for `robot`, looking ahead along
    /// `motion` in steps of `lookahead_step_s`.
    pub fn new(
        robot: &Robot,
        policy: &Policy,
        hold_tolerance_m: f64,
        motion: MotionAhead,
        lookahead_step_s: f64,
    ) -> Self {
        Self {
            policy: *policy,
            rule: None,
            monitor: Monitor::new(robot),
            setpoints: None,
            decision: Decision::default(),
            actions: Vec::new(),
            hold_tolerance_m,
            motion,
            lookahead_step_s,
            ahead: Vec::new(),
            last_t: None,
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
        let spacing_s = self.lookahead_step_s;
        let policy = &self.policy;
        let rule = self
            .rule
            .get_or_insert_with(|| Rule::new(robot, policy, measured));
        let count = rule.poses_ahead(spacing_s);
        self.motion.fill(t, pose, count, spacing_s, &mut self.ahead);
        let dt = self
            .last_t
            .map(|last| t - last)
            .filter(|dt| *dt > 0.0)
            .unwrap_or(spacing_s);
        self.last_t = Some(t);
        self.actions.clear();
        let first = self.setpoints.is_none();
        let setpoints = self.setpoints.get_or_insert_with(|| measured.to_vec());
        if first {
            rule.start(robot, &self.ahead, setpoints, &mut self.decision);
            self.actions.extend_from_slice(&self.decision.actions);
        }
        let positioning = first && setpoints.as_slice() != measured;
        let input = TickInput {
            t,
            dt,
            pairs: self.monitor.pairs(robot, pose, measured),
            ahead: Lookahead {
                poses: &self.ahead,
                spacing_s,
            },
        };
        self.decision.actions.clear();
        if rule.tick(robot, &input, setpoints, &mut self.decision) {
            self.actions.extend_from_slice(&self.decision.actions);
        }
        Outcome {
            setpoints,
            actions: &self.actions,
            lagging,
            positioning,
        }
    }
}

/// Parameters of `cdpm_reconfiguration`.
#[derive(Clone, Debug, PartialEq)]
pub struct ReconfigurationConfig {
    /// Robot file.
    pub robot_file: String,
    /// The rule: `thesis` or `predictive`.
    pub policy: String,
    /// The thesis rule's settings.
    pub rule: ThesisRuleConfig,
    /// The predictive rule's settings (its threshold is `rule`'s).
    pub predictive: PredictiveConfig,
    /// The trajectory file the predictive rule looks ahead along; empty: the commanded
    /// velocity.
    pub trajectory_file: String,
    /// Time between the poses the predictive rule checks ahead, s.
    pub lookahead_step_s: f64,
    /// Largest carriage lag behind its set-point before the trajectory is asked to hold, m.
    pub hold_tolerance_m: f64,
    /// World frame.
    pub frame_id: String,
}

impl ReconfigurationConfig {
    /// The rule these parameters choose.
    pub fn policy(&self) -> Policy {
        match self.policy.as_str() {
            "predictive" => Policy::Predictive(PredictiveConfig {
                threshold_m: self.rule.threshold_m,
                ..self.predictive
            }),
            _ => Policy::Thesis(self.rule),
        }
    }
}

impl Default for ReconfigurationConfig {
    fn default() -> Self {
        Self {
            robot_file: String::new(),
            policy: "thesis".into(),
            rule: ThesisRuleConfig::new(0.132),
            predictive: PredictiveConfig::new(0.132),
            trajectory_file: String::new(),
            lookahead_step_s: 0.1,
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
            .choices(&["thesis", "predictive"]),
            ParamSpec::new(
                "threshold_m",
                ParamValue::Double(self.rule.threshold_m),
                "pair distance that triggers a move, m",
            )
            .double_range(1e-6, 10.0),
            ParamSpec::new(
                "dq_m",
                ParamValue::Double(self.rule.step_m),
                "thesis rule: carriage step of one move (Δq), m",
            )
            .double_range(1e-6, 10.0),
            ParamSpec::new(
                "decision_period_s",
                ParamValue::Double(self.rule.decision_period_s),
                "thesis rule: time between decisions, s",
            )
            .double_range(1e-6, 3600.0),
            ParamSpec::new(
                "margin_m",
                ParamValue::Double(self.predictive.margin_m),
                "predictive rule: clearance aimed for above the threshold, m",
            )
            .double_range(1e-9, 1.0),
            ParamSpec::new(
                "horizon_s",
                ParamValue::Double(self.predictive.horizon_s),
                "predictive rule: how far ahead the motion is checked, s",
            )
            .double_range(1e-3, 60.0),
            ParamSpec::new(
                "return_home",
                ParamValue::Bool(self.predictive.return_home),
                "predictive rule: return the carriages home once clear by two margins",
            ),
            ParamSpec::new(
                "trajectory_file",
                ParamValue::String(self.trajectory_file.clone()),
                "predictive rule: trajectory CSV to look ahead along (empty: commanded velocity)",
            ),
            ParamSpec::new(
                "lookahead_step_s",
                ParamValue::Double(self.lookahead_step_s),
                "predictive rule: time between the poses checked ahead, s",
            )
            .double_range(1e-3, 10.0),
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
        let predictive = PredictiveConfig {
            threshold_m: rule.threshold_m,
            margin_m: p.double("margin_m")?,
            horizon_s: p.double("horizon_s")?,
            return_home: p.bool("return_home")?,
        };
        Ok(Self {
            robot_file: crate::robot_file_param(p)?,
            policy: p.string("policy")?,
            rule,
            predictive,
            trajectory_file: p.string("trajectory_file")?,
            lookahead_step_s: p.double("lookahead_step_s")?,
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
    let motion = if config.trajectory_file.is_empty() {
        MotionAhead::Velocity(None)
    } else {
        let trajectory = Trajectory::load(&config.trajectory_file).map_err(|e| e.to_string())?;
        MotionAhead::file(Player::new(&trajectory, 1.0))
    };
    let mut reconfigurator = Reconfigurator::new(
        &robot,
        &config.policy(),
        config.hold_tolerance_m,
        motion,
        config.lookahead_step_s,
    );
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
            _ if outcome.positioning => (true, "placing the carriages for the start".to_owned()),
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
    use cdpm_core::simulate::simulate;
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
        let mut node = Reconfigurator::new(
            &robot,
            &Policy::Thesis(config),
            0.01,
            MotionAhead::Velocity(None),
            0.1,
        );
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
    fn the_predictive_rule_looking_along_the_file_makes_the_offline_moves_and_holds_to_place() {
        let robot = thesis();
        let trajectory = Trajectory::load(repo("params/trajectories/circular.csv")).unwrap();
        let policy = Policy::Predictive(PredictiveConfig::new(0.132));
        let offline = simulate(&robot, &trajectory, &policy, &robot.home_heights());
        let motion = MotionAhead::file(Player::new(&trajectory, 1.0));
        let mut node = Reconfigurator::new(&robot, &policy, 0.01, motion, 0.1);
        let mut measured = robot.home_heights();
        for (k, (sample, record)) in trajectory.samples.iter().zip(&offline.ticks).enumerate() {
            let outcome = node.tick(&robot, sample.t, &sample.pose, &measured);
            assert_eq!(
                outcome.setpoints,
                record.heights.as_slice(),
                "t = {}",
                sample.t
            );
            // The circular start is too close: the carriages move before the platform does.
            assert_eq!(outcome.positioning, k == 0);
            measured = outcome.setpoints.to_vec();
        }
    }

    #[test]
    fn after_holds_and_a_rewind_the_file_lookahead_starts_where_the_platform_is() {
        let trajectory = Trajectory::load(repo("params/trajectories/circular.csv")).unwrap();
        let file = Player::new(&trajectory, 1.0);
        let mut played = Player::new(&trajectory, 2.0);
        let mut motion = MotionAhead::file(file.clone());
        let mut ahead = Vec::new();
        let look = |at_s: f64| file.pose_at(crate::stamp::nanos(at_s));
        for k in 0..80_i64 {
            if k == 50 {
                // A plant held: the trajectory went back 1.5 s.
                assert!(played.rewind_to((k - 15) * 100_000_000));
            }
            let pose = played.tick(k * 100_000_000, (5..25).contains(&k));
            motion.fill(k as f64 * 0.1, &pose, 3, 0.5, &mut ahead);
            assert_eq!(ahead[0], pose);
            for (n, later) in ahead.iter().enumerate().skip(1) {
                let expected = look(played.file_time_s() + n as f64 * 0.5);
                assert!(
                    (later.position - expected.position).norm() < 1e-6,
                    "tick {k}, pose {n} ahead: {:?} instead of {:?}",
                    later.position,
                    expected.position
                );
            }
        }
        // The held ticks put the platform seconds behind the clock.
        assert!(played.file_time_s() < 7.9 - 2.0);
    }

    #[test]
    fn without_a_file_the_predictive_rule_looks_along_the_commanded_velocity() {
        let start = Pose::from_xyz_rpy([3.0, 3.5, 4.0], [0.0; 3]);
        let next = Pose::from_xyz_rpy([3.01, 3.5, 4.0], [0.0; 3]);
        let mut motion = MotionAhead::Velocity(None);
        let mut ahead = Vec::new();
        motion.fill(0.0, &start, 3, 0.5, &mut ahead);
        assert_eq!(ahead, vec![start; 3], "no velocity known yet");
        motion.fill(0.1, &next, 3, 0.5, &mut ahead);
        // 0.1 m/s along x, 0.5 s apart.
        assert!((ahead[2].position.x - 3.11).abs() < 1e-12);
        assert_eq!(ahead[2].position.y, 3.5);
    }

    #[test]
    fn a_lagging_carriage_asks_for_a_hold() {
        let robot = thesis();
        let mut node = Reconfigurator::new(
            &robot,
            &Policy::Thesis(ThesisRuleConfig::new(0.132)),
            0.01,
            MotionAhead::Velocity(None),
            0.1,
        );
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
