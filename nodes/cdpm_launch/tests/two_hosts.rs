//! A graph split across two hosts: the thesis' circular run with the plant, trajectory, monitor
//! and rule on this host and kinematics and tension on another (a network namespace behind a
//! veth pair), discovery range SUBNET. Its summary equals the offline run's, as on one host. That
//! the default range, LOCALHOST, keeps the other host out is `cdpm_ros`'s
//! `localhost_range_processes_nothing_from_another_host` and
//! `localhost_range_sends_nothing_to_another_host`.

mod support;

use std::path::Path;
use std::process::{Child, Command, Output, Stdio};

use cdpm_test_harness::isolation::{FAR_HOST, rerun_isolated};
use serde_json::Value;
use support::offline::{circular_offline, differences};
use support::{edited_launch_file, launcher_for, node_binary};

const DOMAIN: &str = "83";

/// The nodes that run on the far host, each as its launch-file entry would start it.
const FAR_NODES: [&str; 2] = ["cdpm_kinematics", "cdpm_tension"];

/// Started on the far host; killed when dropped.
struct FarNode(Child);

impl Drop for FarNode {
    fn drop(&mut self) {
        self.0.kill().ok();
        self.0.wait().ok();
    }
}

fn start_on_far_host(far_host: &str, executable: &str, range: &str) -> FarNode {
    let mut command = Command::new("nsenter");
    command
        .args(["-t", far_host, "-n"])
        .arg(node_binary(executable))
        .args(["--ros-args", "-r", "__ns:=/cdpm"])
        .args(["-p", "robot_file:=params/robots/thesis_8cable.yaml"])
        .args(["-p", "use_sim_time:=true"]);
    // A managed node the launcher here does not know of: up by itself.
    if cdpm_nodes::MANAGED_NODES.contains(&executable) {
        command.args(["-p", "autostart:=true"]);
    }
    let child = command
        .current_dir(support::repo())
        .env("ROS_DOMAIN_ID", DOMAIN)
        .env("ROS_AUTOMATIC_DISCOVERY_RANGE", range)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap_or_else(|e| panic!("nsenter {executable}: {e}"));
    FarNode(child)
}

#[test]
fn a_graph_split_across_two_hosts_runs_the_thesis_circular_scenario() {
    if rerun_isolated(
        "a_graph_split_across_two_hosts_runs_the_thesis_circular_scenario",
        FAR_HOST,
    ) {
        return;
    }
    let far_host = std::env::var("CDPM_FAR_HOST").expect("set by the setup");
    let dir = tempfile::tempdir().unwrap();
    let file = edited_launch_file(dir.path(), "thesis_circular", |text| {
        let far = text.find("  - executable: cdpm_kinematics").unwrap();
        let scenario = text.find("scenario:").unwrap();
        format!("{}{}", &text[..far], &text[scenario..])
    });
    let text = std::fs::read_to_string(&file).unwrap();
    for node in FAR_NODES {
        assert!(
            !text.contains(node),
            "{node} still in the launch file: {text}"
        );
    }
    // LOCALHOST first, the control: the two halves do not find each other, and the plant,
    // without winch commands, aborts the run.
    let localhost = run_split(&far_host, &file, "LOCALHOST");
    assert!(
        !localhost.status.success(),
        "a split graph ran under LOCALHOST"
    );
    let stderr = String::from_utf8_lossy(&localhost.stderr);
    assert!(
        stderr.contains("lockstep: no winch_cmd for tick 0"),
        "LOCALHOST failed otherwise: {stderr}"
    );

    let subnet = run_split(&far_host, &file, "SUBNET");
    assert!(
        subnet.status.success(),
        "cdpm_launch failed under SUBNET: {}\n{}",
        subnet.status,
        String::from_utf8_lossy(&subnet.stderr)
    );
    let summary = std::fs::read_to_string(dir.path().join("thesis_circular/summary.json")).unwrap();
    let summary: Value = serde_json::from_str(&summary).unwrap();
    let mut found = Vec::new();
    differences(&circular_offline(), &summary, "", 1e-9, &mut found);
    assert!(found.is_empty(), "{}", found.join("\n"));
    assert_eq!(summary["ticks"], 200);
}

/// The launch file's nodes here and `FAR_NODES` on the far host, all with discovery `range`.
fn run_split(far_host: &str, file: &Path, range: &str) -> Output {
    let _far_nodes: Vec<FarNode> = FAR_NODES
        .iter()
        .map(|node| start_on_far_host(far_host, node, range))
        .collect();
    launcher_for(file, file.parent().unwrap(), DOMAIN)
        .env("ROS_AUTOMATIC_DISCOVERY_RANGE", range)
        .output()
        .unwrap()
}
