//! The commands the plant has received, no DDS.

use std::collections::VecDeque;
use std::time::Instant;

use cdpm_msgs::builtin_interfaces::Time;
use cdpm_msgs::cdpm::{RailCommand, WinchCommand};

/// Rail commands kept to find the one of a winch command's tick.
const RAIL_COMMANDS_KEPT: usize = 16;

/// The latest commands the plant has received.
#[derive(Debug, Default)]
pub(crate) struct Inputs {
    /// The newest winch command, and when it came.
    pub(crate) winch: Option<(WinchCommand, Instant)>,
    /// The latest rail commands, oldest first.
    rails: VecDeque<RailCommand>,
    /// Whether `estop` is true.
    pub(crate) estop: bool,
}

impl Inputs {
    /// For each command topic, whether its command of tick `stamp` is in.
    pub(crate) fn arrived(&self, stamp: Time) -> [(&'static str, bool); 2] {
        [
            (
                "winch_cmd",
                self.winch
                    .as_ref()
                    .is_some_and(|(w, _)| w.header.stamp == stamp),
            ),
            (
                "rail_cmd",
                self.rails.iter().any(|r| r.header.stamp == stamp),
            ),
        ]
    }

    pub(crate) fn ready_for(&self, stamp: Time) -> bool {
        self.arrived(stamp).iter().all(|(_, arrived)| *arrived)
    }

    pub(crate) fn add_rail(&mut self, command: RailCommand, cables: usize) -> Result<(), String> {
        if command.height.len() != cables {
            return Err(format!(
                "{} heights for {cables} cables",
                command.height.len()
            ));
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
        cables: usize,
        now: Time,
        arrived: Instant,
    ) -> Result<bool, String> {
        if command.length.len() != cables {
            return Err(format!(
                "{} lengths for {cables} cables",
                command.length.len()
            ));
        }
        if command.header.stamp > now {
            return Err(format!(
                "stamped {} s, after the current tick ({} s)",
                crate::stamp::seconds(command.header.stamp),
                crate::stamp::seconds(now)
            ));
        }
        if let Some((newest, _)) = &self.winch
            && command.header.stamp < newest.header.stamp
        {
            return Ok(false);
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
