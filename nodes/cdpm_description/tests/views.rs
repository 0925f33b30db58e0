//! The shipped views, `launch_scripts/cdpm.rviz` (RViz2) and `launch_scripts/cdpm.foxglove.json`
//! (Foxglove), name only topics the graph has (in the namespace `/cdpm`) and frames the robot
//! has, show the robot, the platform and the markers, and ask a latched topic's QoS only of a
//! topic published transient-local.

use std::collections::BTreeSet;

use cdpm_core::Robot;
use cdpm_ros::frames;
use cdpm_ros::names::TOPICS;
use cdpm_ros::qos::Purpose;
use serde_json::Value;

fn repo() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Every topic of the graph, as a node in `/cdpm` resolves it.
fn graph_topic(name: &str) -> Option<&'static cdpm_ros::names::TopicSpec> {
    TOPICS.iter().find(|spec| {
        let resolved = if spec.name.starts_with('/') {
            spec.name.to_owned()
        } else {
            format!("/cdpm/{}", spec.name)
        };
        resolved == name
    })
}

/// Every frame the thesis robot's graph has.
fn graph_frames() -> BTreeSet<String> {
    let robot = Robot::load(repo().join("params/robots/thesis_8cable.yaml")).unwrap();
    let mut names = BTreeSet::from([robot.frame_id.clone(), frames::PLATFORM.to_owned()]);
    names.extend((0..robot.rails.len()).map(frames::rail));
    names.extend(robot.cables.iter().map(|c| frames::carriage(&c.name)));
    names.extend((0..robot.cable_count()).map(frames::anchor));
    names
}

/// Every string value in `value` under a key `key` says, with the key's parent.
fn strings<'a>(value: &'a Value, parent: &str, out: &mut Vec<(String, String, &'a str)>) {
    match value {
        Value::Object(map) => {
            for (key, inner) in map {
                if let Value::String(text) = inner {
                    out.push((parent.to_owned(), key.clone(), text.as_str()));
                }
                strings(inner, key, out);
            }
        }
        Value::Array(items) => items.iter().for_each(|v| strings(v, parent, out)),
        _ => {}
    }
}

#[test]
fn the_rviz_config_names_only_what_the_graph_has() {
    let text = std::fs::read_to_string(repo().join("launch_scripts/cdpm.rviz")).unwrap();
    let config: Value = serde_norway::from_str(&text).unwrap();
    let mut found = Vec::new();
    strings(&config, "", &mut found);
    let topics: Vec<&str> = found
        .iter()
        .filter(|(parent, key, _)| parent.ends_with("Topic") && key == "Value")
        .map(|(_, _, topic)| *topic)
        .collect();
    let shown: BTreeSet<&str> = topics.iter().copied().collect();
    assert_eq!(
        shown,
        BTreeSet::from([
            "/cdpm/robot_description",
            "/cdpm/platform_description",
            "/cdpm/markers",
            "/cdpm/workspace"
        ])
    );
    for topic in &topics {
        let spec = graph_topic(topic).unwrap_or_else(|| panic!("{topic}: not in the graph"));
        // The display's durability must match what the publisher offers.
        let displays = config["Visualization Manager"]["Displays"]
            .as_array()
            .unwrap();
        for display in displays {
            for qos in display.as_object().unwrap().values() {
                if qos["Value"] == *topic {
                    let latched = qos["Durability Policy"] == "Transient Local";
                    assert_eq!(latched, spec.purpose == Purpose::Latched, "{topic}");
                }
            }
        }
    }
    let frames = graph_frames();
    for (_, key, frame) in &found {
        if key.ends_with("Frame") && *frame != "<Fixed Frame>" {
            assert!(
                frames.contains(*frame),
                "{key}: {frame} is not a frame of the graph"
            );
        }
    }
    assert_eq!(
        config["Visualization Manager"]["Global Options"]["Fixed Frame"],
        "world"
    );
}

#[test]
fn the_foxglove_layout_names_only_what_the_graph_has() {
    let text = std::fs::read_to_string(repo().join("launch_scripts/cdpm.foxglove.json")).unwrap();
    let layout: Value = serde_json::from_str(&text).unwrap();
    let mut found = Vec::new();
    strings(&layout, "", &mut found);
    let scene = &layout["configById"]["3D!cdpm"];
    let mut topics: Vec<String> = scene["topics"]
        .as_object()
        .unwrap()
        .keys()
        .cloned()
        .collect();
    for (parent, key, text) in &found {
        match key.as_str() {
            "topic" => topics.push((*text).to_owned()),
            // A message path: the topic, then the field.
            "value" if parent == "paths" => {
                topics.push(text.split('.').next().unwrap().to_owned());
            }
            _ => {}
        }
    }
    for topic in &topics {
        assert!(graph_topic(topic).is_some(), "{topic}: not in the graph");
    }
    for expected in [
        "/cdpm/markers",
        "/cdpm/workspace",
        "/cdpm/robot_description",
        "/cdpm/platform_description",
    ] {
        assert!(topics.iter().any(|t| t == expected), "{expected} not shown");
    }
    let frames = graph_frames();
    for (_, key, frame) in &found {
        if matches!(key.as_str(), "followTf" | "frameId") {
            assert!(
                frames.contains(*frame),
                "{key}: {frame} is not a frame of the graph"
            );
        }
    }
}
