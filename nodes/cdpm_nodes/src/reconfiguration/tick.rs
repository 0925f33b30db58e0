//! One tick of the reconfiguration node, no DDS: tick k's commanded pose, measured state and
//! `clearance(k)` in; `rail_cmd(k)`, the decision's `events` and `motion_hold(k)` out.

use cdpm_core::distance::PairDistance;
use cdpm_core::human::{HumanAction, HumanPair};
use cdpm_core::predictive::Carriages;
use cdpm_core::reconfig::Action;
use cdpm_core::{CableGeometry, Robot};
use cdpm_msgs::builtin_interfaces::Time;
use cdpm_msgs::cdpm::{Clearance, ClearancePair, MotionHold, RailCommand, ReconfigurationEvent};
use cdpm_msgs::diagnostic_msgs::KeyValue;
use cdpm_msgs::geometry_msgs::PoseStamped;
use cdpm_msgs::sensor_msgs::JointState;
use cdpm_msgs::std_msgs::Header;
use cdpm_ros::diagnostics::{Level, Status};

use super::hold::hold_reason;
use super::{MotionAhead, Reconfigurator};

/// What one tick publishes.
#[derive(Debug, Clone, PartialEq)]
pub struct ReconfigurationOutput {
    /// The carriage set-points.
    pub rail: RailCommand,
    /// One message per move or carriage held at its limit.
    pub events: Vec<ReconfigurationEvent>,
    /// Whether the trajectory should pause, and why.
    pub motion_hold: MotionHold,
    /// The node's status.
    pub status: Status,
    /// Carriages held at their limit, to log.
    pub warnings: Vec<String>,
}

/// The reconfiguration node's state.
#[derive(Debug)]
pub struct ReconfigurationTick {
    robot: Robot,
    frame_id: String,
    cable_names: Vec<String>,
    rule: Reconfigurator,
    /// The cables at the tick's pose, for the reported pairs' segment parameters.
    geometry: CableGeometry,
    /// Carriage rates where `joint_states` has none.
    rates: crate::joints::RateEstimate,
    pairs: Vec<PairDistance>,
    humans: Vec<HumanPair>,
    /// The people of the tick's `clearance`: each one's id and limb names, as its pairs index
    /// them.
    people: Vec<(String, Vec<String>)>,
    /// The rule runs on the run's time, from its first tick.
    clock: crate::stamp::RunClock,
    moves: u64,
    held: u64,
}

impl ReconfigurationTick {
    /// For `robot`, running `rule`, publishing in `frame_id`.
    pub fn new(robot: Robot, rule: Reconfigurator, frame_id: &str) -> Self {
        Self {
            frame_id: frame_id.to_owned(),
            cable_names: robot.cables.iter().map(|c| c.name.clone()).collect(),
            rule,
            geometry: CableGeometry::new(&robot),
            rates: crate::joints::RateEstimate::default(),
            pairs: Vec::new(),
            humans: Vec::new(),
            people: Vec::new(),
            clock: crate::stamp::RunClock::default(),
            moves: 0,
            held: 0,
            robot,
        }
    }

    /// Seconds from the run's first tick (as this node heard it) to `stamp`.
    pub fn run_time(&self, stamp: Time) -> f64 {
        self.clock.since_start(stamp)
    }

    /// Tick `stamp`'s outputs, or why its inputs cannot be used (the tick is dropped).
    pub fn tick(
        &mut self,
        stamp: Time,
        pose: &PoseStamped,
        state: &JointState,
        clearance: &Clearance,
    ) -> Result<ReconfigurationOutput, String> {
        let pose = crate::pose_from_msg(&pose.pose).map_err(|e| format!("pose_cmd: {e}"))?;
        let measured = self.rates.measured(&self.robot, state)?;
        self.geometry.update(&self.robot, &pose, &measured.heights);
        reported_pairs(&self.robot, &self.geometry, clearance, &mut self.pairs)
            .and_then(|()| {
                let (humans, people) = (&mut self.humans, &mut self.people);
                reported_human_pairs(&self.robot, &self.geometry, clearance, humans, people)
            })
            .map_err(|e| format!("clearance: {e}"))?;
        let header = Header::new(stamp, self.frame_id.clone());
        let robot = &self.robot;
        let carriages = Carriages {
            heights: &measured.heights,
            rates: &measured.height_rates,
        };
        let known = clearance.people_unknown.is_empty();
        let pairs = (
            self.pairs.as_slice(),
            known.then_some(self.humans.as_slice()),
        );
        let threshold = self.rule.human_threshold_m();
        let outcome = self
            .rule
            .tick(robot, self.clock.tick(stamp), &pose, carriages, pairs);
        let people = &self.people;
        let mut warnings = Vec::new();
        for action in outcome.actions {
            if action.moved {
                self.moves += 1;
            } else {
                self.held += 1;
                warnings.push(format!(
                    "{}–{} at {:.4} m: carriage {} is at its limit ({} m), held",
                    robot.cables[action.pair.0].name,
                    robot.cables[action.pair.1].name,
                    action.distance,
                    robot.cables[action.cable].name,
                    action.z
                ));
            }
        }
        for action in outcome.human_actions.iter() {
            if action.moved {
                self.moves += 1;
            } else {
                self.held += 1;
                let (person, limb) = names(people, action.person, action.limb);
                warnings.push(format!(
                    "{} at {:.4} m from {person}'s {limb}: its carriage is at its limit ({} m), \
                     held; the operator must step back",
                    robot.cables[action.cable].name, action.distance, action.z
                ));
            }
        }
        let events = outcome
            .actions
            .iter()
            .map(|action| event_message(robot, header.clone(), action))
            .chain(outcome.human_actions.iter().map(|action| {
                let (person, limb) = names(people, action.person, action.limb);
                human_event_message(robot, header.clone(), action, person, limb)
            }))
            .collect();
        let reason = hold_reason(
            robot,
            people,
            threshold,
            &clearance.people_unknown,
            &outcome,
        );
        let hold = reason.is_some();
        let reason = reason.unwrap_or_default();
        let rail = RailCommand {
            header: header.clone(),
            name: self.cable_names.clone(),
            height: outcome.setpoints.to_vec(),
        };
        let status = Status::new(
            if self.held > 0 {
                Level::Warn
            } else {
                Level::Ok
            },
            if hold {
                reason.clone()
            } else {
                format!("{} moves, {} held at a limit", self.moves, self.held)
            },
            vec![
                KeyValue::new("moves", self.moves),
                KeyValue::new("held_at_limit", self.held),
            ],
        );
        Ok(ReconfigurationOutput {
            rail,
            events,
            motion_hold: MotionHold {
                header,
                hold,
                reason,
            },
            status,
            warnings,
        })
    }
}

/// The cable pairs `clearance` reports, each once, in the order the rule reads them (that of
/// [`cdpm_core::distance::all_cable_pairs`]), with the segment parameters of their closest
/// points on the cables of `geometry`; or what is wrong with it. Cable–human pairs are not the
/// rule's. A missing pair is an error, not a clear one: the rule must see every pair.
fn reported_pairs(
    robot: &Robot,
    geometry: &CableGeometry,
    clearance: &Clearance,
    out: &mut Vec<PairDistance>,
) -> Result<(), String> {
    let index = |name: &str| cable_index(robot, name);
    out.clear();
    for pair in clearance
        .pairs
        .iter()
        .filter(|p| p.kind == ClearancePair::CABLE_CABLE)
    {
        let (a, b) = (index(&pair.cable_a)?, index(&pair.cable_b)?);
        let (i, j) = (a.min(b), a.max(b));
        let (first, second) = if a <= b {
            (pair.point_a, pair.point_b)
        } else {
            (pair.point_b, pair.point_a)
        };
        let finite = [first.x, first.y, first.z, second.x, second.y, second.z]
            .into_iter()
            .chain([pair.distance])
            .all(f64::is_finite);
        if i == j || !finite {
            return Err(format!(
                "pair {}–{} is not a pair of two cables with finite points and distance",
                pair.cable_a, pair.cable_b
            ));
        }
        out.push(PairDistance::reported(
            geometry,
            (i, j),
            pair.distance,
            first.into(),
            second.into(),
        ));
    }
    out.sort_by_key(|p| (p.i, p.j));
    let n = robot.cable_count();
    let expected = n * (n - 1) / 2;
    let distinct = out.windows(2).all(|w| (w[0].i, w[0].j) != (w[1].i, w[1].j));
    if out.len() != expected || !distinct {
        return Err(format!(
            "{} cable pairs, {}; the robot has {expected}",
            out.len(),
            if distinct { "each once" } else { "some twice" }
        ));
    }
    Ok(())
}

/// The index of cable `name`, or that there is none.
fn cable_index(robot: &Robot, name: &str) -> Result<usize, String> {
    robot
        .cables
        .iter()
        .position(|c| c.name == name)
        .ok_or_else(|| format!("no cable {name:?}"))
}

/// The index of `key` in `keys`, which gains it if it is new.
fn index_or_push<K: PartialEq>(keys: &mut Vec<K>, key: K) -> usize {
    keys.iter().position(|k| *k == key).unwrap_or_else(|| {
        keys.push(key);
        keys.len() - 1
    })
}

/// The id and the limb name of person `person`'s limb `limb` in `people`.
pub(super) fn names(people: &[(String, Vec<String>)], person: usize, limb: usize) -> (&str, &str) {
    let (id, limbs) = &people[person];
    (id, &limbs[limb])
}

/// The cable–limb pairs `clearance` reports, with the segment parameters of their closest
/// points on the cables of `geometry`, and the people they name (`people`: each id once, with
/// its limbs as the pairs name them); or what is wrong with them.
fn reported_human_pairs(
    robot: &Robot,
    geometry: &CableGeometry,
    clearance: &Clearance,
    out: &mut Vec<HumanPair>,
    people: &mut Vec<(String, Vec<String>)>,
) -> Result<(), String> {
    out.clear();
    people.clear();
    for pair in clearance
        .pairs
        .iter()
        .filter(|p| p.kind == ClearancePair::CABLE_HUMAN)
    {
        let cable = cable_index(robot, &pair.cable_a)?;
        let (a, b) = (pair.point_a, pair.point_b);
        let finite = [a.x, a.y, a.z, b.x, b.y, b.z, pair.distance]
            .into_iter()
            .all(f64::is_finite);
        if !finite {
            return Err(format!(
                "pair {}–{}'s {} has a point or distance that is not finite",
                pair.cable_a, pair.person, pair.limb
            ));
        }
        let person = match people.iter().position(|(id, _)| *id == pair.person) {
            Some(p) => p,
            None => {
                people.push((pair.person.clone(), Vec::new()));
                people.len() - 1
            }
        };
        let limb = index_or_push(&mut people[person].1, pair.limb.clone());
        let indices = (cable, person, limb);
        out.push(HumanPair::reported(
            geometry,
            indices,
            pair.distance,
            a.into(),
            b.into(),
        ));
    }
    Ok(())
}

/// The `events` message of a move (or hold) for a person's limb.
pub fn human_event_message(
    robot: &Robot,
    header: Header,
    action: &HumanAction,
    person: &str,
    limb: &str,
) -> ReconfigurationEvent {
    let cable = robot.cables[action.cable].name.clone();
    ReconfigurationEvent {
        header,
        kind: event_kind(action.moved),
        cable_a: cable.clone(),
        cable_b: String::new(),
        person: person.to_owned(),
        limb: limb.to_owned(),
        distance: action.distance,
        moved: cable,
        height: action.z,
    }
}

/// An event's kind: a carriage moved, or held at its limit.
fn event_kind(moved: bool) -> u8 {
    if moved {
        ReconfigurationEvent::MOVED
    } else {
        ReconfigurationEvent::AT_LIMIT
    }
}

/// The `events` message of one action.
pub fn event_message(robot: &Robot, header: Header, action: &Action) -> ReconfigurationEvent {
    ReconfigurationEvent {
        header,
        kind: event_kind(action.moved),
        cable_a: robot.cables[action.pair.0].name.clone(),
        cable_b: robot.cables[action.pair.1].name.clone(),
        person: String::new(),
        limb: String::new(),
        distance: action.distance,
        moved: robot.cables[action.cable].name.clone(),
        height: action.z,
    }
}

/// Where the predictive rule looks ahead: along `trajectory_file`, or the commanded velocity.
pub fn motion_ahead(trajectory_file: &str) -> Result<MotionAhead, String> {
    if trajectory_file.is_empty() {
        return Ok(MotionAhead::Velocity(None));
    }
    let trajectory =
        cdpm_core::trajectory::Trajectory::load(trajectory_file).map_err(|e| e.to_string())?;
    Ok(MotionAhead::file(cdpm_core::player::Player::new(
        &trajectory,
        1.0,
    )))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collision_monitor::{CollisionConfig, CollisionTick};
    use crate::test_files::{repo, thesis};
    use cdpm_core::Pose;
    use cdpm_core::carriages::{RailModel, RailModelKind};
    use cdpm_core::player::Player;
    use cdpm_core::predictive::PredictiveConfig;
    use cdpm_core::reconfig::ThesisRuleConfig;
    use cdpm_core::simulate::{Policy, simulate};
    use cdpm_core::trajectory::Trajectory;

    /// `policy` on ideal rails, looking along the commanded velocity.
    fn ideal_rails_rule(policy: &Policy) -> Reconfigurator {
        Reconfigurator::new(
            policy,
            RailModelKind::Ideal,
            0.01,
            MotionAhead::Velocity(None),
            0.1,
            0.35,
        )
    }

    /// A realtime run's first tick, on the system clock (ns).
    const SYSTEM_CLOCK_START: i64 = 1_766_000_000_250_000_000;

    /// Tick k of a run that started at `start_ns`: its inputs with the carriages measured at
    /// `heights` moving at `rates`, and the collision monitor's `clearance(k)` of them.
    fn inputs(
        robot: &Robot,
        monitor: &mut CollisionTick,
        (start_ns, k): (i64, i64),
        pose: &Pose,
        (heights, rates): (&[f64], &[f64]),
    ) -> (Time, PoseStamped, JointState, Clearance) {
        let stamp = Time::from_nanos(start_ns + k * 100_000_000);
        let pose = PoseStamped {
            header: Header::new(stamp, "world"),
            pose: crate::pose_to_msg(pose),
        };
        let n = robot.cable_count();
        let state = crate::joints::joint_state(
            Header::new(stamp, ""),
            &crate::joints::joint_names(robot),
            &vec![1.0; n],
            &vec![0.0; n],
            &vec![0.0; n],
            heights,
            rates,
        );
        let (clearance, _) = monitor.tick(stamp, &pose, &state, Ok(&[])).unwrap();
        (stamp, pose, state, clearance)
    }

    /// The run of `policy` along `trajectory` through the collision monitor's and this node's
    /// ticks from `start_ns` on, with ideal rails, the trajectory played as its node plays it
    /// (paused by the `motion_hold` of the tick before): each tick's set-points and whether it
    /// paused the motion, and why.
    fn run(
        robot: &Robot,
        trajectory: &Trajectory,
        policy: &Policy,
        motion: MotionAhead,
        start_ns: i64,
    ) -> Vec<(Vec<f64>, MotionHold)> {
        let mut monitor = CollisionTick::new(robot.clone(), &CollisionConfig::default());
        let rule = Reconfigurator::new(policy, RailModelKind::Ideal, 0.01, motion, 0.1, 0.35);
        let mut node = ReconfigurationTick::new(robot.clone(), rule, "world");
        let mut player = Player::new(trajectory, 2.0);
        let (mut heights, mut rates) = (robot.home_heights(), vec![0.0; robot.cable_count()]);
        let mut ticks: Vec<(Vec<f64>, MotionHold)> = Vec::new();
        for k in 0..1000 {
            let pause = ticks.last().is_some_and(|(_, hold)| hold.hold);
            let pose = player.tick(k * 100_000_000, pause);
            let measured = (heights.as_slice(), rates.as_slice());
            let (stamp, pose, state, clearance) =
                inputs(robot, &mut monitor, (start_ns, k), &pose, measured);
            let output = node.tick(stamp, &pose, &state, &clearance).unwrap();
            let setpoints = &output.rail.height;
            RailModel::Ideal.advance(robot, &mut heights, &mut rates, setpoints, 0.1);
            ticks.push((output.rail.height, output.motion_hold));
            if player.finished() {
                break;
            }
        }
        ticks
    }

    #[test]
    fn fed_by_the_collision_monitor_the_thesis_rule_makes_the_moves_of_the_offline_run() {
        let robot = thesis();
        let trajectory = Trajectory::load(repo("params/trajectories/circular.csv")).unwrap();
        let policy = Policy::Thesis(ThesisRuleConfig::new(0.132));
        let offline = simulate(&robot, &trajectory, &policy, &robot.home_heights());
        let ticks = run(&robot, &trajectory, &policy, MotionAhead::Velocity(None), 0);
        for ((heights, hold), record) in ticks.iter().zip(&offline.ticks) {
            assert_eq!(heights, &record.heights, "t = {}", record.t);
            assert!(!hold.hold, "ideal rails never lag");
        }
        assert_eq!(ticks.len(), offline.ticks.len());
    }

    #[test]
    fn the_predictive_rule_looking_along_the_file_makes_the_offline_moves_and_waits_for_the_carriages()
     {
        let robot = thesis();
        let trajectory = Trajectory::load(repo("params/trajectories/circular.csv")).unwrap();
        let policy = Policy::Predictive(PredictiveConfig::new(0.132));
        let offline = simulate(&robot, &trajectory, &policy, &robot.home_heights());
        for start_ns in [0, SYSTEM_CLOCK_START] {
            let motion = MotionAhead::file(Player::new(&trajectory, 1.0));
            let ticks = run(&robot, &trajectory, &policy, motion, start_ns);
            assert_eq!(ticks.len(), offline.ticks.len());
            // The circular start is too close: the platform waits while the carriages go to
            // their places, as long as the offline run waits.
            let waiting = (offline.summary.clearance.prepositioning_s / 0.1).round() as usize;
            assert!(waiting > 0);
            for (k, ((heights, hold), record)) in ticks.iter().zip(&offline.ticks).enumerate() {
                assert_eq!(
                    heights, &record.heights,
                    "t = {}, from {start_ns} ns",
                    record.t
                );
                assert_eq!(hold.hold, k < waiting, "tick {k}");
                if hold.hold {
                    assert!(
                        hold.reason.starts_with("waiting for the carriages: cable_"),
                        "{}",
                        hold.reason
                    );
                }
            }
        }
    }

    #[test]
    fn a_clearance_that_leaves_out_or_repeats_a_pair_drops_the_tick() {
        let robot = thesis();
        let mut monitor = CollisionTick::new(robot.clone(), &CollisionConfig::default());
        let policy = Policy::Thesis(ThesisRuleConfig::new(0.132));
        let rule = ideal_rails_rule(&policy);
        let mut node = ReconfigurationTick::new(robot.clone(), rule, "world");
        let pose = Pose::from_xyz_rpy([3.5, 3.5, 4.0], [0.0; 3]);
        let home = robot.home_heights();
        let (stamp, pose, state, clearance) =
            inputs(&robot, &mut monitor, (0, 0), &pose, (&home, &[0.0; 8]));
        let mut short = clearance.clone();
        short.pairs.pop();
        assert_eq!(
            node.tick(stamp, &pose, &state, &short).unwrap_err(),
            "clearance: 27 cable pairs, each once; the robot has 28"
        );
        let mut twice = clearance.clone();
        twice.pairs[1] = twice.pairs[0].clone();
        assert_eq!(
            node.tick(stamp, &pose, &state, &twice).unwrap_err(),
            "clearance: 28 cable pairs, some twice; the robot has 28"
        );
        let mut unknown = clearance.clone();
        unknown.pairs[3].cable_b = "cable_9".into();
        assert_eq!(
            node.tick(stamp, &pose, &state, &unknown).unwrap_err(),
            "clearance: no cable \"cable_9\""
        );
        let mut nan = clearance.clone();
        nan.pairs[5].distance = f64::NAN;
        assert!(node.tick(stamp, &pose, &state, &nan).is_err());
        // The pairs in another order, the cables of one swapped: the same decision.
        let mut shuffled = clearance.clone();
        shuffled.pairs.reverse();
        let first = shuffled.pairs[0].clone();
        shuffled.pairs[0] = ClearancePair {
            cable_a: first.cable_b.clone(),
            cable_b: first.cable_a.clone(),
            point_a: first.point_b,
            point_b: first.point_a,
            ..first
        };
        let expected = node.tick(stamp, &pose, &state, &clearance).unwrap();
        let rule = ideal_rails_rule(&policy);
        let mut fresh = ReconfigurationTick::new(robot.clone(), rule, "world");
        assert_eq!(
            fresh.tick(stamp, &pose, &state, &shuffled).unwrap().rail,
            expected.rail
        );
    }
}
