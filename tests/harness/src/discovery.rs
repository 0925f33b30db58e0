//! What a DDS participant publishes and subscribes to, as an independent peer sees it: Cyclone
//! DDS's built-in discovery topics, read by `tests/interop/discovered.py`.

use std::collections::BTreeMap;

use crate::python;

/// DDS topic names (`rt/cdpm/pose_cmd` for the ROS topic `/cdpm/pose_cmd`) and durability
/// kinds (`TransientLocal`, `Volatile`) of what the other participants on a domain offer.
#[derive(Debug, Clone, PartialEq)]
pub struct Endpoints {
    /// Their writers' topics.
    pub publications: BTreeMap<String, String>,
    /// Their readers' topics.
    pub subscriptions: BTreeMap<String, String>,
}

/// The DDS topic of ROS topic `name` (fully qualified).
pub fn dds_topic(name: &str) -> String {
    format!("rt{name}")
}

/// What the participants on `domain` offer, read once every expected topic has been seen and
/// no new one has come for two seconds; panics with what was seen if the expected ones do not
/// all come within a minute.
pub fn discovered(domain: u16, publications: &[String], subscriptions: &[String]) -> Endpoints {
    let script = format!("{}/../interop/discovered.py", env!("CARGO_MANIFEST_DIR"));
    let mut command = python::command();
    command.arg(script).args(["--domain", &domain.to_string()]);
    for topic in publications {
        command.args(["--expect-pub", topic]);
    }
    for topic in subscriptions {
        command.args(["--expect-sub", topic]);
    }
    let output = command
        .output()
        .unwrap_or_else(|e| panic!("{} ({e})", python::hint()));
    assert!(
        output.status.success(),
        "discovered.py failed: {}\n{}",
        String::from_utf8_lossy(&output.stderr),
        python::hint()
    );
    let found: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    let topics = |kind: &str| -> BTreeMap<String, String> {
        found[kind]
            .as_object()
            .unwrap()
            .iter()
            .map(|(topic, durability)| (topic.clone(), durability.as_str().unwrap().to_owned()))
            .collect()
    };
    let endpoints = Endpoints {
        publications: topics("publications"),
        subscriptions: topics("subscriptions"),
    };
    assert_eq!(
        found["timed_out"], false,
        "not every expected topic was discovered: expected publications {publications:?} and \
         subscriptions {subscriptions:?}, found {endpoints:#?}"
    );
    endpoints
}
