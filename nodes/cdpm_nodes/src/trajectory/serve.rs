//! The trajectory node on DDS: one `pose_cmd` per `joint_states` tick.

use std::time::Instant;

use cdpm_msgs::cdpm::MotionHold;
use cdpm_msgs::geometry_msgs::PoseStamped;
use cdpm_msgs::sensor_msgs::JointState;
use cdpm_ros::throttle::Throttle;
use cdpm_ros::{RosNode, names};
use futures::StreamExt;

use super::{Source, TrajectoryConfig, TrajectoryTick};
use crate::stamp_gate::StampGate;

/// Runs the node.
pub async fn serve(node: &mut RosNode<TrajectoryConfig>) -> Result<(), String> {
    let config = node.config();
    let log = node.log().clone();
    let mut tick = TrajectoryTick::new(Source::of(&config)?, &config);
    let pose_cmd = node.publisher::<PoseStamped>(&names::POSE_CMD)?;
    node.publishers_ready().await?;
    let states = node.tick_subscription::<JointState>(&names::JOINT_STATES)?;
    let motion_holds = node.tick_subscription::<MotionHold>(&names::MOTION_HOLD)?;
    let plant_holds = node.subscription::<MotionHold>(&names::PLANT_HOLD)?;
    let targets = node.external_subscription::<PoseStamped>(&names::TARGET_POSE)?;
    // Each topic's stamps checked against the node's clock before they move any state.
    let gate = |topic: &str| StampGate::new(topic, node.clock().clone(), log.clone());
    let (mut tick_gate, mut motion_gate, mut plant_gate, mut target_gate) = (
        gate(states.topic()),
        gate(motion_holds.topic()),
        gate(plant_holds.topic()),
        gate(targets.topic()),
    );
    let mut ticks = std::pin::pin!(states.decoded(&log).fuse());
    let mut motion_holds = std::pin::pin!(motion_holds.decoded(&log).fuse());
    let mut plant_holds = std::pin::pin!(plant_holds.decoded(&log).fuse());
    let mut targets = std::pin::pin!(targets.decoded(&log).fuse());
    let mut target_warnings = Throttle::default();
    let mut updates = node.config_updates();
    loop {
        futures::select! {
            state = ticks.next() => match state {
                Some((state, _)) => if tick_gate.admits(state.header.stamp) {
                    tick.tick_heard(state.header.stamp, Instant::now());
                },
                None => return Ok(()),
            },
            hold = motion_holds.next() => match hold {
                Some((hold, _)) => if motion_gate.admits(hold.header.stamp) {
                    tick.motion_hold(&hold);
                },
                None => return Ok(()),
            },
            hold = plant_holds.next() => match hold {
                Some((hold, _)) => if plant_gate.admits(hold.header.stamp) {
                    tick.plant_hold(&hold);
                },
                None => return Ok(()),
            },
            target = targets.next() => match target {
                Some((target, _)) => if target_gate.admits(target.header.stamp) {
                    tick.target(&target, node.clock().now());
                },
                None => return Ok(()),
            },
        }
        crate::apply_updates(&mut updates, &mut tick);
        for commanded in tick.commands(Instant::now()) {
            crate::publish(&pose_cmd, "pose_cmd", commanded.pose, &log);
            node.diagnostics().update(commanded.status);
        }
        // Targets come from anyone, at any rate.
        for warning in tick.take_warnings() {
            target_warnings.warn(&log, warning);
        }
    }
}
