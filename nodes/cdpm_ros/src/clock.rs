//! The node's clock: wall time, or the latest `/clock` (rosgraph_msgs/Clock) under
//! `use_sim_time`. ros2-client's own sim time listens for `builtin_interfaces/Time`, which no
//! ROS 2 simulator publishes, so we keep our own.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicI64, Ordering};
use std::time::{SystemTime, UNIX_EPOCH};

use cdpm_msgs::builtin_interfaces::Time;

/// A cheap, cloneable clock shared by a node's tasks.
#[derive(Clone, Debug, Default)]
pub struct RosClock {
    use_sim_time: Arc<AtomicBool>,
    /// Latest `/clock`, nanoseconds; 0 until the first one arrives (as in rclcpp).
    sim_nanos: Arc<AtomicI64>,
}

impl RosClock {
    /// A clock on wall time, or on `/clock` when `use_sim_time`.
    pub fn new(use_sim_time: bool) -> Self {
        let clock = Self::default();
        clock.set_use_sim_time(use_sim_time);
        clock
    }

    /// Switches between wall and sim time (the `use_sim_time` parameter changed).
    pub fn set_use_sim_time(&self, on: bool) {
        self.use_sim_time.store(on, Ordering::Release);
    }

    /// Whether the clock follows `/clock`.
    pub fn uses_sim_time(&self) -> bool {
        self.use_sim_time.load(Ordering::Acquire)
    }

    /// Records a `/clock` message.
    pub fn on_clock(&self, time: Time) {
        self.sim_nanos.store(time.to_nanos(), Ordering::Release);
    }

    /// The current time.
    pub fn now(&self) -> Time {
        if self.uses_sim_time() {
            Time::from_nanos(self.sim_nanos.load(Ordering::Acquire))
        } else {
            wall_time()
        }
    }
}

/// Wall-clock time since the epoch.
pub fn wall_time() -> Time {
    let since_epoch = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .unwrap_or_default();
    Time::from_nanos(i64::try_from(since_epoch.as_nanos()).unwrap_or(i64::MAX))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sim_time_is_zero_until_the_first_clock_then_follows_it() {
        let clock = RosClock::new(true);
        assert_eq!(clock.now(), Time::default());
        clock.on_clock(Time {
            sec: 19,
            nanosec: 900_000_000,
        });
        assert_eq!(
            clock.now(),
            Time {
                sec: 19,
                nanosec: 900_000_000
            }
        );
        clock.set_use_sim_time(false);
        assert!(
            clock.now().sec > 1_700_000_000,
            "wall time once sim time is off"
        );
    }
}
