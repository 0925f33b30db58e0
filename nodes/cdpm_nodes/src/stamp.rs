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

#[cfg(test)]
mod tests {
    use super::*;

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
