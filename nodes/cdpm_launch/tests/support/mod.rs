//! Helpers shared by the graph's tests: the launcher (its node binaries checked fresh once per
//! test binary), launch files edited for a test, the robot of every launch file, and what the
//! independent MCAP readers find in a run's recording.

#![allow(dead_code)] // each test binary uses its own subset

pub mod bag;
pub mod offline;
pub mod peers;
pub mod report;
pub mod views;

use std::path::Path;
use std::process::Command;

use cdpm_core::Robot;
use cdpm_launch::launch_file::EXECUTABLES;
use cdpm_test_harness::python;
use serde_json::Value;

/// The launcher, once the node binaries it starts are known to be built from today's sources.
fn launcher() -> &'static str {
    static CHECKED: std::sync::Once = std::sync::Once::new();
    let launcher = env!("CARGO_BIN_EXE_cdpm_launch");
    CHECKED.call_once(|| {
        cdpm_test_harness::binaries::assert_fresh_beside(
            launcher,
            EXECUTABLES,
            "cargo test --workspace --no-run",
        );
    });
    launcher
}

/// A node's executable, as the launcher would start it.
pub fn node_binary(executable: &str) -> std::path::PathBuf {
    Path::new(launcher())
        .with_file_name(executable)
        .to_path_buf()
}

/// Runs the offline tool `cdpm` with `args` and returns what it wrote, once it has succeeded.
pub fn cdpm(args: &[&std::ffi::OsStr]) -> std::process::Output {
    let output = Command::new(node_binary("cdpm"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "cdpm {args:?}: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    output
}

pub fn repo() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

/// The robot of every launch file.
pub fn thesis_robot() -> Robot {
    Robot::load(repo().join("params/robots/thesis_8cable.yaml")).unwrap()
}

/// `launch_scripts/<name>.yaml` with `edit` applied, written to `dir`.
pub fn edited_launch_file(
    dir: &Path,
    name: &str,
    edit: impl Fn(String) -> String,
) -> std::path::PathBuf {
    let text = std::fs::read_to_string(repo().join(format!("launch_scripts/{name}.yaml"))).unwrap();
    let path = dir.join(format!("{name}.yaml"));
    std::fs::write(&path, edit(text)).unwrap();
    path
}

pub fn launcher_for(file: &Path, runs: &Path, domain: &str) -> Command {
    let mut command = Command::new(launcher());
    command
        .current_dir(repo())
        .arg(file)
        .arg("--runs")
        .arg(runs)
        .env("ROS_DOMAIN_ID", domain)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped());
    command
}

/// The JSON that the independent reader `tests/interop/<script>` prints for `path`, once it
/// has succeeded.
pub fn interop_json(script: &str, path: &Path) -> Value {
    let output = python::command()
        .arg(repo().join("tests/interop").join(script))
        .arg(path)
        .output()
        .unwrap_or_else(|e| panic!("{} ({e})", python::hint()));
    assert!(
        output.status.success(),
        "{script} failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    serde_json::from_slice(&output.stdout).unwrap()
}

/// What rosbags' `AnyReader` finds in the run folder `dir`, opened as a rosbag2 bag.
pub fn read_bag(dir: &Path) -> Value {
    interop_json("read_bag.py", dir)
}

/// What the independent MCAP readers find in `path`.
pub fn read_mcap(path: &Path) -> Value {
    interop_json("read_mcap.py", path)
}

/// The plant's last `/diagnostics` values in a run's MCAP file.
pub fn last_plant_status(mcap: &Path) -> Value {
    let found = read_mcap(mcap);
    found["diagnostics"]
        .as_array()
        .unwrap()
        .iter()
        .rfind(|s| s[0] == "cdpm/cdpm_plant")
        .map(|s| s[3].clone())
        .expect("no plant diagnostics recorded")
}

pub fn floats(value: &Value) -> Vec<f64> {
    value
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect()
}

/// The `joint_states` stamps a run recorded, in order: tick k's is the k-th.
pub fn tick_stamps(found: &Value) -> Vec<i64> {
    found["joint_state_stamps"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_i64().unwrap())
        .collect()
}

/// The tick stamped `stamp` among `ticks` (a realtime run's ticks are on the system clock:
/// their stamps are not multiples of the period).
pub fn tick_of(ticks: &[i64], stamp: i64) -> usize {
    ticks
        .binary_search(&stamp)
        .unwrap_or_else(|_| panic!("no tick is stamped {stamp} ns"))
}

/// `stamps` hold every tick of a realtime run at `period_ns`, in order: each a period after the
/// one before, or more when the tick started late (by more than the plant's 5 ms); a gap of a
/// whole number of periods is a tick the recording lost.
pub fn assert_every_tick(stamps: &[i64], period_ns: i64) {
    for (k, pair) in stamps.windows(2).enumerate() {
        let gap = pair[1] - pair[0];
        let late_start = gap > period_ns + 5_000_000 && gap % period_ns != 0;
        assert!(
            gap == period_ns || late_start,
            "ticks {k} and {} are {gap} ns apart",
            k + 1
        );
    }
}
