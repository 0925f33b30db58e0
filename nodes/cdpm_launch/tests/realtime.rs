//! The README's main command, `launch_scripts/default.yaml`, in real time over DDS.

mod support;

use std::path::{Path, PathBuf};

use cdpm_core::trajectory::Trajectory;
use cdpm_test_harness::isolation::rerun_isolated;
use serde_json::Value;
use support::{last_plant_status, launcher_for, read_mcap, repo};

/// The README's main command: `launch_scripts/default.yaml` runs in real time (its 210 ticks
/// take at least 20.9 s of wall clock) with second-order carriages, and the platform
/// still follows the commanded trajectory exactly: the winch lengths fit the carriages the plant
/// has, the plant holds only after a late tick, and every tick is wrench-feasible. The
/// predictive rule, which plans with the carriages' lag, keeps every tick of the trajectory
/// clear: the platform waits at its start until the carriages are there (it used to set off at
/// once, and 7 ticks were below). It runs on the system clock: no `/clock`, and every tick, log
/// line and status stamped on it. `/tf` has the platform and the carriages at every tick, and
/// `markers` draws every commanded tick's cables from the carriages' exit points to the
/// platform's anchors; `workspace` has the boundary shell of the carriages' feasible
/// workspace, and the summary its volume at the start and the end. `cdpm report` of the run
/// draws its figures with the recording's values.
#[test]
fn default_launch_runs_in_real_time_on_the_path_with_carriage_dynamics() {
    let _alone = ONE_REALTIME_RUN.lock();
    if rerun_isolated(
        "default_launch_runs_in_real_time_on_the_path_with_carriage_dynamics",
        "",
    ) {
        return;
    }
    let runs = tempfile::tempdir().unwrap();
    let mcap = runs_in_real_time(runs.path(), "default", 10.0, 210);
    let found = read_mcap(&mcap);
    assert_on_the_system_clock(&found);
    support::bag::check_bag(mcap.parent().unwrap(), &found);
    for latched in ["/tf_static", "/cdpm/robot_description"] {
        assert!(found["counts"].get(latched).is_some(), "{latched} recorded");
    }
    support::views::check_frames(&found, 210);
    support::views::check_cable_markers(&found);
    let summary = std::fs::read_to_string(runs.path().join("default/summary.json")).unwrap();
    support::views::check_workspace(&found, &serde_json::from_str(&summary).unwrap());
    support::report::check_report(&runs.path().join("default"), &found);
}

/// The same graph at 100 Hz (`launch_scripts/default_100hz.yaml`, 2100 ticks): every tick of
/// the trajectory clear as at 10 Hz (76 were below before the rule planned with the lag).
#[test]
fn the_default_graph_at_100_hz_keeps_every_tick_clear_too() {
    let _alone = ONE_REALTIME_RUN.lock();
    if rerun_isolated("the_default_graph_at_100_hz_keeps_every_tick_clear_too", "") {
        return;
    }
    let runs = tempfile::tempdir().unwrap();
    runs_in_real_time(runs.path(), "default_100hz", 100.0, 2100);
}

/// The realtime runs take turns: two graphs at once on a 2-core machine start ticks late.
static ONE_REALTIME_RUN: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// Runs `launch_scripts/<name>.yaml`, `ticks` at `rate_hz`, and checks it as above; its
/// recording.
fn runs_in_real_time(runs: &Path, name: &str, rate_hz: f64, ticks: u64) -> PathBuf {
    let started = std::time::Instant::now();
    let output = launcher_for(
        &repo().join(format!("launch_scripts/{name}.yaml")),
        runs,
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
        stdout.starts_with(&format!("{ticks} ticks; ")),
        "the summary line: {stdout}"
    );
    let duration_s = (ticks - 1) as f64 / rate_hz;
    assert!(
        elapsed.as_secs_f64() >= duration_s,
        "{ticks} ticks at {rate_hz} Hz took only {elapsed:?}"
    );
    let text = std::fs::read_to_string(runs.join(format!("{name}/summary.json"))).unwrap();
    let summary: Value = serde_json::from_str(&text).unwrap();
    assert_eq!(summary["ticks"], ticks);
    assert_eq!(summary["tension"]["infeasible_ticks"], 0);
    let clearance = &summary["clearance"];
    assert_eq!(clearance["ticks_below_threshold"], 0, "{name}: {stdout}");
    assert!(clearance["cable_cable_min_m"].as_f64().unwrap() >= 0.132);
    let waited = clearance["prepositioning_s"].as_f64().unwrap();
    assert!(waited > 0.0 && waited < 2.0, "{name}: waited {waited} s");
    let mcap = runs.join(format!("{name}/run.mcap"));
    let plant = last_plant_status(&mcap);
    let count = |key: &str| plant[key].as_str().unwrap().parse::<u64>().unwrap();
    // A late tick whose carriages were moving can leave lengths and carriages apart by up to a
    // tick of carriage motion, and the plant then holds for a tick: every hold is such a one.
    assert!(
        count("holds") <= count("missed_ticks"),
        "the plant held with no late tick to explain it: {plant}"
    );
    // Without a late tick the platform is on the path exactly; a tick whose commands come late
    // (this machine runs other tests beside it) leaves it one tick's motion further behind at
    // most (a stall of the VM makes several late in a row).
    let deviation = summary["trajectory"]["max_deviation_m"].as_f64().unwrap();
    let missed = count("missed_ticks");
    let bound = if missed == 0 {
        1e-9
    } else {
        let trajectory = Trajectory::load(repo().join("params/trajectories/circular.csv")).unwrap();
        let sample_s = trajectory.mean_dt();
        let per_tick = trajectory
            .samples
            .windows(2)
            .map(|w| (w[1].pose.position - w[0].pose.position).norm())
            .fold(0.0, f64::max)
            / (sample_s * rate_hz);
        per_tick * missed as f64 * (1.0 + 1e-6)
    };
    assert!(
        deviation <= bound,
        "the platform left the trajectory by {deviation} m ({} ticks late)",
        plant["missed_ticks"]
    );
    mcap
}

/// Most a tick's stamp (when it started) may be from the recorder's log time of it (ms).
const TICK_STAMP_TOLERANCE_MS: f64 = 50.0;

/// `found` (read_mcap.py's view of a realtime run) is on one clock, the system's: nobody
/// published `/clock`; each tick was stamped when it started, within
/// [`TICK_STAMP_TOLERANCE_MS`] of when the recorder logged it; `/rosout` and `/diagnostics` were
/// stamped on the same clock.
fn assert_on_the_system_clock(found: &Value) {
    assert_eq!(found["time_base"], "system_clock");
    let counts = found["counts"].as_object().unwrap();
    assert!(
        !counts.contains_key("/clock"),
        "/clock was published: {counts:?}"
    );
    // In integer nanoseconds: a double keeps only 256 ns of the system clock's 1.8e18 ns, and
    // rounding two stamps a period apart can take 256 ns off their difference.
    let pairs = |topic: &str| -> Vec<(i64, i64)> {
        found["times"][topic]
            .as_array()
            .unwrap()
            .iter()
            .map(|t| (t[0].as_i64().unwrap(), t[1].as_i64().unwrap()))
            .collect()
    };
    let ticks = pairs("joint_states");
    assert_eq!(ticks.len(), 210);
    let mut worst = (0, 0.0_f64);
    for (k, (stamp, logged)) in ticks.iter().enumerate() {
        let apart_ms = (logged - stamp) as f64 / 1e6;
        assert!(
            apart_ms.abs() <= TICK_STAMP_TOLERANCE_MS,
            "tick {k} stamped {stamp} ns, logged {logged} ns: {apart_ms:.1} ms apart"
        );
        if apart_ms.abs() > worst.1 {
            worst = (k, apart_ms.abs());
        }
    }
    eprintln!(
        "tick stamps within {:.2} ms of the recorder's log time (the farthest: tick {})",
        worst.1, worst.0
    );
    // Ticks 10 Hz apart, on schedule unless one started late.
    for pair in ticks.windows(2) {
        let gap_ms = (pair[1].0 - pair[0].0) as f64 / 1e6;
        assert!(gap_ms >= 100.0 - 1e-6, "ticks {gap_ms} ms apart");
    }
    let (first_tick, last_tick) = (ticks[0].0, ticks[ticks.len() - 1].0);
    // A clock from zero (sim time) would be decades off; lines logged before the recorder
    // matched are logged (replayed) later than stamped, never earlier.
    for topic in ["rosout", "diagnostics"] {
        let stamped = pairs(topic);
        assert!(!stamped.is_empty(), "no {topic} recorded");
        for (stamp, logged) in stamped {
            let behind_s = (logged - stamp) as f64 / 1e9;
            assert!(
                (-TICK_STAMP_TOLERANCE_MS / 1e3..60.0).contains(&behind_s),
                "{topic} stamped {stamp} ns, logged {behind_s} s later"
            );
        }
    }
    // The plant's last line comes right after its last tick.
    let rosout = found["times"]["rosout"].as_array().unwrap();
    let done = rosout
        .iter()
        .zip(found["rosout"].as_array().unwrap())
        .rfind(|(_, line)| {
            line[0] == "cdpm.cdpm_plant" && line[1].as_str().unwrap().starts_with("ran 210 ticks")
        })
        .map(|(t, _)| t[0].as_i64().unwrap())
        .expect("the plant's summary line on /rosout");
    let after_s = (done - last_tick) as f64 / 1e9;
    assert!(
        (0.0..0.2 + TICK_STAMP_TOLERANCE_MS / 1e3).contains(&after_s),
        "the plant's last line is stamped {after_s} s after its last tick"
    );
    assert!(done > first_tick);
}
