//! The run's summary, computed from the recorded messages alone, in the schema of
//! `cdpm simulate --summary` so that a run over DDS and an offline run compare field by field.

use cdpm_core::Robot;
use cdpm_core::simulate::{
    CarriageTravel, ClearanceSummary, Event, RailsSummary, Summary, TensionSummary,
    TrajectorySummary,
};
use cdpm_msgs::builtin_interfaces::Time;
use cdpm_msgs::cdpm::{CableTensions, Clearance, RailCommand, ReconfigurationEvent, WinchCommand};
use cdpm_msgs::geometry_msgs::PoseStamped;
use cdpm_msgs::sensor_msgs::JointState;
use cdpm_nodes::{joints, stamp};
use std::collections::BTreeMap;

/// A topic's messages in stamp order, each tick once. Messages from one writer arrive in
/// order; a node restarted mid-run republishes its outputs for the ticks in its transient-local
/// history, and those repeats (not newer than the last one kept) are left out.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct InOrder {
    last: Option<Time>,
}

impl InOrder {
    fn admit(&mut self, stamp: Time) -> bool {
        let newer = self.last.is_none_or(|last| stamp > last);
        if newer {
            self.last = Some(stamp);
        }
        newer
    }
}

/// How far the platform the plant reached at the next tick is from the pose commanded at
/// this one. Ticks are matched by order, not by a period: a realtime run's ticks are not
/// always one period apart (a late tick starts when it really does). Poses arrive in stamp
/// order, so the first one recorded after a command's stamp is the next tick's. Each side waits
/// for the other in a map; a side whose match never comes is dropped once more than
/// [`cdpm_nodes::pairing::MAX_WAITING`] are waiting, so memory stays bounded.
#[derive(Debug, Clone, Default, PartialEq)]
struct Deviation {
    commanded: BTreeMap<Time, [f64; 3]>,
    reached: BTreeMap<Time, [f64; 3]>,
    max_m: f64,
}

impl Deviation {
    fn position(pose: &PoseStamped) -> [f64; 3] {
        let p = &pose.pose.position;
        [p.x, p.y, p.z]
    }

    fn commanded(&mut self, pose: &PoseStamped) {
        Self::wait(&mut self.commanded, pose.header.stamp, Self::position(pose));
        self.settle(pose.header.stamp);
    }

    fn reached(&mut self, pose: &PoseStamped) {
        let stamp = pose.header.stamp;
        Self::wait(&mut self.reached, stamp, Self::position(pose));
        let waiting: Vec<Time> = self.commanded.range(..stamp).map(|(t, _)| *t).collect();
        for commanded in waiting {
            self.settle(commanded);
        }
    }

    fn wait(side: &mut BTreeMap<Time, [f64; 3]>, stamp: Time, position: [f64; 3]) {
        side.insert(stamp, position);
        if side.len() > cdpm_nodes::pairing::MAX_WAITING {
            side.pop_first();
        }
    }

    /// Compares the command of tick `stamp` with the pose of the tick after it, if both are in.
    fn settle(&mut self, stamp: Time) {
        use std::ops::Bound::{Excluded, Unbounded};
        let Some(c) = self.commanded.get(&stamp) else {
            return;
        };
        let Some((&next, r)) = self.reached.range((Excluded(stamp), Unbounded)).next() else {
            return;
        };
        let gap = ((c[0] - r[0]).powi(2) + (c[1] - r[1]).powi(2) + (c[2] - r[2]).powi(2)).sqrt();
        self.max_m = self.max_m.max(gap);
        self.commanded.remove(&stamp);
        self.reached.remove(&next);
    }
}

/// What a run published, tallied as it arrives: the figures the summary needs, never the
/// messages themselves, so that a long run's memory stays flat (but for the reconfiguration
/// events, one per move).
#[derive(Debug, Clone, PartialEq)]
pub struct Recording {
    cable_count: usize,
    joint_states: InOrder,
    ticks: usize,
    first_joint_state: Option<JointState>,
    pose_cmd: InOrder,
    pose: InOrder,
    deviation: Deviation,
    clearance: InOrder,
    threshold_m: Option<f64>,
    clearance_min_m: f64,
    ticks_below: usize,
    rail_cmd: InOrder,
    first_rail: Option<Vec<f64>>,
    last_rail: Option<Vec<f64>>,
    /// The carriages' moves from the first rail command on.
    after_first_rail: CarriageTravel,
    events: Vec<ReconfigurationEvent>,
    tensions: InOrder,
    tension: TensionSummary,
    previous_tensions: Option<Vec<f64>>,
    winch_cmd: InOrder,
}

impl Recording {
    /// Nothing recorded yet, of a robot with `cable_count` cables.
    pub fn new(cable_count: usize) -> Self {
        Self {
            cable_count,
            joint_states: InOrder::default(),
            ticks: 0,
            first_joint_state: None,
            pose_cmd: InOrder::default(),
            pose: InOrder::default(),
            deviation: Deviation::default(),
            clearance: InOrder::default(),
            threshold_m: None,
            clearance_min_m: f64::INFINITY,
            ticks_below: 0,
            rail_cmd: InOrder::default(),
            first_rail: None,
            last_rail: None,
            after_first_rail: CarriageTravel::new(cable_count),
            events: Vec::new(),
            tensions: InOrder::default(),
            tension: TensionSummary {
                feasible_ticks: 0,
                infeasible_ticks: 0,
                min_n: f64::INFINITY,
                max_n: f64::NEG_INFINITY,
                max_step_n: 0.0,
                min_margin_n: f64::INFINITY,
            },
            previous_tensions: None,
            winch_cmd: InOrder::default(),
        }
    }

    /// The ticks recorded so far (`joint_states`, a restarted plant's replay left out).
    pub fn ticks(&self) -> usize {
        self.ticks
    }

    /// A `joint_states` message.
    pub fn joint_states(&mut self, message: JointState) {
        if !self.joint_states.admit(message.header.stamp) {
            return;
        }
        self.ticks += 1;
        if self.first_joint_state.is_none() {
            self.first_joint_state = Some(message);
        }
    }

    /// A `pose_cmd` message.
    pub fn pose_cmd(&mut self, message: PoseStamped) {
        if self.pose_cmd.admit(message.header.stamp) {
            self.deviation.commanded(&message);
        }
    }

    /// A `pose` message (forward kinematics of the measured state).
    pub fn pose(&mut self, message: PoseStamped) {
        if self.pose.admit(message.header.stamp) {
            self.deviation.reached(&message);
        }
    }

    /// A `clearance` message.
    pub fn clearance(&mut self, message: Clearance) {
        if !self.clearance.admit(message.header.stamp) {
            return;
        }
        if self.threshold_m.is_none() {
            self.threshold_m = message.pairs.first().map(|p| p.threshold);
        }
        let closest = message
            .pairs
            .iter()
            .map(|p| p.distance)
            .fold(f64::INFINITY, f64::min);
        self.clearance_min_m = self.clearance_min_m.min(closest);
        self.ticks_below += usize::from(closest < self.threshold_m.unwrap_or(f64::NAN));
    }

    /// A `rail_cmd` message.
    pub fn rail_cmd(&mut self, message: RailCommand) {
        if !self.rail_cmd.admit(message.header.stamp) {
            return;
        }
        if message.height.len() != self.cable_count {
            return;
        }
        match &self.last_rail {
            None => self.first_rail = Some(message.height.clone()),
            Some(was) => self.after_first_rail.step(was, &message.height),
        }
        self.last_rail = Some(message.height);
    }

    /// An `events` message; events come one per move, several per tick, and each is kept once.
    pub fn event(&mut self, message: ReconfigurationEvent) {
        if !self.events.contains(&message) {
            self.events.push(message);
        }
    }

    /// A `tensions` message.
    pub fn tensions(&mut self, message: CableTensions) {
        if !self.tensions.admit(message.header.stamp) {
            return;
        }
        let tension = &mut self.tension;
        if message.feasible {
            tension.feasible_ticks += 1;
        } else {
            tension.infeasible_ticks += 1;
        }
        tension.min_margin_n = tension.min_margin_n.min(message.margin);
        let solved = message.tension.len() == self.cable_count
            && message.tension.iter().all(|t| t.is_finite());
        if !solved {
            self.previous_tensions = None;
            return;
        }
        for (i, &t) in message.tension.iter().enumerate() {
            tension.min_n = tension.min_n.min(t);
            tension.max_n = tension.max_n.max(t);
            if let Some(before) = &self.previous_tensions {
                tension.max_step_n = tension.max_step_n.max((t - before[i]).abs());
            }
        }
        self.previous_tensions = Some(message.tension);
    }

    /// A `winch_cmd` message (only its stamp counts: the recorder waits for the last one).
    pub fn winch_cmd(&mut self, message: &WinchCommand) {
        self.winch_cmd.admit(message.header.stamp);
    }

    /// Whether every per-tick topic has arrived up to the last `joint_states`.
    pub fn complete(&self) -> bool {
        let Some(last) = self.joint_states.last else {
            return false;
        };
        [
            self.pose_cmd,
            self.clearance,
            self.rail_cmd,
            self.tensions,
            self.winch_cmd,
        ]
        .iter()
        .all(|topic| topic.last == Some(last))
    }
}

fn index_of(robot: &Robot, name: &str) -> Result<usize, String> {
    robot
        .cables
        .iter()
        .position(|c| c.name == name)
        .map(|i| i + 1)
        .ok_or_else(|| format!("unknown cable {name}"))
}

/// The event of `message`, at its time since the run's first tick, stamped `start`.
fn event(robot: &Robot, message: &ReconfigurationEvent, start: Time) -> Result<Event, String> {
    Ok(Event {
        t: stamp::seconds(Time::from_nanos(
            message.header.stamp.to_nanos() - start.to_nanos(),
        )),
        kind: "cable_cable",
        pair: [
            index_of(robot, &message.cable_a)?,
            index_of(robot, &message.cable_b)?,
        ],
        distance: message.distance,
        moved: index_of(robot, &message.moved)?,
        z: message.height,
    })
}

/// The summary of `recording` on `robot` under policy `policy`.
pub fn summarize(
    robot: &Robot,
    policy: &'static str,
    recording: &Recording,
) -> Result<Summary, String> {
    let first = recording
        .first_joint_state
        .as_ref()
        .ok_or("no joint_states recorded")?;
    let ticks = recording.ticks;
    let last = recording.joint_states.last.unwrap_or(first.header.stamp);
    let dt = if ticks > 1 {
        let run_ns = last.to_nanos() - first.header.stamp.to_nanos();
        cdpm_core::round_to_nano(run_ns as f64 / 1e9 / (ticks - 1) as f64)
    } else {
        0.0
    };
    let initial_z = joints::measured(robot, first)?.heights;
    // The first command's move away from the measured start, then the moves between commands.
    let mut travel = CarriageTravel::new(robot.cable_count());
    if let Some(first_rail) = &recording.first_rail {
        travel.step(&initial_z, first_rail);
    }
    let travel = travel.then(&recording.after_first_rail);
    let mut moved: Vec<&ReconfigurationEvent> = recording.events.iter().collect();
    moved.sort_by_key(|e| e.header.stamp);
    let mut events = Vec::new();
    let mut at_limit = Vec::new();
    for message in moved {
        if message.kind == ReconfigurationEvent::MOVED {
            events.push(event(robot, message, first.header.stamp)?);
        } else {
            at_limit.push(event(robot, message, first.header.stamp)?);
        }
    }
    let final_z = recording
        .last_rail
        .clone()
        .unwrap_or_else(|| initial_z.clone());
    Ok(Summary {
        ticks,
        dt,
        policy,
        threshold_m: recording.threshold_m.unwrap_or(f64::NAN),
        rails: RailsSummary {
            initial_z,
            final_z,
            travel_m: travel.rounded_travel_m(),
        },
        events,
        at_limit,
        clearance: ClearanceSummary {
            cable_cable_min_m: recording.clearance_min_m,
            ticks_below_threshold: recording.ticks_below,
            direction_reversals: travel.reversals,
        },
        tension: recording.tension.clone(),
        trajectory: TrajectorySummary {
            max_deviation_m: recording.deviation.max_m,
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use cdpm_msgs::std_msgs::Header;

    /// The thesis robot (Tables 2 and 4).
    fn thesis() -> Robot {
        Robot::load(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../params/robots/thesis_8cable.yaml"
        ))
        .unwrap()
    }

    const DT_NS: i64 = 100_000_000;

    fn header(tick: i64) -> Header {
        Header::new(Time::from_nanos(tick * DT_NS), "")
    }

    fn joint_states(robot: &Robot, tick: i64, heights: &[f64]) -> JointState {
        let n = robot.cable_count();
        cdpm_nodes::joints::joint_state(
            header(tick),
            &cdpm_nodes::joints::joint_names(robot),
            &vec![5.0; n],
            &vec![0.0; n],
            &vec![30.0; n],
            heights,
            &vec![0.0; n],
        )
    }

    fn pose(tick: i64, x: f64, y: f64) -> PoseStamped {
        let mut pose = PoseStamped {
            header: header(tick),
            ..PoseStamped::default()
        };
        pose.pose.position.x = x;
        pose.pose.position.y = y;
        pose
    }

    fn rails(tick: i64, heights: Vec<f64>) -> RailCommand {
        RailCommand {
            header: header(tick),
            name: Vec::new(),
            height: heights,
        }
    }

    fn shifted(heights: &[f64], by: f64) -> Vec<f64> {
        heights.iter().map(|z| z + by).collect()
    }

    fn assert_all_near(values: &[f64], expected: f64) {
        assert!(
            values.iter().all(|v| (v - expected).abs() < 1e-9),
            "{values:?} is not {expected} throughout"
        );
    }

    fn tensions(tick: i64, tension: Vec<f64>) -> CableTensions {
        CableTensions {
            header: header(tick),
            name: Vec::new(),
            tension,
            feasible: true,
            margin: 1.0,
            method: String::new(),
        }
    }

    #[test]
    fn a_replayed_history_is_left_out_of_every_figure() {
        let robot = thesis();
        let z0 = robot.home_heights();
        let mut recording = Recording::new(8);
        for tick in 0..3 {
            recording.joint_states(joint_states(&robot, tick, &z0));
            let z = tick as f64 * 0.1;
            recording.rail_cmd(rails(tick, shifted(&z0, z)));
            recording.tensions(tensions(tick, vec![20.0 + 5.0 * z; 8]));
        }
        // A restarted node republishes ticks 1 and 2 with other values: none of them counts.
        for tick in 1..3 {
            recording.joint_states(joint_states(&robot, tick, &z0));
            recording.rail_cmd(rails(tick, shifted(&z0, 0.5)));
            recording.tensions(tensions(tick, vec![90.0; 8]));
        }
        let summary = summarize(&robot, "thesis", &recording).unwrap();
        assert_eq!(summary.ticks, 3);
        assert_eq!(summary.dt, 0.1);
        // Home, home, +0.1, +0.2.
        assert_all_near(&summary.rails.travel_m, 0.2);
        assert_eq!(summary.rails.final_z, shifted(&z0, 0.2));
        assert_eq!(summary.tension.max_n, 21.0);
        assert!((summary.tension.max_step_n - 0.5).abs() < 1e-12);
        assert_eq!(summary.tension.feasible_ticks, 3);
    }

    #[test]
    fn the_first_rail_command_counts_its_move_from_the_measured_start() {
        let robot = thesis();
        let z0 = robot.home_heights();
        let mut recording = Recording::new(8);
        // The rail command can reach the recorder before the tick's joint_states.
        recording.rail_cmd(rails(0, shifted(&z0, 0.5)));
        recording.joint_states(joint_states(&robot, 0, &z0));
        recording.rail_cmd(rails(1, shifted(&z0, 0.25)));
        let summary = summarize(&robot, "thesis", &recording).unwrap();
        assert_eq!(summary.rails.initial_z, z0);
        assert_all_near(&summary.rails.travel_m, 0.75);
    }

    #[test]
    fn the_deviation_pairs_a_command_with_the_next_ticks_pose_in_any_arrival_order() {
        let robot = thesis();
        let mut recording = Recording::new(8);
        // Before the period is known, and the pose before its command.
        recording.pose(pose(1, 0.3, 0.4));
        recording.pose_cmd(pose(0, 0.0, 0.0));
        recording.joint_states(joint_states(&robot, 0, &robot.home_heights()));
        recording.joint_states(joint_states(&robot, 1, &robot.home_heights()));
        // After: command first, then the pose; a same-tick pose is not its match.
        recording.pose_cmd(pose(1, 1.0, 1.0));
        recording.pose(pose(2, 1.0, 1.1));
        let summary = summarize(&robot, "thesis", &recording).unwrap();
        assert!((summary.trajectory.max_deviation_m - 0.5).abs() < 1e-12);
        assert!(recording.deviation.commanded.is_empty());
    }

    #[test]
    fn a_tick_the_recorder_missed_does_not_skew_the_period() {
        let robot = thesis();
        let mut recording = Recording::new(8);
        // Tick 1 never reached the recorder; ticks 2 and 3 give the period.
        for tick in [0, 2, 3] {
            recording.joint_states(joint_states(&robot, tick, &robot.home_heights()));
        }
        recording.pose_cmd(pose(2, 0.0, 0.0));
        recording.pose(pose(3, 0.0, 0.2));
        recording.pose(pose(4, 0.0, 0.7));
        let summary = summarize(&robot, "thesis", &recording).unwrap();
        assert!((summary.trajectory.max_deviation_m - 0.2).abs() < 1e-12);
    }

    #[test]
    fn unmatched_poses_stay_bounded_over_a_long_run() {
        let mut recording = Recording::new(8);
        let many = 3 * cdpm_nodes::pairing::MAX_WAITING as i64;
        // Poses that no command comes before, then commands that no pose comes after.
        for tick in 0..many {
            recording.pose(pose(tick, 0.0, 0.0));
        }
        for tick in many..2 * many {
            recording.pose_cmd(pose(tick, 0.0, 0.0));
        }
        assert_eq!(
            recording.deviation.commanded.len(),
            cdpm_nodes::pairing::MAX_WAITING
        );
        assert_eq!(
            recording.deviation.reached.len(),
            cdpm_nodes::pairing::MAX_WAITING
        );
    }

    #[test]
    fn a_realtime_run_reads_as_its_lockstep_twin() {
        let robot = thesis();
        let z0 = robot.home_heights();
        // Ticks on the system clock; tick 2 started 30 ms late, and the schedule went on
        // from there.
        let start = 1_766_000_000_250_000_000_i64;
        let stamps = [0, 100, 230, 330].map(|ms| Time::from_nanos(start + ms * 1_000_000));
        let mut recording = Recording::new(8);
        for (k, stamp) in stamps.iter().enumerate() {
            let mut state = joint_states(&robot, 0, &z0);
            state.header.stamp = *stamp;
            recording.joint_states(state);
            let mut commanded = pose(0, 3.0 + k as f64 * 0.1, 3.5);
            commanded.header.stamp = *stamp;
            recording.pose_cmd(commanded);
            // The platform reaches each command to 1 mm, at the next tick.
            let mut reached = pose(0, 3.0 + (k as f64 - 1.0) * 0.1 + 0.001, 3.5);
            reached.header.stamp = *stamp;
            recording.pose(reached);
        }
        recording.event(ReconfigurationEvent {
            header: Header::new(stamps[2], ""),
            kind: ReconfigurationEvent::MOVED,
            cable_a: robot.cables[0].name.clone(),
            cable_b: robot.cables[1].name.clone(),
            moved: robot.cables[0].name.clone(),
            ..ReconfigurationEvent::default()
        });
        let summary = summarize(&robot, "thesis", &recording).unwrap();
        assert_eq!(summary.ticks, 4);
        assert_eq!(summary.dt, 0.11, "the mean period, 0.33 s over three");
        assert_eq!(summary.events[0].t, 0.23, "since the first tick");
        assert!(
            (summary.trajectory.max_deviation_m - 0.001).abs() < 1e-9,
            "the late tick's pose is compared too: {}",
            summary.trajectory.max_deviation_m
        );
        assert!(
            recording.deviation.commanded.len() <= 1,
            "only the last waits"
        );
    }

    #[test]
    fn complete_once_every_per_tick_topic_reached_the_last_joint_states() {
        let robot = thesis();
        let mut recording = Recording::new(8);
        assert!(!recording.complete());
        recording.joint_states(joint_states(&robot, 0, &robot.home_heights()));
        recording.pose_cmd(pose(0, 0.0, 0.0));
        recording.clearance(Clearance {
            header: header(0),
            ..Clearance::default()
        });
        recording.rail_cmd(rails(0, robot.home_heights()));
        recording.tensions(tensions(0, vec![20.0; 8]));
        assert!(!recording.complete());
        recording.winch_cmd(&WinchCommand {
            header: header(0),
            ..WinchCommand::default()
        });
        assert!(recording.complete());
    }
}
