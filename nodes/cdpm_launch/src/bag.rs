//! The run folder as a rosbag2 bag, format version 9 (ROS 2 Jazzy): `metadata.yaml` beside the
//! MCAP file, and on each channel the `offered_qos_profiles` as rosbag2 writes them, so that
//! `ros2 bag info` reads the folder and `ros2 bag play` replays each topic at the QoS it was
//! offered (the latched `/tf_static` and `robot_description` transient-local, for late readers).
//!
//! The profile of a topic is the one the graph's nodes publish it with (its purpose's, or the
//! purpose a node publishes it as); `qos_overrides` given to a publishing node are not seen here.
//! A killed launcher leaves no `metadata.yaml`: `ros2 bag reindex` makes one from the MCAP.

use std::path::Path;

use ros2_client::QosProfile;
use ros2_client::qos::{Durability, History, Liveliness, Reliability};
use serde::Serialize;

/// The rosbag2 metadata format version of ROS 2 Jazzy.
pub const VERSION: u32 = 9;

/// A duration as rosbag2 writes one.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
struct Time {
    sec: u64,
    nsec: u32,
}

/// rmw's infinite duration, as rosbag2 writes it.
const INFINITE: Time = Time {
    sec: 9_223_372_036,
    nsec: 854_775_807,
};

fn time(duration: Option<std::time::Duration>) -> Time {
    duration.map_or(INFINITE, |d| Time {
        sec: d.as_secs(),
        nsec: d.subsec_nanos(),
    })
}

/// One offered QoS profile, field for field as rosbag2 9 writes it.
#[derive(Debug, PartialEq, Serialize)]
struct OfferedQos {
    history: &'static str,
    depth: usize,
    reliability: &'static str,
    durability: &'static str,
    deadline: Time,
    lifespan: Time,
    liveliness: &'static str,
    liveliness_lease_duration: Time,
    avoid_ros_namespace_conventions: bool,
}

impl From<&QosProfile> for OfferedQos {
    fn from(qos: &QosProfile) -> Self {
        let (history, depth) = match qos.history {
            History::KeepLast { depth } => ("keep_last", depth),
            History::KeepAll => ("keep_all", 0),
        };
        Self {
            history,
            depth,
            reliability: match qos.reliability {
                Reliability::Reliable { .. } => "reliable",
                Reliability::BestEffort => "best_effort",
            },
            durability: match qos.durability {
                Durability::Volatile => "volatile",
                Durability::TransientLocal => "transient_local",
            },
            deadline: time(qos.deadline),
            lifespan: time(qos.lifespan),
            liveliness: match qos.liveliness {
                Liveliness::Automatic => "automatic",
                Liveliness::ManualByTopic => "manual_by_topic",
            },
            liveliness_lease_duration: time(qos.liveliness_lease),
            avoid_ros_namespace_conventions: false,
        }
    }
}

/// The `offered_qos_profiles` of an MCAP channel: the YAML text of a list of profiles.
pub fn offered_qos_profiles(qos: &QosProfile) -> Result<String, String> {
    serde_norway::to_string(&[OfferedQos::from(qos)]).map_err(|e| e.to_string())
}

/// One recorded topic, as the bag's metadata lists it.
#[derive(Clone, Debug)]
pub struct RecordedTopic {
    /// Resolved name.
    pub name: String,
    /// `package/msg/Type`.
    pub interface: String,
    /// What its publishers offer.
    pub qos: QosProfile,
    /// Messages recorded.
    pub count: u64,
}

/// What the metadata says of the bag.
#[derive(Debug)]
pub struct BagSummary<'a> {
    /// The MCAP file's name, in the same folder.
    pub file_name: &'a str,
    /// Every topic, in channel order.
    pub topics: &'a [RecordedTopic],
    /// The first and last message's log time (ns since the epoch), if any was recorded.
    pub span_ns: Option<(u64, u64)>,
}

#[derive(Serialize)]
struct Nanoseconds {
    nanoseconds: u64,
}

#[derive(Serialize)]
struct SinceEpoch {
    nanoseconds_since_epoch: u64,
}

#[derive(Serialize)]
struct TopicMetadata<'a> {
    name: &'a str,
    #[serde(rename = "type")]
    interface: &'a str,
    serialization_format: &'static str,
    offered_qos_profiles: Vec<OfferedQos>,
    type_description_hash: &'static str,
}

#[derive(Serialize)]
struct TopicWithCount<'a> {
    topic_metadata: TopicMetadata<'a>,
    message_count: u64,
}

#[derive(Serialize)]
struct FileInformation<'a> {
    path: &'a str,
    starting_time: SinceEpoch,
    duration: Nanoseconds,
    message_count: u64,
}

#[derive(Serialize)]
struct BagfileInformation<'a> {
    version: u32,
    storage_identifier: &'static str,
    duration: Nanoseconds,
    starting_time: SinceEpoch,
    message_count: u64,
    topics_with_message_count: Vec<TopicWithCount<'a>>,
    compression_format: &'static str,
    compression_mode: &'static str,
    relative_file_paths: [&'a str; 1],
    files: [FileInformation<'a>; 1],
    custom_data: std::collections::BTreeMap<String, String>,
    ros_distro: &'static str,
}

#[derive(Serialize)]
struct Metadata<'a> {
    rosbag2_bagfile_information: BagfileInformation<'a>,
}

/// The text of `metadata.yaml` for `bag`.
pub fn metadata_yaml(bag: &BagSummary) -> Result<String, String> {
    let (start, end) = bag.span_ns.unwrap_or((0, 0));
    let duration = end.saturating_sub(start);
    let message_count = bag.topics.iter().map(|t| t.count).sum();
    let metadata = Metadata {
        rosbag2_bagfile_information: BagfileInformation {
            version: VERSION,
            storage_identifier: "mcap",
            duration: Nanoseconds {
                nanoseconds: duration,
            },
            starting_time: SinceEpoch {
                nanoseconds_since_epoch: start,
            },
            message_count,
            topics_with_message_count: bag
                .topics
                .iter()
                .map(|t| TopicWithCount {
                    topic_metadata: TopicMetadata {
                        name: &t.name,
                        interface: &t.interface,
                        serialization_format: "cdr",
                        offered_qos_profiles: vec![OfferedQos::from(&t.qos)],
                        // RIHS01 hashes of the types are not computed here; rosbag2 writes an
                        // empty one for a type it has no description of.
                        type_description_hash: "",
                    },
                    message_count: t.count,
                })
                .collect(),
            compression_format: "",
            compression_mode: "",
            relative_file_paths: [bag.file_name],
            files: [FileInformation {
                path: bag.file_name,
                starting_time: SinceEpoch {
                    nanoseconds_since_epoch: start,
                },
                duration: Nanoseconds {
                    nanoseconds: duration,
                },
                message_count,
            }],
            custom_data: std::collections::BTreeMap::new(),
            ros_distro: "jazzy",
        },
    };
    serde_norway::to_string(&metadata).map_err(|e| e.to_string())
}

/// Writes `metadata.yaml` for `bag` into `dir`.
pub fn write_metadata(dir: &Path, bag: &BagSummary) -> Result<(), String> {
    let path = dir.join("metadata.yaml");
    std::fs::write(&path, metadata_yaml(bag)?).map_err(|e| format!("{}: {e}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use cdpm_ros::qos::Purpose;

    #[test]
    fn a_profile_reads_back_as_rosbag2_writes_it() {
        let text = offered_qos_profiles(&Purpose::Latched.publisher()).unwrap();
        let read: serde_norway::Value = serde_norway::from_str(&text).unwrap();
        let profile = &read[0];
        assert_eq!(profile["history"], "keep_last");
        assert_eq!(profile["depth"], 1);
        assert_eq!(profile["reliability"], "reliable");
        assert_eq!(profile["durability"], "transient_local");
        assert_eq!(profile["deadline"]["sec"], 9_223_372_036_u64);
        assert_eq!(profile["deadline"]["nsec"], 854_775_807);
        assert_eq!(profile["liveliness"], "automatic");
        let best_effort = QosProfile::subscription_default()
            .history(History::KeepAll)
            .deadline(Some(std::time::Duration::from_millis(1500)));
        let text = offered_qos_profiles(&best_effort).unwrap();
        let read: serde_norway::Value = serde_norway::from_str(&text).unwrap();
        assert_eq!(read[0]["history"], "keep_all");
        assert_eq!(read[0]["depth"], 0);
        assert_eq!(read[0]["reliability"], "best_effort");
        assert_eq!(read[0]["deadline"]["sec"], 1);
        assert_eq!(read[0]["deadline"]["nsec"], 500_000_000);
    }

    #[test]
    fn the_metadata_totals_the_topics_over_the_span() {
        let topic = |name: &str, count| RecordedTopic {
            name: name.into(),
            interface: "std_msgs/msg/Bool".into(),
            qos: Purpose::Command.publisher(),
            count,
        };
        let topics = [topic("/a", 3), topic("/b", 4)];
        let text = metadata_yaml(&BagSummary {
            file_name: "run.mcap",
            topics: &topics,
            span_ns: Some((1_000, 4_500)),
        })
        .unwrap();
        let read: serde_norway::Value = serde_norway::from_str(&text).unwrap();
        let info = &read["rosbag2_bagfile_information"];
        assert_eq!(info["version"], 9);
        assert_eq!(info["storage_identifier"], "mcap");
        assert_eq!(info["message_count"], 7);
        assert_eq!(info["duration"]["nanoseconds"], 3_500);
        assert_eq!(info["starting_time"]["nanoseconds_since_epoch"], 1_000);
        assert_eq!(info["relative_file_paths"][0], "run.mcap");
        assert_eq!(info["files"][0]["message_count"], 7);
        let b = &info["topics_with_message_count"][1];
        assert_eq!(b["message_count"], 4);
        assert_eq!(b["topic_metadata"]["name"], "/b");
        assert_eq!(b["topic_metadata"]["type"], "std_msgs/msg/Bool");
        assert_eq!(
            b["topic_metadata"]["offered_qos_profiles"][0]["durability"],
            "volatile"
        );
    }
}
