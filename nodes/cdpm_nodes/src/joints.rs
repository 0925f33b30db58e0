//! The plant's `joint_states` layout: for each cable `<name>` (length m, rate m/s, model tension
//! N) and then for each cable `<name>_carriage` (height m, rate m/s, effort 0). All arrays the
//! same length.

use cdpm_core::Robot;
use cdpm_msgs::sensor_msgs::JointState;
use cdpm_msgs::std_msgs::Header;

/// The measured state a controller reads from `joint_states`.
#[derive(Clone, Debug, PartialEq)]
pub struct Measured {
    /// Cable lengths, m.
    pub lengths: Vec<f64>,
    /// Carriage heights, m.
    pub heights: Vec<f64>,
    /// Carriage rates, m/s (zero where the message has no velocities, as ROS allows).
    pub height_rates: Vec<f64>,
}

/// Joint names in plant order.
pub fn joint_names(robot: &Robot) -> Vec<String> {
    let cables = robot.cables.iter().map(|c| c.name.clone());
    let carriages = robot
        .cables
        .iter()
        .map(|c| cdpm_ros::frames::carriage(&c.name));
    cables.chain(carriages).collect()
}

/// A `joint_states` message from the plant's state.
pub fn joint_state(
    header: Header,
    names: &[String],
    lengths: &[f64],
    length_rates: &[f64],
    tensions: &[f64],
    heights: &[f64],
    height_rates: &[f64],
) -> JointState {
    JointState {
        header,
        name: names.to_vec(),
        position: lengths.iter().chain(heights).copied().collect(),
        velocity: length_rates.iter().chain(height_rates).copied().collect(),
        effort: tensions
            .iter()
            .copied()
            .chain(heights.iter().map(|_| 0.0))
            .collect(),
    }
}

/// Reads lengths and heights from a `joint_states` message, by name (any order, extra joints
/// ignored), or says what is wrong with it.
pub fn measured(robot: &Robot, message: &JointState) -> Result<Measured, String> {
    if message.position.len() != message.name.len() {
        return Err(format!(
            "joint_states: {} names but {} positions",
            message.name.len(),
            message.position.len()
        ));
    }
    if !message.velocity.is_empty() && message.velocity.len() != message.name.len() {
        return Err(format!(
            "joint_states: {} names but {} velocities",
            message.name.len(),
            message.velocity.len()
        ));
    }
    let index_of = |name: &str| -> Result<usize, String> {
        message
            .name
            .iter()
            .position(|n| n == name)
            .ok_or_else(|| format!("joint_states: no joint {name}"))
    };
    let finite = |name: &str, field: &str, value: f64| {
        if value.is_finite() {
            Ok(value)
        } else {
            Err(format!("joint_states: joint {name} {field} is {value}"))
        }
    };
    let position = |name: &str| finite(name, "position", message.position[index_of(name)?]);
    let rate = |name: &str| match message.velocity.is_empty() {
        true => Ok(0.0),
        false => finite(name, "velocity", message.velocity[index_of(name)?]),
    };
    let carriage = |c: &cdpm_core::Cable| cdpm_ros::frames::carriage(&c.name);
    let lengths = robot
        .cables
        .iter()
        .map(|c| position(&c.name))
        .collect::<Result<_, _>>()?;
    let heights = robot
        .cables
        .iter()
        .map(|c| position(&carriage(c)))
        .collect::<Result<Vec<f64>, _>>()?;
    let height_rates = robot
        .cables
        .iter()
        .map(|c| rate(&carriage(c)))
        .collect::<Result<_, _>>()?;
    robot
        .check_heights(&heights)
        .map_err(|e| format!("joint_states: carriages: {e}"))?;
    Ok(Measured {
        lengths,
        heights,
        height_rates,
    })
}

/// The `joint_states` of the robot standing still at `pose` with its carriages at `heights`:
/// the cables at the lengths that pose needs, nothing moving, no tension measured.
pub fn at_rest(
    robot: &Robot,
    header: Header,
    pose: &cdpm_core::Pose,
    heights: &[f64],
) -> JointState {
    let lengths = cdpm_core::CableGeometry::compute(robot, pose, heights).lengths;
    let n = robot.cable_count();
    joint_state(
        header,
        &joint_names(robot),
        &lengths,
        &vec![0.0; n],
        &vec![0.0; n],
        heights,
        &vec![0.0; n],
    )
}

/// Tick `stamp`'s per-tick inputs for a robot standing at `standing` with its carriages at home
/// (`joint_states`, and a `rail_cmd` keeping them there) and commanded to `commanded`
/// (`pose_cmd`): what a node's tests feed it.
pub fn standing_tick(
    robot: &Robot,
    stamp: cdpm_msgs::builtin_interfaces::Time,
    standing: &cdpm_core::Pose,
    commanded: &cdpm_core::Pose,
) -> (
    cdpm_msgs::geometry_msgs::PoseStamped,
    cdpm_msgs::cdpm::RailCommand,
    JointState,
) {
    let heights = robot.home_heights();
    let state = at_rest(robot, Header::new(stamp, ""), standing, &heights);
    let rail = cdpm_msgs::cdpm::RailCommand {
        header: Header::new(stamp, ""),
        name: robot.cables.iter().map(|c| c.name.clone()).collect(),
        height: heights,
    };
    let pose = cdpm_msgs::geometry_msgs::PoseStamped {
        header: Header::new(stamp, "world"),
        pose: crate::pose_to_msg(commanded),
    };
    (pose, rail, state)
}

/// A `joint_states` of tick `stamp` with the robot at rest at the box centre, home carriages
/// (what the ticks' tests feed their nodes).
#[cfg(test)]
pub(crate) fn test_state(robot: &Robot, stamp: cdpm_msgs::builtin_interfaces::Time) -> JointState {
    let centre = cdpm_core::Pose::from_position(robot.workspace_box.center());
    at_rest(
        robot,
        Header::new(stamp, ""),
        &centre,
        &robot.home_heights(),
    )
}
