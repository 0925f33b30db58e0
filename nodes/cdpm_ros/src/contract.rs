//! The tick contract: for each node of the graph, what it reads and writes, and for which tick.
//! This table is the one statement of it; the docs link here, and a test starts each node and
//! compares what it really publishes and subscribes, as an independent DDS peer discovers it,
//! with the table (`nodes/cdpm_nodes/tests/contract.rs`).
//!
//! Tick k is the plant's: it publishes `joint_states(k)` (and `/clock`, in lockstep), and every node's output
//! for tick k is stamped with tick k's time and computed only from inputs stamped k (or k − 1
//! where the table says so), so a lockstep run does not depend on timing.

use crate::names::{self, TopicSpec};

/// Which samples of a topic a node takes, or gives.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Timing {
    /// The sample of tick k, for tick k's outputs: the node waits for it.
    TickK,
    /// The sample of tick k − 1, before tick k is commanded.
    TickKMinus1,
    /// The newest sample, whenever it came.
    Latest,
    /// Every sample, as it comes.
    EverySample,
    /// Sent on change and kept for late joiners (transient-local).
    Latched,
    /// Sent when something happens.
    Event,
}

/// What a node does with an input.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Use {
    /// Its content decides the node's outputs.
    Content,
    /// The node waits for it only to know the peer that sends it is alive (an interlock): no
    /// output comes for a tick without it, but what it says is not read.
    PeerAlive,
    /// Only measured, for the node's diagnostics.
    Diagnostics,
}

/// One input of a node.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Input {
    /// The topic.
    pub topic: TopicSpec,
    /// Which samples.
    pub timing: Timing,
    /// What for.
    pub uses: Use,
}

/// One output of a node.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Output {
    /// The topic.
    pub topic: TopicSpec,
    /// Which samples.
    pub timing: Timing,
}

/// A node's part of the contract.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NodeContract {
    /// Its executable (and default node name).
    pub executable: &'static str,
    /// What it reads, besides what every node reads ([`EVERY_NODE_INPUTS`]).
    pub inputs: &'static [Input],
    /// What it writes, besides what every node writes ([`EVERY_NODE_OUTPUTS`]).
    pub outputs: &'static [Output],
}

const fn input(topic: TopicSpec, timing: Timing, uses: Use) -> Input {
    Input {
        topic,
        timing,
        uses,
    }
}

const fn output(topic: TopicSpec, timing: Timing) -> Output {
    Output { topic, timing }
}

use Timing::{Event, EverySample, Latched, Latest, TickK, TickKMinus1};
use Use::{Content, Diagnostics, PeerAlive};

/// What every node writes: its log lines and its status.
pub const EVERY_NODE_OUTPUTS: &[Output] = &[
    output(names::ROSOUT, EverySample),
    output(names::DIAGNOSTICS, EverySample),
];

/// What a node of the table writes only in a lockstep run: `/clock`, the sim time every node
/// follows there. A realtime run is on the system clock, and nobody publishes `/clock`.
pub const LOCKSTEP_ONLY_OUTPUTS: &[TopicSpec] = &[names::CLOCK];

/// What every node reads: sim time, which its clock follows under `use_sim_time`.
pub const EVERY_NODE_INPUTS: &[Input] = &[input(names::CLOCK, Latest, Content)];

/// The graph's nodes.
pub const CONTRACT: &[NodeContract] = &[
    NodeContract {
        executable: "cdpm_plant",
        inputs: &[
            input(names::WINCH_CMD, TickK, Content),
            input(names::RAIL_CMD, TickK, Content),
            input(names::ESTOP, Latest, Content),
            input(names::POSE_CMD, EverySample, Diagnostics),
        ],
        outputs: &[
            output(names::CLOCK, TickK),
            output(names::JOINT_STATES, TickK),
            output(names::PLANT_HOLD, Latched),
        ],
    },
    // In place of the plant on a real robot, never beside it: its driver writes joint_states.
    NodeContract {
        executable: "cdpm_command_guard",
        inputs: &[
            input(names::JOINT_STATES, TickK, Content),
            input(names::WINCH_CMD, TickK, Content),
            input(names::RAIL_CMD, TickK, Content),
            input(names::ESTOP, Latest, Content),
        ],
        outputs: &[
            output(names::PLANT_HOLD, Latched),
            output(names::HARDWARE_COMMANDS, EverySample),
            output(names::HARDWARE_TRAJECTORY, EverySample),
        ],
    },
    NodeContract {
        executable: "cdpm_trajectory",
        inputs: &[
            // Only its stamp: one pose_cmd per tick.
            input(names::JOINT_STATES, TickK, Content),
            input(names::MOTION_HOLD, TickKMinus1, Content),
            input(names::PLANT_HOLD, Latched, Content),
            input(names::TARGET_POSE, Latest, Content),
        ],
        outputs: &[output(names::POSE_CMD, TickK)],
    },
    NodeContract {
        executable: "cdpm_collision_monitor",
        inputs: &[
            input(names::POSE_CMD, TickK, Content),
            input(names::JOINT_STATES, TickK, Content),
        ],
        outputs: &[output(names::CLEARANCE, TickK)],
    },
    NodeContract {
        executable: "cdpm_reconfiguration",
        inputs: &[
            input(names::POSE_CMD, TickK, Content),
            input(names::JOINT_STATES, TickK, Content),
            input(names::CLEARANCE, TickK, Content),
        ],
        outputs: &[
            output(names::RAIL_CMD, TickK),
            output(names::EVENTS, Event),
            output(names::MOTION_HOLD, TickK),
        ],
    },
    NodeContract {
        executable: "cdpm_kinematics",
        inputs: &[
            input(names::POSE_CMD, TickK, Content),
            input(names::RAIL_CMD, TickK, Content),
            // For the carriage prediction of tick k, and the pose estimate of every state.
            input(names::JOINT_STATES, TickK, Content),
            input(names::JOINT_STATES, EverySample, Content),
            input(names::CLEARANCE, TickK, PeerAlive),
            input(names::TENSIONS, TickK, PeerAlive),
        ],
        outputs: &[
            output(names::WINCH_CMD, TickK),
            output(names::POSE, EverySample),
            output(names::TF, EverySample),
        ],
    },
    NodeContract {
        executable: "cdpm_tension",
        inputs: &[
            input(names::POSE_CMD, TickK, Content),
            input(names::RAIL_CMD, TickK, Content),
            input(names::JOINT_STATES, TickK, Content),
        ],
        outputs: &[output(names::TENSIONS, TickK)],
    },
    NodeContract {
        executable: "cdpm_markers",
        inputs: &[
            input(names::POSE_CMD, TickK, Content),
            input(names::JOINT_STATES, TickK, Content),
            input(names::TENSIONS, TickK, Content),
            input(names::CLEARANCE, TickK, Content),
            input(names::SKELETONS, Latest, Content),
        ],
        outputs: &[output(names::MARKERS, EverySample)],
    },
    NodeContract {
        executable: "cdpm_workspace",
        inputs: &[input(names::JOINT_STATES, Latest, Content)],
        outputs: &[output(names::WORKSPACE, Latched)],
    },
    NodeContract {
        executable: "cdpm_description",
        inputs: &[],
        outputs: &[
            output(names::ROBOT_DESCRIPTION, Latched),
            output(names::PLATFORM_DESCRIPTION, Latched),
            output(names::ROBOT_CONFIG, Latched),
            output(names::TF_STATIC, Latched),
        ],
    },
];

/// The contract of `executable`.
pub fn of(executable: &str) -> Option<&'static NodeContract> {
    CONTRACT.iter().find(|node| node.executable == executable)
}

/// The node that writes `topic` per tick, the only one its readers take it from.
pub fn writer_of(topic: &TopicSpec) -> Option<&'static str> {
    CONTRACT
        .iter()
        .find(|node| {
            node.outputs
                .iter()
                .any(|o| o.topic == *topic && o.timing == TickK)
        })
        .map(|node| node.executable)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::qos::Purpose;

    #[test]
    fn every_per_tick_topic_has_one_writer_and_is_read_for_the_tick_it_is_written_for() {
        for topic in names::TOPICS {
            // The guard stands in for the plant: the two are never in one graph.
            let writers: Vec<&str> = CONTRACT
                .iter()
                .filter(|node| node.outputs.iter().any(|o| o.topic == *topic))
                .map(|node| node.executable)
                .filter(|writer| !(*writer == "cdpm_command_guard" && *topic == names::PLANT_HOLD))
                .collect();
            assert!(writers.len() <= 1, "{} has writers {writers:?}", topic.name);
            for node in CONTRACT {
                for read in node.inputs.iter().filter(|i| i.topic == *topic) {
                    if matches!(read.timing, TickK | TickKMinus1) {
                        assert_eq!(
                            writers.len(),
                            1,
                            "{} reads {} per tick, which no node writes",
                            node.executable,
                            topic.name
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn per_tick_topics_have_their_writers() {
        assert_eq!(writer_of(&names::JOINT_STATES), Some("cdpm_plant"));
        assert_eq!(writer_of(&names::CLEARANCE), Some("cdpm_collision_monitor"));
        assert_eq!(writer_of(&names::WINCH_CMD), Some("cdpm_kinematics"));
        assert_eq!(
            writer_of(&names::TARGET_POSE),
            None,
            "anyone may send targets"
        );
        assert_eq!(writer_of(&names::ESTOP), None, "anyone may stop the robot");
    }

    #[test]
    fn latched_links_are_on_latched_topics() {
        let outputs = CONTRACT
            .iter()
            .flat_map(|n| n.outputs.iter().map(|o| (o.topic, o.timing)));
        let inputs = CONTRACT
            .iter()
            .flat_map(|n| n.inputs.iter().map(|i| (i.topic, i.timing)));
        for (topic, timing) in outputs.chain(inputs) {
            assert_eq!(
                timing == Latched,
                topic.purpose == Purpose::Latched,
                "{}: {timing:?} on a {:?} topic",
                topic.name,
                topic.purpose
            );
        }
    }
}
