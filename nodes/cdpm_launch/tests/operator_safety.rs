//! Issue 19 over DDS: the thesis' three cable–human runs (`launch_scripts/human_*.yaml`), the
//! scripted operator published by `cdpm_human_sim` in the Azure Kinect format (circular) and
//! the native one (sinusoidal, random) and read by the collision monitor's adapters, in
//! lockstep: each run's summary equals its offline twin's (`cdpm simulate --human`), ticks and
//! events exactly, floats within 1e-9. The circular run again with the operator as a ZED camera
//! publishes it (float32 keypoints): the same, floats within 1e-5; and as a ROS4HRI tracker
//! (the list of bodies, each joint a frame on `/tf`): the same, floats within 1e-9.

mod support;

use cdpm_core::human::{HumanConfig, ScriptedOperator};
use cdpm_core::reconfig::ThesisRuleConfig;
use cdpm_core::simulate::{Policy, SimOptions, simulate_with};
use cdpm_core::trajectory::Trajectory;
use cdpm_test_harness::isolation::rerun_isolated;
use serde_json::Value;
use support::offline::differences;
use support::{edited_launch_file, launcher_for, repo};

/// The offline run of `name` with its scripted operator at `human_threshold_m`.
fn offline(name: &str, human_threshold_m: f64) -> Value {
    let robot = support::thesis_robot();
    let trajectory = Trajectory::load(repo().join(format!("params/trajectories/{name}.csv")));
    let operator =
        ScriptedOperator::load(repo().join(format!("params/operators/{name}_cable_8.yaml")));
    let options = SimOptions {
        operator: Some(operator.unwrap()),
        human: HumanConfig {
            threshold_m: human_threshold_m,
            uncertainty_m: 0.05,
        },
        ..SimOptions::default()
    };
    let policy = Policy::Thesis(ThesisRuleConfig::new(0.132));
    let run = simulate_with(
        &robot,
        &trajectory.unwrap(),
        &policy,
        &robot.home_heights(),
        &options,
    );
    support::offline::summary_as_launched(&robot, run.summary)
}

#[test]
fn the_three_cable_human_runs_over_dds_equal_their_offline_twins() {
    if rerun_isolated(
        "the_three_cable_human_runs_over_dds_equal_their_offline_twins",
        "",
    ) {
        return;
    }
    for (name, threshold, domain, tolerance, tracker) in [
        ("circular", 0.35, "81", 1e-9, None),
        ("sinusoidal", 0.45, "82", 1e-9, None),
        ("random", 0.5, "83", 1e-9, None),
        ("circular", 0.35, "85", 1e-5, Some("zed")),
        ("circular", 0.35, "86", 1e-9, Some("ros4hri")),
    ] {
        let reference = offline(name, threshold);
        let runs = tempfile::tempdir().unwrap();
        let file = match tracker {
            Some(tracker) => edited_launch_file(runs.path(), &format!("human_{name}"), |text| {
                text.replace("format: azure_kinect", &format!("format: {tracker}"))
                    .replace(
                        "skeleton_input: azure_kinect",
                        &format!("skeleton_input: {tracker}"),
                    )
            }),
            None => repo().join(format!("launch_scripts/human_{name}.yaml")),
        };
        let output = launcher_for(&file, runs.path(), domain).output().unwrap();
        assert!(
            output.status.success(),
            "{name}: {}\n{}",
            output.status,
            String::from_utf8_lossy(&output.stderr)
        );
        let path = runs.path().join(format!("human_{name}/summary.json"));
        let summary: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
        assert!(
            summary["clearance"]["cable_human_ticks_below"]
                .as_u64()
                .unwrap()
                > 0,
            "{name}: the arm comes too close"
        );
        assert!(summary["hold_s"].as_f64().unwrap() > 0.0, "{name}");
        let mut found = Vec::new();
        differences(&reference, &summary, "", tolerance, &mut found);
        assert!(found.is_empty(), "{name}: {}", found.join("\n"));
    }
}
