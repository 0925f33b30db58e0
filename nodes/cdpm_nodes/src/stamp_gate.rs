//! Stamps from the wire, checked against the node's clock before they touch any state: a
//! sample stamped far in the future (forged or broken) would otherwise block a pairing queue,
//! make every real tick look old, or poison a newest-stamp check. Such a sample is dropped and
//! said, at most once a second per topic, with how many were dropped meanwhile.

use std::time::Duration;

use cdpm_msgs::builtin_interfaces::Time;
use cdpm_ros::clock::RosClock;
use cdpm_ros::logging::NodeLog;

use cdpm_ros::throttle::Throttle;

/// How far past the system clock a stamp may be: a tick's samples are stamped when it
/// started, so on one host they are never ahead of it by more than a clock's jitter.
pub const SYSTEM_CLOCK_LEAD: Duration = Duration::from_secs(1);

/// How far past the latest `/clock` a stamp may be under sim time: a tick's samples can come
/// before its `/clock` (another topic, best effort, possibly lost), so ahead by many ticks;
/// this bounds it without ever holding up a lockstep run whose clock lags (100 ticks at 10 Hz).
pub const SIM_TIME_LEAD: Duration = Duration::from_secs(10);

/// How far `stamp` is past `now`, s, when that is more than `allowed`.
fn too_far_ahead(stamp: Time, now: Time, allowed: Duration) -> Option<f64> {
    let lead_ns = stamp.to_nanos().saturating_sub(now.to_nanos());
    (lead_ns > i64::try_from(allowed.as_nanos()).unwrap_or(i64::MAX))
        .then_some(lead_ns as f64 / 1e9)
}

/// The check of one topic's stamps.
pub struct StampGate {
    topic: String,
    clock: RosClock,
    log: NodeLog,
    throttle: Throttle,
}

impl StampGate {
    /// For `topic`, against `clock`, saying what it drops on `log`.
    pub fn new(topic: &str, clock: RosClock, log: NodeLog) -> Self {
        Self {
            topic: topic.to_owned(),
            clock,
            log,
            throttle: Throttle::default(),
        }
    }

    /// Whether a sample stamped `stamp` may go on; one too far in the future is said.
    pub fn admits(&mut self, stamp: Time) -> bool {
        let (allowed, clock) = match self.clock.uses_sim_time() {
            true => (SIM_TIME_LEAD, "/clock"),
            false => (SYSTEM_CLOCK_LEAD, "the system clock"),
        };
        let now = self.clock.now();
        let Some(lead_s) = too_far_ahead(stamp, now, allowed) else {
            return true;
        };
        self.throttle.warn(
            &self.log,
            format_args!(
                "{} stamped {lead_s:.3} s after {clock} (more than {} s ahead): dropped",
                self.topic,
                allowed.as_secs()
            ),
        );
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_stamps_beyond_the_allowed_lead_are_too_far_ahead() {
        let now = Time::from_nanos(1_000_000_000);
        let at = |s: f64| Time::from_nanos((s * 1e9) as i64);
        assert_eq!(too_far_ahead(at(0.5), now, SYSTEM_CLOCK_LEAD), None);
        assert_eq!(
            too_far_ahead(at(2.0), now, SYSTEM_CLOCK_LEAD),
            None,
            "exactly 1 s"
        );
        assert_eq!(too_far_ahead(at(2.5), now, SYSTEM_CLOCK_LEAD), Some(1.5));
        assert_eq!(too_far_ahead(at(10.0), now, SIM_TIME_LEAD), None);
        assert!(too_far_ahead(Time::from_nanos(i64::MAX), now, SIM_TIME_LEAD).is_some());
    }

    fn quiet() -> NodeLog {
        NodeLog::new(
            "/test",
            cdpm_ros::args::LogLevel::Fatal,
            false,
            None,
            RosClock::new(false),
        )
    }

    #[test]
    fn a_gate_drops_what_is_ahead_of_its_clock() {
        let clock = RosClock::new(true);
        clock.on_clock(Time::from_nanos(5_000_000_000));
        let mut gate = StampGate::new("joint_states", clock.clone(), quiet());
        assert!(gate.admits(Time::from_nanos(5_100_000_000)));
        assert!(
            gate.admits(Time::from_nanos(15_000_000_000)),
            "10 s ahead of /clock"
        );
        assert!(!gate.admits(Time::from_nanos(15_100_000_000)));
        assert!(!gate.admits(Time::from_nanos(i64::MAX)));
        // On the system clock: 1 s.
        let mut gate = StampGate::new("joint_states", RosClock::new(false), quiet());
        let now = cdpm_ros::clock::wall_time().to_nanos();
        assert!(gate.admits(Time::from_nanos(now + 500_000_000)));
        assert!(!gate.admits(Time::from_nanos(now + 3_000_000_000)));
    }
}
