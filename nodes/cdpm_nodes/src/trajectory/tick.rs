//! The trajectory node's step, no DDS: the ticks it hears (`joint_states`), the pause requests
//! (`motion_hold`), the plant's stops (`plant_hold`) and an operator's targets in; the
//! `pose_cmd` of every tick that may be commanded out, with the node's status. The wall clock
//! is passed in.

use std::collections::{BTreeMap, VecDeque};
use std::time::Instant;

use cdpm_core::player::Player;
use cdpm_msgs::builtin_interfaces::Time;
use cdpm_msgs::cdpm::MotionHold;
use cdpm_msgs::diagnostic_msgs::KeyValue;
use cdpm_msgs::geometry_msgs::PoseStamped;
use cdpm_msgs::std_msgs::Header;
use cdpm_ros::diagnostics::{Level, Status};

use super::TrajectoryConfig;
use super::operator::{OperatorCommand, OperatorTarget};
use super::pause::{PauseRequest, PauseWait};
use super::plant_stop::PlantStop;

/// Where commanded poses come from.
#[derive(Debug)]
pub enum Source {
    /// A trajectory file, played.
    File(Player),
    /// An operator's `target_pose`.
    Operator(OperatorTarget),
}

impl Source {
    /// The source `config` names: its trajectory file, or the operator.
    pub fn of(config: &TrajectoryConfig) -> Result<Self, String> {
        if config.trajectory_file.is_empty() {
            return Ok(Self::Operator(OperatorTarget::new(
                config.initial_pose,
                config.target_timeout_s,
            )));
        }
        let trajectory = cdpm_core::trajectory::Trajectory::load(&config.trajectory_file)
            .map_err(|e| e.to_string())?;
        Ok(Self::File(Player::new(
            &trajectory,
            config.max_speed_change_per_s,
        )))
    }
}

/// A tick commanded.
#[derive(Debug, Clone, PartialEq)]
pub struct Commanded {
    /// Its `pose_cmd`.
    pub pose: PoseStamped,
    /// The node's status after it.
    pub status: Status,
}

/// The trajectory node's state.
#[derive(Debug)]
pub struct TrajectoryTick {
    source: Source,
    frame_id: String,
    wait_for_motion_hold: bool,
    motion_hold_timeout_ns: i64,
    /// Ticks to command, with when they came.
    waiting: VecDeque<(Time, Instant)>,
    /// `motion_hold` by tick: whether it asks to pause.
    pause_requests: BTreeMap<Time, bool>,
    last_tick: Option<Time>,
    /// The newest tick seen: the graph's clock as this node knows it.
    newest_tick: Time,
    /// The run's time, for what the node says.
    clock: crate::stamp::RunClock,
    plant_stop: PlantStop,
    refused_targets: u64,
    stale_ticks: u64,
    warnings: Vec<String>,
}

impl TrajectoryTick {
    /// Commanding from `source`, as `config` says.
    pub fn new(source: Source, config: &TrajectoryConfig) -> Self {
        Self {
            source,
            frame_id: config.frame_id.clone(),
            wait_for_motion_hold: config.wait_for_motion_hold,
            motion_hold_timeout_ns: cdpm_core::nanos(config.motion_hold_timeout_s),
            waiting: VecDeque::new(),
            pause_requests: BTreeMap::new(),
            last_tick: None,
            newest_tick: Time::default(),
            clock: crate::stamp::RunClock::default(),
            plant_stop: PlantStop::default(),
            refused_targets: 0,
            stale_ticks: 0,
            warnings: Vec::new(),
        }
    }

    /// A tick, heard by its `joint_states` at `now`.
    pub fn tick_heard(&mut self, stamp: Time, now: Instant) {
        self.newest_tick = self.newest_tick.max(stamp);
        self.clock.tick(stamp);
        self.waiting.push_back((stamp, now));
    }

    /// A `motion_hold`.
    pub fn motion_hold(&mut self, message: &MotionHold) {
        self.pause_requests
            .insert(message.header.stamp, message.hold);
    }

    /// A `plant_hold`.
    pub fn plant_hold(&mut self, message: &MotionHold) {
        self.plant_stop.heard(message);
    }

    /// A `target_pose`, come when the node's clock read `now` (the system clock in a realtime
    /// run, sim time in a lockstep one: the ticks' clock either way).
    pub fn target(&mut self, target: &PoseStamped, now: Time) {
        match (&mut self.source, crate::pose_from_msg(&target.pose)) {
            (Source::Operator(operator), Ok(pose)) => {
                // Not before the newest tick: sim time may lag the ticks by one.
                operator.receive(pose, target.header.stamp, now.max(self.newest_tick));
            }
            (Source::Operator(_), Err(e)) => {
                self.refused_targets += 1;
                self.warnings.push(format!("target_pose refused: {e}"));
            }
            (Source::File(_), _) => self
                .warnings
                .push("target_pose ignored: playing a trajectory file".into()),
        }
    }

    /// What happened since the last call that should be logged.
    pub fn take_warnings(&mut self) -> Vec<String> {
        std::mem::take(&mut self.warnings)
    }

    /// Every waiting tick whose previous tick's `motion_hold` is in (or not awaited), commanded
    /// in order, at wall time `now`.
    pub fn commands(&mut self, now: Instant) -> Vec<Commanded> {
        let mut commanded = Vec::new();
        while let Some(&(stamp, came)) = self.waiting.front() {
            let wait = PauseWait {
                previous: self.last_tick,
                wait: self.wait_for_motion_hold,
                newest_tick: self.newest_tick,
                timeout_ns: self.motion_hold_timeout_ns,
                waited: now.saturating_duration_since(came),
            };
            let asked = match wait.decide(stamp, &self.pause_requests) {
                Some(PauseRequest::Move) => false,
                Some(PauseRequest::Pause) => true,
                Some(PauseRequest::NeverCame(previous)) => {
                    self.warnings.push(format!(
                        "motion_hold for {} s never came; pausing",
                        self.clock.since_start(previous)
                    ));
                    true
                }
                None => break,
            };
            self.waiting.pop_front();
            if self.last_tick.is_some_and(|previous| stamp <= previous) {
                continue; // a repeated or stale tick
            }
            commanded.push(self.command(stamp, asked));
        }
        commanded
    }

    /// Tick `stamp`'s command, paused if `asked`.
    fn command(&mut self, stamp: Time, asked: bool) -> Commanded {
        let player = match &mut self.source {
            Source::File(player) => Some(player),
            Source::Operator(_) => None,
        };
        let plant_stopped = self
            .plant_stop
            .pauses(stamp, player, &self.clock, &mut self.warnings);
        let pause = asked || plant_stopped;
        self.pause_requests = self.pause_requests.split_off(&stamp);
        let (pose, status) = match &mut self.source {
            Source::File(player) => {
                let pose = player.tick(stamp.to_nanos(), pause);
                let message = if player.finished() {
                    "trajectory finished".to_owned()
                } else {
                    format!("playing at speed {:.2}", player.speed())
                };
                let values = vec![
                    KeyValue::new("speed", player.speed()),
                    KeyValue::new("file_time_s", player.file_time_s()),
                    KeyValue::new("held", pause),
                    KeyValue::new("plant_holding", plant_stopped),
                ];
                (pose, Status::new(Level::Ok, message, values))
            }
            Source::Operator(operator) => {
                let command = operator.tick(stamp);
                let (level, message) = match command {
                    OperatorCommand::Stand(_, Some(age_s)) => {
                        self.stale_ticks += 1;
                        (
                            Level::Warn,
                            format!("target_pose {age_s:.3} s old: standing"),
                        )
                    }
                    OperatorCommand::Stand(_, None) => (Level::Ok, "no target_pose yet".into()),
                    OperatorCommand::Target(_) => (Level::Ok, "forwarding target_pose".into()),
                };
                let values = vec![
                    KeyValue::new("refused_targets", self.refused_targets),
                    KeyValue::new("ignored_targets", operator.ignored()),
                    KeyValue::new("stale_ticks", self.stale_ticks),
                ];
                (command.pose(), Status::new(level, message, values))
            }
        };
        let pose = self.plant_stop.command(stamp, pose);
        self.last_tick = Some(stamp);
        Commanded {
            pose: PoseStamped {
                header: Header::new(stamp, self.frame_id.clone()),
                pose: crate::pose_to_msg(&pose),
            },
            status,
        }
    }
}

impl crate::Reconfigure<TrajectoryConfig> for TrajectoryTick {
    fn reconfigure(&mut self, config: &TrajectoryConfig) {
        match &mut self.source {
            Source::File(player) => player.set_max_speed_change(config.max_speed_change_per_s),
            Source::Operator(operator) => operator.set_timeout(config.target_timeout_s),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Reconfigure;
    use crate::test_files::repo;
    use cdpm_core::Pose;

    fn tick(k: i64) -> Time {
        Time::from_nanos(k * 100_000_000)
    }

    fn motion_hold(k: i64, hold: bool) -> MotionHold {
        MotionHold {
            header: Header::new(tick(k), ""),
            hold,
            reason: String::new(),
        }
    }

    fn playing() -> (TrajectoryTick, TrajectoryConfig) {
        let config = TrajectoryConfig {
            trajectory_file: repo("params/trajectories/circular.csv"),
            ..TrajectoryConfig::default()
        };
        (
            TrajectoryTick::new(Source::of(&config).unwrap(), &config),
            config,
        )
    }

    /// Ticks 0..`ticks` heard and commanded in lockstep, each paused if `pause(k)`: the speed
    /// factor after each.
    fn speeds(node: &mut TrajectoryTick, ticks: i64, pause: impl Fn(i64) -> bool) -> Vec<f64> {
        let now = Instant::now();
        (0..ticks)
            .map(|k| {
                node.tick_heard(tick(k), now);
                let commanded = node.commands(now);
                assert_eq!(
                    commanded.len(),
                    1,
                    "tick {k} is commanded once its wait is over"
                );
                node.motion_hold(&motion_hold(k, pause(k)));
                let status = &commanded[0].status;
                status
                    .values
                    .iter()
                    .find(|v| v.key == "speed")
                    .unwrap()
                    .value
                    .parse()
                    .unwrap()
            })
            .collect()
    }

    #[test]
    fn a_tick_waits_for_the_previous_motion_hold_and_a_pause_slows_the_file() {
        let (mut node, _) = playing();
        let now = Instant::now();
        node.tick_heard(tick(0), now);
        assert_eq!(
            node.commands(now).len(),
            1,
            "the first tick waits for nothing"
        );
        node.tick_heard(tick(1), now);
        assert!(
            node.commands(now).is_empty(),
            "tick 1 waits for motion_hold(0)"
        );
        node.motion_hold(&motion_hold(0, false));
        let commanded = node.commands(now);
        assert_eq!(commanded[0].pose.header.stamp, tick(1));
        assert_eq!(commanded[0].status.message, "playing at speed 1.00");
        // Under way, a pause slows the platform within the limit (2/s); before it set off, it
        // stayed where it was (the player's tests).
        node.tick_heard(tick(2), now);
        node.motion_hold(&motion_hold(1, true));
        let commanded = node.commands(now);
        assert_eq!(commanded[0].status.message, "playing at speed 0.80");
    }

    #[test]
    fn a_live_max_speed_change_takes_effect_at_the_next_tick() {
        let (mut node, config) = playing();
        let before = speeds(&mut node, 3, |k| k >= 1);
        assert_eq!(before, [1.0, 1.0, 0.8], "2/s over 0.1 s ticks");
        node.reconfigure(&TrajectoryConfig {
            max_speed_change_per_s: 0.5,
            ..config
        });
        let now = Instant::now();
        node.tick_heard(tick(3), now);
        let after = &node.commands(now)[0].status;
        assert_eq!(after.message, "playing at speed 0.75", "0.5/s over 0.1 s");
    }

    #[test]
    fn a_live_target_timeout_takes_effect_at_the_next_tick() {
        let config = TrajectoryConfig {
            wait_for_motion_hold: false,
            ..TrajectoryConfig::default()
        };
        let mut node = TrajectoryTick::new(Source::of(&config).unwrap(), &config);
        let now = Instant::now();
        node.tick_heard(tick(0), now);
        node.commands(now);
        let target = Pose::from_xyz_rpy([3.6, 3.5, 4.0], [0.0; 3]);
        node.target(
            &PoseStamped {
                header: Header::new(tick(0), "world"),
                pose: crate::pose_to_msg(&target),
            },
            tick(0),
        );
        node.tick_heard(tick(4), now);
        let fresh = node.commands(now);
        assert_eq!(
            fresh[0].status.message, "forwarding target_pose",
            "0.4 s old, 0.5 s allowed"
        );
        node.reconfigure(&TrajectoryConfig {
            target_timeout_s: 0.3,
            ..config
        });
        node.tick_heard(tick(5), now);
        let stale = node.commands(now);
        assert_eq!(stale[0].status.message, "target_pose 0.500 s old: standing");
        assert_eq!(stale[0].status.level, Level::Warn);
    }

    #[test]
    fn on_the_system_clock_targets_are_aged_by_their_stamps_and_unstamped_ones_by_arrival() {
        let config = TrajectoryConfig {
            wait_for_motion_hold: false,
            ..TrajectoryConfig::default()
        };
        let mut node = TrajectoryTick::new(Source::of(&config).unwrap(), &config);
        let start = 1_766_000_000_250_000_000_i64;
        let at = |ms: i64| Time::from_nanos(start + ms * 1_000_000);
        let target = |stamp: Time, x: f64| PoseStamped {
            header: Header::new(stamp, "world"),
            pose: crate::pose_to_msg(&Pose::from_xyz_rpy([x, 3.5, 4.0], [0.0; 3])),
        };
        let now = Instant::now();
        let command = |node: &mut TrajectoryTick, ms: i64| {
            node.tick_heard(at(ms), now);
            let commanded = node.commands(now).remove(0);
            (commanded.pose.pose.position.x, commanded.status.message)
        };
        // Unstamped, before the first tick: aged from when it came by the node's clock.
        node.target(&target(Time::default(), 3.1), at(0));
        assert_eq!(
            command(&mut node, 100),
            (3.1, "forwarding target_pose".into())
        );
        // Stamped 0.7 s before it came: already older than target_timeout_s (0.5 s).
        node.target(&target(at(-600), 3.2), at(150));
        assert_eq!(
            command(&mut node, 200),
            (3.1, "target_pose 0.800 s old: standing".into())
        );
        node.target(&target(at(250), 3.3), at(260));
        assert_eq!(
            command(&mut node, 300),
            (3.3, "forwarding target_pose".into())
        );
    }
}
