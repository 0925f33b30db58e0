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
use cdpm_ros::{ExternalSubscription, RosNode, Subscription, names};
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

/// A tracker's topic, heard from any publisher: a transient-local one (`cdpm_human_sim`) replays
/// what a late monitor missed; a tracker's driver may be volatile, and best effort.
type Readers<M> = ExternalSubscription<M>;

/// Transforms as they come, each with whether it is static.
pub type Transforms<'a> = Pin<Box<dyn Stream<Item = (TFMessage, bool)> + Send + 'a>>;

/// The subscriptions of the tracker read, and of the TF tree: `/tf` from any publisher (a
/// transient-local one is `cdpm_human_sim` as ROS4HRI, whose frames a lockstep run must not
/// lose), and `/tf_static`.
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
            let dynamic = node.external_subscription(&names::TF)?;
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
            Input::Ros4Hri(r) => Box::pin(messages(r, log).map(Sample::Bodies)),
        }
    }

    /// Every `/tf` and `/tf_static` message.
    pub fn transforms<'a>(&'a self, log: &NodeLog) -> Transforms<'a> {
        match &self.tf {
            None => Box::pin(futures::stream::pending()),
            Some((dynamic, fixed)) => Box::pin(futures::stream::select(
                messages(dynamic, log).map(|m| (m, false)),
                fixed.decoded(log).map(|(m, _)| (m, true)),
            )),
        }
    }
}

fn readers<M: RosMessage>(
    node: &mut RosNode<CollisionConfig>,
    spec: &names::TopicSpec,
) -> Result<Readers<M>, String> {
    Ok(node.external_subscription(spec)?)
}

/// The messages of a topic's readers.
fn messages<'a, M: RosMessage>(
    readers: &'a Readers<M>,
    log: &NodeLog,
) -> impl Stream<Item = M> + Send + 'a {
    readers.decoded(log).map(|(m, _)| m)
}

fn read<'a, M: RosMessage>(
    readers: &'a Readers<M>,
    log: &NodeLog,
    convert: fn(&M) -> Result<HumanSkeletonArray, String>,
) -> Samples<'a> {
    Box::pin(messages(readers, log).map(move |m| Sample::Skeletons(convert(&m))))
}
