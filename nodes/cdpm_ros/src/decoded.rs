//! A subscription's samples that decode: one that does not is logged and dropped, and the
//! node keeps serving (every node reads its topics through this).

use cdpm_msgs::RosMessage;
use futures::stream::{FusedStream, StreamExt};
use ros2_client::{MessageInfo, ReadError, ReadResult};

use crate::external::{ExternalSubscription, Readers};
use crate::local::Subscription;
use crate::logging::NodeLog;
use crate::throttle::Throttle;

/// A sample and what DDS says of it.
type Delivery<M> = (M, MessageInfo);

impl<M: RosMessage> Subscription<M> {
    /// Every sample that decodes, as it arrives. One that does not is skipped with a warning on
    /// `log` (`<topic>: dropped a sample that does not decode: <error>`), and the stream goes on.
    pub fn decoded(&self, log: &NodeLog) -> impl FusedStream<Item = Delivery<M>> + use<'_, M> {
        without_undecodable(self.async_stream(), self.topic(), log.clone())
    }
}

impl<M: RosMessage> ExternalSubscription<M> {
    /// Every sample that decodes, once, as [`Subscription::decoded`] gives them.
    pub fn decoded(&self, log: &NodeLog) -> impl FusedStream<Item = Delivery<M>> + use<'_, M> {
        without_undecodable(self.async_stream(), self.topic(), log.clone())
    }
}

impl<M: RosMessage> Readers<M> {
    /// Every sample that decodes, as [`Subscription::decoded`] gives them.
    pub fn decoded(&self, log: &NodeLog) -> impl FusedStream<Item = Delivery<M>> + use<'_, M> {
        without_undecodable(self.async_stream(), self.topic(), log.clone())
    }
}

/// `received` without the samples that do not decode, each drop on `topic` logged at warn (at
/// most once a second: anyone may send them at any rate).
fn without_undecodable<'a, M: 'a>(
    received: impl FusedStream<Item = ReadResult<Delivery<M>>> + 'a,
    topic: &'a str,
    log: NodeLog,
) -> impl FusedStream<Item = Delivery<M>> + 'a {
    let mut warnings = Throttle::default();
    received.filter_map(move |received| {
        std::future::ready(match received {
            Ok(delivery) => Some(delivery),
            Err(error) => {
                warnings.warn(&log, undecodable_warning(topic, &error));
                None
            }
        })
    })
}

fn undecodable_warning(topic: &str, error: &ReadError) -> String {
    format!("{topic}: dropped a sample that does not decode: {error}")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::args::LogLevel;
    use crate::clock::RosClock;
    use ros2_client::Gid;

    fn delivery(sequence: i64) -> Delivery<i32> {
        let info = MessageInfo::new(None, None, sequence, Gid::ZERO, None);
        (i32::try_from(sequence).unwrap(), info)
    }

    fn undecodable() -> ReadError {
        ReadError::Deserialization {
            reason: "buffer too short".into(),
        }
    }

    #[test]
    fn samples_that_do_not_decode_are_skipped_and_the_stream_goes_on() {
        // Neither stderr nor /rosout: the warnings go nowhere.
        let log = NodeLog::new("/test", LogLevel::Debug, false, None, RosClock::new(false));
        let received = futures::stream::iter([
            Ok(delivery(1)),
            Err(undecodable()),
            Err(undecodable()),
            Ok(delivery(2)),
        ]);
        let mut decoded = std::pin::pin!(without_undecodable(received.fuse(), "/t", log));
        let passed: Vec<_> = futures::executor::block_on((&mut decoded).collect());
        assert_eq!(passed, [delivery(1), delivery(2)]);
        assert!(decoded.is_terminated(), "it ends when the samples do");
    }

    #[test]
    fn a_dropped_sample_is_named_with_its_topic_and_the_reason() {
        assert_eq!(
            undecodable_warning("/cdpm/joint_states", &undecodable()),
            "/cdpm/joint_states: dropped a sample that does not decode: \
             read deserialization error: buffer too short"
        );
    }
}
