//! The `cdpm` binary as a user runs it: the README's main command, JSON outputs, and errors.

use std::process::{Command, Output};

use serde_json::Value;

fn repo(path: &str) -> String {
    format!("{}/../../{path}", env!("CARGO_MANIFEST_DIR"))
}

fn cdpm(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_cdpm"))
        .args(args)
        .output()
        .expect("cdpm runs")
}

/// `cdpm simulate --robot ROBOT --trajectory TRAJECTORY --threshold THRESHOLD EXTRA…`.
fn simulate(robot: &str, trajectory: &str, threshold: &str, extra: &[&str]) -> Output {
    let mut args = vec![
        "simulate",
        "--robot",
        robot,
        "--trajectory",
        trajectory,
        "--threshold",
        threshold,
    ];
    args.extend_from_slice(extra);
    cdpm(&args)
}

fn json_of(output: &Output) -> Value {
    assert!(
        output.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    serde_json::from_slice(&output.stdout).expect("stdout is JSON")
}

fn stderr_of(output: &Output) -> String {
    assert!(!output.status.success(), "expected failure");
    String::from_utf8_lossy(&output.stderr).into_owned()
}

const ROBOT: &str = "params/robots/thesis_8cable.yaml";

/// The thesis robot file with its first `count` carriage limits replaced, written into `dir`.
fn thesis_robot_with(dir: &tempfile::TempDir, z_limits: &str, count: usize) -> std::path::PathBuf {
    let path = dir.path().join("robot.yaml");
    let yaml = std::fs::read_to_string(repo(ROBOT)).unwrap().replacen(
        "z_limits: [0.0, 10.0]",
        z_limits,
        count,
    );
    std::fs::write(&path, yaml).unwrap();
    path
}

#[test]
fn readme_main_command_writes_the_thesis_summary() {
    let dir = tempfile::tempdir().unwrap();
    let summary_path = dir.path().join("circular.summary.json");
    let ticks_path = dir.path().join("circular.ticks.csv");
    let output = simulate(
        &repo(ROBOT),
        &repo("params/trajectories/circular.csv"),
        "0.132",
        &[
            "--policy",
            "thesis",
            "--summary",
            summary_path.to_str().unwrap(),
            "--ticks",
            ticks_path.to_str().unwrap(),
        ],
    );
    assert!(output.status.success());
    let text = String::from_utf8_lossy(&output.stdout);
    assert!(text.contains("wrench-feasible ticks: 200/200"), "{text}");
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(&summary_path).unwrap()).unwrap();
    assert_eq!(summary["ticks"], 200);
    assert_eq!(summary["dt"], 0.1);
    assert_eq!(
        summary["rails"]["final_z"],
        serde_json::json!([8.3, 0.5, 8.3, 0.5, 8.3, 0.5, 8.3, 0.5])
    );
    let first = &summary["events"][0];
    assert_eq!(first["t"], 0.0);
    assert_eq!(first["kind"], "cable_cable");
    assert_eq!(first["pair"], serde_json::json!([1, 2]));
    assert_eq!(first["moved"], 1);
    assert_eq!(first["z"], 7.6);
    for key in ["cable_cable_min_m", "ticks_below_threshold"] {
        assert!(summary["clearance"][key].is_number(), "{key}");
    }
    assert_eq!(summary["tension"]["feasible_ticks"], 200);
    assert_eq!(summary["tension"]["infeasible_ticks"], 0);
    assert_eq!(summary["trajectory"]["max_deviation_m"], 0.0);
    // The tick log: header plus one row per tick, z_1 ending at 8.3.
    let ticks = std::fs::read_to_string(&ticks_path).unwrap();
    let lines: Vec<&str> = ticks.lines().collect();
    assert_eq!(lines.len(), 201);
    assert!(lines[0].starts_with("t,z_1,z_2"));
    assert!(lines[200].starts_with("19.9,8.3,0.5,"));
}

#[test]
fn simulate_json_on_stdout_equals_the_summary_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.json");
    let out = simulate(
        &repo(ROBOT),
        &repo("params/trajectories/sinusoidal.csv"),
        "0.118",
        &["--json", "--summary", path.to_str().unwrap()],
    );
    let stdout = json_of(&out);
    let file: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    assert_eq!(stdout, file);
    assert!(!stdout["events"].as_array().unwrap().is_empty());
}

#[test]
fn repulsive_mode_leaves_the_trajectory_when_the_carriage_is_blocked() {
    // Limit carriage 1 to its home height: pair 1-2 can only be relieved by the platform.
    let dir = tempfile::tempdir().unwrap();
    let robot = thesis_robot_with(&dir, "z_limits: [0.0, 7.5]", 1);
    let run = |mode: &str| {
        json_of(&simulate(
            robot.to_str().unwrap(),
            &repo("params/trajectories/circular.csv"),
            "0.132",
            &["--on-limit", mode, "--repulsive-gain", "20", "--json"],
        ))
    };
    let hold = run("hold");
    assert!(!hold["at_limit"].as_array().unwrap().is_empty());
    assert_eq!(hold["trajectory"]["max_deviation_m"], 0.0);
    assert_eq!(hold["rails"]["final_z"][0], 7.5);
    let repulsive = run("repulsive");
    let deviation = repulsive["trajectory"]["max_deviation_m"].as_f64().unwrap();
    assert!(deviation > 0.0 && deviation <= 0.05 + 1e-12, "{deviation}");
}

#[test]
fn ik_json_lengths_by_hand() {
    let out = json_of(&cdpm(&[
        "ik",
        "--robot",
        &repo(ROBOT),
        "--pose",
        "3.5,3.5,4",
        "--json",
    ]));
    let lengths = out["lengths"].as_array().unwrap();
    assert_eq!(lengths.len(), 8);
    for l in lengths {
        assert!((l.as_f64().unwrap() - 35.8475f64.sqrt()).abs() < 1e-12);
    }
    assert_eq!(out["structure_matrix"].as_array().unwrap().len(), 6);
    assert_eq!(out["wrench_feasible"], true);
}

#[test]
fn ik_accepts_orientation_and_rails_and_fk_inverts_it() {
    let rails = "7.9,0.5,8.1,0.6,7.7,0.5,8.3,0.4";
    let ik = json_of(&cdpm(&[
        "ik",
        "--robot",
        &repo(ROBOT),
        "--pose",
        "3.2,3.9,4.1,0.05,-0.1,0.2",
        "--rails",
        rails,
        "--json",
    ]));
    let lengths: Vec<String> = ik["lengths"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| format!("{:.17}", v.as_f64().unwrap()))
        .collect();
    let fk = json_of(&cdpm(&[
        "fk",
        "--robot",
        &repo(ROBOT),
        "--lengths",
        &lengths.join(","),
        "--rails",
        rails,
        "--json",
    ]));
    assert_eq!(fk["converged"], true);
    let position: Vec<f64> = fk["pose"]["position"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let rpy: Vec<f64> = fk["pose"]["rpy"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    for (got, want) in position
        .iter()
        .chain(&rpy)
        .zip([3.2, 3.9, 4.1, 0.05, -0.1, 0.2])
    {
        assert!((got - want).abs() < 1e-9, "{got} vs {want}");
    }
}

#[test]
fn bad_inputs_are_refused_with_the_field_named() {
    let bad_pose = cdpm(&["ik", "--robot", &repo(ROBOT), "--pose", "3.5,abc,4"]);
    assert_eq!(
        stderr_of(&bad_pose).trim(),
        "error: --pose: item 2 is not a finite number: \"abc\""
    );
    let bad_rails = cdpm(&[
        "ik",
        "--robot",
        &repo(ROBOT),
        "--pose",
        "3.5,3.5,4",
        "--rails",
        "1,2",
    ]);
    assert!(
        stderr_of(&bad_rails).contains("--rails: 2 values given, robot thesis_8cable has 8 cables")
    );
    let high_rail = cdpm(&[
        "ik",
        "--robot",
        &repo(ROBOT),
        "--pose",
        "3.5,3.5,4",
        "--rails",
        "7.5,0.5,7.5,0.5,7.5,0.5,7.5,12",
    ]);
    assert!(
        stderr_of(&high_rail)
            .contains("--rails: cable 8 (cable_8): height 12 is outside z_limits [0, 10]")
    );
    let missing = cdpm(&[
        "ik",
        "--robot",
        "/nonexistent/robot.yaml",
        "--pose",
        "1,2,3",
    ]);
    assert!(stderr_of(&missing).contains("robot file /nonexistent/robot.yaml"));
    let threshold = simulate(
        &repo(ROBOT),
        &repo("params/trajectories/circular.csv"),
        "-1",
        &[],
    );
    assert!(stderr_of(&threshold).contains("--threshold: must be a finite number > 0, got -1"));
    let trajectory = simulate(&repo(ROBOT), &repo(ROBOT), "0.1", &[]);
    assert!(stderr_of(&trajectory).contains("header must be `t,x,y,z,roll,pitch,yaw`"));
}

#[test]
fn invalid_robot_file_names_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let robot = thesis_robot_with(&dir, "z_limits: [10.0, 0.0]", 2);
    let out = cdpm(&[
        "ik",
        "--robot",
        robot.to_str().unwrap(),
        "--pose",
        "3.5,3.5,4",
    ]);
    let message = stderr_of(&out);
    assert!(
        message.contains("cables[0].z_limits: min 10 > max 0"),
        "{message}"
    );
}

#[test]
fn tension_json_fast_and_qp_agree() {
    let run = |method: &str| {
        json_of(&cdpm(&[
            "tension",
            "--robot",
            &repo(ROBOT),
            "--pose",
            "3.2,3.9,4.1,0.02,-0.03,0.05",
            "--method",
            method,
            "--json",
        ]))
    };
    let fast = run("fast");
    let qp = run("qp");
    assert_eq!(fast["method"], "fast");
    assert_eq!(qp["method"], "qp");
    assert_eq!(fast["feasible"], true);
    assert!(fast["margin"].as_f64().unwrap() > 0.0);
    assert_eq!(fast["binding"].as_array().unwrap().len(), 8);
    let tensions = |v: &Value| -> Vec<f64> {
        v["tensions"]
            .as_array()
            .unwrap()
            .iter()
            .map(|t| t.as_f64().unwrap())
            .collect()
    };
    for (f, q) in tensions(&fast).iter().zip(tensions(&qp)) {
        assert!((f - q).abs() < 1e-6 * q, "{f} vs {q}");
    }
    let infeasible = json_of(&cdpm(&[
        "tension",
        "--robot",
        &repo(ROBOT),
        "--pose",
        "0.4,0.4,4",
        "--json",
    ]));
    assert_eq!(infeasible["feasible"], false);
    assert!(infeasible["margin"].as_f64().unwrap() < 0.0);
}

#[test]
fn workspace_json_and_points_file() {
    let dir = tempfile::tempdir().unwrap();
    let points = dir.path().join("points.csv");
    let out = json_of(&cdpm(&[
        "workspace",
        "--robot",
        &repo(ROBOT),
        "--step",
        "0.5",
        "--box",
        "1,6,1,6,1,7",
        "--orientation",
        "0,0,0.1",
        "--points",
        points.to_str().unwrap(),
        "--json",
    ]));
    assert_eq!(out["total_points"], 11 * 11 * 13);
    let feasible = out["feasible_points"].as_u64().unwrap();
    assert!(feasible > 0 && feasible < 11 * 11 * 13);
    assert_eq!(out["volume_m3"].as_f64().unwrap(), feasible as f64 * 0.125);
    assert!(out["elapsed_s"].as_f64().unwrap() >= 0.0);
    let rows = std::fs::read_to_string(&points).unwrap();
    assert_eq!(rows.lines().count() as u64, feasible + 1);
    assert_eq!(rows.lines().next(), Some("x,y,z"));
    let bad = cdpm(&["workspace", "--robot", &repo(ROBOT), "--step", "0"]);
    assert!(stderr_of(&bad).contains("--step: must be a finite number > 0, got 0"));
    let bad = cdpm(&[
        "workspace",
        "--robot",
        &repo(ROBOT),
        "--step",
        "0.5",
        "--box",
        "1,2,3",
    ]);
    assert!(
        stderr_of(&bad).contains("--box: expected xmin,xmax,ymin,ymax,zmin,zmax, got 3 numbers")
    );
}

#[test]
fn a_full_stdout_is_an_error_not_a_panic() {
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_cdpm"))
        .args([
            "ik",
            "--robot",
            &repo(ROBOT),
            "--pose",
            "3.5,3.5,4",
            "--json",
        ])
        .stdout(full)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).starts_with("error: "));
}

#[test]
fn rule_errors_name_the_flag_and_unused_repulsive_values_are_checked() {
    let circular = repo("params/trajectories/circular.csv");
    let rule_error = |extra: &[&str]| stderr_of(&simulate(&repo(ROBOT), &circular, "0.132", extra));
    assert!(
        rule_error(&["--decision-period", "0"])
            .contains("--decision-period: must be a finite number > 0")
    );
    assert!(
        rule_error(&["--repulsive-gain", "-1"])
            .contains("--repulsive-gain: must be a finite number > 0")
    );
    assert!(rule_error(&["--repulsive-max-offset", "inf"]).contains("--repulsive-max-offset"));
    let huge = cdpm(&[
        "fk",
        "--robot",
        &repo(ROBOT),
        "--lengths",
        "1e300,1,1,1,1,1,1,1",
        "--rails",
        "7.5,0.5,7.5,0.5,7.5,0.5,7.5,0.5",
    ]);
    assert!(
        stderr_of(&huge).contains("--lengths: item 1 is 1e300, beyond the sanity bound of ±1e7")
    );
}

#[test]
fn the_predictive_policy_runs_from_the_command_line_and_names_a_bad_flag() {
    let circular = repo("params/trajectories/circular.csv");
    let summary = json_of(&simulate(
        &repo(ROBOT),
        &circular,
        "0.132",
        &["--policy", "predictive", "--json"],
    ));
    assert_eq!(summary["policy"], "predictive");
    assert_eq!(summary["clearance"]["ticks_below_threshold"], 0);
    assert_eq!(
        summary["clearance"]["direction_reversals"]
            .as_array()
            .unwrap()
            .len(),
        8
    );
    let error = stderr_of(&simulate(
        &repo(ROBOT),
        &circular,
        "0.132",
        &["--policy", "predictive", "--horizon", "0"],
    ));
    assert!(
        error.contains("--horizon: must be a finite number > 0"),
        "{error}"
    );
}

/// `cdpm tension` at a feasible pose with `extra` options.
fn tension(extra: &[&str]) -> Output {
    let robot = repo(ROBOT);
    let mut args = vec![
        "tension",
        "--robot",
        &robot,
        "--pose",
        "3.2,3.9,4.1,0.02,-0.03,0.05",
    ];
    args.extend_from_slice(extra);
    cdpm(&args)
}

#[test]
fn a_choice_takes_its_name_or_the_same_in_kebab_case() {
    let snake = json_of(&tension(&["--objective", "min_norm", "--json"]));
    let kebab = json_of(&tension(&["--objective", "min-norm", "--json"]));
    let default = json_of(&tension(&["--json"]));
    assert_eq!(snake, kebab);
    assert_eq!(snake, default);
    let centered = json_of(&tension(&["--objective", "centered", "--json"]));
    assert_ne!(centered["tensions"], snake["tensions"]);
    let help = String::from_utf8(tension(&["-h"]).stdout).unwrap();
    assert!(
        help.contains("[default: min_norm] [possible values: min_norm, centered]"),
        "{help}"
    );
    assert!(
        help.contains("[default: fast] [possible values: fast, qp, lp]"),
        "{help}"
    );
    let help = String::from_utf8(tension(&["--help"]).stdout).unwrap();
    assert!(
        help.contains("- min_norm: Smallest 2-norm of the tensions"),
        "{help}"
    );
}

#[test]
fn a_bad_choice_is_refused_naming_it_and_listing_the_choices() {
    let error = stderr_of(&tension(&["--objective", "min-nrm"]));
    assert!(
        error.contains("invalid value 'min-nrm' for '--objective <OBJECTIVE>'"),
        "{error}"
    );
    assert!(
        error.contains("[possible values: min_norm, centered]"),
        "{error}"
    );
    let circular = repo("params/trajectories/circular.csv");
    let error = stderr_of(&simulate(
        &repo(ROBOT),
        &circular,
        "0.132",
        &["--on-limit", "push"],
    ));
    assert!(
        error.contains("invalid value 'push' for '--on-limit <ON_LIMIT>'"),
        "{error}"
    );
    assert!(
        error.contains("[possible values: hold, repulsive]"),
        "{error}"
    );
    let error = stderr_of(&simulate(
        &repo(ROBOT),
        &circular,
        "0.132",
        &["--policy", "Thesis"],
    ));
    assert!(
        error.contains("[possible values: thesis, predictive]"),
        "{error}"
    );
}

/// The circular run with the scripted operator of thesis Fig. 24 (`--human`): the arm comes
/// within 0.35 m of cable 8 only, so every cable–human move is cable 8's carriage for that
/// limb; the platform holds meanwhile (paused, not changed: the whole 200-tick trajectory
/// plays, the held ticks on top, with no deviation) and the summary says so on both outputs.
#[test]
fn a_scripted_operator_moves_the_cable_near_the_arm_and_holds_the_platform() {
    let operator = repo("params/operators/circular_cable_8.yaml");
    let human = ["--human", operator.as_str(), "--human-threshold", "0.35"];
    let robot = repo(ROBOT);
    let trajectory = repo("params/trajectories/circular.csv");
    let summary = json_of(&simulate(
        &robot,
        &trajectory,
        "0.132",
        &[&human[..], &["--json"]].concat(),
    ));
    let moves: Vec<&Value> = summary["events"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|e| e["kind"] == "cable_human")
        .collect();
    assert!(moves.len() >= 2, "{summary}");
    let mut heights = Vec::new();
    for event in &moves {
        assert_eq!(event["cable"], 8, "{event}");
        assert_eq!(event["moved"], 8, "{event}");
        assert_eq!(event["person"], "1", "{event}");
        assert!(
            event["limb"].as_str().is_some_and(|l| !l.is_empty()),
            "{event}"
        );
        assert!(event["distance"].as_f64().unwrap() < 0.35, "{event}");
        heights.push(event["z"].as_f64().unwrap());
    }
    assert!(
        heights.windows(2).all(|w| w[1] > w[0]),
        "cable 8's carriage moves away, one way: {heights:?}"
    );
    let clearance = &summary["clearance"];
    assert_eq!(clearance["human_threshold_m"], 0.35);
    let below = clearance["cable_human_ticks_below"].as_u64().unwrap();
    assert!(below > 0, "{clearance}");
    assert!(clearance["cable_human_min_m"].as_f64().unwrap() < 0.35);
    let held_ticks = (summary["hold_s"].as_f64().unwrap() / 0.1).round() as u64;
    assert!(held_ticks > 0, "{summary}");
    assert_eq!(summary["ticks"].as_u64().unwrap(), 200 + held_ticks);
    assert_eq!(summary["trajectory"]["max_deviation_m"], 0.0);
    assert_eq!(summary["tension"]["infeasible_ticks"], 0);

    let text = simulate(&robot, &trajectory, "0.132", &human);
    assert!(text.status.success());
    let text = String::from_utf8_lossy(&text.stdout);
    assert!(
        text.contains(&format!("ticks below 0.35 m: {below}")),
        "{text}"
    );
    assert!(text.contains("platform held"), "{text}");

    // Without an operator, no cable–human figures at all.
    let alone = json_of(&simulate(&robot, &trajectory, "0.132", &["--json"]));
    assert!(
        alone["clearance"]
            .get("cable_human_min_m")
            .is_none_or(Value::is_null)
    );
    assert_eq!(alone["ticks"], 200);

    let missing = stderr_of(&simulate(
        &robot,
        &trajectory,
        "0.132",
        &["--human", "/nonexistent/operator.yaml"],
    ));
    assert!(
        missing.starts_with("error: --human /nonexistent/operator.yaml: "),
        "{missing}"
    );
    let close = stderr_of(&simulate(
        &robot,
        &trajectory,
        "0.132",
        &["--human", operator.as_str(), "--human-threshold", "0.01"],
    ));
    assert!(close.contains("--human-threshold"), "{close}");
}
