//! Subscriptions to what comes from outside the graph (an e-stop, an operator's target pose, a
//! skeleton tracker, a hardware driver's `joint_states`), which must hear any publisher: DDS
//! matches a reader only with writers that offer at least what it asks, so no single QoS hears
//! reliable and best-effort, volatile and transient-local publishers and still gets a latched
//! sample published before it started. Three readers do:
//!
//! | reader | matches | gives |
//! | --- | --- | --- |
//! | reliable, transient-local, keep-last 1000 | reliable transient-local writers | their history, reliably |
//! | reliable, volatile, keep-last 10 | every reliable writer | reliable delivery |
//! | best effort, volatile, keep-last 5 | every writer | best-effort delivery |
//!
//! A sample that reaches more than one of them is passed on once ([`Seen`]: by writer and
//! sequence number).

use std::collections::{BTreeSet, HashMap};

use cdpm_msgs::RosMessage;
use futures::stream::{FusedStream, StreamExt};
use ros2_client::{Gid, MessageInfo, ReadResult};

use crate::local::Subscription;

/// Most sequence numbers remembered per writer to tell a second copy from a new sample: far
/// more than any reader's queue, so a copy is never older than what is remembered.
const REMEMBERED_PER_WRITER: usize = 10_000;

/// Most writers remembered: anyone on the network may make writers, so the oldest is forgotten
/// beyond this (its next copies could pass once more, which a reader of the newest sample or of
/// an idempotent command tolerates).
const REMEMBERED_WRITERS: usize = 256;

/// The samples seen, per writer.
#[derive(Default)]
pub struct Seen {
    writers: HashMap<Gid, (u64, BTreeSet<i64>)>,
    /// Counts samples, to forget the writer heard from least recently.
    clock: u64,
}

impl Seen {
    /// Whether the sample `info` names comes for the first time.
    pub fn first_time(&mut self, info: &MessageInfo) -> bool {
        self.clock += 1;
        let gid = info.publisher_gid();
        if !self.writers.contains_key(&gid) && self.writers.len() >= REMEMBERED_WRITERS {
            let stalest = self
                .writers
                .iter()
                .min_by_key(|(_, (heard, _))| *heard)
                .map(|(gid, _)| *gid);
            if let Some(stalest) = stalest {
                self.writers.remove(&stalest);
            }
        }
        let (heard, numbers) = self.writers.entry(gid).or_default();
        *heard = self.clock;
        let new = numbers.insert(info.sequence_number());
        if numbers.len() > REMEMBERED_PER_WRITER {
            numbers.pop_first();
        }
        new
    }
}

/// A topic read by the three readers of this module, each sample once.
pub struct ExternalSubscription<M: RosMessage> {
    readers: [Subscription<M>; 3],
}

impl<M: RosMessage> ExternalSubscription<M> {
    pub(crate) fn new(readers: [Subscription<M>; 3]) -> Self {
        Self { readers }
    }

    /// The resolved topic name.
    pub fn topic(&self) -> &str {
        self.readers[0].topic()
    }

    /// Every sample as it arrives, once, whichever readers it reached; errors (a sample that
    /// does not decode) pass through.
    pub fn async_stream(&self) -> impl FusedStream<Item = ReadResult<(M, MessageInfo)>> + '_ {
        let [a, b, c] = &self.readers;
        let all = futures::stream::select(
            futures::stream::select(a.async_stream(), b.async_stream()),
            c.async_stream(),
        );
        let mut seen = Seen::default();
        all.filter(move |received| {
            std::future::ready(match received {
                Ok((_, info)) => seen.first_time(info),
                Err(_) => true,
            })
        })
    }
}

/// A topic read either way: from the graph's own nodes at the topic's QoS, or from any publisher.
pub enum Readers<M: RosMessage> {
    /// From the graph's nodes, at the topic's QoS.
    Graph(Box<Subscription<M>>),
    /// From any publisher ([`ExternalSubscription`]).
    AnyPublisher(Box<ExternalSubscription<M>>),
}

impl<M: RosMessage> Readers<M> {
    /// The resolved topic name.
    pub fn topic(&self) -> &str {
        match self {
            Self::Graph(s) => s.topic(),
            Self::AnyPublisher(s) => s.topic(),
        }
    }

    /// Every sample as it arrives (once), errors passed through.
    pub fn async_stream(&self) -> impl FusedStream<Item = ReadResult<(M, MessageInfo)>> + '_ {
        match self {
            Self::Graph(s) => s.async_stream().left_stream(),
            Self::AnyPublisher(s) => s.async_stream().right_stream(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn info(writer: u8, sequence: i64) -> MessageInfo {
        let mut gid = [0; 16];
        gid[15] = writer;
        MessageInfo::new(None, None, sequence, Gid::from(gid), None)
    }

    #[test]
    fn a_copy_passes_once_and_writers_are_told_apart() {
        let mut seen = Seen::default();
        assert!(seen.first_time(&info(1, 5)));
        assert!(!seen.first_time(&info(1, 5)));
        assert!(seen.first_time(&info(2, 5)));
        // History that arrives after newer samples is new, not a copy.
        assert!(seen.first_time(&info(1, 3)));
        assert!(!seen.first_time(&info(1, 3)));
    }

    #[test]
    fn memory_is_bounded_by_writers_and_numbers() {
        let mut seen = Seen::default();
        for writer in 0..=255u8 {
            assert!(seen.first_time(&info(writer, 1)));
        }
        // Writer 0 is the stalest once 1 is heard again; a new writer makes it forgotten.
        assert!(!seen.first_time(&info(1, 1)));
        let mut gid = [0; 16];
        gid[0] = 1;
        assert!(seen.first_time(&MessageInfo::new(None, None, 1, Gid::from(gid), None)));
        assert_eq!(seen.writers.len(), REMEMBERED_WRITERS);
        assert!(seen.first_time(&info(0, 1)), "writer 0 was forgotten");
        for sequence in 0..=REMEMBERED_PER_WRITER as i64 + 10 {
            seen.first_time(&info(7, sequence));
        }
        assert!(
            seen.writers
                .values()
                .all(|(_, n)| n.len() <= REMEMBERED_PER_WRITER)
        );
    }
}
