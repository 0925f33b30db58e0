//! The launcher's recorder: a node that subscribes to every topic the summary needs and keeps
//! what arrives, in order.

use std::sync::{Arc, Mutex};

use cdpm_msgs::RosMessage;
use cdpm_msgs::builtin_interfaces::Time;
use cdpm_ros::RosNode;
use cdpm_ros::names::{self, TopicSpec};
use futures::{FutureExt, StreamExt};
use ros2_client::dds::Subscription;

use crate::launch::summary::Recording;

/// The shared recording.
pub type SharedRecording = Arc<Mutex<Recording>>;

fn subscribe<M: RosMessage>(
    node: &mut RosNode<()>,
    spec: &TopicSpec,
) -> Result<Subscription<M>, String> {
    node.subscription::<M>(spec).map_err(|e| e.to_string())
}

async fn keep<M: RosMessage>(
    subscription: Subscription<M>,
    recording: SharedRecording,
    topic: &'static str,
    store: fn(&mut Recording, M),
    log: cdpm_ros::logging::NodeLog,
) {
    let mut stream = std::pin::pin!(subscription.async_stream());
    while let Some(received) = stream.next().await {
        match received {
            Ok((message, _)) => store(
                &mut recording.lock().unwrap_or_else(|e| e.into_inner()),
                message,
            ),
            Err(e) => log.warn(format!(
                "{topic}: a sample that does not decode was not recorded: {e}"
            )),
        }
    }
}

/// Subscribes `node` to the recorded topics; the returned future keeps recording into
/// `recording` until dropped.
pub fn record(
    node: &mut RosNode<()>,
    recording: SharedRecording,
) -> Result<impl Future<Output = ()> + use<>, String> {
    let log = node.log().clone();
    let tasks = vec![
        keep(
            subscribe(node, &names::JOINT_STATES)?,
            recording.clone(),
            "joint_states",
            |r, m| r.joint_states.push(m),
            log.clone(),
        )
        .boxed_local(),
        keep(
            subscribe(node, &names::POSE_CMD)?,
            recording.clone(),
            "pose_cmd",
            |r, m| r.pose_cmd.push(m),
            log.clone(),
        )
        .boxed_local(),
        keep(
            subscribe(node, &names::POSE)?,
            recording.clone(),
            "pose",
            |r, m| r.pose.push(m),
            log.clone(),
        )
        .boxed_local(),
        keep(
            subscribe(node, &names::CLEARANCE)?,
            recording.clone(),
            "clearance",
            |r, m| r.clearance.push(m),
            log.clone(),
        )
        .boxed_local(),
        keep(
            subscribe(node, &names::RAIL_CMD)?,
            recording.clone(),
            "rail_cmd",
            |r, m| r.rail_cmd.push(m),
            log.clone(),
        )
        .boxed_local(),
        keep(
            subscribe(node, &names::EVENTS)?,
            recording.clone(),
            "events",
            |r, m| r.events.push(m),
            log.clone(),
        )
        .boxed_local(),
        keep(
            subscribe(node, &names::TENSIONS)?,
            recording,
            "tensions",
            |r, m| r.tensions.push(m),
            log,
        )
        .boxed_local(),
    ];
    Ok(futures::future::join_all(tasks).map(drop))
}

/// Whether every per-tick topic has arrived up to the last recorded `joint_states`.
pub fn complete(recording: &Recording) -> bool {
    let Some(last) = recording.joint_states.last().map(|m| m.header.stamp) else {
        return false;
    };
    let reached = |stamp: Option<Time>| stamp == Some(last);
    reached(recording.pose_cmd.last().map(|m| m.header.stamp))
        && reached(recording.clearance.last().map(|m| m.header.stamp))
        && reached(recording.rail_cmd.last().map(|m| m.header.stamp))
        && reached(recording.tensions.last().map(|m| m.header.stamp))
}
