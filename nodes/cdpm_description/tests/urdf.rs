//! The URDF of every robot file (and of the thesis robot in another frame, with other limits and
//! speed) read by an independent reader (`yourdfpy`, through
//! `tests/interop/read_urdf.py`): one tree rooted at the world frame, a fixed joint per rail at
//! its foot, a prismatic joint per cable named as in `joint_states` with the file's limits and
//! carriage speed, its child where the carriage is when the joint is set to a height; and the
//! platform's own tree with each anchor where the file puts it.

use cdpm_core::Robot;
use cdpm_description::urdf::{platform_urdf, robot_urdf};
use cdpm_ros::frames;
use cdpm_test_harness::python;
use serde_json::Value;

fn repo() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// What the reader finds in `urdf`, with `values` set on its joints.
fn read(urdf: &str, values: &[(String, f64)]) -> Value {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("robot.urdf");
    std::fs::write(&path, urdf).unwrap();
    let output = python::command()
        .arg(repo().join("tests/interop/read_urdf.py"))
        .arg(&path)
        .args(
            values
                .iter()
                .map(|(joint, value)| format!("{joint}={value}")),
        )
        .output()
        .unwrap_or_else(|e| panic!("{} ({e})", python::hint()));
    assert!(
        output.status.success(),
        "read_urdf.py: {}\n{}",
        String::from_utf8_lossy(&output.stderr),
        python::hint()
    );
    serde_json::from_slice(&output.stdout).unwrap()
}

fn xyz(value: &Value) -> [f64; 3] {
    let v: Vec<f64> = serde_json::from_value(value.clone()).unwrap();
    [v[0], v[1], v[2]]
}

fn near(a: [f64; 3], b: [f64; 3]) -> bool {
    a.iter().zip(b).all(|(a, b)| (a - b).abs() < 1e-12)
}

/// Every robot file, by name, and the thesis robot changed.
fn robots() -> Vec<(String, Robot)> {
    let mut robots: Vec<(String, Robot)> = std::fs::read_dir(repo().join("params/robots"))
        .unwrap()
        .map(|entry| entry.unwrap().path())
        .filter(|path| path.extension().is_some_and(|e| e == "yaml"))
        .map(|path| (path.display().to_string(), Robot::load(&path).unwrap()))
        .collect();
    let text = std::fs::read_to_string(repo().join("params/robots/thesis_8cable.yaml")).unwrap();
    let changed = text
        .replace("frame_id: world", "frame_id: map")
        .replace("carriage_max_speed: 1.0", "carriage_max_speed: 0.8")
        .replacen("z_limits: [0.0, 10.0]", "z_limits: [0.25, 9.5]", 1);
    robots.push(("changed".into(), Robot::from_yaml(&changed).unwrap()));
    robots
}

#[test]
fn every_robot_file_reads_as_urdf_with_its_rails_carriages_and_anchors() {
    for (what, robot) in robots() {
        // Each carriage set somewhere inside its limits, different for each.
        let heights: Vec<(String, f64)> = robot
            .cables
            .iter()
            .enumerate()
            .map(|(k, cable)| {
                let share = (k as f64 + 1.0) / (robot.cable_count() as f64 + 1.0);
                let limits = cable.z_limits;
                (
                    frames::carriage(&cable.name),
                    limits.min + share * (limits.max - limits.min),
                )
            })
            .collect();
        let found = read(&robot_urdf(&robot), &heights);
        assert_eq!(found["root"], robot.frame_id.as_str(), "{what}");
        let joints = found["joints"].as_array().unwrap();
        assert_eq!(
            joints.len(),
            robot.rails.len() + robot.cable_count(),
            "{what}"
        );
        for (index, rail) in robot.rails.iter().enumerate() {
            let name = format!("rail_{}", index + 1);
            let joint = joints.iter().find(|j| j["name"] == name.as_str()).unwrap();
            assert_eq!(joint["type"], "fixed", "{what} {name}");
            assert_eq!(joint["parent"], robot.frame_id.as_str());
            assert!(
                near(xyz(&joint["origin"]), [rail.xy.x, rail.xy.y, 0.0]),
                "{what} {name}"
            );
        }
        for (index, cable) in robot.cables.iter().enumerate() {
            let name = frames::carriage(&cable.name);
            let joint = joints.iter().find(|j| j["name"] == name.as_str()).unwrap();
            assert_eq!(joint["type"], "prismatic", "{what} {name}");
            assert_eq!(joint["parent"], format!("rail_{}", cable.rail + 1).as_str());
            assert_eq!(xyz(&joint["axis"]), [0.0, 0.0, 1.0]);
            let limit = &joint["limit"];
            assert_eq!(limit["lower"], cable.z_limits.min, "{what} {name}");
            assert_eq!(limit["upper"], cable.z_limits.max, "{what} {name}");
            assert_eq!(limit["velocity"], robot.actuators.carriage_max_speed);
            // The carriage's frame is the cable's exit point at that height.
            let height = heights[index].1;
            let placed = xyz(&found["placed"][joint["child"].as_str().unwrap()]);
            assert!(
                near(placed, [cable.rail_xy.x, cable.rail_xy.y, height]),
                "{what} {name}: {placed:?}"
            );
        }

        let platform = read(&platform_urdf(&robot), &[]);
        assert_eq!(platform["root"], "platform", "{what}");
        for (index, cable) in robot.cables.iter().enumerate() {
            let placed = xyz(&platform["placed"][frames::anchor(index).as_str()]);
            assert!(
                near(placed, cable.anchor.into()),
                "{what} anchor {index}: {placed:?}"
            );
        }
    }
}
