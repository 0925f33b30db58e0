//! The checks a commanded pose must pass before it moves the robot: finite, inside the
//! workspace box, wrench-feasible with the commanded carriages, and reachable within the winch
//! and carriage speed limits since the last accepted command. A refused pose leaves the last
//! good command in force.

use cdpm_core::tension::TensionAllocator;
use cdpm_core::{CableGeometry, Pose, Robot};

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
