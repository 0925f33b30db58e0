//! What a report needs from a run's MCAP file: the robot it ran, and per tick the carriages,
//! the tensions, every pair's distance, the moves and the holds, and the workspace clouds.

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::{Context, Result, bail};
use byteorder::LittleEndian;
use cdpm_core::Robot;
use cdpm_msgs::builtin_interfaces::Time;
use cdpm_msgs::cdpm::{CableTensions, Clearance, ClearancePair, MotionHold, ReconfigurationEvent};
use cdpm_msgs::sensor_msgs::JointState;
use cdpm_msgs::std_msgs;
use serde::de::DeserializeOwned;

/// A pair of a clearance message: two cables, or a cable and a person's limb.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Pair {
    /// Two cables, by name.
    Cables(String, String),
    /// A cable, a person and a limb.
    CableLimb(String, String, String),
}

impl Pair {
    fn of(pair: &ClearancePair) -> Self {
        if pair.kind == ClearancePair::CABLE_HUMAN {
            Self::CableLimb(pair.cable_a.clone(), pair.person.clone(), pair.limb.clone())
        } else {
            Self::Cables(pair.cable_a.clone(), pair.cable_b.clone())
        }
    }

    /// The pair an event moved a carriage for.
    pub fn of_event(event: &ReconfigurationEvent) -> Self {
        if event.person.is_empty() {
            Self::Cables(event.cable_a.clone(), event.cable_b.clone())
        } else {
            Self::CableLimb(
                event.cable_a.clone(),
                event.person.clone(),
                event.limb.clone(),
            )
        }
    }

    /// How a title names it.
    pub fn title(&self) -> String {
        match self {
            Self::Cables(a, b) => format!("{a} – {b}"),
            Self::CableLimb(cable, person, limb) => format!("{cable} – person {person}, {limb}"),
        }
    }

    /// How a file name names it.
    pub fn file_stem(&self) -> String {
        let text = match self {
            Self::Cables(a, b) => format!("pair_{a}-{b}"),
            Self::CableLimb(cable, person, limb) => format!("pair_{cable}-person_{person}-{limb}"),
        };
        text.chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || c == '-' {
                    c
                } else {
                    '_'
                }
            })
            .collect()
    }
}

/// What the report draws, read from the recording.
#[derive(Debug)]
pub struct Recorded {
    /// The robot of the run (its `robot_config`).
    pub robot: Robot,
    /// The first tick's stamp, ns: time 0 of every figure.
    pub start_ns: i64,
    /// Carriage heights per tick stamp, in cable order (m).
    pub heights: BTreeMap<i64, Vec<f64>>,
    /// Tensions per tick stamp, in cable order (N).
    pub tensions: BTreeMap<i64, Vec<f64>>,
    /// Per pair, its distance and threshold per tick stamp (m).
    pub distances: BTreeMap<Pair, BTreeMap<i64, (f64, f64)>>,
    /// The moves, in stamp order.
    pub events: Vec<ReconfigurationEvent>,
    /// The intervals the platform was held (on `motion_hold` or `plant_hold`), ns.
    pub holds: Vec<(i64, i64)>,
    /// Why the file ended before its summary, if it did.
    pub cut: Option<String>,
}

fn nanos(stamp: &Time) -> i64 {
    i64::from(stamp.sec) * 1_000_000_000 + i64::from(stamp.nanosec)
}

/// A CDR sample after its 4-byte encapsulation header (little endian, as ours are written).
fn decode<M: DeserializeOwned>(topic: &str, data: &[u8]) -> Result<M> {
    if data.get(..2) != Some(&[0x00, 0x01]) {
        bail!("{topic}: a sample that is not little-endian CDR");
    }
    cdr_encoding::from_bytes::<M, LittleEndian>(&data[4..])
        .map(|(message, _)| message)
        .map_err(|e| anyhow::anyhow!("{topic}: a sample that does not decode: {e}"))
}

/// Reads the run's recording at `path`.
pub fn read(path: &Path) -> Result<Recorded> {
    let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    let mut robot_config = None;
    let mut heights_by_name: BTreeMap<i64, JointState> = BTreeMap::new();
    let mut tensions_by_name: BTreeMap<i64, CableTensions> = BTreeMap::new();
    let mut distances: BTreeMap<Pair, BTreeMap<i64, (f64, f64)>> = BTreeMap::new();
    let mut events = Vec::new();
    let mut hold_samples: BTreeMap<String, Vec<(i64, bool)>> = BTreeMap::new();
    let mut cut = None;
    let stream = mcap::MessageStream::new(&bytes)
        .with_context(|| format!("{}: not an MCAP file", path.display()))?;
    for message in stream {
        let message = match message {
            Ok(message) => message,
            Err(e) => {
                cut = Some(e.to_string()); // a killed recorder's file ends mid-record
                break;
            }
        };
        let topic = message.channel.topic.as_str();
        let data = &message.data;
        match topic.rsplit('/').next().unwrap_or_default() {
            "robot_config" => {
                robot_config = Some(decode::<std_msgs::String>(topic, data)?.data);
            }
            "joint_states" => {
                let state: JointState = decode(topic, data)?;
                heights_by_name.insert(nanos(&state.header.stamp), state);
            }
            "tensions" => {
                let tensions: CableTensions = decode(topic, data)?;
                tensions_by_name.insert(nanos(&tensions.header.stamp), tensions);
            }
            "clearance" => {
                let clearance: Clearance = decode(topic, data)?;
                let stamp = nanos(&clearance.header.stamp);
                for pair in &clearance.pairs {
                    distances
                        .entry(Pair::of(pair))
                        .or_default()
                        .insert(stamp, (pair.distance, pair.threshold));
                }
            }
            "events" => events.push(decode::<ReconfigurationEvent>(topic, data)?),
            "motion_hold" | "plant_hold" => {
                let hold: MotionHold = decode(topic, data)?;
                hold_samples
                    .entry(topic.to_owned())
                    .or_default()
                    .push((nanos(&hold.header.stamp), hold.hold));
            }
            _ => {}
        }
    }
    let text = robot_config.context("the recording has no robot_config: which robot ran?")?;
    let robot = Robot::from_yaml(&text).context("the recording's robot_config")?;
    let ticks: Vec<i64> = heights_by_name.keys().copied().collect();
    let Some(&start_ns) = ticks.first() else {
        bail!("the recording has no joint_states: the run never ticked");
    };
    let in_cable_order = |names: &[String], values: &[f64], suffix: &str| -> Option<Vec<f64>> {
        robot
            .cables
            .iter()
            .map(|c| {
                let name = format!("{}{suffix}", c.name);
                names
                    .iter()
                    .position(|n| *n == name)
                    .and_then(|i| values.get(i).copied())
            })
            .collect()
    };
    let heights = heights_by_name
        .iter()
        .filter_map(|(t, s)| Some((*t, in_cable_order(&s.name, &s.position, "_carriage")?)))
        .collect();
    let tensions = tensions_by_name
        .iter()
        .filter_map(|(t, s)| Some((*t, in_cable_order(&s.name, &s.tension, "")?)))
        .collect();
    events.sort_by_key(|e| nanos(&e.header.stamp));
    let end_ns = *ticks.last().unwrap_or(&start_ns);
    Ok(Recorded {
        robot,
        start_ns,
        heights,
        tensions,
        distances,
        events,
        holds: hold_intervals(hold_samples, end_ns),
        cut,
    })
}

/// The intervals any hold topic said `hold`, merged, each from its first held stamp to the
/// stamp it was released at (or `end_ns`).
fn hold_intervals(samples: BTreeMap<String, Vec<(i64, bool)>>, end_ns: i64) -> Vec<(i64, i64)> {
    let mut intervals = Vec::new();
    for mut topic in samples.into_values() {
        topic.sort();
        let mut since = None;
        for (stamp, hold) in topic {
            match (since, hold) {
                (None, true) => since = Some(stamp),
                (Some(start), false) => {
                    intervals.push((start, stamp));
                    since = None;
                }
                _ => {}
            }
        }
        if let Some(start) = since {
            intervals.push((start, end_ns));
        }
    }
    intervals.sort();
    let mut merged: Vec<(i64, i64)> = Vec::new();
    for (start, end) in intervals {
        match merged.last_mut() {
            Some(last) if start <= last.1 => last.1 = last.1.max(end),
            _ => merged.push((start, end)),
        }
    }
    merged
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn holds_from_both_topics_merge_into_intervals() {
        let samples = BTreeMap::from([
            (
                "motion_hold".to_owned(),
                vec![(10, false), (20, true), (30, true), (40, false), (90, true)],
            ),
            ("plant_hold".to_owned(), vec![(35, true), (50, false)]),
        ]);
        assert_eq!(hold_intervals(samples, 100), [(20, 50), (90, 100)]);
    }

    #[test]
    fn pairs_name_their_files_safely() {
        let pair = Pair::CableLimb("cable_8".into(), "1".into(), "left forearm".into());
        assert_eq!(pair.file_stem(), "pair_cable_8-person_1-left_forearm");
        assert_eq!(
            Pair::Cables("cable_1".into(), "cable_2".into()).title(),
            "cable_1 – cable_2"
        );
    }
}
