//! The clearance a run kept, tick by tick: the ticks of the trajectory, from its first commanded
//! motion on, apart from the wait at its start while the carriages took their places.

use serde::Serialize;

/// Clearance statistics, measured each tick at the commanded pose with the carriages where they
/// are.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ClearanceSummary {
    /// Smallest distance between any two cables over the trajectory's ticks (m).
    pub cable_cable_min_m: f64,
    /// The trajectory's ticks where some pair was below the threshold.
    pub ticks_below_threshold: usize,
    /// Per carriage, how often it changed direction.
    pub direction_reversals: Vec<usize>,
    /// How long the platform waited at its start pose for the carriages before its first
    /// commanded motion (s).
    pub prepositioning_s: f64,
    /// Ticks below the threshold during that wait.
    pub ticks_below_while_prepositioning: usize,
    /// Smallest distance between a cable and a person's limb over every tick (m); `null`
    /// when no person was seen.
    pub cable_human_min_m: Option<f64>,
    /// Ticks where some cable was closer to a limb than the human threshold (every tick
    /// counts: a person may come at any time, waiting or not).
    pub cable_human_ticks_below: usize,
    /// The human threshold those ticks are judged by (m); `null` when no person was seen.
    pub human_threshold_m: Option<f64>,
}

/// Counts the clearance of a run as its ticks come, in bounded memory. The trajectory's first
/// tick is the last one commanded at the start pose before a moved one (the first tick, when
/// the platform sets off at once); the ticks before it are the wait. Until a moved pose is
/// commanded, which those are is not known: ticks before the newest one at the start pose are
/// the wait's if the platform sets off, the trajectory's if it never does, and are counted
/// both ways; the few after it wait here.
#[derive(Debug, Clone, PartialEq)]
pub struct ClearanceTally {
    threshold_m: f64,
    first_ns: Option<i64>,
    /// The newest tick commanded at the start pose, while no moved one has been.
    last_at_start_ns: Option<i64>,
    /// The trajectory's first tick, once known.
    trajectory_from_ns: Option<i64>,
    /// Ticks before `last_at_start_ns` while no moved pose has been commanded.
    before_start: Count,
    /// Closest distances of later ticks while no moved pose has been commanded.
    pending: Vec<(i64, f64)>,
    trajectory: Count,
    human_threshold_m: f64,
    human: Count,
}

/// Ticks below the threshold and the smallest distance among some ticks.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Count {
    below: usize,
    min_m: f64,
    seen: bool,
}

impl Count {
    const NONE: Self = Self {
        below: 0,
        min_m: f64::INFINITY,
        seen: false,
    };

    fn add(&mut self, closest_m: f64, threshold_m: f64) {
        self.below += usize::from(closest_m < threshold_m);
        self.min_m = self.min_m.min(closest_m);
        self.seen = true;
    }

    fn and(self, other: Self) -> Self {
        Self {
            below: self.below + other.below,
            min_m: self.min_m.min(other.min_m),
            seen: self.seen || other.seen,
        }
    }
}

impl ClearanceTally {
    /// Nothing counted yet; cable pairs closer than `threshold_m` are below, and cables closer
    /// than `human_threshold_m` to a limb.
    pub fn new(threshold_m: f64, human_threshold_m: f64) -> Self {
        Self {
            human_threshold_m,
            human: Count::NONE,
            threshold_m,
            first_ns: None,
            last_at_start_ns: None,
            trajectory_from_ns: None,
            before_start: Count::NONE,
            pending: Vec::new(),
            trajectory: Count::NONE,
        }
    }

    /// The thresholds, once known (the graph learns them from the first `clearance`, before
    /// it counts any).
    pub fn set_thresholds(&mut self, threshold_m: f64, human_threshold_m: f64) {
        self.threshold_m = threshold_m;
        self.human_threshold_m = human_threshold_m;
    }

    /// A tick's closest cable–limb distance (`None`: no person).
    pub fn measured_human(&mut self, closest_m: Option<f64>) {
        if let Some(closest) = closest_m {
            self.human.add(closest, self.human_threshold_m);
        }
    }

    fn seen(&mut self, stamp_ns: i64) {
        self.first_ns = Some(self.first_ns.map_or(stamp_ns, |f| f.min(stamp_ns)));
    }

    /// Tick `stamp_ns` was commanded, at the start pose or not.
    pub fn commanded(&mut self, stamp_ns: i64, at_start: bool) {
        self.seen(stamp_ns);
        if self.trajectory_from_ns.is_some() {
            return;
        }
        if !at_start {
            let from = self.last_at_start_ns.unwrap_or(stamp_ns).min(stamp_ns);
            self.trajectory_from_ns = Some(from);
            for (stamp, closest) in std::mem::take(&mut self.pending) {
                self.count(stamp, closest);
            }
            return;
        }
        let newest = self.last_at_start_ns.map_or(stamp_ns, |s| s.max(stamp_ns));
        self.last_at_start_ns = Some(newest);
        let threshold = self.threshold_m;
        let before_start = &mut self.before_start;
        self.pending.retain(|&(stamp, closest)| {
            let earlier = stamp < newest;
            if earlier {
                before_start.add(closest, threshold);
            }
            !earlier
        });
    }

    /// Tick `stamp_ns`'s closest pair was `closest_m` apart.
    pub fn measured(&mut self, stamp_ns: i64, closest_m: f64) {
        self.seen(stamp_ns);
        match (self.trajectory_from_ns, self.last_at_start_ns) {
            (Some(_), _) => self.count(stamp_ns, closest_m),
            (None, Some(newest)) if stamp_ns < newest => {
                self.before_start.add(closest_m, self.threshold_m);
            }
            (None, _) => self.pending.push((stamp_ns, closest_m)),
        }
    }

    /// A tick once the trajectory's first is known.
    fn count(&mut self, stamp_ns: i64, closest_m: f64) {
        if self.trajectory_from_ns.is_some_and(|from| stamp_ns < from) {
            self.before_start.add(closest_m, self.threshold_m);
        } else {
            self.trajectory.add(closest_m, self.threshold_m);
        }
    }

    /// The summary, with the carriages' `direction_reversals`.
    pub fn summary(&self, direction_reversals: Vec<usize>) -> ClearanceSummary {
        let mut later = Count::NONE;
        for &(_, closest) in &self.pending {
            later.add(closest, self.threshold_m);
        }
        let (trajectory, waited, waited_ns) = match (self.trajectory_from_ns, self.first_ns) {
            (Some(from), Some(first)) => (self.trajectory, self.before_start, from - first),
            // Never set off: every tick is the trajectory's.
            _ => (
                self.trajectory.and(self.before_start).and(later),
                Count::NONE,
                0,
            ),
        };
        ClearanceSummary {
            cable_cable_min_m: trajectory.min_m,
            ticks_below_threshold: trajectory.below,
            direction_reversals,
            prepositioning_s: crate::round_to_nano(waited_ns as f64 / 1e9),
            ticks_below_while_prepositioning: waited.below,
            cable_human_min_m: self.human.seen.then_some(self.human.min_m),
            cable_human_ticks_below: self.human.below,
            human_threshold_m: self.human.seen.then_some(self.human_threshold_m),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TICK: i64 = 100_000_000;

    #[test]
    fn the_wait_at_the_start_is_counted_apart_whatever_order_the_ticks_come_in() {
        // Ticks 0–4 at the start pose (tick 4 is the trajectory's first), 5 on moved; ticks 0–2
        // and 6 below the threshold.
        let closest = [0.10, 0.11, 0.12, 0.14, 0.15, 0.15, 0.12, 0.15];
        for measured_first in [false, true] {
            let mut tally = ClearanceTally::new(0.13, 0.35);
            let measure = |tally: &mut ClearanceTally| {
                for (k, d) in closest.iter().enumerate() {
                    tally.measured(k as i64 * TICK, *d);
                }
            };
            if measured_first {
                measure(&mut tally);
            }
            for k in 0..closest.len() as i64 {
                tally.commanded(k * TICK, k <= 4);
            }
            if !measured_first {
                measure(&mut tally);
            }
            let summary = tally.summary(vec![0]);
            assert_eq!(summary.ticks_below_while_prepositioning, 3);
            assert_eq!(summary.ticks_below_threshold, 1);
            assert_eq!(summary.prepositioning_s, 0.4);
            assert_eq!(summary.cable_cable_min_m, 0.12);
        }
    }

    #[test]
    fn a_run_that_sets_off_at_once_or_never_has_no_wait() {
        let mut at_once = ClearanceTally::new(0.13, 0.35);
        for k in 0..3 {
            at_once.commanded(k * TICK, k == 0);
            at_once.measured(k * TICK, 0.12);
        }
        let summary = at_once.summary(vec![]);
        assert_eq!(
            (summary.prepositioning_s, summary.ticks_below_threshold),
            (0.0, 3)
        );
        let mut standing = ClearanceTally::new(0.13, 0.35);
        for k in 0..3 {
            standing.commanded(k * TICK, true);
            standing.measured(k * TICK, 0.12);
        }
        let summary = standing.summary(vec![]);
        assert_eq!(
            (summary.prepositioning_s, summary.ticks_below_threshold),
            (0.0, 3)
        );
    }

    #[test]
    fn a_long_wait_keeps_only_the_newest_ticks_pending() {
        let mut tally = ClearanceTally::new(0.13, 0.35);
        for k in 0..10_000 {
            tally.commanded(k * TICK, true);
            tally.measured(k * TICK, 0.12);
            assert!(tally.pending.len() <= 1, "tick {k}");
        }
        tally.commanded(10_000 * TICK, false);
        tally.measured(10_000 * TICK, 0.14);
        let summary = tally.summary(vec![]);
        assert_eq!(summary.ticks_below_while_prepositioning, 9_999);
        assert_eq!(summary.ticks_below_threshold, 1);
        assert_eq!(summary.prepositioning_s, 999.9);
    }
}
