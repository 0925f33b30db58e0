//! Which skeleton sample a tick uses, no DDS. In realtime: the newest stamped at or before the
//! tick, if it is younger than `skeleton_timeout_s` at the tick and the tracker was heard within
//! that time (so a sample stamped ahead of the clock neither shadows the ones after it nor keeps
//! a silent tracker looking alive). In lockstep: the newest stamped at or before the tick, and
//! only once a sample stamped at or after it has come (the tracker is past the tick), so that a
//! run gives the same people whatever the timing. Anything else leaves the people unknown, and
//! the platform holds. A person who was in a sample less than `skeleton_timeout_s` before the
//! tick and is missing from the one it uses is not taken as gone yet (a tracker that loses an
//! occluded person just stops sending them): the people are unknown until then.

use std::collections::VecDeque;

use cdpm_core::human::Person;

/// Samples kept: enough for a tracker at 30 Hz and ticks at 10 Hz a second apart.
const KEPT: usize = 64;

/// How far ahead of its arrival a realtime skeleton may be stamped, ns. A tracker stamps with
/// the image's time, before the sample is sent: a stamp ahead of the arrival is a clock ahead
/// of this host's, and the data are that much older than their stamp says.
const STAMPED_AHEAD_LIMIT_NS: i64 = 100_000_000;

/// Why a realtime sample stamped `stamp_ns` that came at `arrival_ns` (both on this host's
/// system clock) cannot be trusted, if it cannot: its tracker's clock is ahead of this host's.
pub fn stamped_ahead(stamp_ns: i64, arrival_ns: i64) -> Option<String> {
    let ahead = stamp_ns - arrival_ns;
    (ahead > STAMPED_AHEAD_LIMIT_NS).then(|| {
        format!(
            "skeleton stamped {:.3} s after it came (more than {} s): is the tracker's clock \
             synchronised with this host's?",
            ahead as f64 / 1e9,
            STAMPED_AHEAD_LIMIT_NS as f64 / 1e9
        )
    })
}

/// The people a tick is measured against.
#[derive(Debug, Clone, PartialEq)]
pub enum PeopleAt<'a> {
    /// These, from a fresh sample.
    Known(&'a [Person]),
    /// Not known, and why: the platform holds.
    Unknown(String),
    /// Lockstep: no sample at or after the tick yet; wait for one.
    NotYet,
}

/// The skeleton samples heard, oldest first.
#[derive(Debug)]
pub struct PeopleBuffer {
    samples: VecDeque<(i64, Result<Vec<Person>, String>)>,
    timeout_ns: i64,
    /// When the newest sample taken came, on the clock the ticks are stamped with.
    last_heard_ns: Option<i64>,
}

impl PeopleBuffer {
    /// No sample yet; one older than `timeout_s` at a tick is stale.
    pub fn new(timeout_s: f64) -> Self {
        Self {
            samples: VecDeque::with_capacity(KEPT),
            timeout_ns: cdpm_core::nanos(timeout_s),
            last_heard_ns: None,
        }
    }

    /// A live change of `skeleton_timeout_s`.
    pub fn set_timeout(&mut self, timeout_s: f64) {
        self.timeout_ns = cdpm_core::nanos(timeout_s);
    }

    /// A sample stamped `stamp_ns` that came at `arrival_ns`: its people, or why they are not
    /// known; whether it was taken. One stamped as one already held (the same sample through a
    /// second subscription) is ignored; one older than the oldest held is of no use and dropped.
    pub fn push(
        &mut self,
        stamp_ns: i64,
        arrival_ns: i64,
        people: Result<Vec<Person>, String>,
    ) -> bool {
        let at = self.samples.partition_point(|(s, _)| *s < stamp_ns);
        if self.samples.get(at).is_some_and(|(s, _)| *s == stamp_ns)
            || (at == 0 && self.samples.len() == KEPT)
        {
            return false;
        }
        self.last_heard_ns = self.last_heard_ns.max(Some(arrival_ns));
        if self.samples.len() == KEPT {
            self.samples.pop_front();
            self.samples.insert(at - 1, (stamp_ns, people));
        } else {
            self.samples.insert(at, (stamp_ns, people));
        }
        true
    }

    /// The people at tick `tick_ns`, `lockstep` or in realtime.
    pub fn at(&self, tick_ns: i64, lockstep: bool) -> PeopleAt<'_> {
        let Some((newest, _)) = self.samples.back() else {
            return if lockstep {
                PeopleAt::NotYet
            } else {
                PeopleAt::Unknown("no skeleton received yet".into())
            };
        };
        if lockstep && *newest < tick_ns {
            return PeopleAt::NotYet;
        }
        // Sim time stands still while a lockstep tick waits: only realtime can hear silence.
        let silent_ns = self.last_heard_ns.map_or(0, |heard| tick_ns - heard);
        if !lockstep && silent_ns > self.timeout_ns {
            return PeopleAt::Unknown(format!(
                "no skeleton heard for {:.3} s (skeleton_timeout_s {} s)",
                silent_ns as f64 / 1e9,
                self.timeout_ns as f64 / 1e9
            ));
        }
        let at = self.samples.partition_point(|(s, _)| *s <= tick_ns);
        let Some((stamp, people)) = at.checked_sub(1).map(|k| &self.samples[k]) else {
            return PeopleAt::Unknown("no skeleton stamped at or before the tick".into());
        };
        let age = tick_ns - stamp;
        if age > self.timeout_ns {
            return PeopleAt::Unknown(format!(
                "the newest skeleton is {:.3} s old (skeleton_timeout_s {} s)",
                age as f64 / 1e9,
                self.timeout_ns as f64 / 1e9
            ));
        }
        match people {
            Ok(people) => match self.vanished(tick_ns, *stamp, people) {
                Some(gone) => PeopleAt::Unknown(format!(
                    "person {gone:?} left the view less than skeleton_timeout_s ({} s) ago",
                    self.timeout_ns as f64 / 1e9
                )),
                None => PeopleAt::Known(people),
            },
            Err(why) => PeopleAt::Unknown(why.clone()),
        }
    }

    /// A person in a sample between `skeleton_timeout_s` before `tick_ns` and `stamp_ns` (the
    /// chosen sample's) who is not among `people`.
    fn vanished(&self, tick_ns: i64, stamp_ns: i64, people: &[Person]) -> Option<&str> {
        let since = tick_ns.saturating_sub(self.timeout_ns);
        self.samples
            .iter()
            .filter(|(s, _)| (since..stamp_ns).contains(s))
            .filter_map(|(_, seen)| seen.as_ref().ok())
            .flatten()
            .map(|p| p.id.as_str())
            .find(|id| !people.iter().any(|p| p.id == *id))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: i64 = 1_000_000;

    /// One person, "1", whose only limb is named `mark`: which sample a tick took.
    fn person(mark: &str) -> Vec<Person> {
        let point = nalgebra::Point3::origin();
        vec![Person {
            id: "1".into(),
            limbs: vec![cdpm_core::human::Limb {
                name: mark.into(),
                capsule: cdpm_core::distance::Capsule {
                    axis: cdpm_core::distance::Segment {
                        start: point,
                        end: point,
                    },
                    radius: 0.1,
                },
            }],
        }]
    }

    fn id(at: PeopleAt<'_>) -> String {
        match at {
            PeopleAt::Known(people) => people[0].limbs[0].name.clone(),
            other => format!("{other:?}"),
        }
    }

    #[test]
    fn lockstep_waits_for_the_tracker_to_pass_the_tick_and_takes_the_newest_before() {
        let mut buffer = PeopleBuffer::new(0.5);
        assert_eq!(buffer.at(100 * MS, true), PeopleAt::NotYet);
        buffer.push(100 * MS, 100 * MS, Ok(person("a")));
        assert_eq!(id(buffer.at(100 * MS, true)), "a");
        assert_eq!(buffer.at(200 * MS, true), PeopleAt::NotYet);
        // Samples may come out of order, and twice.
        buffer.push(233 * MS, 233 * MS, Ok(person("c")));
        buffer.push(166 * MS, 166 * MS, Ok(person("b")));
        buffer.push(166 * MS, 166 * MS, Ok(person("duplicate")));
        assert_eq!(id(buffer.at(200 * MS, true)), "b");
        assert_eq!(id(buffer.at(233 * MS, true)), "c");
    }

    #[test]
    fn realtime_takes_the_newest_at_the_tick_while_fresh_and_says_when_it_is_stale() {
        let mut buffer = PeopleBuffer::new(0.5);
        assert_eq!(
            buffer.at(0, false),
            PeopleAt::Unknown("no skeleton received yet".into())
        );
        buffer.push(1000 * MS, 1000 * MS, Ok(person("a")));
        buffer.push(1100 * MS, 1100 * MS, Ok(person("b")));
        // b is of a later moment than the tick.
        assert_eq!(id(buffer.at(1050 * MS, false)), "a");
        assert_eq!(id(buffer.at(1600 * MS, false)), "b");
        assert_eq!(
            buffer.at(1601 * MS, false),
            PeopleAt::Unknown("no skeleton heard for 0.501 s (skeleton_timeout_s 0.5 s)".into())
        );
        // Heard just now, but of a moment too long ago.
        buffer.push(1101 * MS, 1601 * MS, Ok(person("late")));
        assert_eq!(
            buffer.at(1602 * MS, false),
            PeopleAt::Unknown(
                "the newest skeleton is 0.501 s old (skeleton_timeout_s 0.5 s)".into()
            )
        );
        buffer.push(
            1700 * MS,
            1700 * MS,
            Err("person \"b\" (native): tracking lost".into()),
        );
        assert_eq!(
            buffer.at(1700 * MS, false),
            PeopleAt::Unknown("person \"b\" (native): tracking lost".into())
        );
    }

    #[test]
    fn a_sample_stamped_ahead_neither_shadows_later_ones_nor_keeps_a_silent_tracker_alive() {
        let mut buffer = PeopleBuffer::new(0.5);
        // 0.9 s ahead of the clock: within what the stamp gate lets through.
        buffer.push(1900 * MS, 1000 * MS, Ok(person("ahead")));
        buffer.push(1050 * MS, 1050 * MS, Ok(person("a")));
        buffer.push(1100 * MS, 1100 * MS, Ok(person("b")));
        assert_eq!(id(buffer.at(1100 * MS, false)), "b");
        assert_eq!(id(buffer.at(1600 * MS, false)), "b");
        // Then nothing comes: the tracker is silent, whatever it stamped ahead.
        for tick in [1601, 1900, 2000] {
            assert_eq!(
                buffer.at(tick * MS, false),
                PeopleAt::Unknown(format!(
                    "no skeleton heard for {:.3} s (skeleton_timeout_s 0.5 s)",
                    (tick - 1100) as f64 / 1e3
                )),
                "tick at {tick} ms"
            );
        }
    }

    #[test]
    fn a_sample_stamped_after_it_came_is_from_a_clock_ahead_of_ours() {
        assert_eq!(stamped_ahead(1000 * MS, 1000 * MS), None);
        assert_eq!(stamped_ahead(900 * MS, 1000 * MS), None, "in flight 0.1 s");
        assert_eq!(
            stamped_ahead(1100 * MS, 1000 * MS),
            None,
            "within the limit"
        );
        assert_eq!(
            stamped_ahead(1900 * MS, 1000 * MS).unwrap(),
            "skeleton stamped 0.900 s after it came (more than 0.1 s): is the tracker's clock \
             synchronised with this host's?"
        );
    }

    #[test]
    fn memory_is_bounded_and_old_samples_go_first() {
        let mut buffer = PeopleBuffer::new(0.5);
        for k in 0..1000 {
            buffer.push(k * MS, k * MS, Ok(person(&k.to_string())));
        }
        assert_eq!(buffer.samples.len(), KEPT);
        buffer.push(0, 0, Ok(person("too old")));
        assert_eq!(buffer.samples.front().unwrap().0, (1000 - KEPT as i64) * MS);
        assert_eq!(id(buffer.at(999 * MS, true)), "999");
    }

    #[test]
    fn a_person_missing_from_the_newest_sample_is_not_taken_as_gone_for_the_timeout() {
        for lockstep in [false, true] {
            let mut buffer = PeopleBuffer::new(0.5);
            buffer.push(1000 * MS, 1000 * MS, Ok(person("seen")));
            buffer.push(1100 * MS, 1100 * MS, Ok(Vec::new()));
            let gone = "person \"1\" left the view less than skeleton_timeout_s (0.5 s) ago";
            assert_eq!(
                buffer.at(1100 * MS, lockstep),
                PeopleAt::Unknown(gone.into()),
                "lockstep {lockstep}"
            );
            buffer.push(1500 * MS, 1500 * MS, Ok(Vec::new()));
            assert_eq!(
                buffer.at(1500 * MS, lockstep),
                PeopleAt::Unknown(gone.into())
            );
            // Half a second after it was last seen, nobody is there.
            buffer.push(1501 * MS, 1501 * MS, Ok(Vec::new()));
            assert_eq!(buffer.at(1501 * MS, lockstep), PeopleAt::Known(&[]));
        }
    }
}
