//! One tick of the tension node, no DDS: the allocation at the commanded pose with the predicted
//! carriages.

use cdpm_core::choice::Choice;
use cdpm_core::tension::{Method, TensionAllocator};
use cdpm_core::{CableGeometry, Robot};
use cdpm_msgs::builtin_interfaces::Time;
use cdpm_msgs::cdpm::{CableTensions, RailCommand};
use cdpm_msgs::diagnostic_msgs::KeyValue;
use cdpm_msgs::geometry_msgs::PoseStamped;
use cdpm_msgs::sensor_msgs::JointState;
use cdpm_msgs::std_msgs::Header;
use cdpm_ros::diagnostics::{Level, Status};

use super::TensionConfig;

/// The tension node's state.
#[derive(Debug)]
pub struct TensionTick {
    robot: Robot,
    frame_id: String,
    cable_names: Vec<String>,
    method: Method,
    carriages: crate::carriages::CarriagesAhead,
    allocator: TensionAllocator,
    geometry: CableGeometry,
    infeasible: u64,
    /// The run's time, for what the node says.
    clock: crate::stamp::RunClock,
}

impl TensionTick {
    /// For `robot`, as `config` says.
    pub fn new(robot: Robot, config: &TensionConfig) -> Self {
        Self {
            frame_id: config.frame_id.clone(),
            cable_names: robot.cables.iter().map(|c| c.name.clone()).collect(),
            method: config.method,
            carriages: config.carriages.prediction(&robot),
            allocator: TensionAllocator::new(&robot, config.objective),
            geometry: CableGeometry::new(&robot),
            infeasible: 0,
            clock: crate::stamp::RunClock::default(),
            robot,
        }
    }

    /// `tensions(k)` from tick k's commanded pose, rail command and measured state, with the
    /// node's status; or why the tick's inputs cannot be used.
    pub fn tick(
        &mut self,
        stamp: Time,
        pose: &PoseStamped,
        rail: &RailCommand,
        state: &JointState,
    ) -> Result<(CableTensions, Status), String> {
        let t = self.clock.tick(stamp);
        let pose = crate::pose_from_msg(&pose.pose)
            .map_err(|e| format!("pose_cmd at {t} s dropped: {e}"))?;
        let heights = self
            .carriages
            .after_tick(&self.robot, rail, state)
            .map_err(|e| format!("tick at {t} s skipped: {e}"))?;
        self.geometry.update(&self.robot, &pose, heights);
        let allocation = self.allocator.solve(&self.geometry.structure, self.method);
        self.infeasible += u64::from(!allocation.feasible);
        let message = CableTensions {
            header: Header::new(stamp, self.frame_id.clone()),
            name: self.cable_names.clone(),
            tension: allocation.tensions.clone(),
            feasible: allocation.feasible,
            margin: allocation.margin,
            method: self.method.name().to_owned(),
        };
        let status = Status::new(
            if allocation.feasible {
                Level::Ok
            } else {
                Level::Warn
            },
            format!("margin {:.2} N", allocation.margin),
            vec![
                KeyValue::new("margin_n", allocation.margin),
                KeyValue::new("infeasible_ticks", self.infeasible),
            ],
        );
        Ok((message, status))
    }
}

impl crate::Reconfigure<TensionConfig> for TensionTick {
    fn reconfigure(&mut self, config: &TensionConfig) {
        self.method = config.method;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Reconfigure;
    use crate::test_files::thesis;
    use cdpm_core::Pose;
    use cdpm_core::tension::Objective;

    fn inputs(robot: &Robot) -> (Time, PoseStamped, RailCommand, JointState) {
        let stamp = Time::from_nanos(100_000_000);
        let pose = PoseStamped {
            header: Header::new(stamp, "world"),
            pose: crate::pose_to_msg(&Pose::from_xyz_rpy([3.2, 3.6, 4.1], [0.0, 0.05, 0.0])),
        };
        let rail = RailCommand {
            header: Header::new(stamp, ""),
            name: robot.cables.iter().map(|c| c.name.clone()).collect(),
            height: robot.home_heights(),
        };
        (stamp, pose, rail, crate::joints::test_state(robot, stamp))
    }

    #[test]
    fn the_allocation_is_the_cores_at_the_commanded_pose_and_the_method_is_live() {
        let robot = thesis();
        let (stamp, pose, rail, state) = inputs(&robot);
        let mut tick = TensionTick::new(robot.clone(), &TensionConfig::default());
        let (fast, status) = tick.tick(stamp, &pose, &rail, &state).unwrap();
        let geometry = CableGeometry::compute(
            &robot,
            &crate::pose_from_msg(&pose.pose).unwrap(),
            &robot.home_heights(),
        );
        let mut allocator = TensionAllocator::new(&robot, Objective::MinimumNorm);
        let expected = allocator.solve(&geometry.structure, Method::Fast).clone();
        assert_eq!(fast.tension, expected.tensions);
        assert_eq!((fast.feasible, fast.method.as_str()), (true, "fast"));
        assert_eq!(status.level, Level::Ok);
        tick.reconfigure(&TensionConfig {
            method: Method::Qp,
            ..TensionConfig::default()
        });
        let (qp, _) = tick.tick(stamp, &pose, &rail, &state).unwrap();
        assert_eq!(qp.method, "qp");
        for (a, b) in qp.tension.iter().zip(&fast.tension) {
            assert!(
                (a - b).abs() < 1e-6,
                "the same minimum-norm tensions: {a} vs {b}"
            );
        }
    }

    #[test]
    fn a_rail_command_outside_the_limits_skips_the_tick_named_by_its_run_time() {
        let robot = thesis();
        let (stamp, pose, mut rail, state) = inputs(&robot);
        let mut tick = TensionTick::new(robot, &TensionConfig::default());
        tick.tick(stamp, &pose, &rail, &state).unwrap();
        // Two ticks later, counted from the first.
        let later = Time::from_nanos(stamp.to_nanos() + 200_000_000);
        rail.height[0] = 100.0;
        let error = tick.tick(later, &pose, &rail, &state).unwrap_err();
        assert!(
            error.starts_with("tick at 0.2 s skipped: rail_cmd:"),
            "{error}"
        );
    }
}
