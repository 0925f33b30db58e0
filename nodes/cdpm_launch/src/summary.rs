//! The run's summary, computed from the recorded messages alone, in the schema of
//! `cdpm simulate --summary` so that a run over DDS and an offline run compare field by field.

use cdpm_core::Robot;
use cdpm_core::plant::Refusal;
use cdpm_core::simulate::{
    CarriageTravel, ClearanceTally, Event, RailsSummary, Summary, TensionSummary,
    TrajectorySummary, Trigger,
};
use cdpm_msgs::builtin_interfaces::Time;
use cdpm_msgs::cdpm::{
    CableTensions, Clearance, ClearancePair, MotionHold, RailCommand, ReconfigurationEvent,
    WinchCommand,
};
use cdpm_msgs::diagnostic_msgs::DiagnosticArray;
use cdpm_msgs::geometry_msgs::{Pose, PoseStamped};
use cdpm_msgs::sensor_msgs::JointState;
use cdpm_nodes::joints;
use cdpm_nodes::stamp::RunClock;

use crate::live::LiveStatus;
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
    human_threshold_m: Option<f64>,
    motion_hold: InOrder,
    hold_ticks: usize,
    clearance_tally: ClearanceTally,
    /// The closest pair of the newest clearance, and its distance (m).
    closest_now: Option<(String, f64)>,
    /// The first commanded pose: the trajectory starts when a tick is commanded elsewhere.
    start_pose: Option<Pose>,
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
    /// The plant's counts of refused ticks by kind, as its diagnostics last said.
    refused_ticks: std::collections::BTreeMap<&'static str, u64>,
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
            human_threshold_m: None,
            motion_hold: InOrder::default(),
            hold_ticks: 0,
            closest_now: None,
            clearance_tally: ClearanceTally::new(f64::NAN, f64::NAN),
            start_pose: None,
            rail_cmd: InOrder::default(),
            first_rail: None,
            last_rail: None,
            after_first_rail: CarriageTravel::new(cable_count),
            events: Vec::new(),
            tensions: InOrder::default(),
            tension: TensionSummary::empty(),
            previous_tensions: None,
            winch_cmd: InOrder::default(),
            refused_ticks: cdpm_core::simulate::no_refused_ticks(),
        }
    }

    /// The ticks recorded so far (`joint_states`, a restarted plant's replay left out).
    pub fn ticks(&self) -> usize {
        self.ticks
    }

    /// What the launcher's status line says now.
    pub fn live(&self) -> LiveStatus {
        let first = self.first_joint_state.as_ref().map(|m| m.header.stamp);
        let (time_s, dt) = match (first, self.joint_states.last) {
            (Some(first), Some(last)) if self.ticks > 1 => {
                let mut clock = RunClock::default();
                clock.tick(first);
                let time_s = clock.since_start(last);
                (time_s, time_s / (self.ticks - 1) as f64)
            }
            _ => (0.0, 0.0),
        };
        LiveStatus {
            ticks: self.ticks,
            time_s,
            held_s: self.hold_ticks as f64 * dt,
            closest: self.closest_now.clone(),
            worst_margin_n: self.tensions.last.map(|_| self.tension.min_margin_n),
        }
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
            let start = self.start_pose.get_or_insert(message.pose);
            let at_start = message.pose == *start;
            let stamp = message.header.stamp.to_nanos();
            self.clearance_tally.commanded(stamp, at_start);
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
        let of_kind = |kind: u8| message.pairs.iter().filter(move |p| p.kind == kind);
        if self.threshold_m.is_none() {
            self.threshold_m = of_kind(ClearancePair::CABLE_CABLE)
                .next()
                .map(|p| p.threshold);
        }
        if self.human_threshold_m.is_none() {
            self.human_threshold_m = of_kind(ClearancePair::CABLE_HUMAN)
                .next()
                .map(|p| p.threshold);
        }
        self.clearance_tally.set_thresholds(
            self.threshold_m.unwrap_or(f64::NAN),
            self.human_threshold_m.unwrap_or(f64::NAN),
        );
        // Each pair is judged by the threshold of its kind.
        let closest = |kind: u8| {
            of_kind(kind)
                .map(|p| p.distance)
                .fold(None, |m: Option<f64>, d| Some(m.map_or(d, |m| m.min(d))))
        };
        self.closest_now = message
            .pairs
            .iter()
            .min_by(|a, b| a.distance.total_cmp(&b.distance))
            .map(|p| {
                let other = match p.kind {
                    ClearancePair::CABLE_HUMAN => format!("{} {}", p.person, p.limb),
                    _ => p.cable_b.clone(),
                };
                (format!("{}–{other}", p.cable_a), p.distance)
            });
        let stamp = message.header.stamp.to_nanos();
        let cables = closest(ClearancePair::CABLE_CABLE).unwrap_or(f64::INFINITY);
        self.clearance_tally.measured(stamp, cables);
        self.clearance_tally
            .measured_human(closest(ClearancePair::CABLE_HUMAN));
    }

    /// A `motion_hold` message.
    pub fn motion_hold(&mut self, message: MotionHold) {
        if self.motion_hold.admit(message.header.stamp) {
            self.hold_ticks += usize::from(message.hold);
        }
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

    /// A `/diagnostics` message: the plant's status says how many ticks it refused, by kind.
    pub fn diagnostics(&mut self, message: DiagnosticArray) {
        for status in &message.status {
            let counts: Option<Vec<(&'static str, u64)>> = Refusal::KINDS
                .iter()
                .map(|kind| {
                    let key = format!("refused_{kind}");
                    let value = status.values.iter().find(|v| v.key == key)?;
                    Some((*kind, value.value.parse().ok()?))
                })
                .collect();
            if let Some(counts) = counts {
                self.refused_ticks.extend(counts);
            }
        }
    }

    /// Whether the plant's `ticks` have all arrived (0: as many as it ran, unknown here), and
    /// every per-tick topic up to the last `joint_states`. Topics aligned on a tick are not
    /// enough: a recorder that lags behind the plant sees every topic at the same tick while the
    /// last ticks are still on their way.
    pub fn complete(&self, ticks: u64) -> bool {
        let Some(last) = self.joint_states.last else {
            return false;
        };
        if (self.ticks as u64) < ticks {
            return false;
        }
        [
            self.pose_cmd,
            self.clearance,
            self.rail_cmd,
            self.motion_hold,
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

/// The event of `message`, at its time on the run's `clock` (since its first tick).
fn event(robot: &Robot, message: &ReconfigurationEvent, clock: &RunClock) -> Result<Event, String> {
    let (kind, trigger) = if message.person.is_empty() {
        let pair = [
            index_of(robot, &message.cable_a)?,
            index_of(robot, &message.cable_b)?,
        ];
        ("cable_cable", Trigger::Pair { pair })
    } else {
        let human = Trigger::Human {
            cable: index_of(robot, &message.cable_a)?,
            person: message.person.clone(),
            limb: message.limb.clone(),
        };
        ("cable_human", human)
    };
    Ok(Event {
        t: clock.since_start(message.header.stamp),
        kind,
        trigger,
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
    let mut clock = RunClock::default();
    clock.tick(first.header.stamp);
    let dt = if ticks > 1 {
        cdpm_core::round_to_nano(clock.since_start(last) / (ticks - 1) as f64)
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
            events.push(event(robot, message, &clock)?);
        } else {
            at_limit.push(event(robot, message, &clock)?);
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
        hold_s: cdpm_core::round_to_nano(recording.hold_ticks as f64 * dt),
        clearance: recording.clearance_tally.summary(travel.reversals),
        tension: recording.tension.clone(),
        trajectory: TrajectorySummary {
            max_deviation_m: recording.deviation.max_m,
        },
        refused_ticks: recording.refused_ticks.clone(),
        workspace: None,
    })
}

#[cfg(test)]
mod tests;
