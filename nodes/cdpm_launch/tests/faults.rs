//! The graph when processes die or are stopped: every node killed in turn mid-run, a node that
//! respawns, a killed launcher, and Ctrl-C on the launcher.

mod support;

use std::io::Read;
use std::path::Path;
use std::process::{Child, Command};

use cdpm_core::trajectory::Trajectory;
use cdpm_launch::launch_file::LaunchFile;
use cdpm_msgs::cdpm::WinchCommand;
use cdpm_ros::args::RosArgs;
use cdpm_ros::discovery::{DdsEnvironment, DiscoveryRange};
use cdpm_ros::{RosContext, RosNode, names};
use cdpm_test_harness::isolation::rerun_isolated;
use futures::StreamExt;
use nalgebra::Vector3;
use serde_json::Value;
use support::{
    assert_every_tick, edited_launch_file, last_plant_status, launcher_for, read_mcap, repo,
    tick_of, tick_stamps,
};

/// The two tests that run the 21 s realtime graph several times take turns: two such graphs at
/// once on a 2-core machine start ticks late, and a late tick with second-order carriages moves
/// them for longer than the lengths were computed for, which the path checks see.
static ONE_LONG_REALTIME_RUN: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// The domain of these runs.
const DOMAIN: u16 = 73;
/// Winch commands the graph has sent when a node is killed: the run is well under way, with
/// most of its 210 ticks to go.
const COMMANDS_BEFORE_THE_KILL: usize = 20;

/// Waits until the graph of `launcher` on [`DOMAIN`] has sent `count` winch commands, as a
/// reader of the topic sees them. Not a fixed time: how long a graph takes to start on a loaded
/// 2-core machine varies by seconds (a kill 3 s in once came before the first command). When
/// they do not come within a minute, or the launcher ends first, the test fails with the
/// launcher's log, which says what the graph did instead.
fn wait_for_winch_commands(launcher: &mut Child, count: usize) {
    let heard = cdpm_test_harness::runtime().block_on(async {
        let environment = DdsEnvironment {
            domain_id: DOMAIN,
            range: DiscoveryRange::Localhost,
        };
        let context = RosContext::new(environment).unwrap();
        let args = RosArgs::in_namespace("/cdpm");
        let mut watcher = RosNode::<()>::start(&context, "fault_test_watcher", &args).unwrap();
        let commands = watcher
            .subscription::<WinchCommand>(&names::WINCH_CMD)
            .unwrap();
        let seen = commands
            .async_stream()
            .filter(|r| std::future::ready(r.is_ok()));
        let limit = std::time::Duration::from_secs(60);
        let heard = tokio::time::timeout(limit, seen.take(count).count());
        let heard = tokio::select! {
            heard = heard => heard.unwrap_or(0),
            _ = launcher_exit(launcher) => 0,
        };
        drop(commands);
        watcher.shutdown().await;
        heard
    });
    if heard < count {
        let _ = Command::new("kill")
            .args(["-INT", &launcher.id().to_string()])
            .status();
        let mut log = String::new();
        if let Some(mut stderr) = launcher.stderr.take() {
            let _ = stderr.read_to_string(&mut log);
        }
        panic!(
            "the graph sent {heard} of {count} winch commands within a minute; the launcher ({:?}) said:\n{log}",
            launcher.wait()
        );
    }
}

/// Resolves once `launcher` has exited.
async fn launcher_exit(launcher: &mut Child) {
    while launcher.try_wait().ok().flatten().is_none() {
        tokio::time::sleep(std::time::Duration::from_millis(100)).await;
    }
}

/// Runs `file`, SIGKILLs `node` once the graph has sent [`COMMANDS_BEFORE_THE_KILL`] winch
/// commands (this test's PID namespace holds only our nodes), and returns the launcher's
/// outcome and what the independent reader finds in the MCAP file.
fn kill_mid_run(file: &Path, runs: &Path, node: &str) -> (std::process::Output, Value) {
    let mut launcher = launcher_for(file, runs, &DOMAIN.to_string())
        .spawn()
        .unwrap();
    wait_for_winch_commands(&mut launcher, COMMANDS_BEFORE_THE_KILL);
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
    // The launcher took its whole graph down with it: nothing of this run talks to the next.
    let left = Command::new("pgrep")
        .args(["-fa", "--", "--ros-args"])
        .output()
        .unwrap();
    assert!(
        left.stdout.is_empty(),
        "{node}: the launcher left processes behind: {}",
        String::from_utf8_lossy(&left.stdout)
    );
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
    let _alone = ONE_LONG_REALTIME_RUN.lock();
    if rerun_isolated("every_node_killed_in_turn_is_named_and_the_plant_holds", "") {
        return;
    }
    let file = repo().join("launch_scripts/default.yaml");
    for node in executables_of(&file) {
        let node = node.as_str();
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
        assert!((10..210).contains(&ticks), "{node}: {ticks} ticks recorded");
        if matches!(
            node,
            "cdpm_description" | "cdpm_markers" | "cdpm_workspace" | "cdpm_plant"
        ) {
            continue; // not on the way to the winches, or the plant itself
        }
        let last_command = found["winch_cmd_stamps"]
            .as_array()
            .unwrap()
            .last()
            .and_then(Value::as_i64)
            .unwrap_or_else(|| panic!("{node}: no winch command recorded before the kill"));
        let last_command_tick = tick_of(&tick_stamps(&found), last_command) as i64;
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
    let _alone = ONE_LONG_REALTIME_RUN.lock();
    if rerun_isolated("a_respawned_node_lets_a_realtime_run_resume", "") {
        return;
    }
    for node in ["cdpm_kinematics", "cdpm_trajectory"] {
        let runs = tempfile::tempdir().unwrap();
        resumes_after_a_respawn(runs.path(), node);
    }
}

/// `default.yaml` with `node` respawning, killed mid-run: the checks above.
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
    assert_eq!(found["counts"]["/cdpm/joint_states"], 210, "{node}");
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
    let ticks = tick_stamps(&found);
    let last_command_tick = tick_of(&ticks, last_command);
    assert!(
        last_command_tick >= 200,
        "{node}: winch commands stopped at tick {last_command_tick}"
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
    let file_time_from = |stamp: i64| along_file.range(stamp..).next().unwrap().1.1;
    let after = |stamp: i64, n: usize| ticks[tick_of(&ticks, stamp) + n];
    let stood_at = holds[stop][0].as_i64().unwrap();
    let released = holds[stop..]
        .iter()
        .find(|h| h[1] == false)
        .and_then(|h| h[0].as_i64())
        .unwrap();
    let moved_on = file_time_from(after(released, 3)) - file_time_from(after(stood_at, 1));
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
    assert_eq!(summary["ticks"], 210, "one tick each, replays left out");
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

/// The launcher SIGKILLed mid-run: the MCAP file, written as the run goes and flushed every
/// second, has no summary or footer, but reads record by record (the independent reader's
/// streaming mode): the metadata and every tick up to about a second before the kill, in order;
/// and `cdpm report` draws it, a row for each of those ticks, saying that it ends early.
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
    let stamps = tick_stamps(&found);
    // 6 s at 10 Hz, less the start-up (slow on a loaded machine) and the last unflushed second.
    assert!(stamps.len() >= 20, "{} ticks kept", stamps.len());
    // Every tick up to the cut, in order.
    assert_every_tick(&stamps, 100_000_000);
    assert!(
        found["metadata"]["cdpm_run"]
            .as_array()
            .unwrap()
            .contains(&Value::from("launch_file_text"))
    );
    // `cdpm report` draws it up to the cut, every tick kept, and says where it ends.
    let run = runs.path().join("default");
    let report = support::cdpm(&["report".as_ref(), run.as_os_str()]);
    let said = String::from_utf8_lossy(&report.stderr);
    assert!(said.contains("the recording ends early"), "{said}");
    let heights = std::fs::read_to_string(runs.path().join("default/report/heights.csv")).unwrap();
    assert_eq!(
        heights.lines().count() - 1,
        stamps.len(),
        "a heights row per tick kept"
    );
}

/// The executables a launch file starts.
fn executables_of(file: &Path) -> Vec<String> {
    let launch = LaunchFile::load(file).unwrap();
    launch.nodes.into_iter().map(|n| n.executable).collect()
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
    for node in executables_of(&file) {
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
