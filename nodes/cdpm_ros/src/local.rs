//! Delivery between the nodes of one participant (`cdpm_launch --compose`, or any process with
//! several nodes). RustDDS never hands a participant's own samples to its readers, so, as with
//! rclcpp's intra-process communication, the nodes of one context exchange messages here while
//! every sample still goes out over DDS to the rest of the graph. The topic's purpose is kept:
//! nothing is dropped, and on a transient-local topic a subscriber that joins late first gets
//! each publisher's last samples, as many as that publisher's DDS history keeps.
//!
//! Order matters: RustDDS matches a new writer with the readers its own participant already
//! has, then waits for acknowledgements those readers never send, and a reliable writer blocks
//! for good after 8192 samples (8 s at 1 kHz). So a publisher on a topic that already has a
//! subscription in the same participant is refused; composed nodes create their publishers
//! first and wait for each other ([`crate::RosNode::publishers_ready`]) before subscribing.

use std::any::Any;
use std::collections::{HashMap, VecDeque};
use std::sync::{Arc, Mutex, MutexGuard};
use std::task::Poll;

use cdpm_msgs::RosMessage;
use futures::stream::{FusedStream, StreamExt};
use ros2_client::{Gid, MessageInfo, ReadResult, WriteResult};
use tokio::sync::mpsc;

use crate::qos::Purpose;

type Delivery<M> = (M, MessageInfo);

/// One topic's local subscribers and the history late joiners get.
struct Channel<M> {
    subscribers: Vec<mpsc::UnboundedSender<Delivery<M>>>,
    /// DDS readers of this participant on the topic.
    dds_readers: usize,
    /// Per publisher, its last samples (transient-local topics only).
    history: Vec<(Gid, VecDeque<Delivery<M>>)>,
}

type SharedChannel<M> = Arc<Mutex<Channel<M>>>;

fn lock<M>(channel: &SharedChannel<M>) -> MutexGuard<'_, Channel<M>> {
    // A panic elsewhere while holding the lock leaves the lists intact.
    channel.lock().unwrap_or_else(|e| e.into_inner())
}

/// The topics of one participant, by resolved name.
#[derive(Default)]
pub(crate) struct LocalBus {
    topics: Mutex<HashMap<String, Box<dyn Any + Send>>>,
}

impl LocalBus {
    fn channel<M: Send + 'static>(&self, topic: &str) -> Result<SharedChannel<M>, String> {
        let mut topics = self.topics.lock().unwrap_or_else(|e| e.into_inner());
        let entry = topics.entry(topic.to_owned()).or_insert_with(|| {
            Box::new(Arc::new(Mutex::new(Channel::<M> {
                subscribers: Vec::new(),
                dds_readers: 0,
                history: Vec::new(),
            })))
        });
        entry
            .downcast_ref::<SharedChannel<M>>()
            .cloned()
            .ok_or_else(|| format!("topic {topic} is already in use with another message type"))
    }
}

/// A publisher: local subscribers first, then DDS.
pub struct Publisher<M: RosMessage> {
    dds: ros2_client::dds::Publisher<M>,
    local: SharedChannel<M>,
    gid: Gid,
    /// Samples kept for late local subscribers (0 on a volatile topic).
    kept: usize,
    sequence: std::sync::atomic::AtomicI64,
}

impl<M: RosMessage> Publisher<M> {
    pub(crate) fn new(
        dds: ros2_client::dds::Publisher<M>,
        bus: &LocalBus,
        topic: &str,
        purpose: Purpose,
    ) -> Result<Self, String> {
        let local = bus.channel::<M>(topic)?;
        if lock(&local).dds_readers > 0 {
            return Err(format!(
                "publisher on {topic} created after a subscription to it in the same \
                 participant: RustDDS would wait for acknowledgements that never come and block \
                 it after 8192 samples; create publishers first"
            ));
        }
        let gid = dds.guid().into();
        Ok(Self {
            dds,
            local,
            gid,
            kept: purpose.kept_for_late_joiners(),
            sequence: std::sync::atomic::AtomicI64::new(0),
        })
    }

    /// The DDS writer's id.
    pub fn gid(&self) -> Gid {
        self.gid
    }

    /// Publishes `message` to this process's subscribers and over DDS.
    pub fn publish(&self, message: M) -> WriteResult<(), M> {
        let sequence = self
            .sequence
            .fetch_add(1, std::sync::atomic::Ordering::Relaxed)
            + 1;
        // Stamped as RustDDS stamps what it writes, for latency measurements.
        let now = crate::clock::wall_time().to_nanos();
        let info = MessageInfo::new(
            None,
            Some(ros2_client::ROSTime::from_nanos(now)),
            sequence,
            self.gid,
            None,
        );
        {
            let mut channel = lock(&self.local);
            channel
                .subscribers
                .retain(|s| s.send((message.clone(), info.clone())).is_ok());
            if self.kept > 0 {
                let gid = self.gid;
                let position = match channel.history.iter().position(|(g, _)| *g == gid) {
                    Some(position) => position,
                    None => {
                        channel.history.push((gid, VecDeque::new()));
                        channel.history.len() - 1
                    }
                };
                let samples = &mut channel.history[position].1;
                if samples.len() == self.kept {
                    samples.pop_front();
                }
                samples.push_back((message.clone(), info));
            }
        }
        self.dds.publish(message)
    }
}

impl<M: RosMessage> Drop for Publisher<M> {
    fn drop(&mut self) {
        // As a DDS writer's history goes with it, late joiners get nothing more from this one.
        lock(&self.local)
            .history
            .retain(|(gid, _)| *gid != self.gid);
    }
}

impl<M: RosMessage> Drop for Subscription<M> {
    fn drop(&mut self) {
        lock(&self.channel).dds_readers -= 1;
    }
}

/// A subscription: samples from this process's publishers and, over DDS, from everyone else.
pub struct Subscription<M: RosMessage> {
    dds: ros2_client::dds::Subscription<M>,
    local: Mutex<mpsc::UnboundedReceiver<Delivery<M>>>,
    channel: SharedChannel<M>,
    /// The first 12 bytes (the GUID prefix) of this participant's writers.
    participant: [u8; 12],
    /// The resolved topic name, for log lines.
    topic: String,
}

impl<M: RosMessage> Subscription<M> {
    pub(crate) fn new(
        dds: ros2_client::dds::Subscription<M>,
        bus: &LocalBus,
        topic: &str,
        purpose: Purpose,
        participant: [u8; 12],
    ) -> Result<Self, String> {
        let (sender, receiver) = mpsc::unbounded_channel();
        let local = bus.channel::<M>(topic)?;
        let mut channel = lock(&local);
        if purpose.kept_for_late_joiners() > 0 {
            for (message, info) in channel.history.iter().flat_map(|(_, samples)| samples) {
                sender.send((message.clone(), info.clone())).ok();
            }
        }
        channel.subscribers.push(sender);
        channel.dds_readers += 1;
        drop(channel);
        Ok(Self {
            dds,
            local: Mutex::new(receiver),
            channel: local,
            participant,
            topic: topic.to_owned(),
        })
    }

    /// Whether a DDS sample came from this participant (RustDDS does not deliver those today;
    /// if it ever does, the local copy is the one kept).
    fn is_own(&self, info: &MessageInfo) -> bool {
        info.publisher_gid().as_bytes()[..12] == self.participant
    }

    fn receiver(&self) -> MutexGuard<'_, mpsc::UnboundedReceiver<Delivery<M>>> {
        self.local.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Every sample as it arrives, local and remote.
    pub fn async_stream(&self) -> impl FusedStream<Item = ReadResult<Delivery<M>>> + '_ {
        let local = futures::stream::poll_fn(move |cx| match self.receiver().poll_recv(cx) {
            Poll::Ready(Some(delivery)) => Poll::Ready(Some(Ok(delivery))),
            Poll::Ready(None) => Poll::Ready(None),
            Poll::Pending => Poll::Pending,
        });
        let remote = self
            .dds
            .async_stream()
            .filter(move |r| std::future::ready(!matches!(r, Ok((_, info)) if self.is_own(info))));
        futures::stream::select(local.fuse(), remote)
    }

    /// The resolved topic name.
    pub fn topic(&self) -> &str {
        &self.topic
    }

    /// The DDS reader alone (samples from other participants), for what this type does not
    /// wrap, such as matched-publisher counts.
    pub fn dds(&self) -> &ros2_client::dds::Subscription<M> {
        &self.dds
    }

    /// A sample if one is waiting: local ones first.
    pub fn take(&self) -> ReadResult<Option<Delivery<M>>> {
        if let Ok(delivery) = self.receiver().try_recv() {
            return Ok(Some(delivery));
        }
        loop {
            match self.dds.take()? {
                Some((_, info)) if self.is_own(&info) => continue,
                taken => return Ok(taken),
            }
        }
    }
}
