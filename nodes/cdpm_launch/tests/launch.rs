//! `cdpm_launch launch_scripts/thesis_circular.yaml` over DDS, as processes and composed: the
//! summary computed from the recorded messages equals `cdpm simulate` on the same inputs (ticks,
//! events and carriage heights exactly, floats within 1e-9), twice in a row each; and the MCAP
//! file decodes with the independent Python readers (`tests/interop/read_mcap.py`): one
//! joint_states per tick, 16 joints each.

use std::path::Path;
use std::process::Command;

use cdpm_core::Robot;
use cdpm_core::reconfig::ThesisRuleConfig;
use cdpm_core::simulate::{Policy, simulate};
use cdpm_core::trajectory::Trajectory;
use cdpm_launch::launch_file::EXECUTABLES;
use cdpm_test_harness::isolation::rerun_isolated;
use cdpm_test_harness::python;
use nalgebra::Vector3;
use serde_json::Value;

/// The launcher, once the node binaries it starts are known to be built from today's sources.
fn launcher() -> &'static str {
    static CHECKED: std::sync::Once = std::sync::Once::new();
    let launcher = env!("CARGO_BIN_EXE_cdpm_launch");
    CHECKED.call_once(|| {
        cdpm_test_harness::binaries::assert_fresh_beside(
            launcher,
            EXECUTABLES,
            "cargo test --workspace --no-run",
        );
    });
    launcher
}

fn repo() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

/// The robot of every launch file.
fn thesis_robot() -> Robot {
    Robot::load(repo().join("params/robots/thesis_8cable.yaml")).unwrap()
}

/// The offline reference: `cdpm simulate` of the circular run at 0.132 m.
fn offline() -> Value {
    let robot = thesis_robot();
    let trajectory = Trajectory::load(repo().join("params/trajectories/circular.csv")).unwrap();
    let run = simulate(
        &robot,
        &trajectory,
        &Policy::Thesis(ThesisRuleConfig::new(0.132)),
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
    let output = launcher_for(
        &repo().join("launch_scripts/thesis_circular.yaml"),
        runs,
        domain,
    )
    .args(extra)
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
    let output = python::command()
        .arg(repo().join("tests/interop/read_mcap.py"))
        .arg(path)
        .output()
        .unwrap_or_else(|e| panic!("{} ({e})", python::hint()));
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
    assert_eq!(found["complete"], true, "summary and footer written");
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
    assert_eq!(found["encodings"]["/rosout"][0], "ros2msg");
    assert!(
        found["rosout"].as_array().unwrap().iter().any(|line| {
            line[0] == "cdpm.cdpm_plant"
                && line[1]
                    .as_str()
                    .is_some_and(|m| m.starts_with("ran 200 ticks; done: 0 held, 0 missed; "))
        }),
        "the plant's last log line is recorded: {}",
        found["rosout"]
    );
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
/// trajectory takes at least 20 s of wall clock) with second-order carriages, and the platform
/// still follows the commanded trajectory exactly: the winch lengths fit the carriages the plant
/// has, the plant holds only after a late tick, and every tick is wrench-feasible.
#[test]
fn default_launch_runs_in_real_time_on_the_path_with_carriage_dynamics() {
    if rerun_isolated(
        "default_launch_runs_in_real_time_on_the_path_with_carriage_dynamics",
        "",
    ) {
        return;
    }
    let runs = tempfile::tempdir().unwrap();
    let started = std::time::Instant::now();
    let output = launcher_for(
        &repo().join("launch_scripts/default.yaml"),
        runs.path(),
        "72",
    )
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
    assert_eq!(summary["ticks"], 200);
    assert_eq!(summary["tension"]["infeasible_ticks"], 0);
    // The thesis rule reacts after the fact, and lagging carriages a little later still.
    let closest = summary["clearance"]["cable_cable_min_m"].as_f64().unwrap();
    assert!(closest >= 0.13, "cables came within {closest} m");
    let plant = last_plant_status(&runs.path().join("default/run.mcap"));
    let count = |key: &str| plant[key].as_str().unwrap().parse::<u64>().unwrap();
    // A late tick whose carriages were moving can leave lengths and carriages apart by up to a
    // tick of carriage motion, and the plant then holds for a tick: every hold is such a one.
    assert!(
        count("holds") <= count("missed_ticks"),
        "the plant held with no late tick to explain it: {plant}"
    );
    // Without a late tick the platform is on the path exactly; a tick whose commands come late
    // (this machine runs other tests beside it) leaves it one tick's motion behind at most.
    let deviation = summary["trajectory"]["max_deviation_m"].as_f64().unwrap();
    let bound = if plant["missed_ticks"] == "0" {
        1e-9
    } else {
        let trajectory = Trajectory::load(repo().join("params/trajectories/circular.csv")).unwrap();
        trajectory
            .samples
            .windows(2)
            .map(|w| (w[1].pose.position - w[0].pose.position).norm())
            .fold(0.0, f64::max)
            * (1.0 + 1e-6)
    };
    assert!(
        deviation <= bound,
        "the platform left the trajectory by {deviation} m ({} ticks late)",
        plant["missed_ticks"]
    );
}

/// The plant's last `/diagnostics` values in a run's MCAP file.
fn last_plant_status(mcap: &Path) -> Value {
    let found = read_mcap(mcap);
    found["diagnostics"]
        .as_array()
        .unwrap()
        .iter()
        .rfind(|s| s[0] == "cdpm/cdpm_plant")
        .map(|s| s[3].clone())
        .expect("no plant diagnostics recorded")
}

/// Second-order carriages over DDS in lockstep (`thesis_circular.yaml` with
/// `rail_model: second_order` for the plant, kinematics and tension): the carriages lag their
/// set-points, yet the platform follows the commanded trajectory to 1e-9 m at every tick and the
/// plant never holds, because the winch lengths are computed for the predicted carriages.
#[test]
fn second_order_carriages_in_lockstep_keep_the_platform_on_its_path() {
    if rerun_isolated(
        "second_order_carriages_in_lockstep_keep_the_platform_on_its_path",
        "",
    ) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let file = edited_launch_file(dir.path(), "thesis_circular", |text| {
        let predicted = "params: {robot_file: *robot, rail_model: *rails}";
        text.replace("rail_model: ideal", "rail_model: &rails second_order")
            .replace(
                "cdpm_kinematics\n    params: {robot_file: *robot}",
                &format!("cdpm_kinematics\n    {predicted}"),
            )
            .replace(
                "cdpm_tension\n    params: {robot_file: *robot}",
                &format!("cdpm_tension\n    {predicted}"),
            )
    });
    let text = std::fs::read_to_string(&file).unwrap();
    assert_eq!(text.matches("rail_model: *rails").count(), 2, "{text}");
    let output = launcher_for(&file, dir.path(), "78").output().unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let text = std::fs::read_to_string(dir.path().join("thesis_circular/summary.json")).unwrap();
    let summary: Value = serde_json::from_str(&text).unwrap();
    assert_eq!(summary["ticks"], 200);
    assert_eq!(summary["tension"]["infeasible_ticks"], 0);
    let deviation = summary["trajectory"]["max_deviation_m"].as_f64().unwrap();
    assert!(
        deviation <= 1e-9,
        "the platform left the trajectory by {deviation} m"
    );
    // (A hold would have left the platform behind its commands, so there was none.)
    // The carriages did lag: the clearance history differs from the ideal run's.
    assert_ne!(summary["clearance"], offline()["clearance"]);
}

/// Runs `file`, SIGKILLs `node` 3 s in (this test's PID namespace holds only our nodes), and
/// returns the launcher's outcome and what the independent reader finds in the MCAP file.
fn kill_mid_run(file: &Path, runs: &Path, node: &str) -> (std::process::Output, Value) {
    let launcher = launcher_for(file, runs, "73").spawn().unwrap();
    std::thread::sleep(std::time::Duration::from_secs(3));
    // By command line: process names are cut to 15 characters.
    let pattern = format!("/{node} --ros-args");
    let killed = Command::new("pkill")
        .args(["-KILL", "-f", &pattern])
        .status()
        .unwrap();
    assert!(killed.success(), "{node} was not running");
    let output = launcher.wait_with_output().unwrap();
    let name = file.file_stem().unwrap().to_str().unwrap();
    let found = read_mcap(&runs.join(format!("{name}/run.mcap")));
    (output, found)
}

/// The first tick at which the plant's diagnostics say it holds on a stale command.
fn first_stale_hold(found: &Value) -> Option<i64> {
    found["diagnostics"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| {
            s[0] == "cdpm/cdpm_plant"
                && s[2]
                    .as_str()
                    .unwrap()
                    .starts_with("stopped: the last winch command is")
        })
        .map(|s| s[3]["tick"].as_str().unwrap().parse().unwrap())
}

/// Every node killed in turn mid-run (SIGKILL) in `default.yaml`: the launcher exits non-zero
/// naming it and the MCAP file keeps the run up to then; for every node on the way to the
/// winches (the kinematics node waits for the collision monitor's and the tension allocation's
/// output of each tick), the plant holds within `command_timeout_s` (0.5 s) of the last winch
/// command, and the hold is in the recording.
#[test]
fn every_node_killed_in_turn_is_named_and_the_plant_holds() {
    if rerun_isolated("every_node_killed_in_turn_is_named_and_the_plant_holds", "") {
        return;
    }
    let file = repo().join("launch_scripts/default.yaml");
    for &node in EXECUTABLES {
        let runs = tempfile::tempdir().unwrap();
        let (output, found) = kill_mid_run(&file, runs.path(), node);
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(!output.status.success(), "{node}: the launcher must fail");
        assert!(
            stderr.contains(&format!(
                "cdpm_launch: node {node} ({node}) exited: signal: 9 (SIGKILL)"
            )),
            "{node}: {stderr}"
        );
        let ticks = found["counts"]["/cdpm/joint_states"].as_i64().unwrap();
        assert!((10..200).contains(&ticks), "{node}: {ticks} ticks recorded");
        if matches!(node, "cdpm_description" | "cdpm_plant") {
            continue; // not on the way to the winches, or the plant itself
        }
        let last_command_tick = found["winch_cmd_stamps"]
            .as_array()
            .unwrap()
            .last()
            .and_then(Value::as_i64)
            .unwrap_or_else(|| panic!("{node}: no winch command recorded before the kill"))
            / 100_000_000;
        let first_hold_tick = first_stale_hold(&found)
            .unwrap_or_else(|| panic!("{node}: the plant never held: {}", found["diagnostics"]));
        // Ticks come no faster than every 0.1 s: 0.5 s is 5 ticks, one more for the tick that
        // finds the command too old, one for a command received late in its tick, one for the
        // diagnostics snapshot taken a tick later.
        assert!(
            first_hold_tick > last_command_tick && first_hold_tick <= last_command_tick + 8,
            "{node}: last winch_cmd at tick {last_command_tick}, first hold at tick {first_hold_tick}"
        );
    }
}

/// `respawn: true` on the kinematics node, then on the trajectory node: killed mid-run, the
/// plant holds, the launcher restarts the node, the plant moves again and the realtime run ends
/// normally. The restarted node's replay of its history (transient-local) does not move the
/// plant: older commands are ignored. The trajectory paused on the plant's `plant_hold` at the
/// pose the platform stood at (a restarted trajectory node finds it by replaying the ticks up
/// to it), so the platform never left its path, the samples of `circular.csv` joined by
/// straight lines, and went on from where it stood instead of skipping to where the trajectory
/// would have got to meanwhile.
#[test]
fn a_respawned_node_lets_a_realtime_run_resume() {
    if rerun_isolated("a_respawned_node_lets_a_realtime_run_resume", "") {
        return;
    }
    for node in ["cdpm_kinematics", "cdpm_trajectory"] {
        let runs = tempfile::tempdir().unwrap();
        resumes_after_a_respawn(runs.path(), node);
    }
}

/// `default.yaml` with `node` respawning, killed 3 s in: the checks above.
fn resumes_after_a_respawn(runs: &Path, node: &str) {
    let file = edited_launch_file(runs, "default", |text| {
        text.replace(
            &format!("  - executable: {node}\n"),
            &format!("  - executable: {node}\n    respawn: true\n    respawn_delay_s: 0.5\n"),
        )
    });
    let (output, found) = kill_mid_run(&file, runs, node);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{node}: {stderr}");
    assert!(
        stderr.contains(&format!(
            "cdpm_launch: node {node} ({node}) exited: signal: 9 (SIGKILL); restarting it in 0.5 s"
        )),
        "{stderr}"
    );
    assert_eq!(found["counts"]["/cdpm/joint_states"], 200, "{node}");
    assert!(
        first_stale_hold(&found).is_some(),
        "{node}: the plant did not hold"
    );
    let last_command = found["winch_cmd_stamps"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(Value::as_i64)
        .max()
        .unwrap();
    assert!(
        last_command >= 19_000_000_000,
        "{node}: winch commands stopped at {last_command} ns"
    );
    // The plant says it moves (on its first tick), stops, and moves again.
    let holds = found["plant_holds"].as_array().unwrap();
    let stop = holds.iter().position(|h| h[1] == true);
    assert!(
        holds.len() >= 3
            && holds[0][1] == false
            && stop.is_some()
            && holds[holds.len() - 1][1] == false,
        "{node}: the plant did not say it stopped and then moved again: {holds:?}"
    );
    let stop = stop.unwrap();
    // Where the platform is along the file at each tick (a replayed older tick left out): its
    // distance from the path and the file time there.
    let trajectory = Trajectory::load(repo().join("params/trajectories/circular.csv")).unwrap();
    let mut along_file = std::collections::BTreeMap::new();
    for pose in found["poses"].as_array().unwrap() {
        let stamp = pose[0].as_i64().unwrap();
        let position = Vector3::from_fn(|i, _| pose[i + 1].as_f64().unwrap());
        along_file
            .entry(stamp)
            .or_insert_with(|| on_path(&trajectory, &position));
    }
    let off_path = along_file.values().map(|(off, _)| *off).fold(0.0, f64::max);
    assert!(
        off_path < 1e-4,
        "{node}: the platform left its path by {off_path} m"
    );
    // From where it stood to three ticks after the plant moved again, it went on by at most
    // what the trajectory plays speeding up from a stop (0.1 s of the file); cutting across, it
    // would skip everything played from the last command carried out to the restart, 0.6 s or
    // more (0.8 s seen).
    let tick_ns = 100_000_000;
    let file_time_from = |stamp: i64| along_file.range(stamp..).next().unwrap().1.1;
    let stood_at = holds[stop][0].as_i64().unwrap();
    let released = holds[stop..]
        .iter()
        .find(|h| h[1] == false)
        .and_then(|h| h[0].as_i64())
        .unwrap();
    let moved_on = file_time_from(released + 3 * tick_ns) - file_time_from(stood_at + tick_ns);
    assert!(
        moved_on < 0.3,
        "{node}: the platform skipped {moved_on} s of its trajectory over the hold"
    );
    let plant = last_plant_status(&runs.join("default/run.mcap"));
    assert_ne!(plant["holds"], "0", "{plant}");
    if node == "cdpm_kinematics" {
        // It replayed the winch commands of its history; the plant left them out.
        assert_ne!(plant["old_winch_commands_ignored"], "0", "{plant}");
    }
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(runs.join("default/summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary["ticks"], 200, "one tick each, replays left out");
    let statuses = found["diagnostics"].as_array().unwrap();
    let last = statuses
        .iter()
        .rfind(|s| s[0] == "cdpm/cdpm_plant")
        .unwrap();
    assert_eq!(last[1], 0, "the plant ends moving, not stopped: {last}");
}

/// How far `position` is from `trajectory`'s path (its samples joined by straight lines, as the
/// trajectory node plays it), m, and the file time at the nearest point, s.
fn on_path(trajectory: &Trajectory, position: &Vector3<f64>) -> (f64, f64) {
    trajectory
        .samples
        .windows(2)
        .map(|pair| {
            let (start, end) = (pair[0].pose.position, pair[1].pose.position);
            let along = end - start;
            let fraction = ((position - start).dot(&along) / along.norm_squared()).clamp(0.0, 1.0);
            let distance = (start + along * fraction - position).norm();
            (distance, pair[0].t + fraction * (pair[1].t - pair[0].t))
        })
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .unwrap()
}

/// Runs `peer` beside the started `launcher` and returns the JSON lines it printed: both must
/// succeed (the nodes kept serving to the end of the scenario).
fn peer_lines(launcher: std::process::Child, peer: &mut Command) -> Vec<Value> {
    let peer = peer.output().unwrap_or_else(|e| {
        panic!(
            "the peer did not start ({e}): {}; or tests/interop/fastdds/build.sh for Fast DDS",
            python::hint()
        )
    });
    let launched = launcher.wait_with_output().unwrap();
    assert!(
        peer.status.success(),
        "the peer failed: {}",
        String::from_utf8_lossy(&peer.stderr)
    );
    assert!(
        launched.status.success(),
        "the launcher failed: {}",
        String::from_utf8_lossy(&launched.stderr)
    );
    String::from_utf8_lossy(&peer.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

/// A good operator target: position and orientation as x, y, z, qx, qy, qz, qw.
type Target = [f64; 7];

fn pose_of(target: &Target) -> cdpm_core::Pose {
    let [x, y, z, qx, qy, qz, qw] = *target;
    cdpm_core::Pose {
        position: nalgebra::Vector3::new(x, y, z),
        orientation: nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            qw, qx, qy, qz,
        )),
    }
}

/// How far `lengths` are from the IK of `target` with carriages at `heights` (largest gap, m).
fn ik_error(robot: &Robot, target: &Target, heights: &[f64], lengths: &[f64]) -> f64 {
    cdpm_core::CableGeometry::compute(robot, &pose_of(target), heights)
        .lengths
        .iter()
        .zip(lengths)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
}

fn floats(value: &Value) -> Vec<f64> {
    value
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect()
}

fn stamp_ns(message: &Value) -> i64 {
    let stamp = &message["header"]["stamp"];
    stamp["sec"].as_i64().unwrap() * 1_000_000_000 + stamp["nanosec"].as_i64().unwrap()
}

fn target_of(pose_cmd: &Value) -> Target {
    let (p, q) = (
        &pose_cmd["pose"]["position"],
        &pose_cmd["pose"]["orientation"],
    );
    [
        &p["x"], &p["y"], &p["z"], &q["x"], &q["y"], &q["z"], &q["w"],
    ]
    .map(|v| v.as_f64().unwrap())
}

/// An operator's target stream over a lossy, bursty link (`tests/interop/lossy_relay.py`, a
/// Cyclone DDS peer republishing best effort): samples dropped at random, duplicated, delayed
/// past the trajectory node's `target_timeout_s` and, after blackouts, released in a burst newest
/// first. The graph keeps running to the scenario's end, and a target is commanded only while
/// fresh on the graph's clock, never after a newer one: every change of `pose_cmd` is to a target
/// stamped at most `target_timeout_s` before the tick and newer than the one before.
#[test]
fn a_lossy_bursty_target_stream_never_commands_a_stale_or_older_target() {
    if rerun_isolated(
        "a_lossy_bursty_target_stream_never_commands_a_stale_or_older_target",
        "",
    ) {
        return;
    }
    const TIMEOUT_NS: i64 = 300_000_000;
    let dir = tempfile::tempdir().unwrap();
    let file = edited_launch_file(dir.path(), "operator", |text| {
        text.replace("ticks: 0", "ticks: 110")
            .replace("timeout_s: 0", "timeout_s: 120")
            .replace(
                "trajectory_file: \"\"",
                "trajectory_file: \"\"\n      target_timeout_s: 0.3",
            )
    });
    assert!(
        std::fs::read_to_string(&file)
            .unwrap()
            .contains("target_timeout_s: 0.3")
    );
    // A target moving 2 cm/s along x, re-sent every 50 ms, stamped with the graph's clock.
    let start: Target = [3.0, 3.5, 4.0, 0.0, 0.0, 0.0, 1.0];
    let plan =
        format!(r#"[{{"after_s": 0.0, "target": {start:?}, "velocity": [0.02, 0.0, 0.0]}}]"#);
    std::fs::write(dir.path().join("plan.json"), plan).unwrap();

    let launcher = launcher_for(&file, dir.path(), "75").spawn().unwrap();
    let relay = python::command()
        .arg(repo().join("tests/interop/lossy_relay.py"))
        .args(["--domain", "75", "--from", "/cdpm/operator_target"])
        .args([
            "--to",
            "/cdpm/target_pose",
            "--duration",
            "16",
            "--seed",
            "7",
        ])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("the relay: {} ({e})", python::hint()));
    let mut operator = python::command();
    operator
        .arg(repo().join("tests/interop/cyclone_operator.py"))
        .args(["--domain", "75", "--until-stamp-ns", "10000000000"])
        .args(["--target-topic", "operator_target", "--period", "0.05"])
        .args(["--stamp", "--log-sent", "--plan"])
        .arg(dir.path().join("plan.json"));
    let lines = peer_lines(launcher, &mut operator);
    let relayed = relay.wait_with_output().unwrap();
    assert!(
        relayed.status.success(),
        "the relay failed: {}",
        String::from_utf8_lossy(&relayed.stderr)
    );
    let relay_lines: Vec<Value> = String::from_utf8_lossy(&relayed.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();

    // The link really was lossy, duplicating, reordering and late.
    let stats = &relay_lines.last().unwrap()["stats"];
    for fault in ["dropped", "duplicated", "reordered", "held_in_blackouts"] {
        assert!(stats[fault].as_u64().unwrap() > 0, "no {fault}: {stats}");
    }
    let late = relay_lines
        .iter()
        .filter(|l| l["delay_s"].as_f64().is_some_and(|d| d > 0.3))
        .count();
    assert!(
        late > 5,
        "only {late} samples relayed later than the timeout"
    );

    // The stamp of each target sent, by its x (the target moves along x).
    let sent: Vec<(i64, f64)> = lines
        .iter()
        .filter_map(|l| {
            let sent = l.get("sent")?;
            Some((sent["stamp_ns"].as_i64()?, sent["target"][0].as_f64()?))
        })
        .collect();
    assert!(sent.len() > 100, "{} targets sent", sent.len());
    let poses: std::collections::BTreeMap<i64, f64> = lines
        .iter()
        .filter(|l| l["topic"] == "pose_cmd")
        .map(|l| (stamp_ns(&l["message"]), target_of(&l["message"])[0]))
        .collect();
    assert!(poses.len() >= 80, "{} pose_cmd read", poses.len());
    let mut previous: Option<(f64, i64)> = None;
    let mut changes = 0;
    for (&tick, &x) in &poses {
        if previous.is_some_and(|(last_x, _)| last_x == x) || (previous.is_none() && x == start[0])
        {
            continue; // the pose stands
        }
        let stamp = sent
            .iter()
            .filter(|(_, sent_x)| *sent_x == x)
            .map(|(stamp, _)| *stamp)
            .min()
            .unwrap_or_else(|| panic!("pose_cmd at {tick} ns: x = {x} was never sent"));
        assert!(
            tick - stamp <= TIMEOUT_NS,
            "pose_cmd at {tick} ns commands a target stamped {stamp} ns: older than the timeout"
        );
        if let Some((_, last_stamp)) = previous {
            assert!(
                stamp > last_stamp,
                "pose_cmd at {tick} ns goes back to an older target"
            );
        }
        previous = Some((x, stamp));
        changes += 1;
    }
    // The platform kept following through the faults.
    assert!(changes >= 30, "only {changes} fresh targets commanded");
}

/// `launch_scripts/operator.yaml` with an independent operator on the graph
/// (`tests/interop/cyclone_operator.py`, Cyclone DDS): it reads joint_states and the commands
/// during the run, and its target poses drive the platform: every winch command is the IK of
/// its pose with the commanded carriages (to 1e-9). A NaN, an out-of-box and a too-fast target
/// are refused with the reason on /rosout while the nodes keep serving; the e-stop holds the
/// plant and releasing it lets the platform go on to the next target.
#[test]
fn an_operator_peer_drives_the_platform_and_its_bad_poses_and_estop_are_handled() {
    if rerun_isolated(
        "an_operator_peer_drives_the_platform_and_its_bad_poses_and_estop_are_handled",
        "",
    ) {
        return;
    }
    let robot = thesis_robot();
    let dir = tempfile::tempdir().unwrap();
    // The operator's file, for 150 ticks (15 s at 10 Hz) instead of until Ctrl-C.
    let file = edited_launch_file(dir.path(), "operator", |text| {
        text.replace("ticks: 0", "ticks: 150")
            .replace("timeout_s: 0", "timeout_s: 120")
    });
    let yaw = |angle: f64| [0.0, 0.0, (angle / 2.0).sin(), (angle / 2.0).cos()];
    let a1: Target = [3.02, 3.5, 4.0, 0.0, 0.0, 0.0, 1.0];
    let [_, _, qz, qw] = yaw(0.02);
    let a2: Target = [3.04, 3.52, 4.02, 0.0, 0.0, qz, qw];
    let a3: Target = [3.06, 3.52, 4.02, 0.0, 0.0, qz, qw];
    let a4: Target = [3.1, 3.5, 4.0, 0.0, 0.0, 0.0, 1.0];
    let json = |t: &Target| format!("{t:?}");
    let plan = format!(
        r#"[{{"after_s": 0.0, "target": {}}},
            {{"after_s": 1.0, "target": {}}},
            {{"after_s": 2.0, "target": [NaN, 3.5, 4.0, 0.0, 0.0, 0.0, 1.0]}},
            {{"after_s": 2.5, "target": [3.04, 3.52, 7.9, 0.0, 0.0, 0.0, 1.0]}},
            {{"after_s": 3.0, "target": [4.04, 3.52, 4.02, 0.0, 0.0, {qz}, {qw}]}},
            {{"after_s": 3.5, "target": {}}},
            {{"after_s": 4.5, "estop": true}},
            {{"after_s": 5.0, "target": {}}},
            {{"after_s": 6.5, "estop": false}}]"#,
        json(&a1),
        json(&a2),
        json(&a3),
        json(&a4)
    );
    std::fs::write(dir.path().join("plan.json"), plan).unwrap();

    let launcher = launcher_for(&file, dir.path(), "74").spawn().unwrap();
    let mut operator = python::command();
    operator
        .arg(repo().join("tests/interop/cyclone_operator.py"))
        .args([
            "--domain",
            "74",
            "--until-stamp-ns",
            "14500000000",
            "--plan",
        ])
        .arg(dir.path().join("plan.json"));
    let lines = peer_lines(launcher, &mut operator);
    let on = |topic: &str| -> Vec<&Value> {
        lines
            .iter()
            .filter(|l| l["topic"] == topic)
            .map(|l| &l["message"])
            .collect()
    };
    let by_stamp = |topic: &str| -> std::collections::BTreeMap<i64, &Value> {
        on(topic).into_iter().map(|m| (stamp_ns(m), m)).collect()
    };
    let joint_states = by_stamp("joint_states");
    assert!(
        joint_states.len() >= 60,
        "the operator read {} joint_states",
        joint_states.len()
    );
    assert!(
        joint_states
            .values()
            .all(|m| m["name"].as_array().unwrap().len() == 16)
    );
    let (poses, rails, winches) = (
        by_stamp("pose_cmd"),
        by_stamp("rail_cmd"),
        by_stamp("winch_cmd"),
    );

    // Every winch command for a good target is its IK with that tick's carriages; a refused
    // target leaves the last good lengths.
    let good = [a1, a2, a3, a4];
    let mut driven = [0; 4];
    let mut last_good: Option<usize> = None;
    let mut stood = 0;
    for (stamp, winch) in &winches {
        let lengths = floats(&winch["length"]);
        let (Some(pose), Some(rail)) = (poses.get(stamp), rails.get(stamp)) else {
            continue;
        };
        let commanded = target_of(pose);
        let found = good
            .iter()
            .position(|g| g.iter().zip(&commanded).all(|(a, b)| (a - b).abs() < 1e-12));
        // A refused target (out of the box, too fast) keeps the platform at the last good one,
        // with this tick's carriages.
        let Some(i) = found.or(last_good) else {
            continue;
        };
        let error = ik_error(&robot, &good[i], &floats(&rail["height"]), &lengths);
        assert!(
            error <= 1e-9,
            "tick at {stamp} ns, commanded {commanded:?}: winch lengths off the IK of target {} by \
             {error:e} m",
            i + 1
        );
        if found.is_some() {
            driven[i] += 1;
            last_good = found;
        } else {
            stood += 1;
        }
    }
    assert!(stood >= 5, "{stood} ticks checked with a refused target");
    // Our CableTensions, decoded by Cyclone DDS: one per cable, feasible wherever the target
    // was a good one.
    let allocations = by_stamp("tensions");
    assert!(
        allocations.len() >= 60,
        "{} tensions read",
        allocations.len()
    );
    for (stamp, allocation) in &allocations {
        assert_eq!(allocation["tension"].as_array().unwrap().len(), 8);
        let good_target = poses.get(stamp).is_some_and(|pose| {
            let commanded = target_of(pose);
            good.iter()
                .any(|g| g.iter().zip(&commanded).all(|(a, b)| (a - b).abs() < 1e-12))
        });
        if good_target {
            assert_eq!(allocation["feasible"], true, "at {stamp} ns: {allocation}");
        }
    }
    assert!(
        driven.iter().all(|n| *n > 0),
        "winch commands per good target: {driven:?}"
    );

    let logs: Vec<(String, String)> = on("/rosout")
        .iter()
        .map(|l| {
            (
                l["name"].as_str().unwrap().to_owned(),
                l["msg"].as_str().unwrap().to_owned(),
            )
        })
        .collect();
    let logged = |node: &str, text: &str| {
        logs.iter()
            .any(|(n, m)| n.ends_with(node) && m.contains(text))
    };
    assert!(
        logged(
            "cdpm_trajectory",
            "target_pose refused: position.x is not finite"
        ),
        "{logs:?}"
    );
    assert!(
        logged("cdpm_kinematics", "is outside the workspace box"),
        "{logs:?}"
    );
    assert!(
        logged("cdpm_kinematics", "faster than winch_max_speed"),
        "{logs:?}"
    );

    // The e-stop: every tick the plant says it held, nothing moved.
    let held: Vec<i64> = logs
        .iter()
        .filter(|(n, m)| n.ends_with("cdpm_plant") && m.ends_with("stopped: estop"))
        .map(|(_, m)| {
            m.trim_start_matches("tick ")
                .split(':')
                .next()
                .unwrap()
                .parse()
                .unwrap()
        })
        .collect();
    assert!(
        held.len() >= 15,
        "held for {} ticks of the 2 s e-stop",
        held.len()
    );
    for tick in &held {
        let (before, after) = (
            joint_states.get(&(tick * 100_000_000)),
            joint_states.get(&((tick + 1) * 100_000_000)),
        );
        if let (Some(before), Some(after)) = (before, after) {
            assert_eq!(
                before["position"], after["position"],
                "moved during the e-stop at tick {tick}"
            );
        }
    }
    // Released, the platform went on to the last target: the final lengths are its IK.
    let (_, last) = joint_states.last_key_value().unwrap();
    let measured = floats(&last["position"]);
    let (measured, heights) = measured.split_at(8);
    let error = ik_error(&robot, &a4, heights, measured);
    assert!(
        error <= 1e-9,
        "the platform did not reach the last target: {error:e} m"
    );
}

/// `launch_scripts/<name>.yaml` with `edit` applied, written to `dir`.
fn edited_launch_file(
    dir: &Path,
    name: &str,
    edit: impl Fn(String) -> String,
) -> std::path::PathBuf {
    let text = std::fs::read_to_string(repo().join(format!("launch_scripts/{name}.yaml"))).unwrap();
    let path = dir.join(format!("{name}.yaml"));
    std::fs::write(&path, edit(text)).unwrap();
    path
}

fn launcher_for(file: &Path, runs: &Path, domain: &str) -> Command {
    let mut command = Command::new(launcher());
    command
        .current_dir(repo())
        .arg(file)
        .arg("--runs")
        .arg(runs)
        .env("ROS_DOMAIN_ID", domain)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped());
    command
}

/// Runs `operator.yaml` (open-ended: until Ctrl-C) with `edit` applied, sends the launcher
/// SIGINT after `seconds`, and checks the shutdown: exit code 130, as for an interrupted
/// command, every node stopped by the SIGINT it passed on, none killed and none left running.
/// Returns the launcher's stderr and what the independent reader finds in the MCAP file.
fn interrupted_operator_run(
    dir: &Path,
    domain: &str,
    seconds: u64,
    edit: impl Fn(String) -> String,
) -> (String, Value) {
    let file = edited_launch_file(dir, "operator", edit);
    let child = launcher_for(&file, dir, domain).spawn().unwrap();
    std::thread::sleep(std::time::Duration::from_secs(seconds));
    let interrupted = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(interrupted.success());
    let output = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    assert_eq!(output.status.code(), Some(130), "{stderr}");
    for node in EXECUTABLES {
        assert!(
            stderr.contains(&format!("[cdpm.{node}]: stopping on SIGINT")),
            "{node} was not stopped by SIGINT: {stderr}"
        );
        // By command line: process names are cut to 15 characters.
        let left = Command::new("pgrep")
            .args(["-f", &format!("/{node} --ros-args")])
            .status()
            .unwrap();
        assert!(!left.success(), "{node} is still running");
    }
    assert!(
        !stderr.contains("did not stop"),
        "a node had to be killed: {stderr}"
    );
    let found = read_mcap(&dir.join("operator/run.mcap"));
    (stderr, found)
}

/// Ctrl-C on the launcher of an open-ended run: it sends SIGINT to every node, each stops
/// cleanly, nothing is left running, and the run's MCAP and summary are written; exit code 130.
#[test]
fn ctrl_c_takes_the_graph_down_with_sigint_and_keeps_the_run() {
    if rerun_isolated(
        "ctrl_c_takes_the_graph_down_with_sigint_and_keeps_the_run",
        "",
    ) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let (stderr, found) = interrupted_operator_run(dir.path(), "75", 4, |text| text);
    assert!(stderr.contains("cdpm_launch: interrupted"), "{stderr}");
    let ticks = found["counts"]["/cdpm/joint_states"].as_i64().unwrap();
    assert!(ticks >= 10, "{ticks} ticks recorded in 4 s at 10 Hz");
    let summary: Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("operator/summary.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(summary["ticks"], ticks);
}

/// Ctrl-C before the first tick (the plant's `joint_states` remapped away): there is nothing to
/// summarize, and the launcher says so instead of failing; the shutdown is as clean, exit code
/// 130, and the recording is readable.
#[test]
fn ctrl_c_before_the_first_tick_says_there_is_nothing_to_summarize() {
    if rerun_isolated(
        "ctrl_c_before_the_first_tick_says_there_is_nothing_to_summarize",
        "",
    ) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let (stderr, found) = interrupted_operator_run(dir.path(), "76", 3, |text| {
        text.replace(
            "  - executable: cdpm_plant\n",
            "  - executable: cdpm_plant\n    remaps: {joint_states: /nowhere/joint_states}\n",
        )
    });
    assert!(
        stderr.contains("cdpm_launch: interrupted before the first tick; no summary"),
        "{stderr}"
    );
    assert_eq!(
        found["counts"]["/cdpm/joint_states"],
        Value::Null,
        "{found}"
    );
    assert!(!dir.path().join("operator/summary.json").exists());
}

/// Lockstep without a node the plant waits for (no `cdpm_kinematics`, so no `winch_cmd`): the
/// plant aborts after `lockstep_timeout_s`, naming the topic and the tick, and the launcher
/// fails naming the plant.
#[test]
fn a_lockstep_run_missing_a_command_aborts_naming_the_topic() {
    if rerun_isolated(
        "a_lockstep_run_missing_a_command_aborts_naming_the_topic",
        "",
    ) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let file = edited_launch_file(dir.path(), "thesis_circular", |text| {
        text.replace(
            "  - executable: cdpm_kinematics\n    params: {robot_file: *robot}\n",
            "",
        )
        .replace(
            "      mode: lockstep\n",
            "      mode: lockstep\n      lockstep_timeout_s: 1.0\n",
        )
    });
    let output = launcher_for(&file, dir.path(), "76").output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(!output.status.success());
    assert!(
        stderr.contains("lockstep: no winch_cmd for tick 0 (t = 0 s) within 1 s; aborting the run"),
        "{stderr}"
    );
    assert!(
        stderr.contains("cdpm_launch: node cdpm_plant (cdpm_plant) exited: exit status: 1"),
        "{stderr}"
    );
}

/// A params file with a bad value stops the node before it touches DDS, naming the parameter
/// and the file, as a process and composed; the launcher fails naming the node.
#[test]
fn a_bad_params_file_stops_the_node_naming_the_field() {
    if rerun_isolated("a_bad_params_file_stops_the_node_naming_the_field", "") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let params = dir.path().join("plant.yaml");
    std::fs::write(&params, "/**:\n  ros__parameters:\n    rate_hz: fast\n").unwrap();
    let file = edited_launch_file(dir.path(), "thesis_circular", |text| {
        text.replace(
            "  - executable: cdpm_plant\n",
            &format!(
                "  - executable: cdpm_plant\n    params_files: [{}]\n",
                params.display()
            ),
        )
    });
    for extra in [&[][..], &["--compose"][..]] {
        let output = launcher_for(&file, dir.path(), "77")
            .args(extra)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(!output.status.success(), "{extra:?}");
        assert!(
            stderr.contains(&format!(
                "{}: parameter 'rate_hz': expected double, got string",
                params.display()
            )),
            "{extra:?}: {stderr}"
        );
        assert!(
            stderr.contains("cdpm_launch: ") && stderr.contains("cdpm_plant"),
            "{stderr}"
        );
    }
}

/// The launcher SIGKILLed mid-run: the MCAP file, written as the run goes and flushed every
/// second, has no summary or footer, but reads record by record (the independent reader's
/// streaming mode): the metadata and every tick up to about a second before the kill, in order.
#[test]
fn a_killed_launcher_leaves_a_readable_recording() {
    if rerun_isolated("a_killed_launcher_leaves_a_readable_recording", "") {
        return;
    }
    let runs = tempfile::tempdir().unwrap();
    // No pipes: the nodes, which outlive their killed launcher, would hold them open.
    let mut launcher = launcher_for(
        &repo().join("launch_scripts/default.yaml"),
        runs.path(),
        "79",
    )
    .stdout(std::process::Stdio::null())
    .stderr(std::process::Stdio::null())
    .spawn()
    .unwrap();
    std::thread::sleep(std::time::Duration::from_secs(6));
    launcher.kill().unwrap();
    launcher.wait().unwrap();
    // This test's PID namespace holds only our nodes.
    Command::new("pkill")
        .args(["-INT", "cdpm_"])
        .status()
        .unwrap();
    let found = read_mcap(&runs.path().join("default/run.mcap"));
    assert_eq!(found["complete"], false, "a killed writer wrote no footer");
    assert_eq!(found["profile"], "ros2");
    let stamps: Vec<i64> = found["joint_state_stamps"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_i64().unwrap())
        .collect();
    // 6 s at 10 Hz, less the start-up (slow on a loaded machine) and the last unflushed second.
    assert!(stamps.len() >= 20, "{} ticks kept", stamps.len());
    let expected: Vec<i64> = (0..stamps.len() as i64).map(|k| k * 100_000_000).collect();
    assert_eq!(stamps, expected, "every tick up to the cut, in order");
    assert!(
        found["metadata"]["cdpm_run"]
            .as_array()
            .unwrap()
            .contains(&Value::from("launch_file_text"))
    );
}

/// ROS 2's default middleware on the other side: a C++ peer on eProsima Fast DDS
/// (`tests/interop/fastdds/`: types from IDL written for the ROS 2 names, built by `build.sh`
/// against the Debian packages) publishes a target pose and reads joint_states and our
/// `cdpm_msgs/CableTensions` during an `operator.yaml` run. The platform reaches its target (the
/// lengths it reads are the IK of its pose, to 1e-9), and every allocation it decodes is
/// feasible, one tension per cable within the robot's limits.
#[test]
fn a_fast_dds_peer_drives_the_platform_and_reads_states_and_tensions() {
    if rerun_isolated(
        "a_fast_dds_peer_drives_the_platform_and_reads_states_and_tensions",
        "",
    ) {
        return;
    }
    let built = Command::new(repo().join("tests/interop/fastdds/build.sh"))
        .status()
        .expect("bash");
    assert!(
        built.success(),
        "the Fast DDS peer did not build: apt-get install fastdds-tools libfastrtps-dev fastddsgen g++"
    );
    let robot = thesis_robot();
    let dir = tempfile::tempdir().unwrap();
    let file = edited_launch_file(dir.path(), "operator", |text| {
        text.replace("ticks: 0", "ticks: 100")
            .replace("timeout_s: 0", "timeout_s: 120")
    });
    let launcher = launcher_for(&file, dir.path(), "80").spawn().unwrap();
    let target: Target = [3.05, 3.48, 4.02, 0.0, 0.0, 0.0, 1.0];
    let mut peer = Command::new(repo().join("target/fastdds_peer/fastdds_peer"));
    peer.args(["--domain", "80", "--joint-states", "40", "--tensions", "30"])
        .args(["--target", &target.map(|v| v.to_string()).join(",")]);
    let lines = peer_lines(launcher, &mut peer);
    let states: Vec<&Value> = lines
        .iter()
        .filter(|l| l["topic"] == "joint_states")
        .collect();
    let tensions: Vec<&Value> = lines.iter().filter(|l| l["topic"] == "tensions").collect();
    assert!(states.len() >= 40 && tensions.len() >= 30);
    assert!(
        states
            .iter()
            .all(|s| s["name"].as_array().unwrap().len() == 16)
    );
    let last = floats(&states.last().unwrap()["position"]);
    let (lengths, heights) = last.split_at(8);
    let error = ik_error(&robot, &target, heights, lengths);
    assert!(
        error <= 1e-9,
        "the platform is {error:e} m (in length) off the peer's target"
    );
    let names: Vec<Value> = robot
        .cables
        .iter()
        .map(|c| Value::from(c.name.clone()))
        .collect();
    for allocation in tensions {
        assert_eq!(allocation["feasible"], true, "{allocation}");
        assert_eq!(allocation["name"].as_array().unwrap(), &names);
        for (t, cable) in floats(&allocation["tension"]).iter().zip(&robot.cables) {
            let limits = cable.tension_limits;
            assert!(
                (limits.min - 1e-9..=limits.max + 1e-9).contains(t),
                "{} at {t} N",
                cable.name
            );
        }
    }
}

/// The thesis' three runs over DDS in lockstep with the plant's second-order carriages
/// (composed, so quick), under the thesis rule and the predictive one.
fn rule_run(dir: &Path, trajectory: &str, threshold: f64, policy: &str, rails: &str) -> Value {
    let start: Vec<String> =
        std::fs::read_to_string(repo().join(format!("params/trajectories/{trajectory}.csv")))
            .unwrap()
            .lines()
            .nth(1)
            .unwrap()
            .split(',')
            .skip(1)
            .map(|v| format!("{:?}", v.parse::<f64>().unwrap()))
            .collect();
    let rule = match policy {
        "thesis" => format!("policy: thesis, threshold_m: {threshold}, dq_m: 0.1"),
        _ => format!(
            "policy: predictive, threshold_m: {threshold}, \
             trajectory_file: params/trajectories/{trajectory}.csv"
        ),
    };
    let name = format!("{trajectory}_{policy}_{rails}");
    let text = format!(
        "namespace: /cdpm
nodes:
  - executable: cdpm_plant
    params: {{robot_file: &robot params/robots/thesis_8cable.yaml, mode: lockstep, rate_hz: 10.0,
             ticks: 200, rail_model: {rails}, initial_pose: [{start}]}}
  - executable: cdpm_trajectory
    params: {{trajectory_file: params/trajectories/{trajectory}.csv}}
  - executable: cdpm_collision_monitor
    params: {{robot_file: *robot, threshold_m: {threshold}}}
  - executable: cdpm_reconfiguration
    params: {{robot_file: *robot, {rule}}}
  - executable: cdpm_kinematics
    params: {{robot_file: *robot, rail_model: {rails}, rate_hz: 10.0}}
  - executable: cdpm_tension
    params: {{robot_file: *robot, rail_model: {rails}, rate_hz: 10.0}}
scenario:
  ends_with: cdpm_plant
  timeout_s: 120
",
        start = start.join(", ")
    );
    let file = dir.join(format!("{name}.yaml"));
    std::fs::write(&file, text).unwrap();
    let output = launcher_for(&file, dir, "81")
        .arg("--compose")
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "{name}: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    serde_json::from_str(
        &std::fs::read_to_string(dir.join(format!("{name}/summary.json"))).unwrap(),
    )
    .unwrap()
}

/// Issue 7 over DDS. With ideal rails the predictive rule's one tick below is the first, before
/// any carriage can move; with the second-order carriages it spends fewer ticks below than the
/// thesis rule on every run (on the circular one only at the start, while the carriages reach
/// their start heights), none infeasible, the platform on its path.
#[test]
fn the_predictive_rule_over_dds_spends_fewer_ticks_below_than_the_thesis_rule() {
    if rerun_isolated(
        "the_predictive_rule_over_dds_spends_fewer_ticks_below_than_the_thesis_rule",
        "",
    ) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let below = |s: &Value| s["clearance"]["ticks_below_threshold"].as_u64().unwrap();
    let ideal = rule_run(dir.path(), "circular", 0.132, "predictive", "ideal");
    assert_eq!(ideal["policy"], "predictive");
    assert_eq!(below(&ideal), 1);
    for (trajectory, threshold) in [
        ("circular", 0.132),
        ("sinusoidal", 0.118),
        ("random", 0.119),
    ] {
        let thesis = rule_run(dir.path(), trajectory, threshold, "thesis", "second_order");
        let predictive = rule_run(
            dir.path(),
            trajectory,
            threshold,
            "predictive",
            "second_order",
        );
        assert!(
            below(&predictive) < below(&thesis),
            "{trajectory}: predictive {} ticks below, thesis {}",
            below(&predictive),
            below(&thesis)
        );
        if trajectory != "circular" {
            assert_eq!(below(&predictive), 0, "{trajectory}");
        }
        assert_eq!(predictive["tension"]["infeasible_ticks"], 0, "{trajectory}");
        let deviation = predictive["trajectory"]["max_deviation_m"]
            .as_f64()
            .unwrap();
        assert!(
            deviation <= 1e-9,
            "{trajectory}: {deviation} m off the path"
        );
        let reversals = floats(&predictive["clearance"]["direction_reversals"]);
        assert!(
            reversals.iter().all(|r| *r <= 2.0),
            "{trajectory}: {reversals:?}"
        );
    }
}
