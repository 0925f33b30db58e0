//! The run's summary, computed from the recorded messages alone, in the schema of
//! `cdpm simulate --summary` so that a run over DDS and an offline run compare field by field.

use crate::{joints, stamp};
use cdpm_core::Robot;
use cdpm_core::simulate::{
    ClearanceSummary, Event, RailsSummary, Summary, TensionSummary, TrajectorySummary,
};
use cdpm_msgs::builtin_interfaces::Time;
use cdpm_msgs::cdpm::{CableTensions, Clearance, RailCommand, ReconfigurationEvent, WinchCommand};
use cdpm_msgs::geometry_msgs::PoseStamped;
use cdpm_msgs::sensor_msgs::JointState;

/// What a run published, in arrival order per topic.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Recording {
    /// `joint_states`.
    pub joint_states: Vec<JointState>,
    /// `pose_cmd`.
    pub pose_cmd: Vec<PoseStamped>,
    /// `pose` (forward kinematics of the measured state).
    pub pose: Vec<PoseStamped>,
    /// `clearance`.
    pub clearance: Vec<Clearance>,
    /// `rail_cmd`.
    pub rail_cmd: Vec<RailCommand>,
    /// `events`.
    pub events: Vec<ReconfigurationEvent>,
    /// `tensions`.
    pub tensions: Vec<CableTensions>,
    /// `winch_cmd` (not summarised: the recorder waits for the last one).
    pub winch_cmd: Vec<WinchCommand>,
}

fn index_of(robot: &Robot, name: &str) -> Result<usize, String> {
    robot
        .cables
        .iter()
        .position(|c| c.name == name)
        .map(|i| i + 1)
        .ok_or_else(|| format!("unknown cable {name}"))
}

fn event(robot: &Robot, message: &ReconfigurationEvent) -> Result<Event, String> {
    Ok(Event {
        t: stamp::seconds(message.header.stamp),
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

impl Recording {
    /// Each topic in tick order with one message per stamp (one per event): a node restarted
    /// mid-run republishes its outputs for the ticks in its transient-local history, and those
    /// repeats are left out.
    fn by_tick(&self) -> Self {
        fn once<M: crate::pairing::Stamped + Clone>(messages: &[M]) -> Vec<M> {
            let mut seen = std::collections::BTreeSet::new();
            let mut kept: Vec<M> = messages
                .iter()
                .filter(|m| seen.insert(m.stamp()))
                .cloned()
                .collect();
            kept.sort_by_key(|m| m.stamp());
            kept
        }
        let mut events: Vec<ReconfigurationEvent> = Vec::new();
        for event in &self.events {
            if !events.contains(event) {
                events.push(event.clone());
            }
        }
        events.sort_by_key(|e| e.header.stamp);
        Self {
            joint_states: once(&self.joint_states),
            pose_cmd: once(&self.pose_cmd),
            pose: once(&self.pose),
            clearance: once(&self.clearance),
            rail_cmd: once(&self.rail_cmd),
            events,
            tensions: once(&self.tensions),
            winch_cmd: once(&self.winch_cmd),
        }
    }
}

/// The summary of `recording` on `robot` under policy `policy`.
pub fn summarize(
    robot: &Robot,
    policy: &'static str,
    recording: &Recording,
) -> Result<Summary, String> {
    let recording = &recording.by_tick();
    let ticks = recording.joint_states.len();
    let first = recording
        .joint_states
        .first()
        .ok_or("no joint_states recorded")?;
    let last = recording
        .joint_states
        .last()
        .ok_or("no joint_states recorded")?;
    let dt = if ticks > 1 {
        cdpm_core::round_to_nano(
            (stamp::seconds(last.header.stamp) - stamp::seconds(first.header.stamp))
                / (ticks - 1) as f64,
        )
    } else {
        0.0
    };
    let initial_z = joints::measured(robot, first)?.heights;
    let mut travel = vec![0.0; robot.cable_count()];
    let mut previous = initial_z.clone();
    for command in &recording.rail_cmd {
        for ((total, now), was) in travel.iter_mut().zip(&command.height).zip(&previous) {
            *total += (now - was).abs();
        }
        previous.clone_from(&command.height);
    }
    let mut events = Vec::new();
    let mut at_limit = Vec::new();
    for message in &recording.events {
        if message.kind == ReconfigurationEvent::MOVED {
            events.push(event(robot, message)?);
        } else {
            at_limit.push(event(robot, message)?);
        }
    }
    let threshold_m = recording
        .clearance
        .first()
        .and_then(|c| c.pairs.first())
        .map_or(f64::NAN, |p| p.threshold);
    let mut clearance_min = f64::INFINITY;
    let mut ticks_below = 0;
    for message in &recording.clearance {
        let closest = message
            .pairs
            .iter()
            .map(|p| p.distance)
            .fold(f64::INFINITY, f64::min);
        clearance_min = clearance_min.min(closest);
        ticks_below += usize::from(closest < threshold_m);
    }
    let mut tension = TensionSummary {
        feasible_ticks: 0,
        infeasible_ticks: 0,
        min_n: f64::INFINITY,
        max_n: f64::NEG_INFINITY,
        max_step_n: 0.0,
        min_margin_n: f64::INFINITY,
    };
    let mut previous_tensions: Option<&[f64]> = None;
    for message in &recording.tensions {
        if message.feasible {
            tension.feasible_ticks += 1;
        } else {
            tension.infeasible_ticks += 1;
        }
        tension.min_margin_n = tension.min_margin_n.min(message.margin);
        let solved = message.tension.len() == robot.cable_count()
            && message.tension.iter().all(|t| t.is_finite());
        if !solved {
            previous_tensions = None;
            continue;
        }
        for (i, &t) in message.tension.iter().enumerate() {
            tension.min_n = tension.min_n.min(t);
            tension.max_n = tension.max_n.max(t);
            if let Some(before) = previous_tensions {
                tension.max_step_n = tension.max_step_n.max((t - before[i]).abs());
            }
        }
        previous_tensions = Some(&message.tension);
    }
    // How far the platform the plant reached at tick k+1 is from the pose commanded at tick k.
    let mut max_deviation: f64 = 0.0;
    let reached_at: std::collections::BTreeMap<_, _> =
        recording.pose.iter().map(|p| (p.header.stamp, p)).collect();
    let dt_ns = stamp::nanos(dt);
    for commanded in &recording.pose_cmd {
        let next = Time::from_nanos(commanded.header.stamp.to_nanos() + dt_ns);
        let Some(reached) = reached_at.get(&next) else {
            continue;
        };
        let c = &commanded.pose.position;
        let r = &reached.pose.position;
        let gap = ((c.x - r.x).powi(2) + (c.y - r.y).powi(2) + (c.z - r.z).powi(2)).sqrt();
        max_deviation = max_deviation.max(gap);
    }
    let final_z = recording
        .rail_cmd
        .last()
        .map_or_else(|| initial_z.clone(), |r| r.height.clone());
    Ok(Summary {
        ticks,
        dt,
        policy,
        threshold_m,
        rails: RailsSummary {
            initial_z,
            final_z,
            travel_m: travel.into_iter().map(cdpm_core::round_to_nano).collect(),
        },
        events,
        at_limit,
        clearance: ClearanceSummary {
            cable_cable_min_m: clearance_min,
            ticks_below_threshold: ticks_below,
        },
        tension,
        trajectory: TrajectorySummary {
            max_deviation_m: max_deviation,
        },
    })
}
