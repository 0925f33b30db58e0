//! Lockstep inputs: a controller acts on tick k only when it has every input stamped k.
//! Each topic arrives in order (reliable, and from one writer: [`TickSubscription`]): the
//! oldest stamp both sides have is matched, and what is older on either side can never be. A
//! message stamped ahead of its topic's (within the stamp gate's lead) waits aside and holds
//! nothing up.

use std::collections::BTreeMap;

use cdpm_msgs::RosMessage;
use cdpm_msgs::builtin_interfaces::Time;
use cdpm_msgs::cdpm::{CableTensions, Clearance, MotionHold, RailCommand, WinchCommand};
use cdpm_msgs::geometry_msgs::PoseStamped;
use cdpm_msgs::sensor_msgs::JointState;
use cdpm_ros::TickSubscription;
use cdpm_ros::clock::RosClock;
use cdpm_ros::logging::NodeLog;
use futures::{Stream, StreamExt};

use crate::stamp_gate::StampGate;

/// A message that belongs to one tick.
pub trait Stamped {
    /// The tick's time.
    fn stamp(&self) -> Time;
}

macro_rules! stamped {
    ($($type:ty),*) => {
        $(impl Stamped for $type {
            fn stamp(&self) -> Time {
                self.header.stamp
            }
        })*
    };
}
stamped!(
    PoseStamped,
    JointState,
    RailCommand,
    WinchCommand,
    MotionHold,
    Clearance,
    CableTensions
);

/// Either input of a pairing.
enum Either<A, B> {
    First(A),
    Second(B),
}

/// The decoded samples of `subscription` with their stamps (one that does not decode, or is
/// stamped too far past `clock`, is logged and skipped: [`StampGate`]).
fn stamped<'a, M: RosMessage + Stamped>(
    subscription: &'a TickSubscription<M>,
    log: NodeLog,
    clock: &RosClock,
) -> impl Stream<Item = (Time, M)> + 'a {
    let mut gate = StampGate::new(subscription.topic(), clock.clone(), log.clone());
    subscription.decoded(&log).filter_map(move |(message, _)| {
        let stamp = message.stamp();
        std::future::ready(gate.admits(stamp).then_some((stamp, message)))
    })
}

/// Two stamped streams matched by stamp, in tick order; ends when both do.
pub fn pair<'a, A: 'a, B: 'a>(
    first: impl Stream<Item = (Time, A)> + 'a,
    second: impl Stream<Item = (Time, B)> + 'a,
) -> impl Stream<Item = (Time, A, B)> + 'a {
    let mut pairing = Pairing::<A, B>::default();
    let firsts = first.map(Either::First);
    let seconds = second.map(Either::Second);
    futures::stream::select(firsts, seconds).filter_map(move |received| {
        std::future::ready(match received {
            Either::First((stamp, m)) => pairing.push_first(stamp, m),
            Either::Second((stamp, m)) => pairing.push_second(stamp, m),
        })
    })
}

/// The messages of `first` and `second` matched by stamp, in tick order. A sample that does
/// not decode, or is stamped too far past the node's `clock`, is logged and skipped; the stream
/// ends only when both subscriptions do.
pub fn matched<'a, A, B>(
    first: &'a TickSubscription<A>,
    second: &'a TickSubscription<B>,
    log: NodeLog,
    clock: &RosClock,
) -> impl Stream<Item = (Time, A, B)> + 'a
where
    A: RosMessage + Stamped,
    B: RosMessage + Stamped,
{
    pair(
        stamped(first, log.clone(), clock),
        stamped(second, log, clock),
    )
}

/// The same for three subscriptions.
pub fn matched3<'a, A, B, C>(
    first: &'a TickSubscription<A>,
    second: &'a TickSubscription<B>,
    third: &'a TickSubscription<C>,
    log: NodeLog,
    clock: &RosClock,
) -> impl Stream<Item = (Time, A, B, C)> + 'a
where
    A: RosMessage + Stamped,
    B: RosMessage + Stamped,
    C: RosMessage + Stamped,
{
    let pairs = matched(first, second, log.clone(), clock).map(|(stamp, a, b)| (stamp, (a, b)));
    pair(pairs, stamped(third, log, clock)).map(|(stamp, (a, b), c)| (stamp, a, b, c))
}

/// Most messages kept waiting per side, as many as a lockstep subscription's DDS history: a
/// side that stops cannot grow memory without bound, and a side that lags (a node matched late,
/// a loaded machine at 1 kHz) loses nothing DDS would have kept.
pub const MAX_WAITING: usize = cdpm_ros::qos::LOCKSTEP_DEPTH;

/// Two input streams matched by stamp, each side's waiting messages by stamp (the first of a
/// stamp kept).
#[derive(Debug)]
pub struct Pairing<A, B> {
    first: BTreeMap<Time, A>,
    second: BTreeMap<Time, B>,
    dropped: u64,
}

impl<A, B> Default for Pairing<A, B> {
    fn default() -> Self {
        Self {
            first: BTreeMap::new(),
            second: BTreeMap::new(),
            dropped: 0,
        }
    }
}

impl<A, B> Pairing<A, B> {
    /// Adds a message of the first stream; returns a matched pair if one is complete.
    pub fn push_first(&mut self, stamp: Time, message: A) -> Option<(Time, A, B)> {
        push_bounded(&mut self.first, stamp, message, &mut self.dropped);
        self.matched()
    }

    /// Adds a message of the second stream; returns a matched pair if one is complete.
    pub fn push_second(&mut self, stamp: Time, message: B) -> Option<(Time, A, B)> {
        push_bounded(&mut self.second, stamp, message, &mut self.dropped);
        self.matched()
    }

    /// Messages dropped because their partner never came.
    pub fn dropped(&self) -> u64 {
        self.dropped
    }

    /// The oldest stamp both sides have, matched; what either side has older can never be
    /// matched (each topic comes in order) and is dropped. A message stamped ahead of its
    /// topic's (a forger's) waits without holding up the real ones.
    fn matched(&mut self) -> Option<(Time, A, B)> {
        let stamp = match self.first.len() <= self.second.len() {
            true => self.first.keys().find(|t| self.second.contains_key(t)),
            false => self.second.keys().find(|t| self.first.contains_key(t)),
        }
        .copied()?;
        let first_kept = self.first.split_off(&stamp);
        let second_kept = self.second.split_off(&stamp);
        self.dropped += (self.first.len() + self.second.len()) as u64;
        self.first = first_kept;
        self.second = second_kept;
        let first = self.first.remove(&stamp)?;
        let second = self.second.remove(&stamp)?;
        Some((stamp, first, second))
    }
}

fn push_bounded<T>(queue: &mut BTreeMap<Time, T>, stamp: Time, item: T, dropped: &mut u64) {
    if queue.contains_key(&stamp) {
        *dropped += 1; // a second message of a stamp on one topic: the first stands
        return;
    }
    if queue.len() == MAX_WAITING {
        queue.pop_first();
        *dropped += 1;
    }
    queue.insert(stamp, item);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn t(k: i64) -> Time {
        Time::from_nanos(k * 100_000_000)
    }

    #[test]
    fn pairs_by_stamp_in_either_arrival_order() {
        let mut p = Pairing::default();
        assert_eq!(p.push_first(t(0), "pose0"), None);
        assert_eq!(p.push_second(t(0), "rail0"), Some((t(0), "pose0", "rail0")));
        assert_eq!(p.push_second(t(1), "rail1"), None);
        assert_eq!(p.push_first(t(1), "pose1"), Some((t(1), "pose1", "rail1")));
        assert_eq!(p.dropped(), 0);
    }

    #[test]
    fn an_input_whose_partner_never_comes_is_dropped() {
        let mut p = Pairing::default();
        p.push_first(t(0), 0);
        p.push_first(t(1), 1);
        assert_eq!(p.push_second(t(1), 10), Some((t(1), 1, 10)));
        assert_eq!(p.dropped(), 1);
    }

    /// A sample stamped ahead of its topic's real ones, first in its queue, does not make the
    /// other topic's real samples look old: it is the one dropped.
    #[test]
    fn a_head_stamped_ahead_of_its_queue_is_dropped_not_the_real_partners() {
        let mut p = Pairing::default();
        assert_eq!(p.push_first(t(50), "forged"), None);
        assert_eq!(p.push_second(t(3), "rail3"), None);
        assert_eq!(p.push_first(t(3), "pose3"), Some((t(3), "pose3", "rail3")));
        assert_eq!(p.push_second(t(4), "rail4"), None);
        assert_eq!(p.push_first(t(4), "pose4"), Some((t(4), "pose4", "rail4")));
        // The same on the other side.
        let mut p = Pairing::default();
        p.push_second(t(50), "forged");
        p.push_first(t(3), "pose3");
        assert_eq!(p.push_second(t(3), "rail3"), Some((t(3), "pose3", "rail3")));
    }

    #[test]
    fn waiting_is_bounded() {
        let mut p: Pairing<i64, i64> = Pairing::default();
        for k in 0..(MAX_WAITING as i64 + 5) {
            p.push_first(t(k), k);
        }
        assert_eq!(p.first.len(), MAX_WAITING);
        assert_eq!(p.dropped(), 5);
    }
}
