//! Which map to make next: the newest carriages, coarse first, fine once they stand. Carriage
//! positions that come while a map is being made replace each other (coalesced); a map is
//! never made of positions already mapped at that resolution. A fine map that a move makes
//! moot is given up, so the move's coarse map waits for no more than a column of it.

use cdpm_msgs::builtin_interfaces::Time;

/// How fine a map is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Resolution {
    /// The quick map after a move.
    Coarse,
    /// The map once the carriages stand.
    Fine,
}

/// A map to make: of the carriages at `heights`, as `joint_states` stamped `stamp` had them.
#[derive(Clone, Debug, PartialEq)]
pub struct Job {
    /// The `joint_states` stamp the heights are from; the map's stamp.
    pub stamp: Time,
    /// Carriage heights, m, in cable order.
    pub heights: Vec<f64>,
    /// How fine.
    pub resolution: Resolution,
}

/// The schedule's state.
#[derive(Debug)]
pub struct Schedule {
    move_threshold_m: f64,
    /// Whether a coarse map is worth making (its step differs from the fine one's).
    coarse_first: bool,
    /// The newest carriages heard, not yet handed out as a job.
    newest: Option<(Time, Vec<f64>)>,
    /// The carriages of the last job handed out, and its resolution.
    last: Option<(Vec<f64>, Resolution)>,
    busy: bool,
    coalesced: u64,
}

impl Schedule {
    /// Carriages closer than `move_threshold_m` to the last mapped ones have not moved; with
    /// `coarse_first`, a move is mapped coarsely first.
    pub fn new(move_threshold_m: f64, coarse_first: bool) -> Self {
        Self {
            move_threshold_m,
            coarse_first,
            newest: None,
            last: None,
            busy: false,
            coalesced: 0,
        }
    }

    /// Carriages measured at `stamp`: the job to start now, if the map maker is idle and
    /// there is something new to map.
    pub fn carriages(&mut self, stamp: Time, heights: Vec<f64>) -> Option<Job> {
        if self.newest.is_some() && self.busy {
            self.coalesced += 1;
        }
        self.newest = Some((stamp, heights));
        if self.busy { None } else { self.next() }
    }

    /// The running job is done: the next one, if any.
    pub fn finished(&mut self) -> Option<Job> {
        self.busy = false;
        self.next()
    }

    /// Whether the running job is a fine map of carriages that have moved since: better given
    /// up for the coarse map of where they are now.
    pub fn running_is_moot(&self) -> bool {
        match (&self.last, &self.newest) {
            (Some((mapped, Resolution::Fine)), Some((_, newest))) => {
                self.busy && self.coarse_first && self.moved(mapped, newest)
            }
            _ => false,
        }
    }

    /// The running job was given up: the next one, if any. Its carriages were not mapped
    /// finely, so should they stand there again they are.
    pub fn given_up(&mut self) -> Option<Job> {
        if let Some((_, resolution)) = &mut self.last {
            *resolution = Resolution::Coarse;
        }
        self.finished()
    }

    /// Carriage positions replaced by newer ones before they were mapped.
    pub fn coalesced(&self) -> u64 {
        self.coalesced
    }

    /// Whether any carriage is farther than the threshold `from` where it was.
    fn moved(&self, from: &[f64], to: &[f64]) -> bool {
        from.iter()
            .zip(to)
            .any(|(a, b)| (a - b).abs() > self.move_threshold_m)
    }

    fn next(&mut self) -> Option<Job> {
        let (stamp, heights) = self.newest.take()?;
        let moved = self
            .last
            .as_ref()
            .is_none_or(|(mapped, _)| self.moved(mapped, &heights));
        let resolution = match (&self.last, moved) {
            (_, true) if self.coarse_first => Resolution::Coarse,
            (_, true) => Resolution::Fine,
            (Some((_, Resolution::Coarse)), false) => Resolution::Fine,
            (_, false) => return None, // mapped finely already: nothing new
        };
        self.last = Some((heights.clone(), resolution));
        self.busy = true;
        Some(Job {
            stamp,
            heights,
            resolution,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(sec: i32) -> Time {
        Time { sec, nanosec: 0 }
    }

    #[test]
    fn a_move_is_mapped_coarse_then_fine_and_a_standing_carriage_not_again() {
        let mut s = Schedule::new(1e-3, true);
        let first = s.carriages(at(0), vec![1.0, 2.0]).unwrap();
        assert_eq!(first.resolution, Resolution::Coarse);
        assert_eq!(first.stamp, at(0));
        // The carriages stand: nothing to start while busy; the fine map of them once done.
        assert_eq!(s.carriages(at(1), vec![1.0, 2.0]), None);
        let fine = s.finished().unwrap();
        assert_eq!((fine.resolution, fine.stamp), (Resolution::Fine, at(1)));
        // Still standing (within the threshold): no more maps.
        assert_eq!(s.carriages(at(2), vec![1.0005, 2.0]), None);
        assert_eq!(s.finished(), None);
        assert_eq!(s.carriages(at(3), vec![1.0, 2.0]), None);
        // A move: coarse again.
        let moved = s.carriages(at(4), vec![1.5, 2.0]).unwrap();
        assert_eq!((moved.resolution, moved.stamp), (Resolution::Coarse, at(4)));
    }

    #[test]
    fn moves_during_a_map_are_coalesced_into_the_newest() {
        let mut s = Schedule::new(1e-3, true);
        s.carriages(at(0), vec![1.0]).unwrap();
        for (k, z) in [1.1, 1.2, 1.3].iter().enumerate() {
            assert_eq!(s.carriages(at(k as i32 + 1), vec![*z]), None);
        }
        assert_eq!(s.coalesced(), 2);
        // The newest is mapped coarsely: the fine map of the first stand is skipped.
        let next = s.finished().unwrap();
        assert_eq!(
            (next.resolution, next.heights, next.stamp),
            (Resolution::Coarse, vec![1.3], at(3))
        );
        assert_eq!(s.finished(), None, "nothing newer came: idle until it does");
        let fine = s.carriages(at(4), vec![1.3]).unwrap();
        assert_eq!((fine.resolution, fine.stamp), (Resolution::Fine, at(4)));
    }

    #[test]
    fn a_move_during_a_fine_map_makes_it_moot_and_the_move_is_mapped_coarsely_next() {
        let mut s = Schedule::new(1e-3, true);
        s.carriages(at(0), vec![1.0]).unwrap();
        let fine = s.finished();
        assert_eq!(fine, None, "nothing newer");
        let fine = s.carriages(at(1), vec![1.0]).unwrap();
        assert_eq!(fine.resolution, Resolution::Fine);
        // Standing still, or a coarse map running: nothing is moot.
        assert_eq!(s.carriages(at(2), vec![1.0005]), None);
        assert!(!s.running_is_moot());
        assert_eq!(s.carriages(at(3), vec![1.2]), None);
        assert!(s.running_is_moot());
        let coarse = s.given_up().unwrap();
        assert_eq!(
            (coarse.resolution, coarse.heights, coarse.stamp),
            (Resolution::Coarse, vec![1.2], at(3))
        );
        assert_eq!(s.carriages(at(4), vec![1.2]), None);
        assert!(!s.running_is_moot(), "a coarse map is never given up");
        let fine = s.finished().unwrap();
        assert_eq!(
            (fine.resolution, fine.heights),
            (Resolution::Fine, vec![1.2])
        );
        // Moot, and then back where it was before it is given up: its carriages were never
        // mapped finely, so they are now.
        assert_eq!(s.carriages(at(5), vec![1.4]), None);
        assert!(s.running_is_moot());
        assert_eq!(s.carriages(at(6), vec![1.2]), None);
        let again = s.given_up().unwrap();
        assert_eq!(
            (again.resolution, again.heights, again.stamp),
            (Resolution::Fine, vec![1.2], at(6))
        );
    }

    #[test]
    fn without_a_coarse_step_every_move_is_mapped_finely() {
        let mut s = Schedule::new(1e-3, false);
        assert_eq!(
            s.carriages(at(0), vec![1.0]).unwrap().resolution,
            Resolution::Fine
        );
        assert_eq!(s.finished(), None);
        assert_eq!(s.carriages(at(1), vec![1.0]), None);
        assert_eq!(
            s.carriages(at(2), vec![2.0]).unwrap().resolution,
            Resolution::Fine
        );
    }
}
