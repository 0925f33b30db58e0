//! The markers node on DDS: `pose_cmd(k)`, `joint_states(k)`, `tensions(k)` and `clearance(k)`
//! in, with the newest `skeletons`; `markers` out, one per tick.

use cdpm_msgs::cdpm::{CableTensions, Clearance, HumanSkeletonArray};
use cdpm_msgs::geometry_msgs::PoseStamped;
use cdpm_msgs::sensor_msgs::JointState;
use cdpm_msgs::visualization_msgs::MarkerArray;
use cdpm_ros::qos::Purpose;
use cdpm_ros::{RosNode, names};
use futures::StreamExt;

use super::{MarkersConfig, MarkersTick};
use crate::pairing;

/// Runs the node.
pub async fn serve(node: &mut RosNode<MarkersConfig>) -> Result<(), String> {
    let config = node.config();
    let robot = crate::load_robot(&config.robot_file)?;
    let log = node.log().clone();
    let clock = node.clock().clone();
    // Transient-local, so that a recorder or RViz joining late gets the last ticks' markers.
    let markers = node.publisher_as::<MarkerArray>(&names::MARKERS, Purpose::Lockstep)?;
    node.publishers_ready().await?;
    let poses = node.tick_subscription::<PoseStamped>(&names::POSE_CMD)?;
    let states = node.tick_subscription::<JointState>(&names::JOINT_STATES)?;
    let tensions = node.tick_subscription::<CableTensions>(&names::TENSIONS)?;
    let clearances = node.tick_subscription::<Clearance>(&names::CLEARANCE)?;
    let skeletons = node.subscription::<HumanSkeletonArray>(&names::SKELETONS)?;
    let commands = pairing::matched(&poses, &states, log.clone(), &clock)
        .map(|(stamp, pose, state)| (stamp, (pose, state)));
    let verdicts = pairing::matched(&tensions, &clearances, log.clone(), &clock)
        .map(|(stamp, tension, clearance)| (stamp, (tension, clearance)));
    let mut ticks = std::pin::pin!(pairing::pair(commands, verdicts).fuse());
    let mut people = std::pin::pin!(skeletons.decoded(&log).fuse());
    let mut tick = MarkersTick::new(robot);
    loop {
        futures::select! {
            next = ticks.next() => {
                let Some((stamp, (pose, state), (tension, clearance))) = next else {
                    return Ok(());
                };
                match tick.tick(stamp, &pose, &state, &tension, &clearance) {
                    Ok(message) => crate::publish(&markers, "markers", message, &log),
                    Err(e) => log.warn(format!("markers not drawn: {e}")),
                }
            }
            seen = people.next() => if let Some((message, _)) = seen {
                tick.people(message);
            },
        }
    }
}
