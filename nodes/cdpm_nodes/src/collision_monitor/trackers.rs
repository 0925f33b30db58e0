//! The tracker a collision monitor reads, as `skeleton_input` names it: its subscriptions and
//! its samples, each read into one `HumanSkeletonArray` or refused with the reason (ROS4HRI's
//! lists, whose bodies are TF frames, as they come); and `/tf` and `/tf_static`, which place a
//! tracker's frame, or a ROS4HRI body, in the world.

use std::pin::Pin;

use cdpm_msgs::RosMessage;
use cdpm_msgs::cdpm::HumanSkeletonArray;
use cdpm_msgs::hri_msgs::IdsList;
use cdpm_msgs::tf2_msgs::TFMessage;
use cdpm_msgs::visualization_msgs::MarkerArray;
use cdpm_msgs::zed_msgs::{ObjectsStamped, ZedInterfacesObjectsStamped};
use cdpm_ros::logging::NodeLog;
use cdpm_ros::qos::Purpose;
use cdpm_ros::{RosNode, Subscription, names};
use futures::{Stream, StreamExt};

use super::CollisionConfig;
use super::skeletons::{self, SkeletonInput};
use super::{kinect, zed};

/// A sample as it comes.
pub enum Sample {
    /// Read and checked, or why it was refused.
    Skeletons(Result<HumanSkeletonArray, String>),
    /// ROS4HRI's bodies, read once the TF tree has their frames.
    Bodies(IdsList),
}

/// Skeleton samples as they come.
pub type Samples<'a> = Pin<Box<dyn Stream<Item = Sample> + Send + 'a>>;

/// Both durabilities of one topic: a transient-local publisher (`cdpm_human_sim`) replays what
/// a late monitor missed, and a volatile one (a tracker's driver) matches only a volatile
/// reader.
type Readers<M> = (Subscription<M>, Subscription<M>);

/// Transforms as they come, each with whether it is static.
pub type Transforms<'a> = Pin<Box<dyn Stream<Item = (TFMessage, bool)> + Send + 'a>>;

/// The subscriptions of the tracker read, and of the TF tree: `/tf` of both durabilities (a
/// transient-local publisher is `cdpm_human_sim` as ROS4HRI, whose frames a lockstep run must
/// not lose), and `/tf_static`.
pub struct Tracker {
    input: Input,
    tf: Option<(Readers<TFMessage>, Subscription<TFMessage>)>,
}

enum Input {
    /// None is read.
    None,
    /// `tracker/skeletons`.
    Native(Readers<HumanSkeletonArray>),
    /// `/body_tracking_data`.
    AzureKinect(Readers<MarkerArray>),
    /// The ZED wrapper's `body_trk/skeletons`, 5.x.
    Zed(Readers<ObjectsStamped>),
    /// The same, 4.x.
    ZedInterfaces(Readers<ZedInterfacesObjectsStamped>),
    /// `/humans/bodies/tracked`.
    Ros4Hri(Readers<IdsList>),
}

impl Tracker {
    /// Subscribes to the tracker `input` names, and to the TF tree if it is one.
    pub fn open(node: &mut RosNode<CollisionConfig>, input: SkeletonInput) -> Result<Self, String> {
        let tf = if input == SkeletonInput::None {
            None
        } else {
            let dynamic = (
                node.subscription_as(&names::TF, Purpose::Lockstep)?,
                node.subscription(&names::TF)?,
            );
            Some((dynamic, node.subscription(&names::TF_STATIC)?))
        };
        let input = match input {
            SkeletonInput::None => Input::None,
            SkeletonInput::Native => Input::Native(readers(node, &names::TRACKER_SKELETONS)?),
            SkeletonInput::AzureKinect => {
                Input::AzureKinect(readers(node, &names::BODY_TRACKING_DATA)?)
            }
            SkeletonInput::Zed => Input::Zed(readers(node, &names::ZED_SKELETONS)?),
            SkeletonInput::ZedInterfaces => {
                Input::ZedInterfaces(readers(node, &names::ZED_INTERFACES_SKELETONS)?)
            }
            SkeletonInput::Ros4Hri => Input::Ros4Hri(readers(node, &names::HUMANS_BODIES_TRACKED)?),
        };
        Ok(Self { input, tf })
    }

    /// Every sample, read.
    pub fn samples<'a>(&'a self, log: &NodeLog) -> Samples<'a> {
        match &self.input {
            Input::None => Box::pin(futures::stream::pending()),
            Input::Native(r) => read(r, log, |m| {
                skeletons::checked_native(m).map(|()| skeletons::with_canonical_limbs(m))
            }),
            Input::AzureKinect(r) => read(r, log, kinect::from_azure_kinect),
            Input::Zed(r) => read(r, log, zed::from_zed),
            Input::ZedInterfaces(r) => read(r, log, |m| zed::from_zed(&m.0)),
            Input::Ros4Hri(r) => Box::pin(both(r, log).map(Sample::Bodies)),
        }
    }

    /// Every `/tf` and `/tf_static` message.
    pub fn transforms<'a>(&'a self, log: &NodeLog) -> Transforms<'a> {
        match &self.tf {
            None => Box::pin(futures::stream::pending()),
            Some((dynamic, fixed)) => Box::pin(futures::stream::select(
                both(dynamic, log).map(|m| (m, false)),
                fixed.decoded(log).map(|(m, _)| (m, true)),
            )),
        }
    }
}

fn readers<M: RosMessage>(
    node: &mut RosNode<CollisionConfig>,
    spec: &names::TopicSpec,
) -> Result<Readers<M>, String> {
    Ok((
        node.subscription(spec)?,
        node.subscription_as(spec, Purpose::Command)?,
    ))
}

/// The messages of both readers of a topic.
fn both<'a, M: RosMessage>(
    (a, b): &'a Readers<M>,
    log: &NodeLog,
) -> impl Stream<Item = M> + Send + 'a {
    futures::stream::select(a.decoded(log), b.decoded(log)).map(|(m, _)| m)
}

fn read<'a, M: RosMessage>(
    readers: &'a Readers<M>,
    log: &NodeLog,
    convert: fn(&M) -> Result<HumanSkeletonArray, String>,
) -> Samples<'a> {
    Box::pin(both(readers, log).map(move |m| Sample::Skeletons(convert(&m))))
}
