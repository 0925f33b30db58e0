use super::*;
use cdpm_msgs::std_msgs::Header;

/// The thesis robot (Tables 2 and 4).
fn thesis() -> Robot {
    Robot::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../params/robots/thesis_8cable.yaml"
    ))
    .unwrap()
}

const DT_NS: i64 = 100_000_000;

fn header(tick: i64) -> Header {
    Header::new(Time::from_nanos(tick * DT_NS), "")
}

fn joint_states(robot: &Robot, tick: i64, heights: &[f64]) -> JointState {
    let n = robot.cable_count();
    cdpm_nodes::joints::joint_state(
        header(tick),
        &cdpm_nodes::joints::joint_names(robot),
        &vec![5.0; n],
        &vec![0.0; n],
        &vec![30.0; n],
        heights,
        &vec![0.0; n],
    )
}

fn pose(tick: i64, x: f64, y: f64) -> PoseStamped {
    let mut pose = PoseStamped {
        header: header(tick),
        ..PoseStamped::default()
    };
    pose.pose.position.x = x;
    pose.pose.position.y = y;
    pose
}

fn rails(tick: i64, heights: Vec<f64>) -> RailCommand {
    RailCommand {
        header: header(tick),
        name: Vec::new(),
        height: heights,
    }
}

fn shifted(heights: &[f64], by: f64) -> Vec<f64> {
    heights.iter().map(|z| z + by).collect()
}

fn assert_all_near(values: &[f64], expected: f64) {
    assert!(
        values.iter().all(|v| (v - expected).abs() < 1e-9),
        "{values:?} is not {expected} throughout"
    );
}

fn tensions(tick: i64, tension: Vec<f64>) -> CableTensions {
    CableTensions {
        header: header(tick),
        name: Vec::new(),
        tension,
        feasible: true,
        margin: 1.0,
        method: String::new(),
    }
}

#[test]
fn a_replayed_history_is_left_out_of_every_figure() {
    let robot = thesis();
    let z0 = robot.home_heights();
    let mut recording = Recording::new(8);
    for tick in 0..3 {
        recording.joint_states(joint_states(&robot, tick, &z0));
        let z = tick as f64 * 0.1;
        recording.rail_cmd(rails(tick, shifted(&z0, z)));
        recording.tensions(tensions(tick, vec![20.0 + 5.0 * z; 8]));
    }
    // A restarted node republishes ticks 1 and 2 with other values: none of them counts.
    for tick in 1..3 {
        recording.joint_states(joint_states(&robot, tick, &z0));
        recording.rail_cmd(rails(tick, shifted(&z0, 0.5)));
        recording.tensions(tensions(tick, vec![90.0; 8]));
    }
    let summary = summarize(&robot, "thesis", &recording).unwrap();
    assert_eq!(summary.ticks, 3);
    assert_eq!(summary.dt, 0.1);
    // Home, home, +0.1, +0.2.
    assert_all_near(&summary.rails.travel_m, 0.2);
    assert_eq!(summary.rails.final_z, shifted(&z0, 0.2));
    assert_eq!(summary.tension.max_n, 21.0);
    assert!((summary.tension.max_step_n - 0.5).abs() < 1e-12);
    assert_eq!(summary.tension.feasible_ticks, 3);
}

#[test]
fn the_first_rail_command_counts_its_move_from_the_measured_start() {
    let robot = thesis();
    let z0 = robot.home_heights();
    let mut recording = Recording::new(8);
    // The rail command can reach the recorder before the tick's joint_states.
    recording.rail_cmd(rails(0, shifted(&z0, 0.5)));
    recording.joint_states(joint_states(&robot, 0, &z0));
    recording.rail_cmd(rails(1, shifted(&z0, 0.25)));
    let summary = summarize(&robot, "thesis", &recording).unwrap();
    assert_eq!(summary.rails.initial_z, z0);
    assert_all_near(&summary.rails.travel_m, 0.75);
}

#[test]
fn the_deviation_pairs_a_command_with_the_next_ticks_pose_in_any_arrival_order() {
    let robot = thesis();
    let mut recording = Recording::new(8);
    // Before the period is known, and the pose before its command.
    recording.pose(pose(1, 0.3, 0.4));
    recording.pose_cmd(pose(0, 0.0, 0.0));
    recording.joint_states(joint_states(&robot, 0, &robot.home_heights()));
    recording.joint_states(joint_states(&robot, 1, &robot.home_heights()));
    // After: command first, then the pose; a same-tick pose is not its match.
    recording.pose_cmd(pose(1, 1.0, 1.0));
    recording.pose(pose(2, 1.0, 1.1));
    let summary = summarize(&robot, "thesis", &recording).unwrap();
    assert!((summary.trajectory.max_deviation_m - 0.5).abs() < 1e-12);
    assert!(recording.deviation.commanded.is_empty());
}

#[test]
fn a_tick_the_recorder_missed_does_not_skew_the_period() {
    let robot = thesis();
    let mut recording = Recording::new(8);
    // Tick 1 never reached the recorder; ticks 2 and 3 give the period.
    for tick in [0, 2, 3] {
        recording.joint_states(joint_states(&robot, tick, &robot.home_heights()));
    }
    recording.pose_cmd(pose(2, 0.0, 0.0));
    recording.pose(pose(3, 0.0, 0.2));
    recording.pose(pose(4, 0.0, 0.7));
    let summary = summarize(&robot, "thesis", &recording).unwrap();
    assert!((summary.trajectory.max_deviation_m - 0.2).abs() < 1e-12);
}

#[test]
fn unmatched_poses_stay_bounded_over_a_long_run() {
    let mut recording = Recording::new(8);
    let many = 3 * cdpm_nodes::pairing::MAX_WAITING as i64;
    // Poses that no command comes before, then commands that no pose comes after.
    for tick in 0..many {
        recording.pose(pose(tick, 0.0, 0.0));
    }
    for tick in many..2 * many {
        recording.pose_cmd(pose(tick, 0.0, 0.0));
    }
    assert_eq!(
        recording.deviation.commanded.len(),
        cdpm_nodes::pairing::MAX_WAITING
    );
    assert_eq!(
        recording.deviation.reached.len(),
        cdpm_nodes::pairing::MAX_WAITING
    );
}

#[test]
fn a_realtime_run_reads_as_its_lockstep_twin() {
    let robot = thesis();
    let z0 = robot.home_heights();
    // Ticks on the system clock; tick 2 started 30 ms late, and the schedule went on
    // from there.
    let start = 1_766_000_000_250_000_000_i64;
    let stamps = [0, 100, 230, 330].map(|ms| Time::from_nanos(start + ms * 1_000_000));
    let mut recording = Recording::new(8);
    for (k, stamp) in stamps.iter().enumerate() {
        let mut state = joint_states(&robot, 0, &z0);
        state.header.stamp = *stamp;
        recording.joint_states(state);
        let mut commanded = pose(0, 3.0 + k as f64 * 0.1, 3.5);
        commanded.header.stamp = *stamp;
        recording.pose_cmd(commanded);
        // The platform reaches each command to 1 mm, at the next tick.
        let mut reached = pose(0, 3.0 + (k as f64 - 1.0) * 0.1 + 0.001, 3.5);
        reached.header.stamp = *stamp;
        recording.pose(reached);
    }
    recording.event(ReconfigurationEvent {
        header: Header::new(stamps[2], ""),
        kind: ReconfigurationEvent::MOVED,
        cable_a: robot.cables[0].name.clone(),
        cable_b: robot.cables[1].name.clone(),
        moved: robot.cables[0].name.clone(),
        ..ReconfigurationEvent::default()
    });
    let summary = summarize(&robot, "thesis", &recording).unwrap();
    assert_eq!(summary.ticks, 4);
    assert_eq!(summary.dt, 0.11, "the mean period, 0.33 s over three");
    assert_eq!(summary.events[0].t, 0.23, "since the first tick");
    assert!(
        (summary.trajectory.max_deviation_m - 0.001).abs() < 1e-9,
        "the late tick's pose is compared too: {}",
        summary.trajectory.max_deviation_m
    );
    assert!(
        recording.deviation.commanded.len() <= 1,
        "only the last waits"
    );
}

#[test]
fn complete_once_every_per_tick_topic_reached_the_last_joint_states_of_the_last_tick() {
    let robot = thesis();
    let mut recording = Recording::new(8);
    assert!(!recording.complete(0));
    recording.joint_states(joint_states(&robot, 0, &robot.home_heights()));
    recording.pose_cmd(pose(0, 0.0, 0.0));
    recording.clearance(Clearance {
        header: header(0),
        ..Clearance::default()
    });
    recording.rail_cmd(rails(0, robot.home_heights()));
    recording.tensions(tensions(0, vec![20.0; 8]));
    assert!(!recording.complete(0));
    recording.motion_hold(MotionHold {
        header: header(0),
        ..MotionHold::default()
    });
    assert!(!recording.complete(0));
    recording.winch_cmd(&WinchCommand {
        header: header(0),
        ..WinchCommand::default()
    });
    assert!(recording.complete(0));
    // Every topic at tick 0 of a plant that runs two: the second is still to come.
    assert!(!recording.complete(2));
    recording.joint_states(joint_states(&robot, 1, &robot.home_heights()));
    assert!(
        !recording.complete(2),
        "tick 1's commands are still to come"
    );
}

#[test]
fn refused_ticks_are_counted_by_kind_as_the_plants_diagnostics_last_said() {
    use cdpm_msgs::diagnostic_msgs::{DiagnosticStatus, KeyValue};
    let robot = thesis();
    let mut recording = Recording::new(8);
    recording.joint_states(joint_states(&robot, 0, &robot.home_heights()));
    let plant = |infeasible: u64, contested: u64| DiagnosticArray {
        status: vec![DiagnosticStatus {
            name: "cdpm/cdpm_plant".into(),
            values: Refusal::KINDS
                .iter()
                .map(|kind| {
                    let count = match *kind {
                        "infeasible" => infeasible,
                        "contested" => contested,
                        _ => 0,
                    };
                    KeyValue::new(format!("refused_{kind}"), count)
                })
                .collect(),
            ..DiagnosticStatus::default()
        }],
        ..DiagnosticArray::default()
    };
    let other = DiagnosticArray {
        status: vec![DiagnosticStatus {
            name: "cdpm/cdpm_tension".into(),
            values: vec![KeyValue::new("infeasible_ticks", 9)],
            ..DiagnosticStatus::default()
        }],
        ..DiagnosticArray::default()
    };
    recording.diagnostics(plant(1, 0));
    recording.diagnostics(other);
    recording.diagnostics(plant(2, 3));
    let summary = summarize(&robot, "thesis", &recording).unwrap();
    assert_eq!(summary.refused_ticks["infeasible"], 2);
    assert_eq!(summary.refused_ticks["contested"], 3);
    assert_eq!(summary.refused_ticks["rail_setpoints"], 0);
    assert_eq!(summary.refused_ticks.len(), Refusal::KINDS.len());
}
