//! `cdpm_launch launch_scripts/thesis_circular.yaml` over DDS, as processes and composed: the
//! summary computed from the recorded messages equals `cdpm simulate` on the same inputs (ticks,
//! events and carriage heights exactly, floats within 1e-9), twice in a row each; and the MCAP
//! file decodes with the independent Python readers (`tests/interop/read_mcap.py`): one
//! joint_states per tick, 16 joints each.

use std::path::Path;
use std::process::Command;

use cdpm_core::Robot;
use cdpm_core::reconfig::ThesisRuleConfig;
use cdpm_core::simulate::simulate;
use cdpm_core::trajectory::Trajectory;
use cdpm_ros::isolation::rerun_isolated;
use serde_json::Value;

const LAUNCHER: &str = env!("CARGO_BIN_EXE_cdpm_launch");

fn repo() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

/// The offline reference: `cdpm simulate` of the circular run at 0.132 m.
fn offline() -> Value {
    let robot = Robot::load(repo().join("params/robots/thesis_8cable.yaml")).unwrap();
    let trajectory = Trajectory::load(repo().join("params/trajectories/circular.csv")).unwrap();
    let run = simulate(
        &robot,
        &trajectory,
        ThesisRuleConfig::new(0.132),
        &robot.home_heights(),
    );
    serde_json::to_value(&run.summary).unwrap()
}

/// Differences between two summaries: integers, strings and list lengths exactly, floats within
/// `tolerance`.
fn differences(a: &Value, b: &Value, path: &str, tolerance: f64, out: &mut Vec<String>) {
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            for key in x.keys().chain(y.keys().filter(|k| !x.contains_key(*k))) {
                match (x.get(key), y.get(key)) {
                    (Some(p), Some(q)) => {
                        differences(p, q, &format!("{path}.{key}"), tolerance, out)
                    }
                    _ => out.push(format!("{path}.{key}: only on one side")),
                }
            }
        }
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => {
            for (i, (p, q)) in x.iter().zip(y).enumerate() {
                differences(p, q, &format!("{path}[{i}]"), tolerance, out);
            }
        }
        (Value::Number(p), Value::Number(q)) if p.is_f64() || q.is_f64() => {
            let (p, q) = (p.as_f64().unwrap(), q.as_f64().unwrap());
            if (p - q).abs() > tolerance {
                out.push(format!("{path}: {p} vs {q}"));
            }
        }
        _ if a == b => {}
        _ => out.push(format!("{path}: {a} vs {b}")),
    }
}

fn run_launch(extra: &[&str], runs: &Path, domain: &str) -> Value {
    let output = Command::new(LAUNCHER)
        .current_dir(repo())
        .arg("launch_scripts/thesis_circular.yaml")
        .args(extra)
        .arg("--runs")
        .arg(runs)
        .env("ROS_DOMAIN_ID", domain)
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "cdpm_launch {extra:?} failed: {}\n{}",
        output.status,
        String::from_utf8_lossy(&output.stderr)
    );
    let text = std::fs::read_to_string(runs.join("thesis_circular/summary.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

/// What the independent MCAP readers find in `path`.
fn read_mcap(path: &Path) -> Value {
    let output = Command::new("python3")
        .arg(repo().join("tests/interop/read_mcap.py"))
        .arg(path)
        .output()
        .expect("python3 with mcap and mcap-ros2-support: pip install -r tests/interop/requirements.txt");
    assert!(
        output.status.success(),
        "read_mcap.py failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    serde_json::from_slice(&output.stdout).unwrap()
}

fn check_mcap(path: &Path) {
    let found = read_mcap(path);
    assert_eq!(found["profile"], "ros2");
    assert_eq!(found["counts"]["/cdpm/joint_states"], 200);
    let ticks: Vec<i64> = (0..200).map(|k| k * 100_000_000).collect();
    assert_eq!(
        found["joint_state_stamps"],
        serde_json::json!(ticks),
        "one joint_states per tick, in order"
    );
    assert!(
        found["joints"].as_array().unwrap().iter().all(|n| n == 16),
        "16 joints each"
    );
    for topic in [
        "/cdpm/pose_cmd",
        "/cdpm/rail_cmd",
        "/cdpm/winch_cmd",
        "/cdpm/tensions",
        "/cdpm/clearance",
    ] {
        assert_eq!(found["counts"][topic], 200, "{topic}");
        assert_eq!(found["encodings"][topic][0], "ros2msg");
        assert_eq!(found["encodings"][topic][1], "cdr");
    }
    assert_eq!(found["counts"]["/cdpm/events"], 32);
    assert_eq!(
        found["metadata"]["cdpm_source"],
        serde_json::json!(["cdpm_version", "git_dirty", "git_revision"])
    );
    assert!(
        found["metadata"]["cdpm_robot"]
            .as_array()
            .unwrap()
            .contains(&Value::from("robot_file_text"))
    );
    assert!(
        found["metadata"]["cdpm_run"]
            .as_array()
            .unwrap()
            .contains(&Value::from("launch_file_text"))
    );
}

#[test]
fn thesis_circular_over_dds_equals_the_offline_run() {
    if rerun_isolated("thesis_circular_over_dds_equals_the_offline_run", "") {
        return;
    }
    let reference = offline();
    assert_eq!(reference["ticks"], 200);
    for (mode, extra) in [("processes", &[][..]), ("compose", &["--compose"][..])] {
        for attempt in 1..=2 {
            let runs = tempfile::tempdir().unwrap();
            let summary = run_launch(extra, runs.path(), "71");
            check_mcap(&runs.path().join("thesis_circular/run.mcap"));
            let mut found = Vec::new();
            differences(&reference, &summary, "", 1e-9, &mut found);
            assert!(
                found.is_empty(),
                "{mode}, run {attempt}: {}",
                found.join("\n")
            );
        }
    }
}

/// The README's main command: `launch_scripts/default.yaml` runs in real time (the 20 s
/// trajectory takes at least 20 s of wall clock) and ends where the offline run ends.
#[test]
fn default_launch_runs_in_real_time_to_the_offline_heights() {
    if rerun_isolated(
        "default_launch_runs_in_real_time_to_the_offline_heights",
        "",
    ) {
        return;
    }
    let runs = tempfile::tempdir().unwrap();
    let started = std::time::Instant::now();
    let output = Command::new(LAUNCHER)
        .current_dir(repo())
        .args(["launch_scripts/default.yaml", "--runs"])
        .arg(runs.path())
        .env("ROS_DOMAIN_ID", "72")
        .output()
        .unwrap();
    let elapsed = started.elapsed();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(
        stdout.starts_with("200 ticks; "),
        "the summary line: {stdout}"
    );
    assert!(
        elapsed.as_secs_f64() >= 19.9,
        "200 ticks at 10 Hz took only {elapsed:?}"
    );
    let text = std::fs::read_to_string(runs.path().join("default/summary.json")).unwrap();
    let summary: Value = serde_json::from_str(&text).unwrap();
    let reference = offline();
    assert_eq!(summary["ticks"], 200);
    assert_eq!(summary["tension"]["infeasible_ticks"], 0);
    assert_eq!(summary["rails"]["final_z"], reference["rails"]["final_z"]);
}

/// A node killed mid-run (SIGKILL): the launcher exits non-zero naming it, and what was
/// recorded up to then is in the MCAP file.
#[test]
fn a_killed_node_fails_the_run_by_name_and_the_recording_stays() {
    if rerun_isolated(
        "a_killed_node_fails_the_run_by_name_and_the_recording_stays",
        "",
    ) {
        return;
    }
    let runs = tempfile::tempdir().unwrap();
    let launcher = Command::new(LAUNCHER)
        .current_dir(repo())
        .args(["launch_scripts/default.yaml", "--runs"])
        .arg(runs.path())
        .env("ROS_DOMAIN_ID", "73")
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Mid-run: the realtime run takes 20 s. This test has its own PID namespace, so the only
    // cdpm_kinematics is ours.
    std::thread::sleep(std::time::Duration::from_secs(4));
    let killed = Command::new("pkill")
        .args(["-KILL", "-x", "cdpm_kinematics"])
        .status()
        .unwrap();
    assert!(killed.success(), "cdpm_kinematics was not running");
    let output = launcher.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(!output.status.success(), "the launcher must fail");
    assert!(
        stderr.contains(
            "cdpm_launch: node cdpm_kinematics (cdpm_kinematics) exited: signal: 9 (SIGKILL)"
        ),
        "{stderr}"
    );
    let found = read_mcap(&runs.path().join("default/run.mcap"));
    let ticks = found["counts"]["/cdpm/joint_states"].as_i64().unwrap();
    assert!(
        (20..200).contains(&ticks),
        "recorded up to the kill: {ticks} ticks"
    );
}
