//! The checks a commanded pose must pass before it moves the robot: finite, inside the
//! workspace box, wrench-feasible with the commanded carriages, and reachable within the winch
//! and carriage speed limits since the last accepted command. A refused pose leaves the last
//! good command in force.

use crate::tension::TensionAllocator;
use crate::{CableGeometry, Pose, Robot};

/// Relative slack on speed limits, for set-points such as 8.3 − 8.2 that differ from 0.1 in
/// the last bits.
const SPEED_SLACK: f64 = 1e-9;

/// The last accepted command.
#[derive(Debug, Clone, PartialEq)]
pub struct Accepted {
    /// Its time, ns.
    pub t_ns: i64,
    /// Cable lengths, m.
    pub lengths: Vec<f64>,
    /// Carriage set-points, m.
    pub heights: Vec<f64>,
}

/// Checks `pose` with carriages `heights` at `t_ns`; `geometry` is updated to that pose. Returns
/// why the pose is refused.
pub fn check(
    robot: &Robot,
    geometry: &mut CableGeometry,
    allocator: &mut TensionAllocator,
    t_ns: i64,
    pose: &Pose,
    heights: &[f64],
    previous: Option<&Accepted>,
) -> Result<(), String> {
    let p = pose.position;
    if !p.iter().all(|v| v.is_finite()) || !pose.orientation.coords.iter().all(|v| v.is_finite()) {
        return Err(format!("pose is not finite: {p:?}"));
    }
    let (min, max) = (robot.workspace_box.min, robot.workspace_box.max);
    if (0..3).any(|i| p[i] < min[i] || p[i] > max[i]) {
        return Err(format!(
            "position ({:.3}, {:.3}, {:.3}) is outside the workspace box [{:?}, {:?}]",
            p.x,
            p.y,
            p.z,
            min.as_slice(),
            max.as_slice()
        ));
    }
    geometry.update(robot, pose, heights);
    if !allocator.is_feasible(&geometry.structure) {
        return Err(
            "pose is not wrench-feasible: no tensions within limits balance the load".into(),
        );
    }
    if let Some(previous) = previous {
        let dt = (t_ns - previous.t_ns) as f64 / 1e9;
        if dt <= 0.0 {
            return Err(format!(
                "stamp does not advance past the last command ({} ns)",
                previous.t_ns
            ));
        }
        let limit = |max_speed: f64| max_speed * dt * (1.0 + SPEED_SLACK);
        let too_fast = |now: &[f64], before: &[f64], max_speed: f64| {
            now.iter()
                .zip(before)
                .enumerate()
                .map(|(i, (a, b))| (i, (a - b).abs()))
                .find(|(_, step)| *step > limit(max_speed))
        };
        if let Some((i, step)) = too_fast(
            &geometry.lengths,
            &previous.lengths,
            robot.actuators.winch_max_speed,
        ) {
            return Err(format!(
                "{} would change by {step:.4} m in {dt} s: faster than winch_max_speed {} m/s",
                robot.cables[i].name, robot.actuators.winch_max_speed
            ));
        }
        if let Some((i, step)) = too_fast(
            heights,
            &previous.heights,
            robot.actuators.carriage_max_speed,
        ) {
            return Err(format!(
                "carriage {} would move {step:.4} m in {dt} s: faster than carriage_max_speed {} m/s",
                robot.cables[i].name, robot.actuators.carriage_max_speed
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tension::Objective;
    use crate::test_robots::thesis;

    fn check_pose(robot: &Robot, pose: Pose, previous: Option<&Accepted>) -> Result<(), String> {
        let mut geometry = CableGeometry::new(robot);
        let mut allocator = TensionAllocator::new(robot, Objective::MinimumNorm);
        check(
            robot,
            &mut geometry,
            &mut allocator,
            100_000_000,
            &pose,
            &robot.home_heights(),
            previous,
        )
    }

    #[test]
    fn a_pose_inside_and_feasible_passes() {
        let robot = thesis();
        check_pose(&robot, Pose::from_xyz_rpy([3.5, 3.5, 4.0], [0.0; 3]), None).unwrap();
    }

    #[test]
    fn each_kind_of_bad_pose_is_refused_with_its_reason() {
        let robot = thesis();
        let nan = Pose::from_xyz_rpy([f64::NAN, 3.5, 4.0], [0.0; 3]);
        assert!(
            check_pose(&robot, nan, None)
                .unwrap_err()
                .starts_with("pose is not finite")
        );
        let outside = Pose::from_xyz_rpy([3.5, 3.5, 7.9], [0.0; 3]);
        assert!(
            check_pose(&robot, outside, None)
                .unwrap_err()
                .contains("outside the workspace box")
        );
        let turned = Pose::from_xyz_rpy([3.5, 3.5, 4.0], [0.0, 0.0, 0.9]);
        assert!(
            check_pose(&robot, turned, None)
                .unwrap_err()
                .starts_with("pose is not wrench-feasible")
        );
        // 1.5 m along x in 0.1 s: the cables change by more than 0.5 m (winch_max_speed 5 m/s).
        let start = Pose::from_xyz_rpy([3.0, 3.5, 4.0], [0.0; 3]);
        let before = Accepted {
            t_ns: 0,
            lengths: CableGeometry::compute(&robot, &start, &robot.home_heights()).lengths,
            heights: robot.home_heights(),
        };
        let jump = Pose::from_xyz_rpy([4.5, 3.5, 4.0], [0.0; 3]);
        let err = check_pose(&robot, jump, Some(&before)).unwrap_err();
        assert!(err.contains("faster than winch_max_speed 5 m/s"), "{err}");
    }

    #[test]
    fn a_carriage_set_point_that_jumps_is_refused() {
        let robot = thesis();
        let pose = Pose::from_xyz_rpy([3.5, 3.5, 4.0], [0.0; 3]);
        let mut heights = robot.home_heights();
        let before = Accepted {
            t_ns: 0,
            lengths: CableGeometry::compute(&robot, &pose, &heights).lengths,
            heights: heights.clone(),
        };
        heights[0] += 0.25; // 2.5 m/s against carriage_max_speed 1 m/s
        let mut geometry = CableGeometry::new(&robot);
        let mut allocator = TensionAllocator::new(&robot, Objective::MinimumNorm);
        let err = check(
            &robot,
            &mut geometry,
            &mut allocator,
            100_000_000,
            &pose,
            &heights,
            Some(&before),
        )
        .unwrap_err();
        assert!(
            err.starts_with("carriage cable_1 would move 0.2500 m"),
            "{err}"
        );
    }
}
