//! Warnings an input can repeat at its own rate (a flood of bad samples from the network) are
//! said at most once a second each, with how many were kept quiet: `/rosout` cannot be
//! flooded, and nothing is hidden.

use std::time::{Duration, Instant};

use crate::logging::NodeLog;

/// How often one warning is said at most.
pub const WARNING_PERIOD: Duration = Duration::from_secs(1);

/// At most one warning per period, counting what it kept quiet.
#[derive(Debug, Default)]
pub struct Throttle {
    last: Option<Instant>,
    quiet: u64,
}

impl Throttle {
    /// Says `message` on `log` as a warning, unless one was said within [`WARNING_PERIOD`]; the
    /// next one said counts those kept quiet.
    pub fn warn(&mut self, log: &NodeLog, message: impl std::fmt::Display) {
        if let Some(quiet) = self.due(Instant::now(), WARNING_PERIOD) {
            match quiet {
                0 => log.warn(message),
                n => log.warn(format!("{message} ({n} more since the last warning)")),
            }
        }
    }

    /// Whether to warn at `now`, and how many warnings were kept quiet since the last one.
    fn due(&mut self, now: Instant, period: Duration) -> Option<u64> {
        if self
            .last
            .is_some_and(|last| now.saturating_duration_since(last) < period)
        {
            self.quiet += 1;
            return None;
        }
        self.last = Some(now);
        Some(std::mem::take(&mut self.quiet))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_throttle_warns_once_a_period_and_counts_the_rest() {
        let t0 = Instant::now();
        let mut throttle = Throttle::default();
        let period = Duration::from_secs(1);
        assert_eq!(throttle.due(t0, period), Some(0));
        for ms in [100, 500, 900] {
            assert_eq!(throttle.due(t0 + Duration::from_millis(ms), period), None);
        }
        assert_eq!(
            throttle.due(t0 + Duration::from_millis(1000), period),
            Some(3)
        );
        assert_eq!(throttle.due(t0 + Duration::from_millis(1100), period), None);
    }
}
