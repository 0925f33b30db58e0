//! The run's MCAP file (ROS 2 profile): one channel per topic with its `offered_qos_profiles`,
//! `ros2msg` schemas, CDR messages, and the run's launch file, robot file and git revision as
//! metadata; once finished, the folder's rosbag2 `metadata.yaml` ([`crate::bag`]). `ros2 bag`
//! (with the MCAP storage plugin) and Foxglove read it.
//!
//! The file is written while the run goes, by a thread of its own, and the open chunk is
//! closed and flushed to disk every [`FLUSH_PERIOD`]: if the launcher is killed, everything up
//! to the last flush is in the file (a reader that does not need the summary at the end, such
//! as `mcap recover` or a streaming reader, gets it), and at most that last period is lost.

use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use crate::bag::{self, RecordedTopic};
use crate::recorder::RawMessage;

/// How often the open chunk goes to disk: the most a killed launcher loses.
pub const FLUSH_PERIOD: Duration = Duration::from_secs(1);

/// Metadata records: name → key → value.
pub type Metadata = Vec<(&'static str, BTreeMap<String, String>)>;

/// The file being written.
pub struct McapFile {
    sender: Option<mpsc::Sender<RawMessage>>,
    writer: Option<JoinHandle<Result<(), String>>>,
}

impl McapFile {
    /// Creates `path`, writes the header and `metadata`, and starts the writing thread.
    pub fn create(path: &Path, metadata: &Metadata) -> Result<Self, String> {
        let mut sink = Sink::create(path)?;
        for (name, values) in metadata {
            sink.metadata(name, values)?;
        }
        sink.flush()?;
        let (sender, receiver) = mpsc::channel::<RawMessage>();
        let writer = std::thread::Builder::new()
            .name("mcap writer".into())
            .spawn(move || sink.run(&receiver))
            .map_err(|e| format!("{}: cannot start the writer: {e}", path.display()))?;
        Ok(Self {
            sender: Some(sender),
            writer: Some(writer),
        })
    }

    /// A handle that queues messages for the file.
    pub fn sender(&self) -> mpsc::Sender<RawMessage> {
        self.sender.clone().expect("open until finished")
    }

    /// Writes what is queued, the summary and the footer, and closes the file.
    pub fn finish(mut self) -> Result<(), String> {
        self.sender.take();
        match self.writer.take().map(JoinHandle::join) {
            Some(Ok(result)) => result,
            Some(Err(_)) => Err("the MCAP writer thread panicked".into()),
            None => Ok(()),
        }
    }
}

/// The writing side.
struct Sink {
    path: PathBuf,
    writer: mcap::Writer<BufWriter<File>>,
    /// Per topic, its channel id and its place in `topics`.
    channels: HashMap<String, (u16, usize)>,
    sequences: HashMap<u16, u32>,
    /// Every topic as the bag's metadata lists it, in channel order.
    topics: Vec<RecordedTopic>,
    /// The first and last log time.
    span_ns: Option<(u64, u64)>,
}

impl Sink {
    fn create(path: &Path) -> Result<Self, String> {
        let file = File::create(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let writer = mcap::WriteOptions::new()
            .profile("ros2")
            .create(BufWriter::new(file))
            .map_err(|e| format!("{}: {e}", path.display()))?;
        Ok(Self {
            path: path.to_owned(),
            writer,
            channels: HashMap::new(),
            sequences: HashMap::new(),
            topics: Vec::new(),
            span_ns: None,
        })
    }

    fn fail(&self, e: mcap::McapError) -> String {
        format!("{}: {e}", self.path.display())
    }

    fn metadata(&mut self, name: &str, values: &BTreeMap<String, String>) -> Result<(), String> {
        let record = mcap::records::Metadata {
            name: name.to_owned(),
            metadata: values.clone(),
        };
        self.writer
            .write_metadata(&record)
            .map_err(|e| self.fail(e))
    }

    fn flush(&mut self) -> Result<(), String> {
        self.writer.flush().map_err(|e| self.fail(e))
    }

    fn write(&mut self, message: &RawMessage) -> Result<(), String> {
        let (channel, topic) = match self.channels.get(&message.topic) {
            Some(known) => *known,
            None => {
                let schema = cdpm_msgs::definitions::ros2msg_schema(&message.interface)
                    .ok_or_else(|| format!("no definition of {}", message.interface))?;
                let schema_id = self
                    .writer
                    .add_schema(&message.interface, "ros2msg", schema.as_bytes())
                    .map_err(|e| self.fail(e))?;
                let qos = message.offered.publisher();
                let channel_metadata = BTreeMap::from([(
                    "offered_qos_profiles".to_owned(),
                    bag::offered_qos_profiles(&qos)?,
                )]);
                let id = self
                    .writer
                    .add_channel(schema_id, &message.topic, "cdr", &channel_metadata)
                    .map_err(|e| self.fail(e))?;
                self.channels
                    .insert(message.topic.clone(), (id, self.topics.len()));
                self.topics.push(RecordedTopic {
                    name: message.topic.clone(),
                    interface: message.interface.clone(),
                    qos,
                    count: 0,
                });
                (id, self.topics.len() - 1)
            }
        };
        self.topics[topic].count += 1;
        let t = message.received_ns;
        self.span_ns = Some(self.span_ns.map_or((t, t), |(a, b)| (a.min(t), b.max(t))));
        let sequence = self.sequences.entry(channel).or_insert(0);
        *sequence += 1;
        let header = mcap::records::MessageHeader {
            channel_id: channel,
            sequence: *sequence,
            log_time: message.received_ns,
            publish_time: message.received_ns,
        };
        self.writer
            .write_to_known_channel(&header, &message.cdr)
            .map_err(|e| self.fail(e))
    }

    /// Writes every message received, flushing each period, until the senders are gone.
    fn run(mut self, messages: &mpsc::Receiver<RawMessage>) -> Result<(), String> {
        let mut next_flush = Instant::now() + FLUSH_PERIOD;
        loop {
            let wait = next_flush.saturating_duration_since(Instant::now());
            match messages.recv_timeout(wait) {
                Ok(message) => self.write(&message)?,
                Err(mpsc::RecvTimeoutError::Timeout) => {}
                Err(mpsc::RecvTimeoutError::Disconnected) => break,
            }
            if Instant::now() >= next_flush {
                self.flush()?;
                next_flush = Instant::now() + FLUSH_PERIOD;
            }
        }
        let path = self.path.clone();
        self.writer
            .finish()
            .map_err(|e| format!("{}: {e}", path.display()))?;
        let (Some(dir), Some(file_name)) = (path.parent(), path.file_name()) else {
            return Err(format!("{}: not a file in a folder", path.display()));
        };
        bag::write_metadata(
            dir,
            &bag::BagSummary {
                file_name: &file_name.to_string_lossy(),
                topics: &self.topics,
                span_ns: self.span_ns,
            },
        )
    }
}
