//! What the trajectory does about the plant's stops (`plant_hold`), no DDS: from the tick after
//! the one the platform stands at, it commands that tick's pose, the one command that moves a
//! stopped plant again, and a played file goes back to there. A node started while the plant is
//! stopped (restarted) first replays the ticks up to it from the transient-local history, as its
//! predecessor commanded them, and so finds the same pose.

use cdpm_core::Pose;
use cdpm_core::player::{Player, TickHistory};
use cdpm_msgs::builtin_interfaces::Time;
use cdpm_msgs::cdpm::MotionHold;

use crate::stamp::RunClock;

/// The pose of the tick a stopped plant stands at, as far as the commanded poses tell.
#[derive(Debug, Clone, Copy, PartialEq)]
enum StandPose {
    /// Not looked up yet: no tick after the stop has been commanded.
    Unknown,
    /// The pose commanded at that tick.
    Known(Pose),
    /// That tick is older than the poses kept.
    Forgotten,
}

/// The plant's latest stop notice and the poses commanded, to find where it stands.
#[derive(Debug)]
pub(crate) struct PlantStop {
    /// The tick a stopped plant stands at, and why it stopped.
    stopped_at: Option<(Time, String)>,
    stand: StandPose,
    /// The poses commanded.
    commanded: TickHistory<Pose>,
}

impl Default for PlantStop {
    fn default() -> Self {
        Self {
            stopped_at: None,
            stand: StandPose::Unknown,
            commanded: TickHistory::default(),
        }
    }
}

impl PlantStop {
    /// A `plant_hold` message.
    pub(crate) fn heard(&mut self, message: &MotionHold) {
        self.stopped_at = message
            .hold
            .then(|| (message.header.stamp, message.reason.clone()));
        self.stand = StandPose::Unknown;
    }

    /// Whether the plant is stopped for tick `stamp`; on the first such tick, `player` (a file
    /// being played) goes back to where the platform stands, and what is done is said (in the
    /// run's time of `clock`).
    pub(crate) fn pauses(
        &mut self,
        stamp: Time,
        player: Option<&mut Player>,
        clock: &RunClock,
        warnings: &mut Vec<String>,
    ) -> bool {
        let Some((at, reason)) = &self.stopped_at else {
            return false;
        };
        if stamp <= *at {
            return false; // a tick from before the stop, replayed
        }
        if self.stand == StandPose::Unknown {
            let stand = self.commanded.back_to(at.to_nanos()).copied();
            if let Some(player) = player {
                player.rewind_to(at.to_nanos());
            }
            let tick_s = clock.since_start(*at);
            warnings.push(match stand {
                Some(_) => format!("plant {reason}: pausing at the pose of tick {tick_s} s, where the platform stands"),
                None => format!("plant {reason}: pausing; tick {tick_s} s, where the platform stands, is older than the poses kept"),
            });
            self.stand = stand.map_or(StandPose::Forgotten, StandPose::Known);
        }
        true
    }

    /// The pose to command at tick `stamp` for `pose` from the source: where the platform
    /// stands while the plant is stopped.
    pub(crate) fn command(&mut self, stamp: Time, pose: Pose) -> Pose {
        let pose = match (&self.stopped_at, self.stand) {
            (Some((at, _)), StandPose::Known(stand)) if stamp > *at => stand,
            _ => pose,
        };
        self.commanded.push(stamp.to_nanos(), pose);
        pose
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_files::repo;
    use cdpm_core::trajectory::Trajectory;
    use cdpm_msgs::std_msgs::Header;

    fn circular() -> Trajectory {
        Trajectory::load(repo("params/trajectories/circular.csv")).unwrap()
    }

    fn plant_hold(tick: i64, hold: bool) -> MotionHold {
        MotionHold {
            header: Header::new(Time::from_nanos(tick * 100_000_000), ""),
            hold,
            reason: if hold {
                "stopped: estop".into()
            } else {
                String::new()
            },
        }
    }

    /// Ticks `ticks` of `player` through `stop`, as the node does: the poses commanded.
    fn play(stop: &mut PlantStop, player: &mut Player, ticks: std::ops::Range<i64>) -> Vec<Pose> {
        let mut warnings = Vec::new();
        ticks
            .map(|k| {
                let stamp = Time::from_nanos(k * 100_000_000);
                let paused = stop.pauses(
                    stamp,
                    Some(&mut *player),
                    &RunClock::default(),
                    &mut warnings,
                );
                stop.command(stamp, player.tick(stamp.to_nanos(), paused))
            })
            .collect()
    }

    #[test]
    fn while_the_plant_is_stopped_the_pose_it_stands_at_is_commanded_then_the_file_goes_on() {
        let trajectory = circular();
        let mut player = Player::new(&trajectory, 2.0);
        let mut stop = PlantStop::default();
        let before = play(&mut stop, &mut player, 0..12);
        // The plant stands where tick 6 put it; the trajectory hears it at tick 12.
        stop.heard(&plant_hold(6, true));
        let held = play(&mut stop, &mut player, 12..16);
        assert!(held.iter().all(|pose| *pose == before[6]), "{held:?}");
        stop.heard(&plant_hold(16, false));
        let resumed = play(&mut stop, &mut player, 16..18);
        // From tick 6's point of the file, speeding up from a stop.
        assert!((player.file_time_s() - 0.6) > 0.0 && player.file_time_s() < 0.7);
        assert_ne!(resumed[1], before[6]);
    }

    #[test]
    fn a_node_started_while_the_plant_is_stopped_replays_the_ticks_up_to_it_and_stands_there() {
        let trajectory = circular();
        let mut original = Player::new(&trajectory, 2.0);
        let commanded = play(&mut PlantStop::default(), &mut original, 0..8);
        // Restarted: the latched plant_hold comes first, then joint_states' history.
        let mut player = Player::new(&trajectory, 2.0);
        let mut stop = PlantStop::default();
        stop.heard(&plant_hold(6, true));
        let replayed = play(&mut stop, &mut player, 0..7);
        assert_eq!(
            replayed,
            commanded[..7],
            "the ticks up to the stop, as before"
        );
        let held = play(&mut stop, &mut player, 7..10);
        assert!(held.iter().all(|pose| *pose == commanded[6]));
    }
}
