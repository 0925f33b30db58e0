//! Forward kinematics: IK → FK round trips over several geometries, and the thesis' Table 3 run
//! against an independent least-squares solution (scipy, `tests/fixtures/fk_table3.json`).

use cdpm_core::{CableGeometry, FkOptions, ForwardKinematics, Pose, Robot};
use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};
use serde_json::Value;

fn repo(path: &str) -> String {
    format!("{}/../../{path}", env!("CARGO_MANIFEST_DIR"))
}

/// A robot file from `(rail x, rail y, home z, anchor)` per cable.
fn robot_yaml(cables: &[([f64; 2], f64, [f64; 3])]) -> String {
    let mut yaml = String::from(
        "name: test\nweight_n: 25.0\nworkspace_box: {min: [-1, -1, 0], max: [10, 10, 9]}\ncables:\n",
    );
    for (i, (xy, z, b)) in cables.iter().enumerate() {
        yaml += &format!(
            "  - {{name: c{i}, rail_xy: [{}, {}], attachment_z: {z}, z_limits: [0, 10], \
             anchor: [{}, {}, {}], tension_limits: [20, 120]}}\n",
            xy[0], xy[1], b[0], b[1], b[2]
        );
    }
    yaml
}

fn geometries() -> Vec<(&'static str, Robot)> {
    let thesis = Robot::load(repo("params/robots/thesis_8cable.yaml")).unwrap();
    let seven: Vec<_> = thesis
        .cables
        .iter()
        .take(7)
        .map(|c| ([c.rail_xy.x, c.rail_xy.y], c.home_z, c.anchor.into()))
        .collect();
    // Eight rails, one per cable, on a 9 m × 5 m rectangle, uncrossed, box-shaped platform.
    let eight_rails = [
        ([0.0, 0.0], 6.0, [-0.3, -0.2, 0.2]),
        ([0.0, 0.5], 1.0, [-0.3, -0.1, -0.2]),
        ([9.0, 0.0], 6.0, [0.3, -0.2, 0.2]),
        ([8.5, 0.0], 1.0, [0.2, -0.2, -0.2]),
        ([9.0, 5.0], 6.0, [0.3, 0.2, 0.2]),
        ([9.0, 4.5], 1.0, [0.3, 0.1, -0.2]),
        ([0.0, 5.0], 6.0, [-0.3, 0.2, 0.2]),
        ([0.5, 5.0], 1.0, [-0.2, 0.2, -0.2]),
    ];
    // Ten cables on a triangle of rails, two or more carriages per rail.
    let triangle = [
        ([0.0, 0.0], 7.0, [-0.2, -0.1, -0.2]),
        ([0.0, 0.0], 1.0, [-0.2, -0.1, 0.2]),
        ([0.0, 0.0], 4.0, [-0.1, -0.2, 0.0]),
        ([8.0, 0.0], 7.0, [0.2, -0.1, -0.2]),
        ([8.0, 0.0], 1.0, [0.2, -0.1, 0.2]),
        ([8.0, 0.0], 4.0, [0.1, -0.2, 0.0]),
        ([4.0, 7.0], 7.0, [0.0, 0.25, -0.2]),
        ([4.0, 7.0], 1.0, [0.0, 0.25, 0.2]),
        ([4.0, 7.0], 4.0, [0.1, 0.2, 0.0]),
        ([4.0, 7.0], 5.5, [-0.1, 0.2, 0.1]),
    ];
    vec![
        ("thesis", thesis.clone()),
        (
            "thesis_7_cables",
            Robot::from_yaml(&robot_yaml(&seven)).unwrap(),
        ),
        (
            "eight_rails",
            Robot::from_yaml(&robot_yaml(&eight_rails)).unwrap(),
        ),
        (
            "triangle_10_cables",
            Robot::from_yaml(&robot_yaml(&triangle)).unwrap(),
        ),
    ]
}

fn rotation_angle(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>) -> f64 {
    a.angle_to(b)
}

#[test]
fn ik_then_fk_recovers_the_pose_from_starts_0_3_m_and_10_degrees_off() {
    let ten_degrees = 10f64.to_radians();
    let offsets = [
        Vector3::new(1.0, 0.0, 0.0),
        Vector3::new(0.0, -1.0, 0.0),
        Vector3::new(0.0, 0.0, 1.0),
        Vector3::new(1.0, 1.0, -1.0).normalize(),
        Vector3::new(-1.0, 2.0, 0.5).normalize(),
    ];
    let mut solves = 0;
    for (name, robot) in geometries() {
        let centre = robot.frame_box().center();
        let mut heights = robot.home_heights();
        // Also with carriages moved off their homes, as after a reconfiguration.
        for (k, z) in heights.iter_mut().enumerate() {
            *z += if k % 2 == 0 { 0.3 } else { 0.2 };
        }
        let mut fk = ForwardKinematics::new(&robot);
        let options = FkOptions::new(&robot);
        for carriage_heights in [robot.home_heights(), heights] {
            for (p, rpy) in [
                ([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
                ([0.7, -0.4, 0.3], [0.1, -0.05, 0.2]),
                ([-0.5, 0.6, -0.6], [-0.15, 0.1, -0.3]),
            ] {
                let truth = Pose::from_xyz_rpy((centre + Vector3::from(p)).into(), rpy);
                let lengths = CableGeometry::compute(&robot, &truth, &carriage_heights).lengths;
                for dir in &offsets {
                    let start = Pose {
                        position: truth.position + 0.3 * dir,
                        orientation: UnitQuaternion::from_scaled_axis(
                            dir.cross(&Vector3::new(0.3, 0.5, 0.8)).normalize() * ten_degrees,
                        ) * truth.orientation,
                    };
                    assert!(
                        (rotation_angle(&start.orientation, &truth.orientation) - ten_degrees)
                            .abs()
                            < 1e-12
                    );
                    let sol = fk.solve(&robot, &lengths, &carriage_heights, &start, &options);
                    let position_error = (sol.pose.position - truth.position).norm();
                    let angle_error = rotation_angle(&sol.pose.orientation, &truth.orientation);
                    assert!(sol.converged, "{name}: {sol:?}");
                    assert!(
                        position_error < 1e-9,
                        "{name}: position off by {position_error:e}"
                    );
                    assert!(
                        angle_error < 1e-9,
                        "{name}: orientation off by {angle_error:e}"
                    );
                    assert!(sol.residual_norm < 1e-9, "{name}: {sol:?}");
                    solves += 1;
                }
            }
        }
    }
    assert_eq!(solves, 4 * 2 * 3 * 5);
}

fn vec3(v: &Value) -> Vector3<f64> {
    Vector3::from_iterator(v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()))
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

#[test]
fn table_3_run_matches_scipy_least_squares() {
    let robot = Robot::load(repo("params/robots/thesis_8cable.yaml")).unwrap();
    let fixture: Value = serde_json::from_str(
        &std::fs::read_to_string(repo("tests/fixtures/fk_table3.json")).unwrap(),
    )
    .unwrap();
    let samples = fixture["samples"].as_array().unwrap();
    assert_eq!(samples.len(), 201);
    let mut fk = ForwardKinematics::new(&robot);
    let options = FkOptions::new(&robot);
    let mut worst_position: f64 = 0.0;
    let mut worst_angle: f64 = 0.0;
    let mut most_iterations = 0;
    for sample in samples {
        let t = sample["t"].as_f64().unwrap();
        let heights = floats(&sample["heights"]);
        let lengths = floats(&sample["lengths"]);
        let start_rpy = floats(&sample["start_rpy"]);
        let start = Pose::from_xyz_rpy(
            vec3(&sample["start_position"]).into(),
            [start_rpy[0], start_rpy[1], start_rpy[2]],
        );
        let sol = fk.solve(&robot, &lengths, &heights, &start, &options);
        let reference_rows = sample["rotation_matrix"].as_array().unwrap();
        let reference = Matrix3::from_fn(|r, c| reference_rows[r][c].as_f64().unwrap());
        let reference =
            UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(reference));
        let position_error = (sol.pose.position - vec3(&sample["position"])).norm();
        let angle_error = sol.pose.orientation.angle_to(&reference);
        let reference_residual = sample["residual_norm"].as_f64().unwrap();
        assert!(sol.converged, "t = {t}: {sol:?}");
        assert!(
            position_error < 1e-6,
            "t = {t}: position off by {position_error:e}"
        );
        assert!(
            angle_error < 1e-6,
            "t = {t}: orientation off by {angle_error:e}"
        );
        assert!(
            (sol.residual_norm - reference_residual).abs() < 1e-9,
            "t = {t}"
        );
        // The lengths are inconsistent: the least-squares residual is far from zero.
        assert!(sol.residual_norm > 0.5);
        worst_position = worst_position.max(position_error);
        worst_angle = worst_angle.max(angle_error);
        most_iterations = most_iterations.max(sol.iterations);
    }
    eprintln!(
        "Table 3 vs scipy: worst position {worst_position:e} m, worst angle {worst_angle:e} rad, \
         at most {most_iterations} iterations"
    );
}
