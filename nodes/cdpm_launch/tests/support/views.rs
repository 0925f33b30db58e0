//! What a recording shows the views: `/tf` and `markers`, against the recorded ticks.

use serde_json::Value;

use super::floats;

/// `/tf` in a recording `found`: for every tick, `world` → `platform` once, equal to that tick's
/// `pose` (to 1e-9), and each `rail_<i>` → `<cable>_carriage` at its `joint_states` height.
pub fn check_frames(found: &Value, ticks: usize) {
    let robot = super::thesis_robot();
    let transforms = found["tf"].as_array().unwrap();
    let poses = found["poses"].as_array().unwrap();
    let orientations = found["orientations"].as_array().unwrap();
    let heights = found["carriage_heights"].as_array().unwrap();
    assert_eq!(poses.len(), ticks, "a pose per tick");
    for ((pose, orientation), state) in poses.iter().zip(orientations).zip(heights) {
        let stamp = &pose[0];
        let at: Vec<&Value> = transforms.iter().filter(|t| t[0] == *stamp).collect();
        let platform: Vec<&&Value> = at.iter().filter(|t| t[2] == "platform").collect();
        assert_eq!(platform.len(), 1, "world → platform once at {stamp}");
        let platform = platform[0];
        assert_eq!(platform[1], "world");
        let values = |v: &[Value]| v.iter().map(|x| x.as_f64().unwrap()).collect::<Vec<f64>>();
        let pose = pose.as_array().unwrap();
        let orientation = orientation.as_array().unwrap();
        let expected = values(&pose[1..4])
            .into_iter()
            .chain(values(&orientation[1..5]));
        let platform = platform.as_array().unwrap();
        for (got, want) in values(&platform[3..10]).into_iter().zip(expected) {
            assert!(
                (got - want).abs() < 1e-9,
                "platform at {stamp}: {platform:?}"
            );
        }
        assert_eq!(state[0], *stamp);
        for cable in &robot.cables {
            let child = format!("{}_carriage", cable.name);
            let frame = at.iter().find(|t| t[2] == child.as_str()).unwrap();
            assert_eq!(frame[1], format!("rail_{}", cable.rail + 1).as_str());
            assert_eq!(frame[5], state[1][&child], "{child} at {stamp}");
        }
    }
}

/// In `found`, a `markers` message for every tick with a winch command (which needs what the
/// markers need, and more), each cable drawn from its carriage's exit point at that tick's
/// `joint_states` height to its anchor on the platform at that tick's `pose_cmd` (to 1e-9 m).
pub fn check_cable_markers(found: &Value) {
    let robot = super::thesis_robot();
    let at = |key: &str, stamp: &Value| {
        found[key]
            .as_array()
            .unwrap()
            .iter()
            .find(|row| row[0] == *stamp)
            .cloned()
    };
    for stamp in found["winch_cmd_stamps"].as_array().unwrap() {
        assert!(
            at("cable_markers", stamp).is_some(),
            "no markers at {stamp}"
        );
    }
    let drawn = found["cable_markers"].as_array().unwrap();
    assert!(!drawn.is_empty());
    for row in drawn {
        let stamp = &row[0];
        let pose = at("pose_cmds", stamp).unwrap();
        let p = floats(&pose);
        let platform = cdpm_core::Pose {
            position: nalgebra::Vector3::new(p[1], p[2], p[3]),
            orientation: nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                p[7], p[4], p[5], p[6],
            )),
        };
        let heights = at("carriage_heights", stamp).unwrap();
        let heights: Vec<f64> = robot
            .cables
            .iter()
            .map(|c| heights[1][format!("{}_carriage", c.name)].as_f64().unwrap())
            .collect();
        let geometry = cdpm_core::CableGeometry::compute(&robot, &platform, &heights);
        let points = row[1].as_array().unwrap();
        assert_eq!(points.len(), 2 * robot.cable_count());
        for k in 0..robot.cable_count() {
            let (exit, anchor) = (floats(&points[2 * k]), floats(&points[2 * k + 1]));
            for axis in 0..3 {
                assert!(
                    (exit[axis] - geometry.carriages[(axis, k)]).abs() < 1e-9,
                    "{stamp}"
                );
                assert!(
                    (anchor[axis] - geometry.anchors[(axis, k)]).abs() < 1e-9,
                    "{stamp}"
                );
            }
        }
    }
}
