//! Each node publishes and subscribes to what the tick contract (`cdpm_ros::contract`) says it
//! does, no more and no less, as an independent DDS peer (Cyclone DDS) discovers it: the node
//! runs alone in a private network namespace and the peer reads the built-in discovery topics.

use std::collections::BTreeSet;
use std::path::Path;
use std::process::{Child, Command, Stdio};

use cdpm_ros::contract::{self, EVERY_NODE_INPUTS, EVERY_NODE_OUTPUTS};
use cdpm_ros::qos::Purpose;
use cdpm_test_harness::discovery::{dds_topic, discovered};
use cdpm_test_harness::isolation::rerun_isolated;

const NAMESPACE: &str = "/cdpm";

fn repo() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

/// The DDS topic of one of the table's topic names, in the launch files' namespace.
fn topic(name: &str) -> String {
    if name.starts_with('/') {
        dds_topic(name)
    } else {
        dds_topic(&format!("{NAMESPACE}/{name}"))
    }
}

/// How a node is run for its check.
#[derive(Clone, Copy, PartialEq)]
enum Run {
    Lockstep,
    Realtime,
}

/// `executable` started alone on `domain`, with what it needs to run and wait for its inputs,
/// and the `extra` parameters.
fn start(executable: &str, binary: &str, domain: u16, run: Run, extra: &[&str]) -> Child {
    let robot = repo().join("params/robots/thesis_8cable.yaml");
    let parameters = match executable {
        "cdpm_plant" if run == Run::Realtime => vec![
            format!("robot_file:={}", robot.display()),
            "mode:=realtime".to_owned(),
            "ticks:=0".to_owned(),
        ],
        // The plant would abort a lockstep run whose commands do not come.
        "cdpm_plant" => vec![
            format!("robot_file:={}", robot.display()),
            "lockstep_timeout_s:=3600".to_owned(),
        ],
        // With no trajectory file it follows an operator's target_pose.
        "cdpm_trajectory" => vec![],
        "cdpm_description" => vec![format!("robot_file:={}", robot.display())],
        _ => vec![format!("robot_file:={}", robot.display())],
    };
    let mut command = Command::new(binary);
    command.args(["--ros-args", "-r", &format!("__ns:={NAMESPACE}")]);
    for parameter in parameters
        .iter()
        .map(String::as_str)
        .chain(extra.iter().copied())
    {
        command.args(["-p", parameter]);
    }
    command
        .env("ROS_DOMAIN_ID", domain.to_string())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap_or_else(|e| panic!("{binary}: {e}"))
}

/// Runs `executable` and compares what it offers with its row of the table.
fn check(executable: &str, binary: &str, domain: u16, run: Run) {
    check_with(executable, binary, domain, run, &[], &[]);
}

/// [`check`], with the `extra` parameters, which leave out the outputs named `left_out`.
fn check_with(
    executable: &str,
    binary: &str,
    domain: u16,
    run: Run,
    extra: &[&str],
    left_out: &[&str],
) {
    let row =
        contract::of(executable).unwrap_or_else(|| panic!("{executable} is not in the table"));
    let mut node = start(executable, binary, domain, run, extra);
    let outputs = row
        .outputs
        .iter()
        .chain(EVERY_NODE_OUTPUTS)
        .filter(|o| run == Run::Lockstep || !contract::LOCKSTEP_ONLY_OUTPUTS.contains(&o.topic))
        .filter(|o| !left_out.contains(&o.topic.name));
    let mut publications: BTreeSet<String> = outputs.clone().map(|o| topic(o.topic.name)).collect();
    // A managed node says its every lifecycle step.
    if cdpm_nodes::MANAGED_NODES.contains(&executable) {
        publications.insert(topic(&format!("{executable}/transition_event")));
    }
    let inputs = row.inputs.iter().chain(EVERY_NODE_INPUTS);
    let subscriptions: BTreeSet<String> = inputs.map(|i| topic(i.topic.name)).collect();
    let found = discovered(
        domain,
        &publications.iter().cloned().collect::<Vec<_>>(),
        &subscriptions.iter().cloned().collect::<Vec<_>>(),
    );
    node.kill().ok();
    node.wait().ok();
    // The graph's topics: not the parameter services and events every ROS node has.
    let graph = |topics: &std::collections::BTreeMap<String, String>| -> BTreeSet<String> {
        topics
            .keys()
            .filter(|t| t.starts_with("rt/") && t.as_str() != "rt/parameter_events")
            .cloned()
            .collect()
    };
    let (published, subscribed) = (graph(&found.publications), graph(&found.subscriptions));
    assert_eq!(
        published,
        publications,
        "{executable} publishes {:?} beyond the contract and lacks {:?}",
        published.difference(&publications).collect::<Vec<_>>(),
        publications.difference(&published).collect::<Vec<_>>()
    );
    assert_eq!(
        subscribed,
        subscriptions,
        "{executable} subscribes to {:?} beyond the contract and lacks {:?}",
        subscribed.difference(&subscriptions).collect::<Vec<_>>(),
        subscriptions.difference(&subscribed).collect::<Vec<_>>()
    );
    for output in outputs.filter(|o| o.topic.purpose == Purpose::Latched) {
        assert_eq!(
            found.publications[&topic(output.topic.name)],
            "TransientLocal",
            "{executable}'s latched {} is not kept for late joiners",
            output.topic.name
        );
    }
}

macro_rules! contract_tests {
    ($($test:ident: $executable:literal at $binary:expr, on $domain:literal),* $(,)?) => {
        $(
            #[test]
            fn $test() {
                if rerun_isolated(stringify!($test), "") {
                    return;
                }
                check($executable, &$binary, $domain, Run::Lockstep);
            }
        )*

        /// Every node of the table has its test above.
        #[test]
        fn every_node_of_the_table_is_checked() {
            // The guard is checked below, once with each hardware interface.
            let checked = [$($executable),*, "cdpm_command_guard"];
            for row in contract::CONTRACT {
                assert!(checked.contains(&row.executable), "{} has no contract test", row.executable);
            }
        }
    };
}

/// `cdpm_description`'s binary is another crate's: the one beside this crate's, built by
/// `cargo test --workspace`.
fn description_binary() -> String {
    let plant = env!("CARGO_BIN_EXE_cdpm_plant");
    cdpm_test_harness::binaries::assert_fresh_beside(
        plant,
        &["cdpm_description"],
        "cargo test --workspace --no-run",
    );
    Path::new(plant)
        .with_file_name("cdpm_description")
        .display()
        .to_string()
}

contract_tests! {
    the_plant_offers_what_the_contract_says:
        "cdpm_plant" at env!("CARGO_BIN_EXE_cdpm_plant"), on 40,
    the_trajectory_offers_what_the_contract_says:
        "cdpm_trajectory" at env!("CARGO_BIN_EXE_cdpm_trajectory"), on 41,
    the_collision_monitor_offers_what_the_contract_says:
        "cdpm_collision_monitor" at env!("CARGO_BIN_EXE_cdpm_collision_monitor"), on 42,
    the_reconfiguration_offers_what_the_contract_says:
        "cdpm_reconfiguration" at env!("CARGO_BIN_EXE_cdpm_reconfiguration"), on 43,
    the_kinematics_offers_what_the_contract_says:
        "cdpm_kinematics" at env!("CARGO_BIN_EXE_cdpm_kinematics"), on 44,
    the_tension_offers_what_the_contract_says:
        "cdpm_tension" at env!("CARGO_BIN_EXE_cdpm_tension"), on 45,
    the_description_offers_what_the_contract_says:
        "cdpm_description" at description_binary(), on 46,
    the_markers_offer_what_the_contract_says:
        "cdpm_markers" at env!("CARGO_BIN_EXE_cdpm_markers"), on 47,
    the_workspace_offers_what_the_contract_says:
        "cdpm_workspace" at env!("CARGO_BIN_EXE_cdpm_workspace"), on 49,
}

/// The command guard publishes the set-points on the topic of the interface asked for, and
/// only there.
#[test]
fn the_command_guard_offers_what_the_contract_says_for_each_interface() {
    if rerun_isolated(
        "the_command_guard_offers_what_the_contract_says_for_each_interface",
        "",
    ) {
        return;
    }
    let binary = env!("CARGO_BIN_EXE_cdpm_command_guard");
    for (domain, interface, left_out) in [
        (52, "forward_command", "hardware_trajectory"),
        (53, "joint_trajectory", "hardware_commands"),
    ] {
        let parameter = format!("hardware_interface:={interface}");
        check_with(
            "cdpm_command_guard",
            binary,
            domain,
            Run::Realtime,
            &[&parameter],
            &[left_out],
        );
    }
}

/// The workspace node makes its maps on a thread of its own at nice 19, the lowest priority,
/// so that the realtime graph beside it keeps its ticks (as `/proc` shows the thread).
#[test]
fn the_workspace_maps_at_the_lowest_priority() {
    if rerun_isolated("the_workspace_maps_at_the_lowest_priority", "") {
        return;
    }
    let binary = env!("CARGO_BIN_EXE_cdpm_workspace");
    let mut node = start("cdpm_workspace", binary, 50, Run::Lockstep, &[]);
    let tasks = format!("/proc/{}/task", node.id());
    let limit = std::time::Instant::now() + std::time::Duration::from_secs(20);
    let nice = loop {
        let map_thread = std::fs::read_dir(&tasks).unwrap().flatten().find(|task| {
            let comm = std::fs::read_to_string(task.path().join("comm")).unwrap_or_default();
            comm.trim() == cdpm_nodes::workspace::MAP_THREAD
        });
        if let Some(task) = map_thread {
            let stat = std::fs::read_to_string(task.path().join("stat")).unwrap();
            // Fields after the command's closing parenthesis: state is field 3, nice field 19.
            let fields: Vec<&str> = stat
                .rsplit_once(')')
                .unwrap()
                .1
                .split_whitespace()
                .collect();
            break fields[19 - 3].parse::<i32>().unwrap();
        }
        assert!(
            std::time::Instant::now() < limit,
            "no {} thread",
            cdpm_nodes::workspace::MAP_THREAD
        );
        std::thread::sleep(std::time::Duration::from_millis(50));
    };
    node.kill().ok();
    node.wait().ok();
    assert_eq!(nice, cdpm_nodes::workspace::MAP_NICE);
    assert_eq!(nice, 19);
}

/// A realtime run is on the system clock: the plant publishes no `/clock`, the rest as in
/// lockstep.
#[test]
fn the_realtime_plant_offers_the_same_but_no_clock() {
    if rerun_isolated("the_realtime_plant_offers_the_same_but_no_clock", "") {
        return;
    }
    check(
        "cdpm_plant",
        env!("CARGO_BIN_EXE_cdpm_plant"),
        47,
        Run::Realtime,
    );
}

/// A `qos_overrides` parameter changes what the node offers on the wire, as an independent peer
/// discovers it: the plant's `joint_states` made volatile, its other per-tick topic unchanged.
#[test]
fn a_qos_override_changes_what_the_peer_discovers() {
    if rerun_isolated("a_qos_override_changes_what_the_peer_discovers", "") {
        return;
    }
    let mut node = start(
        "cdpm_plant",
        env!("CARGO_BIN_EXE_cdpm_plant"),
        51,
        Run::Lockstep,
        &["qos_overrides./cdpm/joint_states.publisher.durability:=volatile"],
    );
    let (joint_states, plant_hold) = (topic("joint_states"), topic("plant_hold"));
    let found = discovered(51, &[joint_states.clone(), plant_hold.clone()], &[]);
    node.kill().ok();
    node.wait().ok();
    assert_eq!(found.publications[&joint_states], "Volatile");
    assert_eq!(found.publications[&plant_hold], "TransientLocal");
}
