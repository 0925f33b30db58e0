//! When the plant becomes stopped and moves again, for `plant_hold`: the trajectory pauses on
//! it and resumes from where the platform stands instead of cutting across to where it would
//! be. No DDS.

use cdpm_msgs::builtin_interfaces::Time;
use cdpm_msgs::cdpm::MotionHold;
use cdpm_msgs::std_msgs::Header;

use super::TickOutcome;

/// Which stop a tick's outcome is, as `plant_hold` tells them apart.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum StopKind {
    Estop,
    LostCommands,
    StateOutOfLimits,
    /// Still stopped: a command for elsewhere than where the platform stands was refused.
    AwayFromStand,
}

/// What `plant_hold` last said.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Announced {
    Nothing,
    Moving,
    Stopped(StopKind),
}

/// The `plant_hold` messages of a run.
#[derive(Debug)]
pub(crate) struct StopNotice {
    announced: Announced,
}

impl Default for StopNotice {
    fn default() -> Self {
        Self {
            announced: Announced::Nothing,
        }
    }
}

impl StopNotice {
    /// The `plant_hold` message for tick `tick`'s `outcome` on the first tick and whenever the
    /// plant becomes stopped, moves again or is stopped for another reason. A refused tick
    /// counts as moving, unless the plant is `still_stopped` (a stop goes on until a step is
    /// carried out). While stopped, the stamp is `standing_at`: the tick of the last command it
    /// carried out, where the platform stands (none carried out yet: the first tick's).
    pub(crate) fn notice(
        &mut self,
        tick: Time,
        standing_at: Time,
        outcome: &TickOutcome,
        still_stopped: bool,
    ) -> Option<MotionHold> {
        let stop = outcome.stop_kind();
        if stop.is_none() && still_stopped {
            return None;
        }
        let now = stop.map_or(Announced::Moving, Announced::Stopped);
        if self.announced == now {
            return None;
        }
        self.announced = now;
        Some(match stop {
            Some(_) => MotionHold {
                header: Header::new(standing_at, ""),
                hold: true,
                reason: outcome.to_string(),
            },
            None => MotionHold {
                header: Header::new(tick, ""),
                hold: false,
                reason: String::new(),
            },
        })
    }
}

impl TickOutcome {
    /// Which stop this is, if the plant is stopped.
    fn stop_kind(&self) -> Option<StopKind> {
        use cdpm_core::plant::Refusal;
        match self {
            Self::Stopped(super::StopCause::Estop(_)) => Some(StopKind::Estop),
            Self::Stopped(super::StopCause::LostCommands { .. }) => Some(StopKind::LostCommands),
            Self::Stopped(super::StopCause::StateOutOfLimits) => Some(StopKind::StateOutOfLimits),
            Self::Refused(Refusal::AwayFromStand { .. }) => Some(StopKind::AwayFromStand),
            Self::Moved | Self::NoCommand | Self::Refused(_) => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::StopCause;
    use cdpm_core::plant::Refusal;

    #[test]
    fn plant_hold_is_said_on_change_with_where_the_platform_stands() {
        let mut notice = StopNotice::default();
        let tick = |k: i64| Time::from_nanos(k * 100_000_000);
        let start = notice
            .notice(tick(0), tick(0), &TickOutcome::Moved, false)
            .unwrap();
        assert!(!start.hold, "the first tick says it moves");
        assert_eq!(
            notice.notice(tick(1), tick(0), &TickOutcome::Moved, false),
            None
        );
        // An infeasible command only refuses its tick: not a stop.
        assert_eq!(
            notice.notice(
                tick(2),
                tick(1),
                &TickOutcome::Refused(Refusal::Infeasible),
                false
            ),
            None
        );
        let lost = TickOutcome::Stopped(StopCause::LostCommands { age_s: 0.6 });
        let first = notice.notice(tick(9), tick(3), &lost, false).unwrap();
        assert!(first.hold);
        assert_eq!(
            first.header.stamp,
            tick(3),
            "stands where tick 3's command put it"
        );
        assert_eq!(
            first.reason,
            "stopped: the last winch command is 0.600 s old"
        );
        let older = TickOutcome::Stopped(StopCause::LostCommands { age_s: 0.7 });
        assert_eq!(notice.notice(tick(10), tick(3), &older, false), None);
        let estop = notice
            .notice(
                tick(11),
                tick(3),
                &TickOutcome::Stopped(StopCause::Estop(crate::plant::Latched::Pressed)),
                false,
            )
            .unwrap();
        assert_eq!(
            (estop.hold, estop.reason.as_str()),
            (true, "stopped: estop")
        );
        let away = TickOutcome::Refused(Refusal::AwayFromStand { away_m: 0.2 });
        assert!(
            notice.notice(tick(12), tick(3), &away, false).unwrap().hold,
            "still stopped"
        );
        let moving = notice
            .notice(tick(13), tick(13), &TickOutcome::Moved, false)
            .unwrap();
        assert!(!moving.hold);
        assert_eq!(moving.header.stamp, tick(13));
        assert_eq!(
            notice.notice(tick(14), tick(14), &TickOutcome::Moved, false),
            None
        );
        // A tick refused while the plant is still stopped does not end the stop.
        let mut stopped = StopNotice::default();
        let lost = TickOutcome::Stopped(StopCause::LostCommands { age_s: 0.6 });
        assert!(stopped.notice(tick(5), tick(3), &lost, true).is_some());
        let infeasible = TickOutcome::Refused(Refusal::Infeasible);
        assert_eq!(stopped.notice(tick(6), tick(3), &infeasible, true), None);
        let resumed = stopped.notice(tick(7), tick(7), &TickOutcome::Moved, false);
        assert!(!resumed.unwrap().hold);
    }
}
