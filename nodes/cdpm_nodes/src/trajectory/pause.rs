//! The wait for `motion_hold(k−1)` before tick k is commanded, no DDS.

use std::collections::BTreeMap;

use cdpm_msgs::builtin_interfaces::Time;

/// What the previous tick's `motion_hold` asks of the next command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum PauseRequest {
    /// Go on.
    Move,
    /// Pause: time-scale to a stop.
    Pause,
    /// The `motion_hold` of this tick never came: paused, to be safe.
    NeverCame(Time),
}

/// How a tick waits for the previous tick's `motion_hold`.
pub(crate) struct PauseWait {
    /// The tick last commanded.
    pub(crate) previous: Option<Time>,
    /// Whether to wait for it at all (`wait_for_motion_hold`).
    pub(crate) wait: bool,
    /// The newest tick seen.
    pub(crate) newest_tick: Time,
    /// How much newer than the waiting tick the newest must be, and how long it must have
    /// waited, before the wait is given up.
    pub(crate) timeout_ns: i64,
    /// How long the waiting tick has waited since it arrived.
    pub(crate) waited: std::time::Duration,
}

impl PauseWait {
    /// The decision for tick `stamp`, or `None` while its `motion_hold` is still awaited. A
    /// lost sample cannot stall a realtime run: once ticks more than the timeout later have
    /// come and the tick has waited that long, the missing one counts as a pause. In lockstep
    /// the plant waits for this tick's command, no later tick comes, and so the wait never
    /// gives up; a restarted node, handed the history of ticks all at once, waits for the
    /// history of `motion_hold` too.
    pub(crate) fn decide(
        &self,
        stamp: Time,
        requests: &BTreeMap<Time, bool>,
    ) -> Option<PauseRequest> {
        let Some(previous) = self.previous else {
            return Some(PauseRequest::Move);
        };
        let request = match requests.get(&previous) {
            Some(true) => PauseRequest::Pause,
            Some(false) => PauseRequest::Move,
            None if !self.wait => PauseRequest::Move,
            None if self.newest_tick.to_nanos() - stamp.to_nanos() > self.timeout_ns
                && self.waited.as_nanos() > self.timeout_ns.unsigned_abs().into() =>
            {
                PauseRequest::NeverCame(previous)
            }
            None => return None,
        };
        Some(request)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ms(t: i64) -> Time {
        Time::from_nanos(t * 1_000_000)
    }

    fn wait(previous: Option<i64>, newest_ms: i64) -> PauseWait {
        PauseWait {
            previous: previous.map(ms),
            wait: true,
            newest_tick: ms(newest_ms),
            timeout_ns: 500_000_000,
            // As in a realtime run: the tick has waited as long as the later ones took.
            waited: std::time::Duration::from_millis(newest_ms.unsigned_abs()),
        }
    }

    #[test]
    fn a_tick_waits_for_the_previous_ticks_motion_hold_and_follows_it() {
        let mut seen = BTreeMap::new();
        assert_eq!(wait(None, 0).decide(ms(0), &seen), Some(PauseRequest::Move));
        // Lockstep: the plant waits for this tick, no newer tick comes, the wait lasts.
        assert_eq!(wait(Some(0), 1).decide(ms(1), &seen), None);
        // At 1 Hz too: a period longer than the timeout is no reason to give up.
        assert_eq!(wait(Some(0), 1000).decide(ms(1000), &seen), None);
        seen.insert(ms(0), true);
        assert_eq!(
            wait(Some(0), 1).decide(ms(1), &seen),
            Some(PauseRequest::Pause)
        );
        seen.insert(ms(0), false);
        assert_eq!(
            wait(Some(0), 1).decide(ms(1), &seen),
            Some(PauseRequest::Move)
        );
    }

    #[test]
    fn a_lost_motion_hold_counts_as_a_pause_once_ticks_past_the_timeout_wait() {
        let seen = BTreeMap::new();
        // Realtime: ticks keep coming; 0.5 s of them is not yet past the timeout.
        assert_eq!(wait(Some(0), 501).decide(ms(1), &seen), None);
        assert_eq!(
            wait(Some(0), 502).decide(ms(1), &seen),
            Some(PauseRequest::NeverCame(ms(0)))
        );
        let unawaited = PauseWait {
            wait: false,
            ..wait(Some(0), 1)
        };
        assert_eq!(unawaited.decide(ms(1), &seen), Some(PauseRequest::Move));
        // A restarted node gets the history of ticks all at once: however far the newest is,
        // a tick that only just came waits for the history of motion_hold.
        let replayed = PauseWait {
            waited: std::time::Duration::from_millis(3),
            ..wait(Some(0), 20_000)
        };
        assert_eq!(replayed.decide(ms(1), &seen), None);
    }
}
