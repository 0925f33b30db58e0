//! One tick of the collision monitor: the clearance of every cable pair, no DDS.

use cdpm_core::Robot;
use cdpm_core::distance::{CablePairs, PairDistance};
use cdpm_msgs::builtin_interfaces::Time;
use cdpm_msgs::cdpm::{Clearance, ClearancePair};
use cdpm_msgs::diagnostic_msgs::KeyValue;
use cdpm_msgs::geometry_msgs::PoseStamped;
use cdpm_msgs::sensor_msgs::JointState;
use cdpm_msgs::std_msgs::Header;
use cdpm_ros::diagnostics::Level;

use super::CollisionConfig;
use cdpm_ros::diagnostics::Status;

/// The collision monitor's state: the robot, its pair buffers and the counts it reports.
#[derive(Debug)]
pub struct CollisionTick {
    robot: Robot,
    pairs: CablePairs,
    threshold_m: f64,
    frame_id: String,
    ticks: u64,
    refused: u64,
}

impl CollisionTick {
    /// For `robot`, as `config` says.
    pub fn new(robot: Robot, config: &CollisionConfig) -> Self {
        Self {
            pairs: CablePairs::new(&robot),
            robot,
            threshold_m: config.threshold_m,
            frame_id: config.frame_id.clone(),
            ticks: 0,
            refused: 0,
        }
    }

    /// The `clearance` of tick `stamp` from its commanded pose and measured state, with the
    /// node's status; or why the tick's inputs cannot be used (the tick is dropped).
    pub fn tick(
        &mut self,
        stamp: Time,
        pose: &PoseStamped,
        state: &JointState,
    ) -> Result<(Clearance, Status), String> {
        let inputs = crate::pose_from_msg(&pose.pose)
            .map_err(|e| format!("pose_cmd: {e}"))
            .and_then(|pose| Ok((pose, crate::joints::measured(&self.robot, state)?)));
        let (pose, measured) = inputs.inspect_err(|_| self.refused += 1)?;
        let threshold = self.threshold_m;
        let pairs = self.pairs.at(&self.robot, &pose, &measured.heights);
        let closest = pairs
            .iter()
            .map(|p| p.closest.distance)
            .fold(f64::INFINITY, f64::min);
        let header = Header::new(stamp, self.frame_id.clone());
        let clearance = clearance_message(&self.robot, header, pairs, threshold);
        self.ticks += 1;
        let status = Status {
            level: if closest < threshold {
                Level::Warn
            } else {
                Level::Ok
            },
            message: format!("closest pair {closest:.4} m (threshold {threshold} m)"),
            values: vec![
                KeyValue::new("ticks", self.ticks),
                KeyValue::new("closest_m", closest),
                KeyValue::new("refused_inputs", self.refused),
            ],
        };
        Ok((clearance, status))
    }
}

impl crate::Reconfigure<CollisionConfig> for CollisionTick {
    fn reconfigure(&mut self, config: &CollisionConfig) {
        self.threshold_m = config.threshold_m;
    }
}

/// The `clearance` message for `pairs`.
pub fn clearance_message(
    robot: &Robot,
    header: Header,
    pairs: &[PairDistance],
    threshold: f64,
) -> Clearance {
    let pairs = pairs
        .iter()
        .map(|p| ClearancePair {
            kind: ClearancePair::CABLE_CABLE,
            cable_a: robot.cables[p.i].name.clone(),
            cable_b: robot.cables[p.j].name.clone(),
            person: String::new(),
            limb: String::new(),
            distance: p.closest.distance,
            threshold,
            point_a: p.closest.on_first.into(),
            point_b: p.closest.on_second.into(),
        })
        .collect();
    Clearance { header, pairs }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Reconfigure;
    use crate::test_files::thesis;
    use cdpm_core::Pose;

    fn inputs(robot: &Robot, k: i64) -> (Time, PoseStamped, JointState) {
        let stamp = Time::from_nanos(k * 100_000_000);
        let pose = Pose::from_xyz_rpy([3.0, 3.5, 4.0], [0.0; 3]);
        let message = PoseStamped {
            header: Header::new(stamp, "world"),
            pose: crate::pose_to_msg(&pose),
        };
        (stamp, message, crate::joints::test_state(robot, stamp))
    }

    #[test]
    fn every_pair_is_measured_at_the_commanded_pose_with_the_measured_carriages() {
        let robot = thesis();
        let mut tick = CollisionTick::new(robot.clone(), &CollisionConfig::default());
        let (stamp, pose, state) = inputs(&robot, 3);
        let (clearance, status) = tick.tick(stamp, &pose, &state).unwrap();
        assert_eq!(clearance.header.stamp, stamp);
        assert_eq!(clearance.pairs.len(), 28, "8 cables: 28 pairs");
        let mut reference = CablePairs::new(&robot);
        let expected = reference.at(
            &robot,
            &Pose::from_xyz_rpy([3.0, 3.5, 4.0], [0.0; 3]),
            &robot.home_heights(),
        );
        for (pair, expected) in clearance.pairs.iter().zip(expected) {
            assert_eq!(pair.distance, expected.closest.distance);
            assert_eq!(pair.threshold, 0.132);
        }
        assert!(status.message.starts_with("closest pair 0.13"));
    }

    #[test]
    fn a_live_threshold_change_takes_effect_at_the_next_tick() {
        let robot = thesis();
        let low = CollisionConfig {
            threshold_m: 0.1,
            ..CollisionConfig::default()
        };
        let mut tick = CollisionTick::new(robot.clone(), &low);
        let (stamp, pose, state) = inputs(&robot, 0);
        let (_, before) = tick.tick(stamp, &pose, &state).unwrap();
        assert_eq!(before.level, Level::Ok, "{}", before.message);
        tick.reconfigure(&CollisionConfig {
            threshold_m: 0.5,
            ..CollisionConfig::default()
        });
        let (clearance, after) = tick.tick(stamp, &pose, &state).unwrap();
        assert!(clearance.pairs.iter().all(|p| p.threshold == 0.5));
        assert_eq!(after.level, Level::Warn, "{}", after.message);
    }

    #[test]
    fn a_bad_input_drops_the_tick_and_is_counted() {
        let robot = thesis();
        let mut tick = CollisionTick::new(robot.clone(), &CollisionConfig::default());
        let (stamp, mut pose, state) = inputs(&robot, 0);
        pose.pose.position.x = f64::NAN;
        assert_eq!(
            tick.tick(stamp, &pose, &state).unwrap_err(),
            "pose_cmd: position.x is not finite (NaN)"
        );
        let (stamp, pose, _) = inputs(&robot, 1);
        let (_, status) = tick.tick(stamp, &pose, &state).unwrap();
        assert!(
            status
                .values
                .iter()
                .any(|v| v.key == "refused_inputs" && v.value == "1")
        );
    }
}
