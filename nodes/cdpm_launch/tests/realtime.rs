//! The README's main command, `launch_scripts/default.yaml`, in real time over DDS.

mod support;

use cdpm_core::trajectory::Trajectory;
use cdpm_test_harness::isolation::rerun_isolated;
use serde_json::Value;
use support::{last_plant_status, launcher_for, repo};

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
