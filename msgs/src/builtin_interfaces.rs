//! `builtin_interfaces`: Time and Duration.

use serde::{Deserialize, Serialize};

use crate::ros_message;

const NANOS_PER_SECOND: i64 = 1_000_000_000;

/// `builtin_interfaces/msg/Time`: seconds and nanoseconds since the epoch (or since the start of
/// a simulation, under sim time). `nanosec` is always below 1e9.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize,
)]
pub struct Time {
    /// Whole seconds.
    pub sec: i32,
    /// Nanoseconds past `sec`, in `0..1e9`.
    pub nanosec: u32,
}

/// `builtin_interfaces/msg/Duration`, with the same normalisation as [`Time`].
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize,
)]
pub struct Duration {
    /// Whole seconds (negative for negative durations).
    pub sec: i32,
    /// Nanoseconds past `sec`, in `0..1e9`.
    pub nanosec: u32,
}

ros_message!(Time, "builtin_interfaces", "Time");
ros_message!(Duration, "builtin_interfaces", "Duration");

/// Splits nanoseconds into whole seconds (floored) and the non-negative remainder, saturating at
/// the range of `i32` seconds (years 1901–2038, as ROS 2 itself).
fn split_nanos(nanos: i64) -> (i32, u32) {
    let sec = nanos.div_euclid(NANOS_PER_SECOND);
    let nanosec = nanos.rem_euclid(NANOS_PER_SECOND) as u32;
    match i32::try_from(sec) {
        Ok(sec) => (sec, nanosec),
        Err(_) if sec < 0 => (i32::MIN, 0),
        Err(_) => (i32::MAX, (NANOS_PER_SECOND - 1) as u32),
    }
}

fn join_nanos(sec: i32, nanosec: u32) -> i64 {
    i64::from(sec) * NANOS_PER_SECOND + i64::from(nanosec)
}

impl Time {
    /// The time `nanos` nanoseconds after the epoch.
    pub fn from_nanos(nanos: i64) -> Self {
        let (sec, nanosec) = split_nanos(nanos);
        Self { sec, nanosec }
    }

    /// Nanoseconds since the epoch.
    pub fn to_nanos(self) -> i64 {
        join_nanos(self.sec, self.nanosec)
    }

    /// Seconds since the epoch, as a float (exact to the nanosecond for about 104 days).
    pub fn as_secs_f64(self) -> f64 {
        f64::from(self.sec) + f64::from(self.nanosec) * 1e-9
    }

    /// The time nearest to `seconds` after the epoch.
    pub fn from_secs_f64(seconds: f64) -> Self {
        Self::from_nanos((seconds * 1e9).round() as i64)
    }
}

impl Duration {
    /// A duration of `nanos` nanoseconds.
    pub fn from_nanos(nanos: i64) -> Self {
        let (sec, nanosec) = split_nanos(nanos);
        Self { sec, nanosec }
    }

    /// The duration in nanoseconds.
    pub fn to_nanos(self) -> i64 {
        join_nanos(self.sec, self.nanosec)
    }
}

impl From<ros2_client::ROSTime> for Time {
    fn from(time: ros2_client::ROSTime) -> Self {
        Self::from_nanos(time.to_nanos())
    }
}

impl From<std::time::Duration> for Duration {
    fn from(duration: std::time::Duration) -> Self {
        Self::from_nanos(i64::try_from(duration.as_nanos()).unwrap_or(i64::MAX))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn negative_times_keep_a_positive_nanosecond_part() {
        assert_eq!(
            Time::from_nanos(-1),
            Time {
                sec: -1,
                nanosec: 999_999_999
            }
        );
        assert_eq!(
            Time::from_nanos(-1_000_000_000),
            Time {
                sec: -1,
                nanosec: 0
            }
        );
        assert_eq!(
            Duration::from_nanos(1_500_000_000),
            Duration {
                sec: 1,
                nanosec: 500_000_000
            }
        );
    }

    #[test]
    fn out_of_range_saturates_instead_of_wrapping() {
        assert_eq!(Time::from_nanos(i64::MAX).sec, i32::MAX);
        assert_eq!(
            Time::from_nanos(i64::MIN),
            Time {
                sec: i32::MIN,
                nanosec: 0
            }
        );
    }

    #[test]
    fn seconds_as_float_round_to_the_nanosecond() {
        assert_eq!(
            Time::from_secs_f64(0.1),
            Time {
                sec: 0,
                nanosec: 100_000_000
            }
        );
        assert_eq!(Time::from_secs_f64(19.9).to_nanos(), 19_900_000_000);
        assert_eq!(
            Time {
                sec: 2,
                nanosec: 250_000_000
            }
            .as_secs_f64(),
            2.25
        );
    }

    proptest! {
        #[test]
        fn nanoseconds_round_trip(nanos in i64::from(i32::MIN) * 1_000_000_000..i64::from(i32::MAX) * 1_000_000_000) {
            prop_assert_eq!(Time::from_nanos(nanos).to_nanos(), nanos);
            prop_assert_eq!(Duration::from_nanos(nanos).to_nanos(), nanos);
            prop_assert!(Time::from_nanos(nanos).nanosec < 1_000_000_000);
        }
    }
}
