//! The launcher's recorder: a node subscribed to every topic of the graph. It keeps each
//! message as CDR (for the MCAP file) and tallies the topics the summary needs.

use std::sync::{Arc, Mutex, mpsc};

use byteorder::LittleEndian;
use cdpm_msgs::RosMessage;
use cdpm_msgs::cdpm::{
    CableTensions, Clearance, HumanSkeletonArray, MotionHold, RailCommand, ReconfigurationEvent,
    WinchCommand,
};
use cdpm_msgs::diagnostic_msgs::DiagnosticArray;
use cdpm_msgs::geometry_msgs::PoseStamped;
use cdpm_msgs::hri_msgs::IdsList;
use cdpm_msgs::rcl_interfaces::Log;
use cdpm_msgs::rosgraph_msgs::Clock;
use cdpm_msgs::sensor_msgs::{JointState, PointCloud2};
use cdpm_msgs::std_msgs;
use cdpm_msgs::tf2_msgs::TFMessage;
use cdpm_msgs::trajectory_msgs::JointTrajectory;
use cdpm_msgs::visualization_msgs::MarkerArray;
use cdpm_msgs::zed_msgs::ObjectsStamped;
use cdpm_ros::external::Readers;
use cdpm_ros::logging::NodeLog;
use cdpm_ros::names::{self, TopicSpec};
use cdpm_ros::qos::Purpose;
use cdpm_ros::{RosNode, contract};
use futures::future::LocalBoxFuture;
use futures::{FutureExt, StreamExt};

use crate::summary::Recording;

/// The CDR encapsulation header ROS 2 writes before a message: CDR, little endian.
const CDR_LE: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// Topics whose publishers may be ours (transient-local) or anyone's (a tracker's driver, a tf2
/// broadcaster, an e-stop button, a teleop device: volatile, perhaps best effort), read from
/// any publisher, each sample once ([`cdpm_ros::external`]).
const FROM_ANY_PUBLISHER: [&TopicSpec; 8] = [
    &names::TF,
    &names::MARKERS,
    &names::TRACKER_SKELETONS,
    &names::BODY_TRACKING_DATA,
    &names::ZED_SKELETONS,
    &names::HUMANS_BODIES_TRACKED,
    &names::ESTOP,
    &names::TARGET_POSE,
];

/// The QoS our nodes publish `spec`'s topic with: its purpose's, except where a node publishes it
/// as another (`publisher_as`: the kinematics node's and a simulated tracker's `/tf`, and the
/// markers, transient-local so that a lockstep run's late readers lose none).
fn offered_as(spec: &TopicSpec) -> Purpose {
    if [&names::TF, &names::MARKERS].contains(&spec) {
        Purpose::Lockstep
    } else {
        spec.purpose
    }
}

/// One message as it travelled.
#[derive(Debug, Clone, PartialEq)]
pub struct RawMessage {
    /// Resolved topic name, e.g. `/cdpm/joint_states`.
    pub topic: String,
    /// `package/msg/Type`.
    pub interface: String,
    /// The QoS the graph's nodes publish it with.
    pub offered: Purpose,
    /// When the recorder received it, ns since the epoch.
    pub received_ns: u64,
    /// Its CDR bytes, encapsulation header included.
    pub cdr: Vec<u8>,
}

/// The summary's tally, shared with the launcher.
pub type SharedRecording = Arc<Mutex<Recording>>;

/// Where recorded messages go.
#[derive(Clone)]
struct Sinks {
    /// The summary's tally.
    recording: SharedRecording,
    /// Every message, as CDR, to the MCAP file.
    file: mpsc::Sender<RawMessage>,
    log: NodeLog,
}

/// Records `spec`'s topic; `store` keeps the decoded message too. The file gets every writer's
/// samples; the summary, on a per-tick topic, only those of the node the tick contract names
/// (as every node of the graph takes them), so that a second writer cannot change it. Both come
/// from one reader, each sample filed before it is tallied: the run that ends once the tally is
/// complete then finds every tallied sample in its file.
fn keep<'a, M: RosMessage>(
    node: &mut RosNode<()>,
    spec: &'static TopicSpec,
    sinks: Sinks,
    store: Option<fn(&mut Recording, M)>,
) -> Result<LocalBoxFuture<'a, ()>, String> {
    let topic = node.resolve(spec.name);
    let (Some(store), Some(_)) = (store, contract::writer_of(spec)) else {
        return record_to_file(node, spec, topic, sinks, store);
    };
    let subscription = node.tick_subscription::<M>(spec)?;
    Ok(async move {
        // The file is closed only after this task is dropped: a send cannot fail here.
        let file_each = |(message, _): &(M, _)| {
            to_file(&sinks, spec, &topic, message);
        };
        let mut stream = std::pin::pin!(subscription.decoded_seeing_all(&sinks.log, file_each));
        while let Some((message, _)) = stream.next().await {
            store(
                &mut sinks.recording.lock().unwrap_or_else(|e| e.into_inner()),
                message,
            );
        }
    }
    .boxed_local())
}

/// Records every sample of `spec`'s `topic` to the file; `store` keeps the decoded message too.
fn record_to_file<'a, M: RosMessage>(
    node: &mut RosNode<()>,
    spec: &'static TopicSpec,
    topic: String,
    sinks: Sinks,
    store: Option<fn(&mut Recording, M)>,
) -> Result<LocalBoxFuture<'a, ()>, String> {
    // A driver's joint_states, named by `joint_states_writer`, come at any QoS too.
    let driver_states = *spec == names::JOINT_STATES && node.joint_states_writer().is_some();
    let reader = match FROM_ANY_PUBLISHER.contains(&spec) || driver_states {
        true => Readers::AnyPublisher(Box::new(node.external_subscription::<M>(spec)?)),
        false => Readers::Graph(Box::new(node.subscription::<M>(spec)?)),
    };
    Ok(async move {
        let mut stream = std::pin::pin!(reader.async_stream());
        while let Some(received) = stream.next().await {
            let message = match received {
                Ok((message, _)) => message,
                Err(e) => {
                    sinks.log.warn(format!(
                        "{topic}: a sample that does not decode was not recorded: {e}"
                    ));
                    continue;
                }
            };
            if !to_file(&sinks, spec, &topic, &message) {
                return;
            }
            if let Some(store) = store {
                store(
                    &mut sinks.recording.lock().unwrap_or_else(|e| e.into_inner()),
                    message,
                );
            }
        }
    }
    .boxed_local())
}

/// Sends `message` of `spec`'s `topic` to the file as CDR; false once the file is closed (the run
/// is over). One that does not encode is logged and skipped.
fn to_file<M: RosMessage>(sinks: &Sinks, spec: &TopicSpec, topic: &str, message: &M) -> bool {
    // Our encoding is byte-identical to ROS 2's (msgs/tests/golden_cdr.rs).
    let cdr = match cdr_encoding::to_vec::<M, LittleEndian>(message) {
        Ok(body) => CDR_LE.iter().copied().chain(body).collect(),
        Err(e) => {
            sinks.log.warn(format!("{topic}: not recorded: {e}"));
            return true;
        }
    };
    let raw = RawMessage {
        topic: topic.to_owned(),
        interface: M::interface_name(),
        offered: offered_as(spec),
        received_ns: u64::try_from(cdpm_ros::clock::wall_time().to_nanos()).unwrap_or(0),
        cdr,
    };
    sinks.file.send(raw).is_ok()
}

/// Subscribes `node` to every topic of the graph, once the nodes composed with it have their
/// publishers, and records every message to `file` and the summary's topics into `recording`
/// until dropped.
pub async fn record(
    node: &mut RosNode<()>,
    recording: SharedRecording,
    file: mpsc::Sender<RawMessage>,
) -> Result<(), String> {
    node.publishers_ready().await?;
    let sinks = Sinks {
        recording,
        file,
        log: node.log().clone(),
    };
    let r = || sinks.clone();
    let tasks = vec![
        keep::<JointState>(
            node,
            &names::JOINT_STATES,
            r(),
            Some(Recording::joint_states),
        )?,
        keep::<PoseStamped>(node, &names::POSE_CMD, r(), Some(Recording::pose_cmd))?,
        keep::<PoseStamped>(node, &names::POSE, r(), Some(Recording::pose))?,
        keep::<Clearance>(node, &names::CLEARANCE, r(), Some(Recording::clearance))?,
        keep::<RailCommand>(node, &names::RAIL_CMD, r(), Some(Recording::rail_cmd))?,
        keep::<ReconfigurationEvent>(node, &names::EVENTS, r(), Some(Recording::event))?,
        keep::<CableTensions>(node, &names::TENSIONS, r(), Some(Recording::tensions))?,
        keep::<PoseStamped>(node, &names::TARGET_POSE, r(), None)?,
        keep::<MotionHold>(node, &names::MOTION_HOLD, r(), Some(Recording::motion_hold))?,
        keep::<HumanSkeletonArray>(node, &names::SKELETONS, r(), None)?,
        keep::<HumanSkeletonArray>(node, &names::TRACKER_SKELETONS, r(), None)?,
        keep::<MarkerArray>(node, &names::BODY_TRACKING_DATA, r(), None)?,
        keep::<ObjectsStamped>(node, &names::ZED_SKELETONS, r(), None)?,
        keep::<IdsList>(node, &names::HUMANS_BODIES_TRACKED, r(), None)?,
        keep::<MotionHold>(node, &names::PLANT_HOLD, r(), None)?,
        keep::<WinchCommand>(node, &names::WINCH_CMD, r(), Some(|r, m| r.winch_cmd(&m)))?,
        keep::<std_msgs::Float64MultiArray>(node, &names::HARDWARE_COMMANDS, r(), None)?,
        keep::<JointTrajectory>(node, &names::HARDWARE_TRAJECTORY, r(), None)?,
        keep::<std_msgs::Bool>(node, &names::ESTOP, r(), None)?,
        keep::<std_msgs::String>(node, &names::ROBOT_DESCRIPTION, r(), None)?,
        keep::<std_msgs::String>(node, &names::PLATFORM_DESCRIPTION, r(), None)?,
        keep::<std_msgs::String>(node, &names::ROBOT_CONFIG, r(), None)?,
        keep::<Clock>(node, &names::CLOCK, r(), None)?,
        keep::<TFMessage>(node, &names::TF, r(), None)?,
        keep::<TFMessage>(node, &names::TF_STATIC, r(), None)?,
        keep::<MarkerArray>(node, &names::MARKERS, r(), None)?,
        keep::<PointCloud2>(node, &names::WORKSPACE, r(), None)?,
        keep::<DiagnosticArray>(node, &names::DIAGNOSTICS, r(), Some(Recording::diagnostics))?,
        keep::<Log>(node, &names::ROSOUT, r(), None)?,
    ];
    futures::future::join_all(tasks).await;
    Ok(())
}
