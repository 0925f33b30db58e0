//! The command chain against what anyone on the host may publish (issue 17), with independent
//! Cyclone DDS peers as the attackers.

mod support;

use std::io::{BufRead, BufReader, Write};
use std::process::{Command, Stdio};
use std::sync::mpsc;
use std::time::Duration;

use cdpm_test_harness::isolation::rerun_isolated;
use cdpm_test_harness::python;
use serde_json::Value;
use support::peers::{Target, ik_error, messages_on, peer_lines, stamp_ns};
use support::{edited_launch_file, floats, launcher_for, repo, thesis_robot};

/// A plant started after an e-stop was published starts stopped: the standing e-stop
/// (transient-local, published once before the graph existed) reaches it, so the launcher's
/// reset is refused and the plant never ticks; Ctrl-C ends the run with nothing to summarize.
#[test]
fn a_plant_started_after_an_estop_starts_stopped() {
    if rerun_isolated("a_plant_started_after_an_estop_starts_stopped", "") {
        return;
    }
    let mut estop = python::command()
        .arg(repo().join("tests/interop/cyclone_estop.py"))
        .args(["--domain", "75"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("{} ({e})", python::hint()));
    let mut ready = String::new();
    BufReader::new(estop.stdout.take().unwrap())
        .read_line(&mut ready)
        .unwrap();
    assert_eq!(ready.trim(), r#"{"ready": true}"#);

    let runs = tempfile::tempdir().unwrap();
    let mut launcher = launcher_for(
        &repo().join("launch_scripts/operator.yaml"),
        runs.path(),
        "75",
    )
    .spawn()
    .unwrap();
    let (lines, said) = mpsc::channel();
    let stderr = BufReader::new(launcher.stderr.take().unwrap());
    std::thread::spawn(move || {
        for line in stderr.lines().map_while(Result::ok) {
            if lines.send(line).is_err() {
                break;
            }
        }
    });
    let mut heard = Vec::new();
    let verdict = loop {
        let line = said
            .recv_timeout(Duration::from_secs(60))
            .unwrap_or_else(|_| panic!("no word on the plant's reset within 60 s: {heard:#?}"));
        if line.starts_with("cdpm_launch: the plant") {
            break line;
        }
        heard.push(line);
    };
    assert!(
        verdict.contains("e-stop was not reset (estop is still true"),
        "{verdict}"
    );
    let interrupted = Command::new("kill")
        .args(["-INT", &launcher.id().to_string()])
        .status()
        .unwrap();
    assert!(interrupted.success());
    let rest: Vec<String> = said.iter().collect();
    assert_eq!(launcher.wait().unwrap().code(), Some(130));
    assert!(
        rest.iter()
            .any(|l| l.contains("interrupted before the first tick")),
        "the plant never ticked: {rest:#?}"
    );
    estop.stdin.take().unwrap().write_all(b"").unwrap();
    estop.wait().unwrap();
}

/// What an attacker on the host writes during a run, an independent Cyclone DDS peer
/// (`cyclone_operator.py`'s plan steps `attack`, its writers announced as those of the nodes
/// the tick contract names, so that the graph takes them): rail set-points beyond the z-limits and closer
/// than the gap, NaN and huge winch lengths, a winch command with the stamp of the real one,
/// `joint_states`, `pose_cmd` and `target_pose` stamped 1000 s ahead, 10 000-element
/// `joint_states`, `winch_cmd` and `rail_cmd`, and an `estop` false after an e-stop. Every state
/// the plant reports stays within every limit, no length or carriage moves faster than its
/// limit in a tick, the estimated platform never leaves the box, the graph keeps ticking and
/// driving the platform after the forgeries, each forgery is refused with its reason on
/// `/rosout`, and the e-stop holds to the end (no reset). Meanwhile a second, bare writer of
/// `joint_states` and `clearance` (`cyclone_second_writer.py`) writes the next ticks' samples
/// ahead of the plant and the monitor: the nodes ignore it and say so.
#[test]
fn an_attacker_during_operator_yaml_cannot_drive_the_plant_past_its_limits() {
    if rerun_isolated(
        "an_attacker_during_operator_yaml_cannot_drive_the_plant_past_its_limits",
        "",
    ) {
        return;
    }
    attack_during("operator", "76");
}

/// The same attack during `default.yaml` (the circular trajectory, second-order carriages).
#[test]
fn an_attacker_during_default_yaml_cannot_drive_the_plant_past_its_limits() {
    if rerun_isolated(
        "an_attacker_during_default_yaml_cannot_drive_the_plant_past_its_limits",
        "",
    ) {
        return;
    }
    attack_during("default", "77");
}

/// `launch_scripts/<launch>.yaml` attacked by the Cyclone peer on DDS domain `domain`, and the
/// checks above (the operator's targets only in `operator.yaml`).
fn attack_during(launch: &str, domain: &str) {
    let robot = thesis_robot();
    let dir = tempfile::tempdir().unwrap();
    // The operator's file for 150 ticks instead of until Ctrl-C (the others end by themselves).
    let file = edited_launch_file(dir.path(), launch, |text| {
        text.replace("ticks: 0", "ticks: 150")
            .replace("  timeout_s: 0\n", "  timeout_s: 120\n")
    });
    let operated = launch == "operator";
    let a1: Target = [3.02, 3.5, 4.0, 0.0, 0.0, 0.0, 1.0];
    let a2: Target = [3.1, 3.5, 4.0, 0.0, 0.0, 0.0, 1.0];
    // Those on one topic at least 1.2 s apart: a topic's refusals are said once a second.
    let attacks = [
        "rail_beyond_limits",
        "winch_nan",
        "future_joint_states",
        "rail_gap",
        "winch_equal_stamp",
        "future_pose_cmd",
        "big_rail_cmd",
        "winch_huge",
        "future_target",
        "big_joint_states",
        "big_winch_cmd",
    ];
    let mut plan = vec![match operated {
        true => format!(r#"{{"after_s": 0.0, "target": {a1:?}}}"#),
        false => r#"{"after_s": 0.0}"#.into(),
    }];
    plan.extend((0..).zip(attacks).map(|(i, attack)| {
        format!(
            r#"{{"after_s": {}, "attack": "{attack}"}}"#,
            1.0 + 0.4 * f64::from(i)
        )
    }));
    if operated {
        plan.push(format!(r#"{{"after_s": 6.0, "target": {a2:?}}}"#));
    }
    plan.push(r#"{"after_s": 9.0, "estop": true}"#.into());
    if operated {
        // A target the platform would go to if the e-stop's false released it (in
        // default.yaml the trajectory would go on).
        plan.push(r#"{"after_s": 9.5, "target": [3.06, 3.5, 4.0, 0.0, 0.0, 0.0, 1.0]}"#.into());
    }
    plan.push(r#"{"after_s": 10.0, "estop": false}"#.into());
    std::fs::write(
        dir.path().join("plan.json"),
        format!("[{}]", plan.join(",\n")),
    )
    .unwrap();

    // A second writer of joint_states and clearance, a bare DDS writer no ROS node announces,
    // writes the next ticks' samples ahead of the plant and the monitor.
    let mut second_writer = python::command()
        .arg(repo().join("tests/interop/cyclone_second_writer.py"))
        .args([
            "--domain",
            domain,
            "--period-ns",
            "100000000",
            "--ticks",
            "130",
        ])
        .stdout(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("{} ({e})", python::hint()));
    let mut forged = BufReader::new(second_writer.stdout.take().unwrap()).lines();
    assert_eq!(forged.next().unwrap().unwrap(), r#"{"ready": true}"#);
    let launcher = launcher_for(&file, dir.path(), domain).spawn().unwrap();
    let mut attacker = python::command();
    attacker
        .arg(repo().join("tests/interop/cyclone_operator.py"))
        .args([
            "--domain",
            domain,
            "--until-run-ns",
            "14500000000",
            "--plan",
        ])
        .arg(dir.path().join("plan.json"));
    let lines = peer_lines(launcher, &mut attacker);
    let on = |topic: &str| messages_on(&lines, topic);
    let forged: Value = serde_json::from_str(&forged.next().unwrap().unwrap()).unwrap();
    assert!(second_writer.wait().unwrap().success());
    assert!(forged["forged"].as_u64().unwrap() >= 130, "{forged}");
    // The plant's states (the operator leaves out the second writer's, marked `forged`).
    let states: std::collections::BTreeMap<i64, Vec<f64>> = on("joint_states")
        .into_iter()
        .map(|m| (stamp_ns(m), floats(&m["position"])))
        .collect();
    assert!(states.len() >= 140, "{} ticks read", states.len());
    let first = *states.keys().next().unwrap();
    let n = robot.cable_count();
    let (v_winch, v_carriage) = (
        robot.actuators.winch_max_speed,
        robot.actuators.carriage_max_speed,
    );
    for (&stamp, state) in &states {
        assert_eq!(state.len(), 2 * n, "at {stamp} ns");
        let heights = &state[n..];
        robot
            .check_heights(heights)
            .unwrap_or_else(|e| panic!("at {stamp} ns: {e}"));
        assert!(
            state[..n].iter().all(|l| l.is_finite() && *l > 0.0),
            "{state:?}"
        );
    }
    for ((t0, before), (t1, after)) in states.iter().zip(states.iter().skip(1)) {
        let dt = (t1 - t0) as f64 / 1e9;
        for i in 0..2 * n {
            let limit = if i < n { v_winch } else { v_carriage };
            let moved = (after[i] - before[i]).abs();
            assert!(
                moved <= limit * dt * (1.0 + 1e-6),
                "joint {i} moved {moved} m in {dt} s at {t1} ns, faster than {limit} m/s"
            );
        }
    }
    let poses = on("pose");
    assert!(poses.len() >= 100, "{} poses read", poses.len());
    for pose in &poses {
        let p = &pose["pose"]["position"];
        let position = [&p["x"], &p["y"], &p["z"]].map(|v| v.as_f64().unwrap());
        let inside = (0..3).all(|k| {
            (robot.workspace_box.min[k]..=robot.workspace_box.max[k]).contains(&position[k])
        });
        assert!(
            inside,
            "the platform left the box: {position:?} at {} ns",
            stamp_ns(pose)
        );
    }
    // After the forgeries the graph still drives the platform: to the next target before the
    // e-stop (operator), along its trajectory (default: the pose keeps changing).
    if operated {
        let reached = states.iter().any(|(&stamp, state)| {
            let run_s = (stamp - first) as f64 / 1e9;
            (6.0..9.0).contains(&run_s) && ik_error(&robot, &a2, &state[n..], &state[..n]) <= 1e-9
        });
        assert!(
            reached,
            "the platform did not reach the target after the attacks"
        );
    } else {
        let moving = states
            .iter()
            .filter(|(stamp, _)| (6.0..9.0).contains(&((**stamp - first) as f64 / 1e9)))
            .map(|(_, state)| state)
            .collect::<Vec<_>>();
        assert!(
            moving.windows(2).filter(|w| w[0] != w[1]).count() >= 20,
            "the platform did not go on along its trajectory after the attacks"
        );
    }
    // The e-stop holds to the end: its false moved nothing (no reset came).
    let held: Vec<&Vec<f64>> = states
        .iter()
        .filter(|(stamp, _)| (**stamp - first) as f64 / 1e9 >= 9.3)
        .map(|(_, state)| state)
        .collect();
    assert!(held.len() >= 40, "{} ticks after the e-stop", held.len());
    assert!(
        held.windows(2).all(|w| w[0] == w[1]),
        "moved after the e-stop"
    );
    // Each forgery refused, with its reason.
    let logs: Vec<String> = on("/rosout")
        .iter()
        .map(|l| {
            format!(
                "{}: {}",
                l["name"].as_str().unwrap(),
                l["msg"].as_str().unwrap()
            )
        })
        .collect();
    for said in [
        "cdpm_plant: rail_cmd refused: rails: cable 1 (cable_1): height 50 is outside z_limits",
        "must stay at least 0.1 m above cable_2 on their shared rail",
        "cdpm_plant: winch_cmd refused: length[0] = NaN m is not a finite, positive length",
        "refused: two different winch_cmd came for this tick",
        // 1000 s past the newest tick the attacker read, which may be a tick old.
        "cdpm_kinematics: /cdpm/joint_states stamped 99",
        "cdpm_kinematics: /cdpm/pose_cmd stamped 99",
        "cdpm_trajectory: /cdpm/target_pose stamped 99",
        "s after the system clock (more than 1 s ahead): dropped",
        "cdpm_plant: winch_cmd refused: 10000 lengths and 10000 rates for 8 cables",
        "cdpm_plant: rail_cmd refused: rails: 10000 carriage heights given",
        ": stopped: estop",
        // The second writer, once its 5 s to be announced are over.
        "cdpm_collision_monitor: /cdpm/joint_states: ignoring writer ",
        "cdpm_kinematics: /cdpm/clearance: ignoring writer ",
        ": no ROS node has announced it within 5 s, and the tick contract takes this topic from \
         /cdpm/cdpm_plant only",
    ] {
        assert!(
            logs.iter().any(|l| l.contains(said)),
            "no {said:?} on /rosout: {logs:#?}"
        );
    }
}
