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
    /// Carriage rates, m/s (zero where the message has no velocities, as ROS allows; see
    /// [`RateEstimate`]).
    pub height_rates: Vec<f64>,
    /// Whether the message had velocities.
    pub rates_measured: bool,
}

/// Longest gap between two `joint_states` over which a carriage rate is still estimated.
pub const LONGEST_RATE_GAP_S: f64 = 1.0;

/// Carriage rates for `joint_states` that have none (a hardware driver's, positions only, as
/// ros2_control's `joint_state_broadcaster` publishes a position-only interface): the backward
/// difference of each carriage's height over the stamps of two messages in a row. The first
/// message, one older than the newest, or one more than [`LONGEST_RATE_GAP_S`] after it, has
/// rates of zero; the same message again has the rates it had. An estimate is no faster than
/// the carriages go: beyond that it is the stamps' jitter, which would make a carriage that
/// stops after a move at full speed look unable to.
#[derive(Clone, Debug, Default)]
pub struct RateEstimate {
    /// The newest message's stamp (ns), heights and rates.
    last: Option<(i64, Vec<f64>, Vec<f64>)>,
}

impl RateEstimate {
    /// [`measured`], with the carriage rates estimated where the message has none.
    pub fn measured(&mut self, robot: &Robot, message: &JointState) -> Result<Measured, String> {
        let mut measured = measured(robot, message)?;
        let stamp = message.header.stamp.to_nanos();
        if !measured.rates_measured {
            match &self.last {
                Some((last, _, rates)) if stamp == *last => measured.height_rates.clone_from(rates),
                Some((last, heights, _))
                    if stamp > *last && (stamp - last) as f64 / 1e9 <= LONGEST_RATE_GAP_S =>
                {
                    let dt = (stamp - last) as f64 / 1e9;
                    let fastest = robot.actuators.carriage_max_speed;
                    measured.height_rates = (measured.heights.iter().zip(heights))
                        .map(|(now, before)| ((now - before) / dt).clamp(-fastest, fastest))
                        .collect();
                }
                _ => {}
            }
        }
        if self.last.as_ref().is_none_or(|(last, _, _)| stamp > *last) {
            self.last = Some((
                stamp,
                measured.heights.clone(),
                measured.height_rates.clone(),
            ));
        }
        Ok(measured)
    }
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
        rates_measured: !message.velocity.is_empty(),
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

#[cfg(test)]
mod tests {
    use super::*;
    use cdpm_msgs::builtin_interfaces::Time;

    /// Positions only, as a hardware driver may publish them: the carriages at `heights` at
    /// `ms` milliseconds.
    fn positions_only(robot: &Robot, ms: f64, heights: &[f64]) -> JointState {
        let pose = cdpm_core::Pose::from_position(robot.workspace_box.center());
        let stamp = Time::from_nanos((ms * 1e6).round() as i64);
        let mut state = at_rest(robot, Header::new(stamp, ""), &pose, heights);
        state.velocity.clear();
        state
    }

    #[test]
    fn missing_rates_are_the_backward_difference_of_the_heights() {
        let robot = crate::test_files::thesis();
        let home = robot.home_heights();
        let moved: Vec<f64> = home.iter().map(|h| h + 0.01).collect();
        let mut rates = RateEstimate::default();
        let first = rates
            .measured(&robot, &positions_only(&robot, 0.0, &home))
            .unwrap();
        assert!(!first.rates_measured);
        assert!(
            first.height_rates.iter().all(|r| *r == 0.0),
            "nothing before"
        );
        let second = positions_only(&robot, 100.0, &moved);
        let estimated = rates.measured(&robot, &second).unwrap().height_rates;
        for rate in &estimated {
            assert!((rate - 0.1).abs() < 1e-12, "0.01 m in 0.1 s: {rate}");
        }
        assert_eq!(
            rates.measured(&robot, &second).unwrap().height_rates,
            estimated,
            "the same message again"
        );
        let older = rates
            .measured(&robot, &positions_only(&robot, 50.0, &home))
            .unwrap();
        assert!(older.height_rates.iter().all(|r| *r == 0.0), "an older one");
        let after_gap = positions_only(&robot, 1_200.0, &home);
        let after_gap = rates.measured(&robot, &after_gap).unwrap();
        assert!(
            after_gap.height_rates.iter().all(|r| *r == 0.0),
            "1.1 s later"
        );
    }

    #[test]
    fn an_estimate_is_no_faster_than_the_carriages_go() {
        let robot = crate::test_files::thesis();
        let fastest = robot.actuators.carriage_max_speed;
        let home = robot.home_heights();
        // A move at full speed, over stamps 0.2 ms short of the 0.1 s tick.
        let moved: Vec<f64> = home.iter().map(|h| h - fastest * 0.1).collect();
        let mut rates = RateEstimate::default();
        rates
            .measured(&robot, &positions_only(&robot, 0.0, &home))
            .unwrap();
        let estimated = rates
            .measured(&robot, &positions_only(&robot, 99.8, &moved))
            .unwrap()
            .height_rates;
        assert_eq!(estimated, vec![-fastest; robot.cable_count()]);
    }

    #[test]
    fn measured_rates_are_kept() {
        let robot = crate::test_files::thesis();
        let mut state = test_state(&robot, Time::from_nanos(0));
        let n = robot.cable_count();
        for rate in &mut state.velocity[n..] {
            *rate = 0.25;
        }
        let measured = RateEstimate::default().measured(&robot, &state).unwrap();
        assert!(measured.rates_measured);
        assert_eq!(measured.height_rates, vec![0.25; n]);
    }
}
