//! A run folder as a rosbag2 bag, read by an independent reader (rosbags' `AnyReader`).

use std::path::Path;

use serde_json::Value;

/// A rosbag2 QoS profile as `metadata.yaml` and the MCAP's `offered_qos_profiles` give it.
fn qos(history: &str, depth: u64, reliability: &str, durability: &str) -> Value {
    let infinite = serde_json::json!({"sec": 9_223_372_036_u64, "nsec": 854_775_807});
    serde_json::json!([{
        "history": history, "depth": depth, "reliability": reliability,
        "durability": durability, "deadline": infinite, "lifespan": infinite,
        "liveliness": "automatic", "liveliness_lease_duration": infinite,
        "avoid_ros_namespace_conventions": false,
    }])
}

/// The run folder opened as a rosbag2 bag by rosbags' `AnyReader`: every topic the MCAP readers
/// count, with the same count in the metadata and read back, and each topic's offered QoS as
/// the graph's nodes publish it (so `ros2 bag play` replays the latched ones transient-local).
pub fn check_bag(dir: &Path, mcap: &Value) {
    let bag = super::read_bag(dir);
    let counts = mcap["counts"].as_object().unwrap();
    let topics = bag["topics"].as_object().unwrap();
    assert_eq!(
        topics.keys().collect::<Vec<_>>(),
        counts.keys().collect::<Vec<_>>(),
        "the bag's topics are the MCAP's"
    );
    for (topic, count) in counts {
        assert_eq!(&topics[topic]["count"], count, "{topic} in metadata.yaml");
        assert_eq!(
            &topics[topic]["read"], count,
            "{topic} read through the bag"
        );
        // Every topic with the one profile its publishers offer, whole.
        let profiles = topics[topic]["qos"].as_array().unwrap();
        assert_eq!(profiles.len(), 1, "{topic}: {profiles:?}");
        let keys: Vec<&String> = profiles[0].as_object().unwrap().keys().collect();
        let expected = qos("keep_last", 1, "reliable", "volatile");
        let expected: Vec<&String> = expected[0].as_object().unwrap().keys().collect();
        assert_eq!(keys, expected, "{topic}");
    }
    let total: u64 = counts.values().map(|c| c.as_u64().unwrap()).sum();
    assert_eq!(bag["message_count"], total);
    let per_tick = qos("keep_last", 1000, "reliable", "transient_local");
    let latched = qos("keep_last", 1, "reliable", "transient_local");
    for (topic, expected) in [
        ("/cdpm/joint_states", &per_tick),
        ("/tf", &per_tick),
        ("/cdpm/plant_hold", &latched),
        ("/clock", &qos("keep_last", 5, "reliable", "volatile")),
        ("/rosout", &per_tick),
        // Where the run has a description: latched, so a replay reaches late readers.
        ("/tf_static", &latched),
        ("/cdpm/robot_description", &latched),
        ("/cdpm/platform_description", &latched),
        ("/cdpm/robot_config", &latched),
    ] {
        if let Some(found) = topics.get(topic) {
            assert_eq!(&found["qos"], expected, "{topic}");
        }
    }
}
