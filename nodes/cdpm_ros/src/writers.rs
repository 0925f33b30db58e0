//! Who wrote a sample. A per-tick topic is taken only from the node the tick contract names as
//! its writer ([`crate::contract::writer_of`]): any participant on the host may open a writer on
//! `joint_states` and stamp its samples like the plant's, and the first sample of a stamp wins a
//! tick. Which node owns a DDS writer is what ROS 2 discovery says: every ROS 2 participant
//! announces its nodes and their writers on `ros_discovery_info` (`rmw_dds_common`), as
//! `ros2 node info` reads it.
//!
//! A sample passes when its writer is listed as the expected node's, or when its participant
//! hosts that node but has not listed the writer yet (announcements of a participant still
//! creating its writers lag). One of another node's writer is dropped at once; one from a writer
//! discovery does not know yet waits (a node's first sample may come before its announcement)
//! for at most [`UNKNOWN_WRITER_GRACE`], then is dropped. Either way the writer is reported once.
//! Without DDS Security this is a check of what participants say, not of who they are: a
//! participant may also announce a writer as the plant's.

use std::collections::{BTreeMap, BTreeSet, VecDeque};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use cdpm_msgs::RosMessage;
use futures::{Stream, StreamExt};
use ros2_client::dds::rustdds::policy::{Durability, History, Reliability};
use ros2_client::dds::rustdds::{QosPolicyBuilder, TopicKind};
use ros2_client::entities_info::ParticipantEntitiesInfo;
use ros2_client::{Context, Gid, MessageInfo};
use serde::Deserialize;
use tokio::sync::watch;

use crate::external::Readers;
use crate::logging::NodeLog;
use crate::throttle::Throttle;

/// How long a sample of a writer no node has announced yet waits for the announcement.
pub const UNKNOWN_WRITER_GRACE: Duration = Duration::from_secs(5);

/// How often the announcements are read (polled: two readers, drained together).
const ANNOUNCEMENT_POLL: Duration = Duration::from_millis(20);

/// How often a participant's announcement is repeated.
pub const REANNOUNCE_PERIOD: Duration = Duration::from_millis(250);

/// Most samples waiting for their writer's announcement, per subscription.
pub const MAX_WAITING: usize = 1000;

/// `rmw_dds_common/msg/ParticipantEntitiesInfo`, in its field order (CDR has no names).
#[derive(Debug, Deserialize)]
struct ParticipantEntities {
    gid: Gid,
    nodes: Vec<NodeEntities>,
}

/// `rmw_dds_common/msg/NodeEntitiesInfo`.
#[derive(Debug, Deserialize)]
struct NodeEntities {
    namespace: String,
    name: String,
    _readers: Vec<Gid>,
    writers: Vec<Gid>,
}

impl ParticipantEntities {
    /// What it announces: its nodes, and the owner of each writer listed.
    fn announcement(&self) -> Announcement {
        Announcement {
            nodes: self
                .nodes
                .iter()
                .map(NodeEntities::fully_qualified_name)
                .collect(),
            writers: self
                .nodes
                .iter()
                .flat_map(|node| {
                    let name = node.fully_qualified_name();
                    node.writers.iter().map(move |w| (*w, name.clone()))
                })
                .collect(),
        }
    }
}

impl NodeEntities {
    fn fully_qualified_name(&self) -> String {
        fully_qualified(&self.namespace, &self.name)
    }
}

fn fully_qualified(namespace: &str, name: &str) -> String {
    format!("{}/{name}", namespace.trim_end_matches('/'))
}

/// What a participant announced last: its nodes, and which of them owns each writer it listed.
#[derive(Debug, Default)]
struct Announcement {
    nodes: Vec<String>,
    writers: BTreeMap<Gid, String>,
}

/// The participants' announcements, by GUID prefix (the first 12 bytes of every GUID of a
/// participant's entities).
type Announced = BTreeMap<[u8; 12], Announcement>;

fn prefix(gid: Gid) -> [u8; 12] {
    let mut prefix = [0; 12];
    prefix.copy_from_slice(&gid.as_bytes()[..12]);
    prefix
}

/// Who owns a writer, as far as discovery has said.
#[derive(Clone, Debug, PartialEq)]
pub enum Owner {
    /// A node listed the writer as its own.
    Node(String),
    /// Its participant announced these nodes but did not list the writer (yet: announcements
    /// of a participant that is still creating its writers may come late, or be superseded).
    ParticipantOf(Vec<String>),
    /// Nothing from its participant.
    Unknown,
}

/// The node owning each writer of this participant's nodes (RustDDS does not hand a
/// participant its own announcements).
pub(crate) type LocalWriters = Arc<Mutex<BTreeMap<Gid, String>>>;

/// The owners of the graph's writers: those of this process's nodes as they create them, the
/// others' from `ros_discovery_info`. Cheap to clone; [`Self::changes`] ticks on every
/// announcement.
#[derive(Clone)]
pub struct WriterOwners {
    announced: Arc<Mutex<Announced>>,
    changes: watch::Receiver<u64>,
    local: LocalWriters,
}

impl WriterOwners {
    /// Starts reading `ros_discovery_info` on `context`'s participant, and announcing the
    /// participant's own nodes there again every [`REANNOUNCE_PERIOD`]; `serve` must run for
    /// either to happen.
    ///
    /// Why again: ros2-client announces a participant each time one of its nodes creates an
    /// entity, a burst at start, on a reliable keep-last-1 writer, and readers that matched
    /// during the burst were seen to miss its end for good (in one start of the graph in two,
    /// some node heard nothing, or an early list, from some participant). The repeats, best
    /// effort, carry ros2-client's own current announcement, so every reader has the whole list
    /// within a period.
    pub(crate) fn start(
        context: &Context,
        local: LocalWriters,
        log: NodeLog,
    ) -> Result<(Self, impl Future<Output = ()> + Send + 'static), String> {
        let participant = context.domain_participant();
        // Best effort: a reliable writer or reader of this participant would wait for
        // acknowledgements from its own counterpart, which RustDDS matches too and never sends.
        let qos = QosPolicyBuilder::new()
            .reliability(Reliability::BestEffort)
            // Transient-local: the announcements of participants that were there first.
            .durability(Durability::TransientLocal)
            .history(History::KeepLast { depth: 64 })
            .build();
        let topic = participant
            .create_topic(
                "ros_discovery_info".to_owned(),
                "rmw_dds_common::msg::dds_::ParticipantEntitiesInfo_".to_owned(),
                &qos,
                TopicKind::NoKey,
            )
            .map_err(|e| format!("topic ros_discovery_info: {e}"))?;
        let repeats = participant
            .create_publisher(&qos)
            .and_then(|p| {
                let last = qos.modify_by(
                    &QosPolicyBuilder::new()
                        .history(History::KeepLast { depth: 1 })
                        .build(),
                );
                p.create_datawriter_no_key_cdr::<ParticipantEntitiesInfo>(&topic, Some(last))
            })
            .map_err(|e| format!("writer of ros_discovery_info: {e}"))?;
        // Two readers: the repeats are best effort, and a participant that announces once, as
        // every ROS 2 middleware does, is reliable; its history reaches reliable readers only.
        let reliable = qos.modify_by(
            &QosPolicyBuilder::new()
                .reliability(Reliability::Reliable {
                    max_blocking_time: ros2_client::dds::rustdds::Duration::ZERO,
                })
                .build(),
        );
        let subscriber = participant
            .create_subscriber(&qos)
            .map_err(|e| format!("subscriber of ros_discovery_info: {e}"))?;
        let mut readers = Vec::new();
        for qos in [None, Some(reliable)] {
            let reader = subscriber
                .create_datareader_no_key_cdr::<ParticipantEntities>(&topic, qos)
                .map_err(|e| format!("reader of ros_discovery_info: {e}"))?;
            readers.push(reader);
        }
        let announced = Arc::new(Mutex::new(Announced::new()));
        let (tell, changes) = watch::channel(0);
        let owners = Self {
            announced: Arc::clone(&announced),
            changes,
            local,
        };
        let context = context.clone();
        let serve = async move {
            let mut poll = tokio::time::interval(ANNOUNCEMENT_POLL);
            let mut last_repeat: Option<Instant> = None;
            loop {
                poll.tick().await;
                if last_repeat.is_none_or(|t| t.elapsed() >= REANNOUNCE_PERIOD) {
                    last_repeat = Some(Instant::now());
                    if let Err(e) = repeats.write(context.participant_entities_info(), None) {
                        log.debug(format!("ros_discovery_info: not announced again: {e}"));
                    }
                }
                let mut heard = false;
                for reader in &mut readers {
                    loop {
                        match reader.take_next_sample() {
                            Ok(Some(sample)) => {
                                let info = sample.into_value();
                                lock(&announced).insert(prefix(info.gid), info.announcement());
                                heard = true;
                            }
                            Ok(None) => break,
                            Err(e) => {
                                log.debug(format!("ros_discovery_info: a sample dropped: {e}"))
                            }
                        }
                    }
                }
                if heard {
                    tell.send_modify(|n| *n += 1);
                }
            }
        };
        Ok((owners, serve))
    }

    /// Who owns `writer`.
    pub fn owner(&self, writer: Gid) -> Owner {
        if let Some(node) = lock(&self.local).get(&writer) {
            return Owner::Node(node.clone());
        }
        match lock(&self.announced).get(&prefix(writer)) {
            Some(announced) => match announced.writers.get(&writer) {
                Some(node) => Owner::Node(node.clone()),
                None => Owner::ParticipantOf(announced.nodes.clone()),
            },
            None => Owner::Unknown,
        }
    }

    /// Ticks whenever an announcement comes.
    pub fn changes(&self) -> watch::Receiver<u64> {
        self.changes.clone()
    }
}

fn lock<T>(shared: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    // A panic elsewhere while holding the lock leaves the map intact.
    shared.lock().unwrap_or_else(|e| e.into_inner())
}

/// Records that `writer` belongs to node `node` of this process.
pub(crate) fn record_local(local: &LocalWriters, writer: Gid, node: &str) {
    lock(local).insert(writer, node.to_owned());
}

/// One subscription's samples, let through only from the writers of the expected node.
#[derive(Debug)]
pub struct OneWriter<M> {
    topic: String,
    expected: String,
    waiting: VecDeque<(Gid, Instant, M)>,
    reported: BTreeSet<Gid>,
}

impl<M> OneWriter<M> {
    /// Samples of `topic`, taken from node `expected` (fully qualified) only.
    pub fn new(topic: &str, expected: &str) -> Self {
        Self {
            topic: topic.to_owned(),
            expected: expected.to_owned(),
            waiting: VecDeque::new(),
            reported: BTreeSet::new(),
        }
    }

    /// A sample from `writer` arrived at `now`: returns the samples that may go on, in arrival
    /// order, and what to report.
    pub fn arrived(
        &mut self,
        writer: Gid,
        message: M,
        now: Instant,
        owner: impl Fn(Gid) -> Owner,
    ) -> (Vec<M>, Vec<String>) {
        let mut reports = Vec::new();
        if self.waiting.len() == MAX_WAITING
            && let Some((oldest, _, _)) = self.waiting.pop_front()
        {
            reports.push(format!(
                "{}: dropped a sample of writer {oldest:?}: {MAX_WAITING} samples wait for their \
                 writers' announcements",
                self.topic
            ));
        }
        self.waiting.push_back((writer, now, message));
        let (passed, mut more) = self.announced(now, owner);
        reports.append(&mut more);
        (passed, reports)
    }

    /// Discovery said something new (or time went by): the waiting samples whose writers are now
    /// known go on or are dropped.
    pub fn announced(
        &mut self,
        now: Instant,
        owner: impl Fn(Gid) -> Owner,
    ) -> (Vec<M>, Vec<String>) {
        let (mut passed, mut reports) = (Vec::new(), Vec::new());
        for (writer, since, message) in std::mem::take(&mut self.waiting) {
            let reason = match owner(writer) {
                Owner::Node(node) if node == self.expected => None,
                Owner::ParticipantOf(nodes) if nodes.contains(&self.expected) => None,
                Owner::Node(node) => Some(format!("it is {node}'s")),
                _ if now.duration_since(since) < UNKNOWN_WRITER_GRACE => {
                    self.waiting.push_back((writer, since, message));
                    continue;
                }
                Owner::ParticipantOf(nodes) => {
                    Some(format!("its participant has nodes {nodes:?} only",))
                }
                Owner::Unknown => Some(format!(
                    "no ROS node has announced it within {} s",
                    UNKNOWN_WRITER_GRACE.as_secs()
                )),
            };
            let Some(reason) = reason else {
                passed.push(message);
                continue;
            };
            if self.reported.insert(writer) {
                reports.push(format!(
                    "{}: ignoring writer {writer:?}: {reason}, and the tick contract takes this \
                     topic from {} only",
                    self.topic, self.expected
                ));
            }
        }
        (passed, reports)
    }
}

/// A subscription to a per-tick topic that takes it from one node only
/// ([`crate::RosNode::tick_subscription`]).
pub struct TickSubscription<M: RosMessage> {
    pub(crate) readers: Readers<M>,
    pub(crate) expected: String,
    pub(crate) owners: WriterOwners,
}

impl<M: RosMessage> TickSubscription<M> {
    /// The topic's resolved name.
    pub fn topic(&self) -> &str {
        self.readers.topic()
    }

    /// The node it is taken from, e.g. `/cdpm/cdpm_plant`.
    pub fn writer(&self) -> &str {
        &self.expected
    }

    /// Every sample that decodes and comes from the expected node, as it arrives; the others are
    /// reported on `log`, once per writer.
    pub fn decoded(&self, log: &NodeLog) -> impl Stream<Item = Delivery<M>> + use<'_, M> {
        self.decoded_seeing_all(log, |_| {})
    }

    /// As [`Self::decoded`], with `each` shown every sample that decodes first, whichever node
    /// wrote it: a recorder files them all from the same reader, so that what it tallies is
    /// always in its file already.
    pub fn decoded_seeing_all<'a, F: FnMut(&Delivery<M>) + 'a>(
        &'a self,
        log: &NodeLog,
        each: F,
    ) -> impl Stream<Item = Delivery<M>> + use<'a, M, F> {
        from_writer(
            self.readers.decoded(log).inspect(each),
            self.topic(),
            &self.expected,
            &self.owners,
            log.clone(),
        )
    }
}

/// A sample and what DDS says of it (its writer among it).
type Delivery<M> = (M, MessageInfo);

/// `samples` of `topic` from node `expected` only, the others reported on `log` once per writer.
fn from_writer<'a, M: 'a>(
    samples: impl Stream<Item = Delivery<M>> + 'a,
    topic: &str,
    expected: &str,
    owners: &WriterOwners,
    log: NodeLog,
) -> impl Stream<Item = Delivery<M>> + 'a {
    enum Event<M> {
        Sample(Delivery<M>),
        Announcement,
        End,
    }
    let mut filter = OneWriter::new(topic, expected);
    // Once per writer, and at most once a second: anyone may open writers at any rate.
    let mut warnings = Throttle::default();
    let lookup = owners.clone();
    let announcements = every_change(owners.changes()).map(|()| Event::Announcement);
    // The announcements never end: the stream ends when the samples do.
    let samples = samples
        .map(Event::Sample)
        .chain(futures::stream::once(async { Event::End }));
    futures::stream::select(samples, announcements)
        .take_while(|event| std::future::ready(!matches!(event, Event::End)))
        .flat_map(move |event| {
            let now = Instant::now();
            let owner = |writer| lookup.owner(writer);
            let (passed, reports) = match event {
                Event::Sample(delivery) => {
                    let writer = delivery.1.publisher_gid();
                    filter.arrived(writer, delivery, now, owner)
                }
                Event::Announcement | Event::End => filter.announced(now, owner),
            };
            for report in reports {
                warnings.warn(&log, report);
            }
            futures::stream::iter(passed)
        })
}

/// Every change of `changes`, as a stream.
fn every_change(changes: watch::Receiver<u64>) -> impl Stream<Item = ()> {
    futures::stream::unfold(changes, |mut changes| async move {
        changes.changed().await.ok()?;
        Some(((), changes))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gid(n: u8) -> Gid {
        let mut bytes = [0u8; 16];
        bytes[15] = n;
        serde_json::from_value(serde_json::json!(bytes)).unwrap()
    }

    const PLANT: &str = "/cdpm/cdpm_plant";

    fn owners(known: &[(u8, &str)]) -> impl Fn(Gid) -> Owner {
        let known: BTreeMap<Gid, String> = known
            .iter()
            .map(|(n, node)| (gid(*n), (*node).to_owned()))
            .collect();
        move |writer| {
            known
                .get(&writer)
                .cloned()
                .map_or(Owner::Unknown, Owner::Node)
        }
    }

    #[test]
    fn the_expected_nodes_samples_pass_and_another_nodes_are_reported_once() {
        let mut filter = OneWriter::new("/cdpm/joint_states", PLANT);
        let now = Instant::now();
        let known = owners(&[(1, PLANT), (2, "/cdpm/intruder")]);
        assert_eq!(filter.arrived(gid(1), "real0", now, &known).0, ["real0"]);
        let (passed, reports) = filter.arrived(gid(2), "forged", now, &known);
        assert!(passed.is_empty());
        assert_eq!(
            reports,
            [format!(
                "/cdpm/joint_states: ignoring writer {:?}: it is /cdpm/intruder's, and the tick \
                 contract takes this topic from /cdpm/cdpm_plant only",
                gid(2)
            )]
        );
        let (passed, reports) = filter.arrived(gid(2), "forged", now, &known);
        assert!(passed.is_empty() && reports.is_empty(), "said once");
        assert_eq!(filter.arrived(gid(1), "real1", now, &known).0, ["real1"]);
    }

    #[test]
    fn a_sample_waits_for_its_writers_announcement_and_keeps_its_order() {
        let mut filter = OneWriter::new("/cdpm/joint_states", PLANT);
        let start = Instant::now();
        let nobody = owners(&[]);
        assert!(filter.arrived(gid(1), 0, start, &nobody).0.is_empty());
        assert!(filter.arrived(gid(1), 1, start, &nobody).0.is_empty());
        let (passed, reports) = filter.announced(start, owners(&[(1, PLANT)]));
        assert_eq!(passed, [0, 1]);
        assert!(reports.is_empty());
    }

    #[test]
    fn a_writer_nobody_announces_is_dropped_after_the_grace_and_holds_up_nobody() {
        let mut filter = OneWriter::new("/cdpm/clearance", "/cdpm/cdpm_collision_monitor");
        let start = Instant::now();
        let known = owners(&[(1, "/cdpm/cdpm_collision_monitor")]);
        assert!(filter.arrived(gid(9), "bare", start, &known).0.is_empty());
        // The real writer's samples pass while the bare one's waits.
        assert_eq!(filter.arrived(gid(1), "real", start, &known).0, ["real"]);
        let later = start + UNKNOWN_WRITER_GRACE;
        let (passed, reports) = filter.announced(later, &known);
        assert!(passed.is_empty());
        assert_eq!(reports.len(), 1);
        assert!(
            reports[0].contains("no ROS node has announced it within 5 s"),
            "{reports:?}"
        );
        assert!(filter.waiting.is_empty());
    }

    #[test]
    fn a_writer_its_participant_does_not_list_passes_if_the_participant_hosts_the_node() {
        let mut filter = OneWriter::new("/cdpm/joint_states", PLANT);
        let now = Instant::now();
        let plants = |_| Owner::ParticipantOf(vec![PLANT.to_owned()]);
        assert_eq!(filter.arrived(gid(1), "real", now, plants).0, ["real"]);
        // A participant with other nodes only: it may still be announcing, so it waits, then is
        // ignored.
        let others = |_| Owner::ParticipantOf(vec!["/cdpm/cdpm_launch".to_owned()]);
        assert!(filter.arrived(gid(2), "other", now, others).0.is_empty());
        let (passed, reports) = filter.announced(now + UNKNOWN_WRITER_GRACE, others);
        assert!(passed.is_empty());
        assert!(
            reports[0].contains(r#"its participant has nodes ["/cdpm/cdpm_launch"] only"#),
            "{reports:?}"
        );
    }

    #[test]
    fn waiting_is_bounded() {
        let mut filter = OneWriter::new("/cdpm/joint_states", PLANT);
        let now = Instant::now();
        for k in 0..MAX_WAITING + 3 {
            filter.arrived(gid(7), k, now, owners(&[]));
        }
        assert_eq!(filter.waiting.len(), MAX_WAITING);
        assert_eq!(filter.waiting.front().map(|(_, _, k)| *k), Some(3));
    }

    #[test]
    fn discovery_info_decodes_as_rmw_dds_common_writes_it() {
        // ParticipantEntitiesInfo as ros2-client writes it (its own serde form of the message).
        let mut node = ros2_client::entities_info::NodeEntitiesInfo::new(
            ros2_client::NodeName::new("/cdpm", "cdpm_plant").unwrap(),
        );
        node.add_writer(gid(3));
        let info = ros2_client::entities_info::ParticipantEntitiesInfo::new(gid(1), vec![node]);
        let bytes = cdr_encoding::to_vec::<_, byteorder::LittleEndian>(&info).unwrap();
        let (decoded, _) =
            cdr_encoding::from_bytes::<ParticipantEntities, byteorder::LittleEndian>(&bytes)
                .unwrap();
        assert_eq!(decoded.gid, gid(1));
        assert_eq!(decoded.nodes[0].fully_qualified_name(), PLANT);
        assert_eq!(decoded.nodes[0].writers, [gid(3)]);
    }
}
