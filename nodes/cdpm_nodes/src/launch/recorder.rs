//! The launcher's recorder: a node subscribed to every topic of the graph. It keeps each
//! message as CDR (for the MCAP file) and, for the topics the summary needs, decoded.

use std::sync::{Arc, Mutex};
use std::time::{SystemTime, UNIX_EPOCH};

use byteorder::LittleEndian;
use cdpm_msgs::RosMessage;
use cdpm_msgs::builtin_interfaces::Time;
use cdpm_msgs::cdpm::{
    CableTensions, Clearance, MotionHold, RailCommand, ReconfigurationEvent, WinchCommand,
};
use cdpm_msgs::diagnostic_msgs::DiagnosticArray;
use cdpm_msgs::geometry_msgs::PoseStamped;
use cdpm_msgs::rcl_interfaces::Log;
use cdpm_msgs::rosgraph_msgs::Clock;
use cdpm_msgs::sensor_msgs::JointState;
use cdpm_msgs::std_msgs;
use cdpm_msgs::tf2_msgs::TFMessage;
use cdpm_ros::RosNode;
use cdpm_ros::logging::NodeLog;
use cdpm_ros::names::{self, TopicSpec};
use futures::future::LocalBoxFuture;
use futures::{FutureExt, StreamExt};

use crate::launch::summary::Recording;

/// The CDR encapsulation header ROS 2 writes before a message: CDR, little endian.
const CDR_LE: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// One message as it travelled.
#[derive(Debug, Clone, PartialEq)]
pub struct RawMessage {
    /// Resolved topic name, e.g. `/cdpm/joint_states`.
    pub topic: String,
    /// `package/msg/Type`.
    pub interface: String,
    /// When the recorder received it, ns since the epoch.
    pub received_ns: u64,
    /// Its CDR bytes, encapsulation header included.
    pub cdr: Vec<u8>,
}

/// What the recorder has: every message as CDR, and the summary's topics decoded.
#[derive(Debug, Clone, Default)]
pub struct Recorded {
    /// Every message, in arrival order.
    pub raw: Vec<RawMessage>,
    /// The decoded topics the summary reads.
    pub decoded: Recording,
}

/// The shared recording.
pub type SharedRecording = Arc<Mutex<Recorded>>;

fn now_ns() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| u64::try_from(d.as_nanos()).unwrap_or(u64::MAX))
}

/// Records `spec`'s topic; `store` keeps the decoded message too.
fn keep<'a, M: RosMessage>(
    node: &mut RosNode<()>,
    spec: &'static TopicSpec,
    recording: SharedRecording,
    store: Option<fn(&mut Recording, M)>,
    log: NodeLog,
) -> Result<LocalBoxFuture<'a, ()>, String> {
    let subscription = node.subscription::<M>(spec)?;
    let topic = node.resolve(spec.name);
    Ok(async move {
        let mut stream = std::pin::pin!(subscription.async_stream());
        while let Some(received) = stream.next().await {
            let message = match received {
                Ok((message, _)) => message,
                Err(e) => {
                    log.warn(format!(
                        "{topic}: a sample that does not decode was not recorded: {e}"
                    ));
                    continue;
                }
            };
            // Our encoding is byte-identical to ROS 2's (msgs/tests/golden_cdr.rs).
            let cdr = match cdr_encoding::to_vec::<M, LittleEndian>(&message) {
                Ok(body) => CDR_LE.iter().copied().chain(body).collect(),
                Err(e) => {
                    log.warn(format!("{topic}: not recorded: {e}"));
                    continue;
                }
            };
            let mut recorded = recording.lock().unwrap_or_else(|e| e.into_inner());
            recorded.raw.push(RawMessage {
                topic: topic.clone(),
                interface: M::interface_name(),
                received_ns: now_ns(),
                cdr,
            });
            if let Some(store) = store {
                store(&mut recorded.decoded, message);
            }
        }
    }
    .boxed_local())
}

/// Subscribes `node` to every topic of the graph; the returned future keeps recording into
/// `recording` until dropped.
pub fn record(
    node: &mut RosNode<()>,
    recording: SharedRecording,
) -> Result<impl Future<Output = ()> + use<>, String> {
    let log = node.log().clone();
    let r = || recording.clone();
    let l = || log.clone();
    let tasks = vec![
        keep::<JointState>(
            node,
            &names::JOINT_STATES,
            r(),
            Some(|r, m| r.joint_states.push(m)),
            l(),
        )?,
        keep::<PoseStamped>(
            node,
            &names::POSE_CMD,
            r(),
            Some(|r, m| r.pose_cmd.push(m)),
            l(),
        )?,
        keep::<PoseStamped>(node, &names::POSE, r(), Some(|r, m| r.pose.push(m)), l())?,
        keep::<Clearance>(
            node,
            &names::CLEARANCE,
            r(),
            Some(|r, m| r.clearance.push(m)),
            l(),
        )?,
        keep::<RailCommand>(
            node,
            &names::RAIL_CMD,
            r(),
            Some(|r, m| r.rail_cmd.push(m)),
            l(),
        )?,
        keep::<ReconfigurationEvent>(
            node,
            &names::EVENTS,
            r(),
            Some(|r, m| r.events.push(m)),
            l(),
        )?,
        keep::<CableTensions>(
            node,
            &names::TENSIONS,
            r(),
            Some(|r, m| r.tensions.push(m)),
            l(),
        )?,
        keep::<PoseStamped>(node, &names::TARGET_POSE, r(), None, l())?,
        keep::<MotionHold>(node, &names::MOTION_HOLD, r(), None, l())?,
        keep::<WinchCommand>(node, &names::WINCH_CMD, r(), None, l())?,
        keep::<std_msgs::Bool>(node, &names::ESTOP, r(), None, l())?,
        keep::<std_msgs::String>(node, &names::ROBOT_DESCRIPTION, r(), None, l())?,
        keep::<Clock>(node, &names::CLOCK, r(), None, l())?,
        keep::<TFMessage>(node, &names::TF, r(), None, l())?,
        keep::<TFMessage>(node, &names::TF_STATIC, r(), None, l())?,
        keep::<DiagnosticArray>(node, &names::DIAGNOSTICS, r(), None, l())?,
        keep::<Log>(node, &names::ROSOUT, r(), None, l())?,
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
