//! The simulated operator on DDS: `joint_states(k)` in (its stamp only), the operator out.

use cdpm_msgs::cdpm::HumanSkeletonArray;
use cdpm_msgs::hri_msgs::IdsList;
use cdpm_msgs::sensor_msgs::JointState;
use cdpm_msgs::tf2_msgs::TFMessage;
use cdpm_msgs::visualization_msgs::MarkerArray;
use cdpm_msgs::zed_msgs::ObjectsStamped;
use cdpm_ros::logging::NodeLog;
use cdpm_ros::qos::Purpose;
use cdpm_ros::{Publisher, RosNode, names};
use futures::StreamExt;

use super::{HumanSample, HumanSimConfig, HumanSimTick, TrackerFormat};
use crate::stamp_gate::StampGate;

/// Runs the node: one sample per tick.
pub async fn serve(node: &mut RosNode<HumanSimConfig>) -> Result<(), String> {
    let config = node.config();
    let log = node.log().clone();
    let mut tick = HumanSimTick::new(&config)?;
    let outlet = Outlet::open(node, config.format)?;
    node.publishers_ready().await?;
    let states = node.tick_subscription::<JointState>(&names::JOINT_STATES)?;
    let mut gate = StampGate::new(states.topic(), node.clock().clone(), log.clone());
    let mut ticks = std::pin::pin!(states.decoded(&log));
    while let Some((state, _)) = ticks.next().await {
        let stamp = state.header.stamp;
        if !gate.admits(stamp) {
            continue;
        }
        outlet.send(tick.tick(stamp), &log);
    }
    Ok(())
}

/// The publisher of the format published.
enum Outlet {
    Native(Publisher<HumanSkeletonArray>),
    AzureKinect(Publisher<MarkerArray>),
    Zed(Publisher<ObjectsStamped>),
    /// `/tf`, transient-local as the list is: a lockstep run loses no frame of a list.
    Ros4Hri(Box<(Publisher<TFMessage>, Publisher<IdsList>)>),
}

impl Outlet {
    fn open(node: &mut RosNode<HumanSimConfig>, format: TrackerFormat) -> Result<Self, String> {
        Ok(match format {
            TrackerFormat::Native => Self::Native(node.publisher(&names::TRACKER_SKELETONS)?),
            TrackerFormat::AzureKinect => {
                Self::AzureKinect(node.publisher(&names::BODY_TRACKING_DATA)?)
            }
            TrackerFormat::Zed => Self::Zed(node.publisher(&names::ZED_SKELETONS)?),
            TrackerFormat::Ros4Hri => Self::Ros4Hri(Box::new((
                node.publisher_as(&names::TF, Purpose::Lockstep)?,
                node.publisher(&names::HUMANS_BODIES_TRACKED)?,
            ))),
        })
    }

    fn send(&self, sample: HumanSample, log: &NodeLog) {
        match (self, sample) {
            (Self::Native(out), HumanSample::Native(m)) => {
                crate::publish(out, "tracker/skeletons", m, log)
            }
            (Self::AzureKinect(out), HumanSample::AzureKinect(m)) => {
                crate::publish(out, "/body_tracking_data", m, log);
            }
            (Self::Zed(out), HumanSample::Zed(m)) => {
                crate::publish(out, "body_trk/skeletons", m, log)
            }
            (Self::Ros4Hri(outlets), HumanSample::Ros4Hri(frames, list)) => {
                let (tf, bodies) = &**outlets;
                crate::publish(tf, "/tf", frames, log);
                crate::publish(bodies, "/humans/bodies/tracked", list, log);
            }
            (_, sample) => log.error(format!("a sample not in the published format: {sample:?}")),
        }
    }
}
