//! One tick of the collision monitor: the clearance of every cable pair and of every cable to
//! every limb of the people beside the robot, no DDS.

use cdpm_core::distance::{CablePairs, PairDistance};
use cdpm_core::human::{HumanPair, Person, cable_limb_pairs, too_close};
use cdpm_core::{CableGeometry, Robot};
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
    geometry: CableGeometry,
    humans: Vec<HumanPair>,
    threshold_m: f64,
    human_threshold_m: f64,
    frame_id: String,
    ticks: u64,
    refused: u64,
}

impl CollisionTick {
    /// For `robot`, as `config` says.
    pub fn new(robot: Robot, config: &CollisionConfig) -> Self {
        Self {
            pairs: CablePairs::new(&robot),
            geometry: CableGeometry::new(&robot),
            humans: Vec::new(),
            robot,
            threshold_m: config.threshold_m,
            human_threshold_m: config.human_threshold_m,
            frame_id: config.frame_id.clone(),
            ticks: 0,
            refused: 0,
        }
    }

    /// The `clearance` of tick `stamp` from its commanded pose and measured state, and the
    /// `people` beside the robot (or why they are not known), with the node's status; or why
    /// the tick's inputs cannot be used (the tick is dropped).
    pub fn tick(
        &mut self,
        stamp: Time,
        pose: &PoseStamped,
        state: &JointState,
        people: Result<&[Person], String>,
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
        let mut clearance = clearance_message(&self.robot, header, pairs, threshold);
        let (people, unknown) = match people {
            Ok(people) => (people, String::new()),
            Err(why) => (&[][..], why),
        };
        self.geometry.update(&self.robot, &pose, &measured.heights);
        cable_limb_pairs(&self.geometry, people, &mut self.humans);
        let human_threshold = self.human_threshold_m;
        clearance.pairs.extend(
            self.humans
                .iter()
                .map(|p| human_pair_message(&self.robot, people, p, human_threshold)),
        );
        clearance.people_unknown = unknown;
        let closest_limb = cdpm_core::human::closest(&self.humans);
        self.ticks += 1;
        let too_close = closest < threshold
            || closest_limb.is_some_and(|p| too_close(p.closest.distance, human_threshold));
        let mut message = format!("closest pair {closest:.4} m (threshold {threshold} m)");
        if let Some(limb) = closest_limb {
            let person = &people[limb.person];
            message.push_str(&format!(
                "; closest limb {:.4} m, {}–{}'s {} (threshold {human_threshold} m)",
                limb.closest.distance,
                self.robot.cables[limb.cable].name,
                person.id,
                person.limbs[limb.limb].name
            ));
        }
        if !clearance.people_unknown.is_empty() {
            message.push_str(&format!("; people unknown: {}", clearance.people_unknown));
        }
        let status = Status {
            level: if too_close || !clearance.people_unknown.is_empty() {
                Level::Warn
            } else {
                Level::Ok
            },
            message,
            values: vec![
                KeyValue::new("ticks", self.ticks),
                KeyValue::new("closest_m", closest),
                KeyValue::new(
                    "closest_limb_m",
                    closest_limb.map_or(f64::INFINITY, |p| p.closest.distance),
                ),
                KeyValue::new("people", people.len()),
                KeyValue::new("refused_inputs", self.refused),
            ],
        };
        Ok((clearance, status))
    }
}

/// The `clearance` pair of cable–limb pair `pair` of `people`.
fn human_pair_message(
    robot: &Robot,
    people: &[Person],
    pair: &HumanPair,
    threshold: f64,
) -> ClearancePair {
    let person = &people[pair.person];
    ClearancePair {
        kind: ClearancePair::CABLE_HUMAN,
        cable_a: robot.cables[pair.cable].name.clone(),
        cable_b: String::new(),
        person: person.id.clone(),
        limb: person.limbs[pair.limb].name.clone(),
        distance: pair.closest.distance,
        threshold,
        point_a: pair.closest.on_first.into(),
        point_b: pair.closest.on_second.into(),
    }
}

impl crate::Reconfigure<CollisionConfig> for CollisionTick {
    fn reconfigure(&mut self, config: &CollisionConfig) {
        self.threshold_m = config.threshold_m;
        self.human_threshold_m = config.human_threshold_m;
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
    Clearance {
        header,
        pairs,
        people_unknown: String::new(),
    }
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
        let (clearance, status) = tick.tick(stamp, &pose, &state, Ok(&[])).unwrap();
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
        let (_, before) = tick.tick(stamp, &pose, &state, Ok(&[])).unwrap();
        assert_eq!(before.level, Level::Ok, "{}", before.message);
        tick.reconfigure(&CollisionConfig {
            threshold_m: 0.5,
            ..CollisionConfig::default()
        });
        let (clearance, after) = tick.tick(stamp, &pose, &state, Ok(&[])).unwrap();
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
            tick.tick(stamp, &pose, &state, Ok(&[])).unwrap_err(),
            "pose_cmd: position.x is not finite (NaN)"
        );
        let (stamp, pose, _) = inputs(&robot, 1);
        let (_, status) = tick.tick(stamp, &pose, &state, Ok(&[])).unwrap();
        assert!(
            status
                .values
                .iter()
                .any(|v| v.key == "refused_inputs" && v.value == "1")
        );
    }
}
