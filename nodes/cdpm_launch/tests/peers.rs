//! Independent DDS peers on the graph: a Cyclone DDS operator driving the platform, the same
//! operator over a lossy, bursty relay, and a C++ peer on eProsima Fast DDS.

mod support;

use std::process::Command;

use cdpm_test_harness::isolation::rerun_isolated;
use cdpm_test_harness::python;
use serde_json::Value;
use support::peers::{
    RunEnd, Target, ik_error, messages_on, peer_lines, peer_lines_ending, stamp_ns, target_of,
};
use support::{edited_launch_file, floats, launcher_for, repo, thesis_robot};

/// `launch_scripts/operator.yaml` with an independent operator on the graph
/// (`tests/interop/cyclone_operator.py`, Cyclone DDS): it reads joint_states and the commands
/// during the run, and its target poses drive the platform: every winch command is the IK of
/// its pose with the commanded carriages (to 1e-9). A NaN, an out-of-box and a too-fast target
/// are refused with the reason on /rosout while the nodes keep serving; the e-stop latches: a
/// reset while it is still true is refused, releasing it (`estop` false) moves nothing, and only
/// the peer's `~/reset_estop` call (std_srvs/Trigger) lets the platform go on to the next target.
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
            .replace("  timeout_s: 0\n", "  timeout_s: 120\n")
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
            {{"after_s": 5.5, "reset": true}},
            {{"after_s": 6.5, "estop": false}},
            {{"after_s": 8.0, "reset": true}}]"#,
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
        .args(["--domain", "74", "--until-run-ns", "14500000000", "--plan"])
        .arg(dir.path().join("plan.json"));
    let lines = peer_lines(launcher, &mut operator);
    let on = |topic: &str| messages_on(&lines, topic);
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
    // Pressed at 4.5 s, released at 6.5 s, reset at 8 s: held for about 35 ticks, not 20.
    assert!(
        held.len() >= 30,
        "held for {} ticks of the 3.5 s from the e-stop to its reset",
        held.len()
    );
    // Every client of the service reads every answer: the launcher's at the start come first.
    let answers: Vec<(bool, &str)> = on("reset_estop")
        .iter()
        .map(|a| {
            (
                a["success"].as_bool().unwrap(),
                a["message"].as_str().unwrap(),
            )
        })
        .collect();
    let launchers = answers
        .iter()
        .position(|(_, message)| message.contains("not reset since the plant started"))
        .expect("the launcher's reset at the start");
    assert_eq!(
        answers[launchers + 1..],
        [
            (
                false,
                "estop is still true: release it (publish false), then reset"
            ),
            (true, "released (latched by estop)"),
        ],
        "the plant's answers to the peer's resets"
    );
    // The operator reads every tick from the first (transient-local): tick k is the k-th.
    let ticks: Vec<&Value> = joint_states.values().copied().collect();
    for &tick in &held {
        let tick = usize::try_from(tick).unwrap();
        let (before, after) = (ticks.get(tick), ticks.get(tick + 1));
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

/// The stamp and x of each target the operator peer sent (`--log-sent`): its targets move or
/// differ along x.
fn sent_targets(lines: &[Value]) -> Vec<(i64, f64)> {
    lines
        .iter()
        .filter_map(|l| {
            let sent = l.get("sent")?;
            Some((sent["stamp_ns"].as_i64()?, sent["target"][0].as_f64()?))
        })
        .collect()
}

/// The x of each `pose_cmd` the peer read, by its stamp.
fn commanded_x(lines: &[Value]) -> std::collections::BTreeMap<i64, f64> {
    lines
        .iter()
        .filter(|l| l["topic"] == "pose_cmd")
        .map(|l| (stamp_ns(&l["message"]), target_of(&l["message"])[0]))
        .collect()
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
            .replace("  timeout_s: 0\n", "  timeout_s: 120\n")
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
        .args(["--domain", "75", "--until-run-ns", "10000000000"])
        .args(["--target-topic", "operator_target", "--period", "0.05"])
        .args(["--stamp", "graph", "--log-sent", "--plan"])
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
    let sent = sent_targets(&lines);
    assert!(sent.len() > 100, "{} targets sent", sent.len());
    let poses = commanded_x(&lines);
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

/// An operator's device on the same host stamps its `target_pose` with the system clock, as a
/// ROS node does by default, and a realtime run is on that clock too: during `operator.yaml`, a
/// Cyclone DDS peer sends a fresh target, then one stamped 1 s in the past (older than
/// `target_timeout_s`, 0.5 s, when it arrives), then a fresh one. The fresh ones are commanded
/// within the timeout of their stamps, by the ticks' own stamps; the old one never is, and the
/// platform stands at the first meanwhile.
#[test]
fn targets_stamped_on_the_system_clock_are_aged_by_their_stamps() {
    if rerun_isolated(
        "targets_stamped_on_the_system_clock_are_aged_by_their_stamps",
        "",
    ) {
        return;
    }
    const TIMEOUT_NS: i64 = 500_000_000;
    let dir = tempfile::tempdir().unwrap();
    let file = repo().join("launch_scripts/operator.yaml");
    let fresh: Target = [3.03, 3.5, 4.0, 0.0, 0.0, 0.0, 1.0];
    let old: Target = [3.06, 3.5, 4.0, 0.0, 0.0, 0.0, 1.0];
    let again: Target = [3.09, 3.5, 4.0, 0.0, 0.0, 0.0, 1.0];
    let plan = format!(
        r#"[{{"after_s": 0.0, "target": {fresh:?}}},
            {{"after_s": 2.0, "target": {old:?}, "stamp_age_s": 1.0}},
            {{"after_s": 4.0, "target": {again:?}}}]"#
    );
    std::fs::write(dir.path().join("plan.json"), plan).unwrap();
    let launcher = launcher_for(&file, dir.path(), "76").spawn().unwrap();
    let mut operator = python::command();
    operator
        .arg(repo().join("tests/interop/cyclone_operator.py"))
        .args(["--domain", "76", "--until-run-ns", "8000000000"])
        .args(["--stamp", "system", "--log-sent", "--plan"])
        .arg(dir.path().join("plan.json"));
    let lines = peer_lines_ending(launcher, &mut operator, RunEnd::AfterThePeer);

    let sent = sent_targets(&lines);
    let poses: Vec<(i64, f64)> = commanded_x(&lines).into_iter().collect();
    assert!(poses.len() >= 60, "{} pose_cmd read", poses.len());
    let commanded = |x: f64| poses.iter().filter(move |(_, p)| *p == x).map(|(t, _)| *t);
    assert!(
        commanded(old[0]).next().is_none(),
        "the target stamped 1 s old was commanded"
    );
    for target in [fresh, again] {
        let first_tick = commanded(target[0])
            .min()
            .unwrap_or_else(|| panic!("{target:?} was never commanded"));
        // The newest sample of that target sent by then: its stamp is on the ticks' clock.
        let stamp = sent
            .iter()
            .filter(|(stamp, x)| *x == target[0] && *stamp <= first_tick)
            .map(|(stamp, _)| *stamp)
            .max()
            .unwrap_or_else(|| {
                panic!("{target:?} commanded at {first_tick} ns before it was sent")
            });
        assert!(
            first_tick - stamp <= TIMEOUT_NS,
            "{target:?} commanded at {first_tick} ns, stamped {stamp} ns"
        );
    }
    // While the old target streamed, the platform stood at the fresh one.
    let old_sent = sent.iter().filter(|(_, x)| *x == old[0]).count();
    assert!(old_sent >= 10, "{old_sent} old targets sent");
    let again_from = commanded(again[0]).min().unwrap();
    let stood = commanded(fresh[0]).filter(|t| *t < again_from).count();
    assert!(stood >= 30, "the first target commanded for {stood} ticks");
}

/// ROS 2's default middleware on the other side: a C++ peer on eProsima Fast DDS
/// (`tests/interop/fastdds/`: types from IDL written for the ROS 2 names, built by `build.sh`
/// against the Debian packages) publishes a target pose and reads joint_states and our
/// `cdpm_msgs/CableTensions` during an `operator.yaml` run. The platform reaches its target (the
/// lengths it reads are the IK of its pose, to 1e-9), and every allocation it decodes is
/// feasible, one tension per cable within the robot's limits. Discovery finds every node of the
/// graph whole: each one's parameter services, announced first, reach the peer too (a Fast DDS
/// peer starting with the graph once lost the SEDP samples it had to have repaired, and with
/// them whole nodes: `vendor/README.md`).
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
    // The operator's run goes on until the peer has read what it reads (or its own 60 s pass).
    let file = edited_launch_file(dir.path(), "operator", |text| {
        text.replace("  timeout_s: 0\n", "  timeout_s: 120\n")
    });
    let launcher = launcher_for(&file, dir.path(), "80").spawn().unwrap();
    let target: Target = [3.05, 3.48, 4.02, 0.0, 0.0, 0.0, 1.0];
    let mut peer = Command::new(repo().join("target/fastdds_peer/fastdds_peer"));
    peer.args(["--domain", "80", "--joint-states", "40", "--tensions", "30"])
        .args(["--target", &target.map(|v| v.to_string()).join(",")]);
    let lines = peer_lines_ending(launcher, &mut peer, RunEnd::AfterThePeer);
    let discovered: std::collections::BTreeSet<&str> = lines
        .iter()
        .filter_map(|l| l["discovered_writer"].as_str())
        .collect();
    let launch: Value = serde_norway::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
    let nodes = launch["nodes"].as_array().unwrap().iter();
    let executables = nodes.map(|n| n["executable"].as_str().unwrap());
    for node in executables.chain(["cdpm_launch", "cdpm_recorder"]) {
        for service in [
            "get_parameters",
            "get_parameter_types",
            "set_parameters",
            "set_parameters_atomically",
            "list_parameters",
            "describe_parameters",
        ] {
            let writer = format!("rr/cdpm/{node}/{service}Reply");
            assert!(
                discovered.contains(writer.as_str()),
                "the Fast DDS peer never discovered {writer}; it found {discovered:?}"
            );
        }
    }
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
