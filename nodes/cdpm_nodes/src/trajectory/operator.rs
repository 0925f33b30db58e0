//! An operator's `target_pose` stream, filtered, no DDS.

use std::collections::VecDeque;

use cdpm_core::Pose;
use cdpm_msgs::builtin_interfaces::Time;

/// How many targets from after the newest tick are kept (a second of a 256 Hz stream).
const PENDING_LIMIT: usize = 256;

/// An operator's `target_pose` stream, filtered: a target is commanded only while fresh, and
/// never one older than a target already taken. Times are the graph's (tick stamps).
///
/// A stamped target is ordered and aged by its stamp, which must be on the graph's clock: the
/// system clock in a realtime run, as any ROS node stamps by default, or sim time in a lockstep
/// one (a publisher with `use_sim_time`). A duplicate or one that arrives after a newer one
/// (reordered, or replayed by a relay) is ignored. An unstamped target (stamp zero, as
/// `ros2 topic pub` sends) ages from its arrival, and so does one stamped ahead of the graph's
/// clock (another clock: its stamps still order it). Once the newest target is older than the
/// timeout, the last commanded pose stands until a fresh one comes.
///
/// A tick commands only what was on the graph by its stamp: a target stamped (or, unstamped,
/// arrived) after it waits for the next tick, however long the tick waited for its
/// `motion_hold`, so no command is stamped before the target it carries.
#[derive(Debug, Clone)]
pub struct OperatorTarget {
    timeout_ns: i64,
    /// The newest target a tick has seen: pose and the graph time its age counts from.
    newest: Option<(Pose, i64)>,
    /// Targets taken but from after the newest tick, oldest first (their graph times rise).
    pending: VecDeque<(Pose, i64)>,
    newest_stamp: Option<Time>,
    commanded: Pose,
    ignored: u64,
}

/// What a tick commands for an operator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum OperatorCommand {
    /// The newest target, fresh.
    Target(Pose),
    /// No fresh target: the last commanded pose (or the initial one), with the newest target's
    /// age in s if there is one.
    Stand(Pose, Option<f64>),
}

impl OperatorCommand {
    /// The pose commanded.
    pub fn pose(&self) -> Pose {
        match *self {
            Self::Target(pose) | Self::Stand(pose, _) => pose,
        }
    }
}

impl OperatorTarget {
    /// Commands `initial` until a target comes; targets older than `timeout_s` are stale.
    pub fn new(initial: Pose, timeout_s: f64) -> Self {
        Self {
            timeout_ns: cdpm_core::nanos(timeout_s),
            newest: None,
            pending: VecDeque::new(),
            newest_stamp: None,
            commanded: initial,
            ignored: 0,
        }
    }

    /// Changes the timeout (a live parameter).
    pub fn set_timeout(&mut self, timeout_s: f64) {
        self.timeout_ns = cdpm_core::nanos(timeout_s);
    }

    /// Takes a target stamped `stamp` that arrived when the graph's clock was at `now`;
    /// false if it is ignored as a duplicate or older than one taken.
    pub fn receive(&mut self, pose: Pose, stamp: Time, now: Time) -> bool {
        let since = if stamp == Time::default() {
            now.to_nanos()
        } else {
            if self.newest_stamp.is_some_and(|newest| stamp <= newest) {
                self.ignored += 1;
                return false;
            }
            self.newest_stamp = Some(stamp);
            // Ahead of the graph's clock: not on it, so its age counts from its arrival.
            stamp.to_nanos().min(now.to_nanos())
        };
        if self.pending.len() == PENDING_LIMIT {
            // Targets faster than ticks: the oldest waiting one is superseded anyway.
            self.pending.pop_front();
        }
        self.pending.push_back((pose, since));
        true
    }

    /// The command of the tick stamped `tick`.
    pub fn tick(&mut self, tick: Time) -> OperatorCommand {
        while let Some(&(pose, since)) = self.pending.front() {
            if since > tick.to_nanos() {
                break;
            }
            self.newest = Some((pose, since));
            self.pending.pop_front();
        }
        match self.newest {
            Some((pose, since)) if tick.to_nanos() - since <= self.timeout_ns => {
                self.commanded = pose;
                OperatorCommand::Target(pose)
            }
            Some((_, since)) => {
                OperatorCommand::Stand(self.commanded, Some((tick.to_nanos() - since) as f64 / 1e9))
            }
            None => OperatorCommand::Stand(self.commanded, None),
        }
    }

    /// Targets ignored as duplicates or out of order.
    pub fn ignored(&self) -> u64 {
        self.ignored
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(x: f64) -> Pose {
        Pose::from_xyz_rpy([x, 3.5, 4.0], [0.0; 3])
    }

    fn ms(t: i64) -> Time {
        Time::from_nanos(t * 1_000_000)
    }

    #[test]
    fn a_stamped_target_is_commanded_while_fresh_then_the_pose_stands() {
        let mut target = OperatorTarget::new(at(3.0), 0.3);
        assert_eq!(target.tick(ms(0)), OperatorCommand::Stand(at(3.0), None));
        assert!(target.receive(at(3.1), ms(100), ms(100)));
        assert_eq!(target.tick(ms(100)), OperatorCommand::Target(at(3.1)));
        assert_eq!(
            target.tick(ms(400)),
            OperatorCommand::Target(at(3.1)),
            "0.3 s old: fresh"
        );
        assert_eq!(
            target.tick(ms(500)),
            OperatorCommand::Stand(at(3.1), Some(0.4))
        );
    }

    #[test]
    fn a_target_from_after_a_tick_is_commanded_from_the_next_tick_on() {
        let mut target = OperatorTarget::new(at(3.0), 0.3);
        assert!(target.receive(at(3.1), ms(100), ms(100)));
        // Stamped after tick 0.1 s, it came while that tick waited for its motion_hold.
        assert!(target.receive(at(3.2), ms(120), ms(130)));
        assert_eq!(target.tick(ms(100)), OperatorCommand::Target(at(3.1)));
        assert_eq!(target.tick(ms(200)), OperatorCommand::Target(at(3.2)));
        // Unstamped, it is from when it came: after tick 0.3 s, though before its command.
        assert!(target.receive(at(3.3), Time::default(), ms(310)));
        assert_eq!(target.tick(ms(300)), OperatorCommand::Target(at(3.2)));
        assert_eq!(target.tick(ms(400)), OperatorCommand::Target(at(3.3)));
    }

    #[test]
    fn a_target_delayed_past_the_timeout_is_never_commanded() {
        let mut target = OperatorTarget::new(at(3.0), 0.3);
        // Stamped at 0.1 s, it arrives at 0.6 s: it goes straight to stale.
        assert!(target.receive(at(3.1), ms(100), ms(600)));
        assert_eq!(
            target.tick(ms(600)),
            OperatorCommand::Stand(at(3.0), Some(0.5))
        );
    }

    #[test]
    fn duplicates_and_reordered_targets_are_ignored() {
        let mut target = OperatorTarget::new(at(3.0), 0.3);
        assert!(target.receive(at(3.2), ms(200), ms(200)));
        assert!(!target.receive(at(3.2), ms(200), ms(200)), "duplicate");
        assert!(
            !target.receive(at(3.1), ms(100), ms(250)),
            "older than one taken"
        );
        assert_eq!(target.tick(ms(300)), OperatorCommand::Target(at(3.2)));
        assert_eq!(target.ignored(), 2);
    }

    #[test]
    fn unstamped_and_foreign_clock_targets_age_from_their_arrival() {
        let mut target = OperatorTarget::new(at(3.0), 0.3);
        assert!(target.receive(at(3.1), Time::default(), ms(1000)));
        assert_eq!(target.tick(ms(1300)), OperatorCommand::Target(at(3.1)));
        assert_eq!(
            target.tick(ms(1400)),
            OperatorCommand::Stand(at(3.1), Some(0.4))
        );
        // A wall-clock stamp, far ahead of the graph's: fresh from its arrival, and ordered.
        let wall = Time::from_nanos(1_797_000_000_000_000_000);
        assert!(target.receive(at(3.2), wall, ms(1500)));
        assert_eq!(target.tick(ms(1700)), OperatorCommand::Target(at(3.2)));
        assert!(!target.receive(at(3.3), Time::from_nanos(wall.to_nanos() - 1), ms(1700)));
        assert_eq!(
            target.tick(ms(1900)),
            OperatorCommand::Stand(at(3.2), Some(0.4))
        );
    }
}
