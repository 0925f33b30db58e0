//! The graph in lockstep over DDS against the offline models. `cdpm_launch
//! launch_scripts/thesis_circular.yaml`, as processes and composed: the summary computed from the
//! recorded messages equals `cdpm simulate` on the same inputs (ticks, events and carriage heights
//! exactly, floats within 1e-9), twice in a row each; and the MCAP file decodes with the
//! independent Python readers (`tests/interop/read_mcap.py`): one joint_states per tick, 16
//! joints each, and on `/tf` the platform at each tick's `pose` and each carriage at its
//! `joint_states` height on its rail, every tick. Second-order carriages keep the platform on its path; the predictive rule spends
//! no tick below the threshold, with second-order carriages too, as offline; a lockstep run missing a
//! command aborts.

mod support;

use std::path::Path;

use cdpm_core::carriages::RailModelKind;
use cdpm_core::predictive::PredictiveConfig;
use cdpm_core::simulate::{Policy, SimOptions, simulate_with};
use cdpm_core::trajectory::Trajectory;
use cdpm_test_harness::isolation::rerun_isolated;
use serde_json::Value;
use support::offline::{circular_offline, differences};
use support::{edited_launch_file, floats, launcher_for, read_mcap, repo};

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
    support::views::check_frames(&found, 200);
    support::bag::check_bag(path.parent().unwrap(), &found);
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
    let reference = circular_offline();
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
    assert_ne!(summary["clearance"], circular_offline()["clearance"]);
    // The commanded lengths fit the lagging carriages to the forward kinematics' precision:
    // the plant's fk_residual_tolerance_m (1e-6 m) has a margin of 1e6 at least. (Its last
    // line says; a lockstep run is over before its diagnostics are published again.)
    let found = read_mcap(&dir.path().join("thesis_circular/run.mcap"));
    let last_line = found["rosout"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|line| line[0] == "cdpm.cdpm_plant")
        .filter_map(|line| line[1].as_str())
        .find(|m| m.starts_with("ran 200 ticks"))
        .unwrap_or_else(|| panic!("no last line of the plant: {}", found["rosout"]));
    let residual: f64 = last_line
        .split("largest FK residual ")
        .nth(1)
        .and_then(|rest| rest.split(' ').next())
        .and_then(|r| r.parse().ok())
        .unwrap_or_else(|| panic!("{last_line}"));
    assert!(residual <= 1e-12, "largest FK residual {residual} m");
}

/// One of the thesis' three runs over DDS in lockstep, `ticks` long, with the carriages of
/// `rails` (composed, so quick), under the thesis rule or the predictive one.
fn rule_run(
    dir: &Path,
    (trajectory, threshold, ticks): (&str, f64, usize),
    policy: &str,
    rails: &str,
) -> Value {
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
             ticks: {ticks}, rail_model: {rails}, initial_pose: [{start}]}}
  - executable: cdpm_trajectory
    params: {{trajectory_file: params/trajectories/{trajectory}.csv}}
  - executable: cdpm_collision_monitor
    params: {{robot_file: *robot, threshold_m: {threshold}}}
  - executable: cdpm_reconfiguration
    params: {{robot_file: *robot, rail_model: {rails}, {rule}}}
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

/// The offline run of `trajectory` under the predictive rule with second-order carriages.
fn predictive_offline(trajectory: &str, threshold: f64) -> Value {
    let robot = support::thesis_robot();
    let file = repo().join(format!("params/trajectories/{trajectory}.csv"));
    let rails = RailModelKind::SecondOrder;
    let policy = Policy::Predictive(PredictiveConfig {
        rails,
        ..PredictiveConfig::new(threshold)
    });
    let options = SimOptions {
        rails,
        ..SimOptions::default()
    };
    let trajectory = Trajectory::load(file).unwrap();
    let run = simulate_with(
        &robot,
        &trajectory,
        &policy,
        &robot.home_heights(),
        &options,
    );
    support::offline::summary_as_launched(&robot, run.summary)
}

/// Issues 7 and 18 over DDS. With second-order carriages the predictive rule, which predicts
/// them, keeps every tick of the three runs clear (the circular one waits at its start for the
/// carriages), none infeasible, the platform on its path; the run equals the offline one with
/// `--rail-model second_order` (ticks, events exactly, floats within 1e-9). The thesis rule
/// has ticks below on each. Ideal carriages travel to their start heights within the same
/// speed and acceleration: no ticks below either.
#[test]
fn the_predictive_rule_over_dds_keeps_every_tick_clear_and_equals_the_offline_run() {
    if rerun_isolated(
        "the_predictive_rule_over_dds_keeps_every_tick_clear_and_equals_the_offline_run",
        "",
    ) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let below = |s: &Value| s["clearance"]["ticks_below_threshold"].as_u64().unwrap();
    let ideal = rule_run(dir.path(), ("circular", 0.132, 200), "predictive", "ideal");
    assert_eq!(ideal["policy"], "predictive");
    assert_eq!(below(&ideal), 0);
    for (trajectory, threshold) in [
        ("circular", 0.132),
        ("sinusoidal", 0.118),
        ("random", 0.119),
    ] {
        let run = (trajectory, threshold, 200);
        let thesis = rule_run(dir.path(), run, "thesis", "second_order");
        assert!(
            below(&thesis) > 0,
            "{trajectory}: the thesis rule reacts late"
        );
        let offline = predictive_offline(trajectory, threshold);
        let ticks = offline["ticks"].as_u64().unwrap() as usize;
        let run = (trajectory, threshold, ticks);
        let predictive = rule_run(dir.path(), run, "predictive", "second_order");
        let mut found = Vec::new();
        differences(&offline, &predictive, "", 1e-9, &mut found);
        assert!(found.is_empty(), "{trajectory}: {found:#?}");
        assert_eq!(below(&predictive), 0, "{trajectory}");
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
        let waited = predictive["clearance"]["prepositioning_s"]
            .as_f64()
            .unwrap();
        assert_eq!(
            waited > 0.0,
            trajectory == "circular",
            "{trajectory}: {waited} s"
        );
    }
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

/// A second writer of `joint_states` and `clearance` (an independent Cyclone DDS peer,
/// `tests/interop/cyclone_second_writer.py`) writes each of the next three ticks' samples before
/// the plant and the monitor do, stamped as theirs will be: carriages 0.2 m off, and nobody
/// near; it announces its writers as those of a ROS node `/cdpm/intruder`. Every node takes these
/// topics from the node the tick contract names only, so the run is the offline one to 1e-9, and
/// each reader says once that it ignores the writer. (A bare DDS writer no node announces is
/// ignored too, after `UNKNOWN_WRITER_GRACE`, longer than this run: `cdpm_ros::writers`' tests.)
#[test]
fn a_second_writer_of_per_tick_topics_changes_nothing() {
    if rerun_isolated("a_second_writer_of_per_tick_topics_changes_nothing", "") {
        return;
    }
    let mut forger = cdpm_test_harness::python::command()
        .arg(repo().join("tests/interop/cyclone_second_writer.py"))
        .args([
            "--domain",
            "79",
            "--period-ns",
            "100000000",
            "--ticks",
            "150",
        ])
        .args(["--announce-as", "/cdpm/intruder"])
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("{} ({e})", cdpm_test_harness::python::hint()));
    let mut lines = std::io::BufRead::lines(std::io::BufReader::new(forger.stdout.take().unwrap()));
    let ready = lines.next().unwrap().unwrap();
    assert_eq!(ready, r#"{"ready": true}"#);

    let runs = tempfile::tempdir().unwrap();
    let summary = run_launch(&[], runs.path(), "79");
    let forged: Value = serde_json::from_str(&lines.next().unwrap().unwrap()).unwrap();
    assert!(forger.wait().unwrap().success());
    assert!(forged["forged"].as_u64().unwrap() >= 150, "{forged}");

    let mut found = Vec::new();
    differences(&circular_offline(), &summary, "", 1e-9, &mut found);
    assert!(found.is_empty(), "{}", found.join("\n"));
    let recorded = read_mcap(&runs.path().join("thesis_circular/run.mcap"));
    let rosout = recorded["rosout"].as_array().unwrap();
    for (node, topic) in [
        ("cdpm_trajectory", "joint_states"),
        ("cdpm_collision_monitor", "joint_states"),
        ("cdpm_reconfiguration", "joint_states"),
        ("cdpm_reconfiguration", "clearance"),
        ("cdpm_kinematics", "joint_states"),
        ("cdpm_kinematics", "clearance"),
        ("cdpm_tension", "joint_states"),
    ] {
        let said: Vec<&Value> = rosout
            .iter()
            .filter(|line| {
                line[0] == format!("cdpm.{node}")
                    && line[1]
                        .as_str()
                        .is_some_and(|m| m.starts_with(&format!("/cdpm/{topic}: ignoring writer ")))
            })
            .collect();
        // Once per subscription (the kinematics reads joint_states twice).
        assert!(
            !said.is_empty(),
            "{node} did not report the writer on {topic}"
        );
        for line in said {
            assert!(
                line[1]
                    .as_str()
                    .unwrap()
                    .contains(": it is /cdpm/intruder's"),
                "{line}"
            );
        }
    }
}
