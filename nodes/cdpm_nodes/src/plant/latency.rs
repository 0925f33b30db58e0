//! The command latency the plant measures, no DDS.

use std::collections::VecDeque;

use cdpm_msgs::builtin_interfaces::Time;

/// Pose commands whose publication times are kept to match their winch commands.
const POSE_COMMANDS_KEPT: usize = 64;

/// How long the graph takes for a tick: from its `pose_cmd` published (the DDS source
/// timestamp) to its `winch_cmd` received here, on the host's wall clock.
#[derive(Debug)]
pub(crate) struct CommandLatency {
    /// The latest pose commands' stamps and publication times (ns since the epoch).
    published: VecDeque<(Time, i64)>,
    /// Latencies in µs.
    histogram: hdrhistogram::Histogram<u64>,
}

impl CommandLatency {
    pub(crate) fn new() -> Self {
        Self {
            published: VecDeque::new(),
            // 1 µs to 1000 s, 3 significant digits.
            histogram: hdrhistogram::Histogram::new_with_bounds(1, 1_000_000_000, 3)
                .expect("valid histogram bounds"),
        }
    }

    /// The pose command of tick `stamp` was published at `published_ns` (its DDS source
    /// timestamp, ns since the epoch).
    pub(crate) fn pose_published(&mut self, stamp: Time, published_ns: i64) {
        if self.published.len() == POSE_COMMANDS_KEPT {
            self.published.pop_front();
        }
        self.published.push_back((stamp, published_ns));
    }

    /// The winch command of tick `stamp` came at `now_ns` (ns since the epoch).
    pub(crate) fn winch_received(&mut self, stamp: Time, now_ns: i64) {
        if let Some(&(_, published)) = self.published.iter().find(|(s, _)| *s == stamp) {
            let micros = ((now_ns - published) / 1000).max(1);
            self.histogram.saturating_record(micros as u64);
        }
    }

    /// p50, p99 and max in ms, once one tick was measured.
    pub(crate) fn summary(&self) -> Option<[f64; 3]> {
        (!self.histogram.is_empty()).then(|| {
            [
                self.histogram.value_at_quantile(0.5),
                self.histogram.value_at_quantile(0.99),
                self.histogram.max(),
            ]
            .map(|micros| micros as f64 / 1000.0)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_latency_of_a_tick_runs_from_its_pose_to_its_winch_command() {
        let mut latency = CommandLatency::new();
        assert_eq!(latency.summary(), None);
        let tick = |k: i64| Time::from_nanos(k * 100_000_000);
        latency.pose_published(tick(1), 1_000_000_000);
        latency.pose_published(tick(2), 2_000_000_000);
        latency.winch_received(tick(2), 2_003_000_000);
        latency.winch_received(tick(1), 1_001_000_000);
        // A winch command for a tick whose pose was not seen is not measured.
        latency.winch_received(tick(3), 9_000_000_000);
        let [p50, p99, max] = latency.summary().unwrap();
        assert!((p50 - 1.0).abs() < 0.01 && (p99 - 3.0).abs() < 0.01 && (max - 3.0).abs() < 0.01);
    }
}
