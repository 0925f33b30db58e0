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

/// `workspace` in a recording `found` of the thesis robot (its `summary.json` beside it as
/// `summary`): clouds came, in `world` with x, y, z and margin; the first and the last hold
/// exactly the boundary shell of what `cdpm workspace --points` finds feasible at the carriages
/// of the `joint_states` their stamp names (each feasible point one of whose six neighbours
/// along the grid's axes is not, worked out here from the CSV), every margin ≥ 0, each message
/// under 512 KB; the newest map's status on `/diagnostics` has the volume `cdpm workspace`
/// finds at its carriages and a mean margin; and the summary's volumes are what
/// `cdpm workspace` reports at the start's and the end's carriages.
pub fn check_workspace(found: &Value, summary: &Value) {
    let clouds = found["workspace"].as_array().unwrap();
    assert!(clouds.len() >= 2, "{} workspace clouds", clouds.len());
    for cloud in [&clouds[0], clouds.last().unwrap()] {
        assert_eq!(cloud["frame_id"], "world");
        assert_eq!(
            cloud["fields"],
            serde_json::json!(["x", "y", "z", "margin"])
        );
        let points: Vec<Vec<f64>> = cloud["points"]
            .as_array()
            .unwrap()
            .iter()
            .map(floats)
            .collect();
        assert_eq!(points.len() as u64, cloud["count"].as_u64().unwrap());
        assert!(points.iter().all(|p| p[3] >= 0.0), "a margin below 0");
        let state = found["carriage_heights"]
            .as_array()
            .unwrap()
            .iter()
            .find(|s| s[0] == cloud["stamp"])
            .unwrap_or_else(|| panic!("no joint_states at the cloud's stamp {}", cloud["stamp"]));
        let heights: Vec<f64> = super::thesis_robot()
            .cables
            .iter()
            .map(|c| state[1][format!("{}_carriage", c.name)].as_f64().unwrap())
            .collect();
        let step = grid_step(&points);
        let expected = boundary_at(&heights, step);
        assert_eq!(points.len(), expected.len(), "shell sizes at step {step} m");
        for (got, want) in points.iter().zip(&expected) {
            let off = (0..3).map(|k| (got[k] - want[k]).abs()).fold(0.0, f64::max);
            assert!(off < 1e-5, "cloud point {got:?}, shell point {want:?}");
        }
        // Under 512 KB: 16 bytes a point.
        assert!(points.len() * 16 < 512 * 1024, "{} points", points.len());
    }
    // The newest map's status on /diagnostics (published at its own rate, so not every map's):
    // the volume `cdpm workspace` finds at its carriages and step, and a mean margin.
    let status = found["diagnostics"]
        .as_array()
        .unwrap()
        .iter()
        .rfind(|s| s[0] == "cdpm/cdpm_workspace" && s[3].get("volume_m3").is_some())
        .expect("no workspace map status on /diagnostics");
    let value = |key: &str| -> f64 { status[3][key].as_str().unwrap().parse().unwrap() };
    let (sec, nanosec) = status[3]["heights_stamp"]
        .as_str()
        .unwrap()
        .split_once('.')
        .unwrap();
    let stamp = sec.parse::<i64>().unwrap() * 1_000_000_000 + nanosec.parse::<i64>().unwrap();
    let state = found["carriage_heights"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s[0] == stamp)
        .unwrap_or_else(|| panic!("no joint_states at the status's stamp {stamp}"));
    let heights: Vec<f64> = super::thesis_robot()
        .cables
        .iter()
        .map(|c| state[1][format!("{}_carriage", c.name)].as_f64().unwrap())
        .collect();
    let step = value("step_m");
    let volume = feasible_points(&heights, step).len() as f64 * step.powi(3);
    assert!((value("volume_m3") - volume).abs() < 1e-9, "{status}");
    assert!(value("mean_margin_n") > 0.0, "{status}");

    let rails = &summary["rails"];
    let workspace = &summary["workspace"];
    assert_eq!(workspace["step_m"], 0.1);
    for (z, volume) in [
        ("initial_z", "initial_volume_m3"),
        ("final_z", "final_volume_m3"),
    ] {
        let heights = floats(&rails[z]);
        let found = feasible_points(&heights, 0.1).len() as f64 * 1e-3;
        let summarized = workspace[volume].as_f64().unwrap();
        assert!(
            (summarized - found).abs() < 1e-9,
            "{volume}: {summarized} vs {found}"
        );
    }
}

/// The boundary shell of the thesis robot's level workspace at `heights`, mapped at `step` by
/// `cdpm workspace --points`, x-major.
pub fn boundary_at(heights: &[f64], step: f64) -> Vec<[f64; 3]> {
    shell_of(&feasible_points(heights, step), step)
}

/// The spacing of a cloud's grid: the smallest gap between two points of one vertical line.
pub fn grid_step(points: &[Vec<f64>]) -> f64 {
    let mut gaps = Vec::new();
    for (a, b) in points.iter().zip(points.iter().skip(1)) {
        if a[0] == b[0] && a[1] == b[1] {
            gaps.push(b[2] - a[2]);
        }
    }
    let step = gaps.into_iter().fold(f64::INFINITY, f64::min);
    // Grid steps are given in millimetres or coarser; the cloud's are float32.
    (step * 1000.0).round() / 1000.0
}

/// The feasible points `cdpm workspace --points` writes for the thesis robot at `heights`.
fn feasible_points(heights: &[f64], step: f64) -> Vec<[f64; 3]> {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("points.csv");
    let rails = heights
        .iter()
        .map(|z| z.to_string())
        .collect::<Vec<_>>()
        .join(",");
    let robot = super::repo().join("params/robots/thesis_8cable.yaml");
    let step = step.to_string();
    super::cdpm(&[
        "workspace".as_ref(),
        "--robot".as_ref(),
        robot.as_os_str(),
        "--step".as_ref(),
        step.as_ref(),
        "--rails".as_ref(),
        rails.as_ref(),
        "--points".as_ref(),
        csv.as_os_str(),
    ]);
    let text = std::fs::read_to_string(&csv).unwrap();
    text.lines()
        .skip(1)
        .map(|line| {
            let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
            [v[0], v[1], v[2]]
        })
        .collect()
}

/// The points of `feasible` (x-major, on a grid of spacing `step` from the robot's box
/// corner) that have a neighbour at ±`step` along some axis that is not in `feasible`.
fn shell_of(feasible: &[[f64; 3]], step: f64) -> Vec<[f64; 3]> {
    let corner = super::thesis_robot().workspace_box.min;
    let index = |p: &[f64; 3]| -> [i64; 3] {
        std::array::from_fn(|k| ((p[k] - corner[k]) / step).round() as i64)
    };
    let set: std::collections::HashSet<[i64; 3]> = feasible.iter().map(index).collect();
    feasible
        .iter()
        .filter(|p| {
            let [i, j, k] = index(p);
            [
                [i - 1, j, k],
                [i + 1, j, k],
                [i, j - 1, k],
                [i, j + 1, k],
                [i, j, k - 1],
                [i, j, k + 1],
            ]
            .iter()
            .any(|n| !set.contains(n))
        })
        .copied()
        .collect()
}
