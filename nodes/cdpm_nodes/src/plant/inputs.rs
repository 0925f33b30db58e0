//! The commands the plant has received, no DDS. Whatever sent them, a rail command must be
//! within the robot's carriage limits, a winch command within the winches' (finite, positive
//! lengths; finite rates within `winch_max_speed`), and a tick has one command per topic: a second,
//! different one for the same tick means another writer is on the topic, and that tick is
//! refused rather than either command trusted.

use std::collections::VecDeque;
use std::time::Instant;

use cdpm_core::Robot;
use cdpm_core::plant::Refusal;
use cdpm_msgs::builtin_interfaces::Time;
use cdpm_msgs::cdpm::{RailCommand, WinchCommand};

/// Rail commands kept to find the one of a winch command's tick.
const RAIL_COMMANDS_KEPT: usize = 16;

/// Refusals kept: all are of the current tick, one per kind at most.
const REFUSALS_KEPT: usize = Refusal::KINDS.len();

/// Whether `command`'s lengths are finite and positive and its rates finite and within
/// `winch_max_speed`, or the first that is not.
fn within_winch_limits(command: &WinchCommand, robot: &Robot) -> Result<(), String> {
    // The kinematics' rates are differences over a tick: the last bits may pass the limit.
    let max_speed = robot.actuators.winch_max_speed * (1.0 + 1e-9);
    if let Some((i, length)) =
        (command.length.iter().enumerate()).find(|(_, l)| !(l.is_finite() && **l > 0.0))
    {
        return Err(format!(
            "length[{i}] = {length} m is not a finite, positive length"
        ));
    }
    if let Some((i, rate)) =
        (command.velocity.iter().enumerate()).find(|(_, v)| !v.is_finite() || v.abs() > max_speed)
    {
        return Err(format!(
            "velocity[{i}] = {rate} m/s is beyond winch_max_speed ({} m/s)",
            robot.actuators.winch_max_speed
        ));
    }
    Ok(())
}

/// The latest commands the plant has received.
#[derive(Debug, Default)]
pub(crate) struct Inputs {
    /// The newest winch command, and when it came.
    pub(crate) winch: Option<(WinchCommand, Instant)>,
    /// The latest rail commands, oldest first.
    rails: VecDeque<RailCommand>,
    /// The latest ticks whose commands are refused whatever else comes, and why.
    refused: VecDeque<(Time, Refusal)>,
}

impl Inputs {
    /// For each command topic, whether its command of tick `stamp` is in.
    pub(crate) fn arrived(&self, stamp: Time) -> [(&'static str, bool); 2] {
        [
            (
                "winch_cmd",
                self.winch
                    .as_ref()
                    .is_some_and(|(w, _)| w.header.stamp == stamp)
                    || self.refusal(stamp).is_some(),
            ),
            (
                "rail_cmd",
                self.rails.iter().any(|r| r.header.stamp == stamp) || self.refusal(stamp).is_some(),
            ),
        ]
    }

    /// Why the commands of tick `stamp` are refused, if they are.
    pub(crate) fn refusal(&self, stamp: Time) -> Option<Refusal> {
        self.refused
            .iter()
            .find(|(tick, _)| *tick == stamp)
            .map(|(_, refusal)| *refusal)
    }

    /// Refuses tick `stamp` if it is the current tick, `now`: an older one has been run, and
    /// a flood of refusals for old ticks must not push out the current tick's.
    fn refuse(&mut self, stamp: Time, now: Time, refusal: Refusal) {
        if stamp == now && self.refusal(stamp).is_none() {
            self.refused.retain(|(tick, _)| *tick == now);
            if self.refused.len() == REFUSALS_KEPT {
                self.refused.pop_front();
            }
            self.refused.push_back((stamp, refusal));
        }
    }

    pub(crate) fn ready_for(&self, stamp: Time) -> bool {
        self.arrived(stamp).iter().all(|(_, arrived)| *arrived)
    }

    /// Keeps a rail command for its tick; one outside `robot`'s carriage limits, or a second,
    /// different one for a tick, refuses that tick, and the error says why. One stamped after
    /// the current tick `now` (no tick's yet) is dropped: it would take a later tick's place.
    pub(crate) fn add_rail(
        &mut self,
        command: RailCommand,
        robot: &Robot,
        now: Time,
    ) -> Result<(), String> {
        let stamp = command.header.stamp;
        if stamp > now {
            return Err(format!(
                "stamped {} s, after the current tick ({} s)",
                crate::stamp::seconds(stamp),
                crate::stamp::seconds(now)
            ));
        }
        if let Err(e) = robot.check_heights(&command.height) {
            self.refuse(stamp, now, Refusal::RailSetpoints);
            return Err(format!(
                "{e}: tick {} s refused",
                crate::stamp::seconds(stamp)
            ));
        }
        if let Some(taken) = self.rails.iter().find(|r| r.header.stamp == stamp) {
            if taken.height == command.height {
                return Ok(()); // the same command again (a replay)
            }
            self.refuse(stamp, now, Refusal::Contested { topic: "rail_cmd" });
            return Err(
                "a second, different rail_cmd for the same tick: the tick is refused".into(),
            );
        }
        // One older than the newest winch command is for a tick no command will use: kept, a
        // flood of them would push out the current tick's.
        if self
            .winch
            .as_ref()
            .is_some_and(|(w, _)| stamp < w.header.stamp)
        {
            return Ok(());
        }
        if self.rails.len() == RAIL_COMMANDS_KEPT {
            self.rails.pop_front();
        }
        self.rails.push_back(command);
        Ok(())
    }

    /// Keeps `command`, which came at `arrived`, if it is the newest and says whether it did:
    /// one older than the last (a restarted node replaying its history, a reordered sample) is
    /// left out, and one stamped after the current tick `now` (no tick's, so nothing could ever
    /// replace it) is refused.
    pub(crate) fn add_winch(
        &mut self,
        command: WinchCommand,
        robot: &Robot,
        now: Time,
        arrived: Instant,
    ) -> Result<bool, String> {
        let cables = robot.cable_count();
        if command.length.len() != cables || command.velocity.len() != cables {
            return Err(format!(
                "{} lengths and {} rates for {cables} cables",
                command.length.len(),
                command.velocity.len()
            ));
        }
        if command.header.stamp > now {
            return Err(format!(
                "stamped {} s, after the current tick ({} s)",
                crate::stamp::seconds(command.header.stamp),
                crate::stamp::seconds(now)
            ));
        }
        if let Err(e) = within_winch_limits(&command, robot) {
            self.refuse(command.header.stamp, now, Refusal::WinchCommand);
            return Err(format!(
                "{e}: tick {} s refused",
                crate::stamp::seconds(command.header.stamp)
            ));
        }
        if let Some((newest, _)) = &self.winch {
            if command.header.stamp < newest.header.stamp {
                return Ok(false);
            }
            if command.header.stamp == newest.header.stamp {
                if command.length == newest.length && command.velocity == newest.velocity {
                    return Ok(false); // the same command again (a replay)
                }
                let stamp = command.header.stamp;
                self.refuse(stamp, now, Refusal::Contested { topic: "winch_cmd" });
                return Err(
                    "a second, different winch_cmd for the same tick: the tick is refused, \
                     not the first command replaced"
                        .into(),
                );
            }
        }
        self.winch = Some((command, arrived));
        Ok(true)
    }

    /// The stamp of the newest winch command.
    pub(crate) fn newest_winch_stamp(&self) -> Time {
        self.winch
            .as_ref()
            .map_or(Time::default(), |(w, _)| w.header.stamp)
    }

    /// The rail command of the winch command's tick: the lengths were computed for where it
    /// takes the carriages.
    pub(crate) fn rail_for(&self, winch: &WinchCommand) -> Option<&RailCommand> {
        self.rails
            .iter()
            .rev()
            .find(|r| r.header.stamp == winch.header.stamp)
    }
}
