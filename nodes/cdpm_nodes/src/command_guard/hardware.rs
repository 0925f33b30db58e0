//! The guarded set-points as ros2_control's controllers take them, no DDS.

use cdpm_core::Robot;
use cdpm_msgs::builtin_interfaces::Duration;
use cdpm_msgs::std_msgs::{Float64MultiArray, Header};
use cdpm_msgs::trajectory_msgs::{JointTrajectory, JointTrajectoryPoint};

use super::GuardConfig;

/// Which controller the set-points go to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HardwareInterface {
    /// A position `forward_command_controller`: `std_msgs/Float64MultiArray`, one value per
    /// joint in its `joints` order.
    ForwardCommand,
    /// A `joint_trajectory_controller`: one point a tick, reached one period on.
    JointTrajectory,
}

/// One tick's set-points for the hardware.
#[derive(Clone, Debug, PartialEq)]
pub enum HardwareCommand {
    /// For a forward_command_controller.
    Forward(Float64MultiArray),
    /// For a joint_trajectory_controller.
    Trajectory(JointTrajectory),
}

/// Our set-points (cable lengths and carriage heights, m) in the hardware's joints and units.
#[derive(Clone, Debug, PartialEq)]
pub struct HardwareOutput {
    interface: HardwareInterface,
    joints: Vec<String>,
    cables: usize,
    /// Per hardware joint: which of ours (lengths, then heights), its scale and offset.
    sources: Vec<(usize, f64, f64)>,
    period: Duration,
}

impl HardwareOutput {
    /// The output `config` asks for, or which hardware joint is not one of `robot`'s.
    pub fn new(robot: &Robot, config: &GuardConfig) -> Result<Self, String> {
        let ours = crate::joints::joint_names(robot);
        let joints = if config.joints.is_empty() {
            ours.clone()
        } else {
            config.joints.clone()
        };
        let sources = joints
            .iter()
            .enumerate()
            .map(|(i, joint)| {
                let index = ours.iter().position(|o| o == joint).ok_or_else(|| {
                    format!(
                        "hardware_joints: '{joint}' is not a joint of {} (its joints: {})",
                        robot.name,
                        ours.join(", ")
                    )
                })?;
                let scale = config.scale.get(i).copied().unwrap_or(1.0);
                let offset = config.offset.get(i).copied().unwrap_or(0.0);
                Ok((index, scale, offset))
            })
            .collect::<Result<Vec<_>, String>>()?;
        let period_ns = crate::stamp::tick_nanos(config.plant.rate_hz);
        Ok(Self {
            interface: config.interface,
            joints,
            cables: robot.cable_count(),
            sources,
            period: Duration::from_nanos(period_ns),
        })
    }

    /// The hardware set-points for cable `lengths` and carriage `heights`.
    pub fn command(&self, lengths: &[f64], heights: &[f64]) -> HardwareCommand {
        let value = |index: usize| match index.checked_sub(self.cables) {
            None => lengths[index],
            Some(carriage) => heights[carriage],
        };
        let positions: Vec<f64> = self
            .sources
            .iter()
            .map(|&(index, scale, offset)| scale * value(index) + offset)
            .collect();
        match self.interface {
            HardwareInterface::ForwardCommand => HardwareCommand::Forward(Float64MultiArray {
                data: positions,
                ..Float64MultiArray::default()
            }),
            // Stamp zero: the controller starts the point when it comes.
            HardwareInterface::JointTrajectory => HardwareCommand::Trajectory(JointTrajectory {
                header: Header::default(),
                joint_names: self.joints.clone(),
                points: vec![JointTrajectoryPoint {
                    positions,
                    time_from_start: self.period,
                    ..JointTrajectoryPoint::default()
                }],
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn output(config: GuardConfig) -> Result<HardwareOutput, String> {
        HardwareOutput::new(&crate::test_files::thesis(), &config)
    }

    #[test]
    fn by_default_every_joint_goes_in_plant_order_in_metres() {
        let out = output(GuardConfig::default()).unwrap();
        let lengths: Vec<f64> = (1..=8).map(f64::from).collect();
        let heights: Vec<f64> = (11..=18).map(f64::from).collect();
        let HardwareCommand::Forward(array) = out.command(&lengths, &heights) else {
            panic!("forward_command by default");
        };
        assert_eq!(array.data, [lengths, heights].concat());
        assert!(
            array.layout.dim.is_empty(),
            "a flat array, as the controller reads it"
        );
    }

    #[test]
    fn hardware_joints_pick_and_order_ours_with_scale_and_offset() {
        let robot = crate::test_files::thesis();
        let (cable_2, carriage_1) = (
            robot.cables[1].name.clone(),
            cdpm_ros::frames::carriage(&robot.cables[0].name),
        );
        let config = GuardConfig {
            interface: HardwareInterface::JointTrajectory,
            joints: vec![carriage_1.clone(), cable_2.clone()],
            // A drum of radius 0.05 m: 20 rad per metre, zero at 1 m of cable.
            scale: vec![1.0, 20.0],
            offset: vec![0.0, -20.0],
            ..GuardConfig::default()
        };
        let out = output(config).unwrap();
        let lengths: Vec<f64> = (1..=8).map(f64::from).collect();
        let heights: Vec<f64> = (1..=8).map(|k| f64::from(k) / 4.0).collect();
        let HardwareCommand::Trajectory(trajectory) = out.command(&lengths, &heights) else {
            panic!("joint_trajectory asked for");
        };
        assert_eq!(trajectory.joint_names, [carriage_1, cable_2]);
        assert_eq!(trajectory.header.stamp.to_nanos(), 0, "start on arrival");
        let [point] = &trajectory.points[..] else {
            panic!("one point a tick")
        };
        assert_eq!(point.positions, [0.25, 20.0 * 2.0 - 20.0]);
        assert_eq!(point.time_from_start, Duration::from_nanos(100_000_000));
    }

    #[test]
    fn a_hardware_joint_that_is_not_ours_is_named() {
        let config = GuardConfig {
            joints: vec!["winch_9".into()],
            ..GuardConfig::default()
        };
        let error = output(config).unwrap_err();
        assert!(
            error.starts_with("hardware_joints: 'winch_9' is not a joint of thesis_8cable"),
            "{error}"
        );
    }
}
