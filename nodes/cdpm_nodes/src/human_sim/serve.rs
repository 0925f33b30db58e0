//! The simulated operator on DDS: `joint_states(k)` in (its stamp only), the operator out.

use cdpm_msgs::cdpm::HumanSkeletonArray;
use cdpm_msgs::sensor_msgs::JointState;
use cdpm_msgs::visualization_msgs::MarkerArray;
use cdpm_ros::{RosNode, names};
use futures::StreamExt;

use super::{HumanSample, HumanSimConfig, HumanSimTick, TrackerFormat};
use crate::stamp_gate::StampGate;

/// Runs the node: one sample per tick.
pub async fn serve(node: &mut RosNode<HumanSimConfig>) -> Result<(), String> {
    let config = node.config();
    let log = node.log().clone();
    let mut tick = HumanSimTick::new(&config)?;
    let (native, kinect) = match config.format {
        TrackerFormat::Native => (
            Some(node.publisher::<HumanSkeletonArray>(&names::TRACKER_SKELETONS)?),
            None,
        ),
        TrackerFormat::AzureKinect => (
            None,
            Some(node.publisher::<MarkerArray>(&names::BODY_TRACKING_DATA)?),
        ),
    };
    node.publishers_ready().await?;
    let states = node.tick_subscription::<JointState>(&names::JOINT_STATES)?;
    let mut gate = StampGate::new(states.topic(), node.clock().clone(), log.clone());
    let mut ticks = std::pin::pin!(states.decoded(&log));
    while let Some((state, _)) = ticks.next().await {
        let stamp = state.header.stamp;
        if !gate.admits(stamp) {
            continue;
        }
        match (tick.tick(stamp), &native, &kinect) {
            (HumanSample::Native(message), Some(out), _) => {
                crate::publish(out, "tracker/skeletons", message, &log);
            }
            (HumanSample::AzureKinect(markers), _, Some(out)) => {
                crate::publish(out, "/body_tracking_data", markers, &log);
            }
            _ => unreachable!("the publisher is the format's"),
        }
    }
    Ok(())
}
