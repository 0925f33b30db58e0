//! The run's MCAP file (ROS 2 profile): one channel per topic, `ros2msg` schemas, CDR messages,
//! and the run's launch file, robot file and git revision as metadata. `ros2 bag` (with the MCAP
//! storage plugin) and Foxglove read it.

use std::collections::{BTreeMap, HashMap};
use std::io::BufWriter;
use std::path::Path;

use crate::launch::recorder::RawMessage;

/// Writes `messages` to `path` with `metadata` (name → key → value).
pub fn write(
    path: &Path,
    messages: &[RawMessage],
    metadata: &[(&str, BTreeMap<String, String>)],
) -> Result<(), String> {
    let fail = |e: mcap::McapError| format!("{}: {e}", path.display());
    let file = std::fs::File::create(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut writer = mcap::WriteOptions::new()
        .profile("ros2")
        .create(BufWriter::new(file))
        .map_err(fail)?;
    let mut channels: HashMap<&str, u16> = HashMap::new();
    let mut sequences: HashMap<u16, u32> = HashMap::new();
    for message in messages {
        let channel = match channels.get(message.topic.as_str()) {
            Some(id) => *id,
            None => {
                let schema = cdpm_msgs::definitions::ros2msg_schema(&message.interface)
                    .ok_or_else(|| format!("no definition of {}", message.interface))?;
                let schema_id = writer
                    .add_schema(&message.interface, "ros2msg", schema.as_bytes())
                    .map_err(fail)?;
                let id = writer
                    .add_channel(schema_id, &message.topic, "cdr", &BTreeMap::new())
                    .map_err(fail)?;
                channels.insert(&message.topic, id);
                id
            }
        };
        let sequence = sequences.entry(channel).or_insert(0);
        *sequence += 1;
        let header = mcap::records::MessageHeader {
            channel_id: channel,
            sequence: *sequence,
            log_time: message.received_ns,
            publish_time: message.received_ns,
        };
        writer
            .write_to_known_channel(&header, &message.cdr)
            .map_err(fail)?;
    }
    for (name, values) in metadata {
        writer
            .write_metadata(&mcap::records::Metadata {
                name: (*name).to_owned(),
                metadata: values.clone(),
            })
            .map_err(fail)?;
    }
    writer.finish().map_err(fail)?;
    Ok(())
}
