//! Real hardware in place of the plant: an independent Cyclone DDS peer
//! (`tests/interop/cyclone_driver.py`) announced as ros2_control's
//! `/cdpm/joint_state_broadcaster` publishes `joint_states` volatile, with positions only, on the
//! system clock, and its ideal winches and carriages go where the commands put them; the command
//! chain runs on its states, started with `joint_states_writer` naming it.

mod support;

use std::collections::BTreeMap;
use std::process::{Child, Command, Output};

use cdpm_test_harness::isolation::rerun_isolated;
use cdpm_test_harness::python;
use serde_json::Value;
use support::peers::{RunEnd, ik_error, messages_on, peer_lines_ending, stamp_ns, target_of};
use support::{floats, repo, thesis_robot};

/// The driver runs take turns: two realtime graphs and their drivers at once on a 2-core
/// machine make the driver's states late (in CI a state came two rail steps behind, and the
/// kinematics refused the tick; see docs/results.md, "Not yet here").
static ONE_DRIVER_RUN: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// The command chain on the circular trajectory, reading the driver's states, in namespace
/// `/cdpm` on `domain`.
fn command_chain(domain: &str) -> Vec<Child> {
    let file = |path: &str| repo().join(path).display().to_string();
    let robot_file = format!("robot_file:={}", file("params/robots/thesis_8cable.yaml"));
    let trajectory = format!(
        "trajectory_file:={}",
        file("params/trajectories/circular.csv")
    );
    let threshold = "threshold_m:=0.132".to_owned();
    let nodes: Vec<(&str, Vec<String>)> = vec![
        ("cdpm_trajectory", vec![trajectory]),
        (
            "cdpm_collision_monitor",
            vec![robot_file.clone(), threshold.clone()],
        ),
        ("cdpm_reconfiguration", vec![robot_file.clone(), threshold]),
        // Managed: up by itself, with no launcher to bring it up.
        (
            "cdpm_kinematics",
            vec![robot_file.clone(), "autostart:=true".to_owned()],
        ),
        ("cdpm_tension", vec![robot_file]),
    ];
    nodes
        .iter()
        .map(|(executable, parameters)| {
            let mut command = Command::new(support::node_binary(executable));
            command.args(["--ros-args", "-r", "__ns:=/cdpm"]);
            for parameter in parameters
                .iter()
                .map(String::as_str)
                .chain(["joint_states_writer:=/cdpm/joint_state_broadcaster"])
            {
                command.args(["-p", parameter]);
            }
            command
                .env("ROS_DOMAIN_ID", domain)
                .stdout(std::process::Stdio::null())
                .spawn()
                .unwrap()
        })
        .collect()
}

/// The driver with `arguments` on `domain`, its robot at the circle's start.
fn driver(domain: &str, arguments: &[&str]) -> Command {
    let robot = thesis_robot();
    let start = [3.0, 3.5, 4.0, 0.0, 0.0, 0.0, 1.0];
    let heights = robot.home_heights();
    let lengths =
        cdpm_core::CableGeometry::compute(&robot, &support::peers::pose_of(&start), &heights)
            .lengths;
    let cables: Vec<&str> = robot.cables.iter().map(|c| c.name.as_str()).collect();
    let mut command = python::command();
    command
        .arg(repo().join("tests/interop/cyclone_driver.py"))
        .args(["--domain", domain, "--cables", &cables.join(",")])
        .args(["--lengths", &serde_json::to_string(&lengths).unwrap()])
        .args(["--heights", &serde_json::to_string(&heights).unwrap()])
        .args(arguments);
    command
}

/// Runs `driver` beside the `running` nodes (then stopped); the JSON lines it printed.
fn driver_run(mut running: Vec<Child>, mut driver: Command) -> Vec<Value> {
    let peer: Output = driver
        .output()
        .unwrap_or_else(|e| panic!("{} ({e})", python::hint()));
    for node in &mut running {
        node.kill().ok();
        node.wait().ok();
    }
    assert!(
        peer.status.success(),
        "{}",
        String::from_utf8_lossy(&peer.stderr)
    );
    String::from_utf8_lossy(&peer.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

/// The messages on `topic` the driver read, by stamp.
fn by_stamp<'a>(lines: &'a [Value], topic: &str) -> BTreeMap<i64, &'a Value> {
    messages_on(lines, topic)
        .into_iter()
        .map(|m| (stamp_ns(m), m))
        .collect()
}

/// The chain reads the driver's states, and commands the circle: every winch command of a tick
/// on time (its state showing the tick before's commands) is the IK of that tick's commanded
/// pose with that tick's carriages (to 1e-9 m), and the platform moves.
#[test]
fn a_volatile_position_only_driver_drives_the_command_chain() {
    let _alone = ONE_DRIVER_RUN.lock();
    if rerun_isolated(
        "a_volatile_position_only_driver_drives_the_command_chain",
        "",
    ) {
        return;
    }
    let robot = thesis_robot();
    let lines = driver_run(command_chain("80"), driver("80", &["--seconds", "8"]));
    let (poses, rails, winches) = (
        by_stamp(&lines, "pose_cmd"),
        by_stamp(&lines, "rail_cmd"),
        by_stamp(&lines, "winch_cmd"),
    );
    // The driver is on its own clock: a state written before the last tick's commands came
    // shows older carriages, and the prediction rightly differs from rail_cmd. A tick is on time
    // when its state and the one before show the commands of the ticks before them.
    let states: Vec<(i64, Option<i64>)> = lines
        .iter()
        .filter_map(|l| {
            let state = l.get("state")?;
            Some((state["stamp_ns"].as_i64()?, state["rail_cmd_ns"].as_i64()))
        })
        .collect();
    let on_time: std::collections::BTreeSet<i64> = states
        .windows(3)
        .filter(|w| w[2].1 == Some(w[1].0) && w[1].1 == Some(w[0].0))
        .map(|w| w[2].0)
        .collect();
    let mut xs = Vec::new();
    for (stamp, winch) in &winches {
        let (Some(pose), Some(rail)) = (poses.get(stamp), rails.get(stamp)) else {
            continue;
        };
        if !on_time.contains(stamp) {
            continue;
        }
        let target = target_of(pose);
        let error = ik_error(
            &robot,
            &target,
            &floats(&rail["height"]),
            &floats(&winch["length"]),
        );
        assert!(
            error <= 1e-9,
            "tick at {stamp} ns: winch lengths off the IK by {error:e} m"
        );
        xs.push(target[0]);
    }
    assert!(
        xs.len() >= 40,
        "{} ticks commanded on time on the driver's states in 8 s at 10 Hz",
        xs.len()
    );
    assert!(
        travel(&xs) > 0.1,
        "the platform moved {} m along x",
        travel(&xs)
    );
}

fn travel(xs: &[f64]) -> f64 {
    xs.iter().copied().fold(f64::MIN, f64::max) - xs.iter().copied().fold(f64::MAX, f64::min)
}

/// `launch_scripts/hardware_ros2_control.yaml`, with a ros2_control stack behind
/// `cdpm_command_guard`: the driver takes only the guard's set-points (std_msgs/Float64MultiArray
/// on `forward_position_controller/commands`, as a position forward_command_controller), and
/// resets the guard's e-stop, which the launcher leaves to a person, until it succeeds once the
/// launcher has brought the guard up; its times count from that release, not from a start whose
/// distance to it varies. Every set-point it gets is a tick's winch command with
/// the carriages that tick's lengths were computed for, the IK of its commanded pose (to 1e-9 m),
/// and the platform follows the circle. While its state is out of limits (a carriage reported 1 m
/// below its rail) no set-point comes; once it presses the e-stop, every set-point is the same
/// hold, where the robot stands.
#[test]
fn behind_the_command_guard_a_ros2_control_stack_follows_and_its_bad_state_or_estop_stop_it() {
    let _alone = ONE_DRIVER_RUN.lock();
    if rerun_isolated(
        "behind_the_command_guard_a_ros2_control_stack_follows_and_its_bad_state_or_estop_stop_it",
        "",
    ) {
        return;
    }
    const BAD_FROM_S: f64 = 4.0;
    const BAD_UNTIL_S: f64 = 5.0;
    const ESTOP_AT_S: f64 = 7.0;
    let robot = thesis_robot();
    let z_min = robot.cables[0].z_limits.min.to_string();
    let (bad_from, bad_until, estop_at) = (
        BAD_FROM_S.to_string(),
        BAD_UNTIL_S.to_string(),
        ESTOP_AT_S.to_string(),
    );
    let runs = tempfile::tempdir().unwrap();
    let file = repo().join("launch_scripts/hardware_ros2_control.yaml");
    let launcher = support::launcher_for(&file, runs.path(), "81")
        .spawn()
        .unwrap();
    let mut driver = driver(
        "81",
        &[
            "--commands",
            "forward",
            "--commands-topic",
            "forward_position_controller/commands",
            "--seconds",
            "9",
            "--bad-state",
            &bad_from,
            &bad_until,
            "--z-min",
            &z_min,
            "--estop-at",
            &estop_at,
        ],
    );
    let lines = peer_lines_ending(launcher, &mut driver, RunEnd::AfterThePeer);
    let (poses, winches) = (by_stamp(&lines, "pose_cmd"), by_stamp(&lines, "winch_cmd"));
    let n = robot.cable_count();
    // Each set-point with where the robot stood when it came (the newest state before it).
    let mut standing = Vec::new();
    let set_points: Vec<(f64, Vec<f64>, Vec<f64>)> = lines
        .iter()
        .filter_map(|l| {
            if let Some(position) = l.get("state").and_then(|s| s.get("position")) {
                standing = floats(position);
            }
            (l["topic"] == "hardware_commands").then(|| {
                let after_s = l["after_s"].as_f64().unwrap();
                (after_s, floats(&l["message"]["data"]), standing.clone())
            })
        })
        .collect();
    let close = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| (x - y).abs() <= 1e-12);
    let (mut holds, mut xs) = (0, Vec::new());
    for (after_s, data, stood) in set_points.iter().filter(|(t, _, _)| *t < BAD_FROM_S) {
        assert_eq!(data.len(), 2 * n, "a length and a height per cable");
        // Until the reset, and on any stop, where the robot stands.
        if close(stood, data) {
            holds += 1;
            continue;
        }
        let (lengths, heights) = data.split_at(n);
        let (stamp, _) = winches
            .iter()
            .find(|(_, w)| close(&floats(&w["length"]), lengths))
            .unwrap_or_else(|| {
                panic!("the set-point at {after_s} s is neither a hold nor a tick's winch_cmd")
            });
        let target = target_of(poses[stamp]);
        let error = ik_error(&robot, &target, heights, lengths);
        assert!(
            error <= 1e-9,
            "the set-point at {after_s} s is off the IK of its tick by {error:e} m"
        );
        xs.push(target[0]);
    }
    assert!(
        xs.len() >= 20,
        "{} set-points moved the robot before the bad state ({holds} held it)",
        xs.len()
    );
    assert!(
        travel(&xs) > 0.05,
        "the platform moved {} m along x",
        travel(&xs)
    );
    // A set-point in flight when the first bad state was written may still come.
    let while_bad = set_points
        .iter()
        .filter(|(t, _, _)| (BAD_FROM_S + 0.15..BAD_UNTIL_S).contains(t))
        .count();
    assert_eq!(while_bad, 0, "set-points while the state was out of limits");
    let pressed_s = lines
        .iter()
        .find_map(|l| l["estop_after_s"].as_f64())
        .expect("the e-stop was pressed");
    let held: Vec<&Vec<f64>> = set_points
        .iter()
        .filter(|(t, _, _)| *t > pressed_s + 0.15)
        .map(|(_, data, _)| data)
        .collect();
    assert!(
        held.len() >= 10,
        "{} set-points after the e-stop",
        held.len()
    );
    assert!(
        held.iter().all(|data| close(data, held[0])),
        "the robot moved after the e-stop"
    );
}
