//! Tick times. A run's clock is kept in integer nanoseconds so that tick k of a 0.1 s run is
//! exactly the time a trajectory file writes as `0.1·k`, with no drift from summing floats.

use cdpm_msgs::builtin_interfaces::Time;

/// Nanoseconds of `seconds`, rounded.
pub fn nanos(seconds: f64) -> i64 {
    (seconds * 1e9).round() as i64
}

/// Seconds of a stamp, as the trajectory file would write them (`300_000_000 ns` → `0.3`).
pub fn seconds(stamp: Time) -> f64 {
    stamp.to_nanos() as f64 / 1e9
}

/// The tick period at `rate_hz`, whole nanoseconds: tick k is at `k` times it.
pub fn tick_nanos(rate_hz: f64) -> i64 {
    (1e9 / rate_hz).round() as i64
}

/// A run's time as a node tells it: seconds since the first tick it heard. A lockstep run's
/// ticks start at zero, so this is their stamp; a realtime run's are on the system clock,
/// and its times read the same as the lockstep run's.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RunClock {
    first: Option<Time>,
}

impl RunClock {
    /// Seconds from the first tick heard to tick `stamp`, which is heard now.
    pub fn tick(&mut self, stamp: Time) -> f64 {
        let first = *self.first.get_or_insert(stamp);
        since(first, stamp)
    }

    /// Seconds from the first tick heard to `stamp` (from `stamp` itself before any).
    pub fn since_start(&self, stamp: Time) -> f64 {
        since(self.first.unwrap_or(stamp), stamp)
    }
}

/// Seconds from `first` to `stamp`, exact to the nanosecond before the division.
fn since(first: Time, stamp: Time) -> f64 {
    (stamp.to_nanos() - first.to_nanos()) as f64 / 1e9
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn run_times_count_from_the_first_tick_and_equal_lockstep_stamps() {
        let mut lockstep = RunClock::default();
        let mut realtime = RunClock::default();
        let start = 1_766_000_000_250_000_000;
        for k in 0..200_i64 {
            let sim = Time::from_nanos(k * 100_000_000);
            assert_eq!(lockstep.tick(sim), seconds(sim), "tick {k}");
            let wall = Time::from_nanos(start + k * 100_000_000);
            assert_eq!(realtime.tick(wall), seconds(sim), "tick {k}");
        }
        assert_eq!(
            realtime.since_start(Time::from_nanos(start + 50_000_000)),
            0.05
        );
        assert_eq!(
            RunClock::default().since_start(Time::from_nanos(start)),
            0.0
        );
    }

    #[test]
    fn tick_times_equal_the_parsed_trajectory_times() {
        for k in 0..200_i64 {
            let parsed: f64 = format!("{}.{}", k / 10, k % 10).parse().unwrap();
            let stamp = Time::from_nanos(k * 100_000_000);
            assert_eq!(seconds(stamp), parsed, "tick {k}");
            assert_eq!(nanos(parsed), k * 100_000_000);
        }
    }
}
