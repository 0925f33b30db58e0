//! The plant's timing policy: when a realtime tick starts, and its stamp on the system clock.

use std::time::{Duration, Instant};

use cdpm_msgs::builtin_interfaces::Time;

/// A tick that starts later than this after its scheduled start (or a period, if shorter)
/// starts when it really does, and the schedule goes on from there: a tick's stamp is never
/// further than this from when it began, and late ticks are skipped rather than bunched.
pub const LATE_START: Duration = Duration::from_millis(5);

/// Realtime ticks from a thread of its own: tokio's timers round to whole milliseconds, too
/// coarse at 1 kHz, where `thread::sleep` keeps to tens of microseconds. Each tick's start is
/// sent as ROS time from the system clock; the first tick starts when the pacer does, the
/// next one period later. A plant still busy when a tick starts takes the newest start, and
/// the ticks between are merged into its step. In lockstep there is none and no tick ends.
pub(crate) struct Pacer {
    starts: Option<tokio::sync::watch::Receiver<Time>>,
}

/// When the tick scheduled at `scheduled` starts, woken at `woke`: on schedule, or, if the
/// thread woke later than [`LATE_START`] (or `period`, if shorter), when it woke.
pub fn tick_start(scheduled: Instant, period: Duration, woke: Instant) -> Instant {
    if woke > scheduled + LATE_START.min(period) {
        woke
    } else {
        scheduled
    }
}

/// The system clock's time at `at`, from one reading of it at `origin`: monotonic through
/// the run, whatever the system clock does meanwhile.
fn stamp_at(origin: (Instant, Time), at: Instant) -> Time {
    let since =
        i64::try_from(at.saturating_duration_since(origin.0).as_nanos()).unwrap_or(i64::MAX);
    Time::from_nanos(origin.1.to_nanos().saturating_add(since))
}

impl Pacer {
    /// Starts ticking every `period` (realtime) or not at all (lockstep); the first tick's
    /// stamp: now on the system clock, or zero in lockstep (sim time starts there).
    pub(crate) fn start(period: Duration, realtime: bool) -> (Self, Time) {
        if !realtime {
            return (Self { starts: None }, Time::default());
        }
        let origin = (Instant::now(), cdpm_ros::clock::wall_time());
        let (sender, starts) = tokio::sync::watch::channel(origin.1);
        std::thread::spawn(move || {
            let mut start = origin.0;
            loop {
                let scheduled = start + period;
                std::thread::sleep(scheduled.saturating_duration_since(Instant::now()));
                start = tick_start(scheduled, period, Instant::now());
                if sender.send(stamp_at(origin, start)).is_err() {
                    return; // the plant has ended
                }
            }
        });
        (
            Self {
                starts: Some(starts),
            },
            origin.1,
        )
    }

    /// The stamp of the next tick, once it starts (realtime); never, in lockstep.
    pub(crate) async fn next_start(&mut self) -> Time {
        match &mut self.starts {
            // The sender ends only when this receiver is dropped.
            Some(starts) => {
                drop(starts.changed().await);
                *starts.borrow_and_update()
            }
            None => futures::future::pending().await,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_tick_starts_on_schedule_unless_it_wakes_late_then_when_it_woke() {
        let scheduled = Instant::now();
        let period = Duration::from_millis(100);
        let on_time = scheduled + Duration::from_micros(80);
        assert_eq!(tick_start(scheduled, period, on_time), scheduled);
        let late = scheduled + Duration::from_millis(30);
        assert_eq!(tick_start(scheduled, period, late), late);
        // At 1 kHz a period is shorter than LATE_START: late by more than a period.
        let fast = Duration::from_millis(1);
        let late = scheduled + Duration::from_micros(1_500);
        assert_eq!(tick_start(scheduled, fast, late), late);
        assert_eq!(
            tick_start(scheduled, fast, scheduled + Duration::from_micros(900)),
            scheduled
        );
    }

    #[test]
    fn stamps_are_the_system_clock_read_once_plus_the_monotonic_time_since() {
        let origin = (Instant::now(), Time::from_nanos(1_766_000_000_123_456_789));
        let at = origin.0 + Duration::from_millis(2_500);
        assert_eq!(
            stamp_at(origin, at),
            Time::from_nanos(1_766_000_002_623_456_789)
        );
        assert_eq!(stamp_at(origin, origin.0), origin.1);
    }

    #[tokio::test]
    async fn realtime_ticks_come_a_period_apart_on_the_system_clock() {
        let before = cdpm_ros::clock::wall_time();
        let (mut pacer, first) = Pacer::start(Duration::from_millis(20), true);
        assert!(
            first >= before,
            "the first tick is stamped when the pacer starts"
        );
        let second = pacer.next_start().await;
        // Either on schedule, exactly a period on, or late by more than LATE_START.
        let gap = second.to_nanos() - first.to_nanos();
        assert!(gap == 20_000_000 || gap > 25_000_000, "gap {gap} ns");
        let (_, lockstep) = Pacer::start(Duration::from_millis(20), false);
        assert_eq!(lockstep, Time::default());
    }
}
