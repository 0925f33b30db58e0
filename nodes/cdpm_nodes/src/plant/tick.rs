//! The plant's step, no DDS: the commands received in; each tick's `/clock` and `joint_states`,
//! the outcome of applying the tick's commands, `plant_hold` when it changes, and the node's
//! status out. Wall time and the ticks' stamps are passed in: a lockstep run's ticks are a
//! period apart on sim time from zero, a realtime run's are when each tick started on the
//! system clock, and each step integrates the time from its tick's stamp to the next's.
//!
//! The rule that matters most for safety lives here: an e-stop or a lost command stream
//! *stops* the plant (announced on `plant_hold`; it moves again only on a command for where the
//! platform stands), a command the plant cannot carry out is *refused* for its tick, and
//! nothing else moves the robot.

use std::time::Instant;

use cdpm_core::Robot;
use cdpm_core::carriages::RailModel;
use cdpm_core::plant::{CarriageMotion, Plant, Refusal};
use cdpm_msgs::builtin_interfaces::Time;
use cdpm_msgs::cdpm::{MotionHold, RailCommand, WinchCommand};
use cdpm_msgs::diagnostic_msgs::KeyValue;
use cdpm_msgs::rosgraph_msgs::Clock;
use cdpm_msgs::sensor_msgs::JointState;
use cdpm_msgs::std_msgs::Header;
use cdpm_ros::diagnostics::{Level, Status};

use super::inputs::Inputs;
use super::latency::CommandLatency;
use super::notice::StopNotice;
use super::{PlantConfig, PlantMode};

/// Why the plant is stopped: it says so on `plant_hold`, and moves again only on a command for
/// where the platform stands.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StopCause {
    /// `estop` is true.
    Estop,
    /// No winch command for longer than `command_timeout_s`.
    LostCommands {
        /// The last command's age, s.
        age_s: f64,
    },
}

/// What a tick did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TickOutcome {
    /// The platform moved as commanded.
    Moved,
    /// No command yet (a realtime start): nothing moved.
    NoCommand,
    /// The tick's command was refused: nothing moved.
    Refused(Refusal),
    /// The plant is stopped: nothing moved.
    Stopped(StopCause),
}

impl std::fmt::Display for TickOutcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Moved => write!(f, "moved"),
            Self::NoCommand => write!(f, "no winch command yet"),
            Self::Refused(refusal) => write!(f, "{refusal}"),
            Self::Stopped(StopCause::Estop) => write!(f, "stopped: estop"),
            Self::Stopped(StopCause::LostCommands { age_s }) => {
                write!(f, "stopped: the last winch command is {age_s:.3} s old")
            }
        }
    }
}

/// What one tick gives to publish and log.
#[derive(Debug, Clone, PartialEq)]
pub struct PlantStep {
    /// The tick's number.
    pub tick: i64,
    /// What the tick did.
    pub outcome: TickOutcome,
    /// `plant_hold`, when the plant became stopped or moved again.
    pub notice: Option<MotionHold>,
    /// The node's status.
    pub status: Status,
}

/// The plant node's state: the simulated robot and what it has received.
#[derive(Debug)]
pub struct PlantTick {
    robot: Robot,
    plant: Plant,
    mode: PlantMode,
    dt_ns: i64,
    /// The first tick's stamp, and the stamp of the tick being run.
    start: Time,
    stamp: Time,
    command_timeout_s: f64,
    joint_names: Vec<String>,
    inputs: Inputs,
    latency: CommandLatency,
    notice: StopNotice,
    /// The stamp of the winch command last applied, and of the last one carried out (the
    /// platform stands where it put it).
    last_applied: Option<Time>,
    carried_out: Option<Time>,
    /// The tick being run.
    k: i64,
    not_moved: u64,
    misses: u64,
    old_commands: u64,
}

impl PlantTick {
    /// The plant of `config`, at rest at its initial pose and heights (checked here), its
    /// first tick stamped `start`.
    pub fn new(robot: Robot, config: &PlantConfig, start: Time) -> Result<Self, String> {
        let heights = if config.initial_heights.is_empty() {
            robot.home_heights()
        } else {
            config.initial_heights.clone()
        };
        robot
            .check_heights(&heights)
            .map_err(|e| format!("initial_heights: {e}"))?;
        let model = RailModel::of(config.rail_model, &robot);
        let plant = Plant::new(&robot, model, config.initial_pose, &heights)
            .map_err(|e| format!("initial_pose: {e}"))?;
        Ok(Self {
            joint_names: crate::joints::joint_names(&robot),
            robot,
            plant,
            mode: config.mode,
            dt_ns: crate::stamp::tick_nanos(config.rate_hz),
            start,
            stamp: start,
            command_timeout_s: config.command_timeout_s,
            inputs: Inputs::default(),
            latency: CommandLatency::new(),
            notice: StopNotice::default(),
            last_applied: None,
            carried_out: None,
            k: 0,
            not_moved: 0,
            misses: 0,
            old_commands: 0,
        })
    }

    /// The time of the tick being run.
    pub fn stamp(&self) -> Time {
        self.stamp
    }

    /// The stamp of the tick after this one if it starts on schedule, a period on: every
    /// lockstep tick's.
    pub fn next_on_schedule(&self) -> Time {
        Time::from_nanos(self.stamp.to_nanos() + self.dt_ns)
    }

    /// Ticks run so far.
    pub fn ticks_run(&self) -> i64 {
        self.k
    }

    /// The tick's `/clock` and `joint_states`: the state its commands start from.
    pub fn outputs(&self) -> (Clock, JointState) {
        let stamp = self.stamp();
        let state = self.plant.state();
        let joints = crate::joints::joint_state(
            Header::new(stamp, ""),
            &self.joint_names,
            &state.lengths,
            &state.length_rates,
            &state.tensions,
            &state.heights,
            &state.height_rates,
        );
        (Clock { clock: stamp }, joints)
    }

    /// A `winch_cmd` that came at `arrived` (wall time `arrived_ns`, for the latency), or why it
    /// was dropped.
    pub fn winch(
        &mut self,
        command: WinchCommand,
        arrived: Instant,
        arrived_ns: i64,
    ) -> Result<(), String> {
        let cables = self.robot.cable_count();
        let stamp = self.stamp();
        if self.inputs.add_winch(command, cables, stamp, arrived)? {
            self.latency
                .winch_received(self.inputs.newest_winch_stamp(), arrived_ns);
        } else {
            self.old_commands += 1;
        }
        Ok(())
    }

    /// A `rail_cmd`, or why it was dropped.
    pub fn rail(&mut self, command: RailCommand) -> Result<(), String> {
        self.inputs.add_rail(command, self.robot.cable_count())
    }

    /// An `estop`.
    pub fn estop(&mut self, stop: bool) {
        self.inputs.estop = stop;
    }

    /// A `pose_cmd` of tick `stamp`, published at `published_ns` (for the latency).
    pub fn pose_published(&mut self, stamp: Time, published_ns: i64) {
        self.latency.pose_published(stamp, published_ns);
    }

    /// Whether every command of the tick being run is in (lockstep waits for them).
    pub fn ready(&self) -> bool {
        self.inputs.ready_for(self.stamp())
    }

    /// The command topics whose command of the tick being run has not come.
    pub fn missing(&self) -> Vec<&'static str> {
        self.inputs
            .arrived(self.stamp())
            .into_iter()
            .filter(|(_, arrived)| !arrived)
            .map(|(topic, _)| topic)
            .collect()
    }

    /// Applies the tick's commands at wall time `now` over the time until the next tick,
    /// stamped `next`, and moves on to it.
    pub fn step(&mut self, now: Instant, next: Time) -> PlantStep {
        let stamp = self.stamp();
        let lockstep = self.mode == PlantMode::Lockstep;
        if !lockstep && !self.ready() {
            self.misses += 1;
        }
        // From the nanoseconds: seconds of the system clock (1.8e9) keep only 0.2 µs in an f64.
        let dt = (next.to_nanos() - stamp.to_nanos()) as f64 / 1e9;
        let outcome = self.apply(stamp, dt, now);
        // Stopped before any command was carried out: the platform stands where it started.
        let standing_at = self.carried_out.unwrap_or(self.start);
        let notice = self
            .notice
            .notice(stamp, standing_at, &outcome, self.plant.is_stopped());
        let k = self.k;
        let (level, message) = match outcome {
            TickOutcome::Moved | TickOutcome::NoCommand => (Level::Ok, format!("tick {k}")),
            TickOutcome::Stopped(_) | TickOutcome::Refused(_) => {
                self.not_moved += 1;
                match outcome {
                    TickOutcome::Stopped(_) => self.plant.stop(self.command_timeout_s, true),
                    // Refused while stopped: the stop goes on, its patience not renewed.
                    TickOutcome::Refused(Refusal::AwayFromStand { .. }) => {
                        self.plant.stop(self.command_timeout_s, false);
                    }
                    _ => self.plant.brake(),
                }
                (Level::Error, outcome.to_string())
            }
        };
        let mut values = vec![
            KeyValue::new("tick", k),
            KeyValue::new("holds", self.not_moved),
            KeyValue::new("missed_ticks", self.misses),
            KeyValue::new("old_winch_commands_ignored", self.old_commands),
        ];
        if let Some([p50, p99, max]) = self.latency.summary() {
            values.extend([
                KeyValue::new("command_latency_p50_ms", p50),
                KeyValue::new("command_latency_p99_ms", p99),
                KeyValue::new("command_latency_max_ms", max),
            ]);
        }
        self.k += 1;
        self.stamp = next;
        PlantStep {
            tick: k,
            outcome,
            notice,
            status: Status::new(level, message, values),
        }
    }

    /// The tick's commands applied to the plant for `dt` s.
    fn apply(&mut self, stamp: Time, dt: f64, now: Instant) -> TickOutcome {
        if self.inputs.estop {
            return TickOutcome::Stopped(StopCause::Estop);
        }
        let Some((command, received)) = &self.inputs.winch else {
            self.plant.brake();
            return TickOutcome::NoCommand;
        };
        // Old by the wall clock, or by its stamp (a restarted node replaying history).
        let age_s = now
            .saturating_duration_since(*received)
            .as_secs_f64()
            .max((stamp.to_nanos() - command.header.stamp.to_nanos()) as f64 / 1e9);
        if self.mode == PlantMode::Realtime && age_s > self.command_timeout_s {
            return TickOutcome::Stopped(StopCause::LostCommands { age_s });
        }
        // A command applied for the first time follows its tick's rail command, even late;
        // applied again (realtime, no newer one came), its carriages stop rather than move on
        // past where its lengths were computed for.
        let fresh = self.last_applied < Some(command.header.stamp);
        let carriages = match self.inputs.rail_for(command) {
            Some(rail) if fresh => CarriageMotion::Follow(&rail.height),
            _ => CarriageMotion::Brake,
        };
        self.last_applied = Some(command.header.stamp);
        match self.plant.step(dt, &command.length, carriages) {
            Ok(()) => {
                self.carried_out = Some(command.header.stamp);
                TickOutcome::Moved
            }
            Err(refusal) => TickOutcome::Refused(refusal),
        }
    }

    /// The run's last line: ticks, ticks not moved, misses and the command latency.
    pub fn summary(&self) -> String {
        let timing = match self.latency.summary() {
            Some([p50, p99, max]) => format!(
                "; pose_cmd to winch_cmd latency p50 {p50:.3} ms, p99 {p99:.3} ms, max {max:.3} ms"
            ),
            None => String::new(),
        };
        format!(
            "ran {} ticks; done: {} held, {} missed{timing}",
            self.k, self.not_moved, self.misses
        )
    }
}

impl crate::Reconfigure<PlantConfig> for PlantTick {
    fn reconfigure(&mut self, config: &PlantConfig) {
        self.command_timeout_s = config.command_timeout_s;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Reconfigure;
    use crate::test_files::{repo, thesis};
    use std::time::Duration;

    /// A realtime run's first tick, on the system clock.
    const START: Time = Time {
        sec: 1_766_000_000,
        nanosec: 250_000_000,
    };

    fn realtime() -> PlantConfig {
        PlantConfig {
            robot_file: repo("params/robots/thesis_8cable.yaml"),
            mode: PlantMode::Realtime,
            ..PlantConfig::default()
        }
    }

    /// Tick 0's commands, to stand where the plant is.
    fn stand_still(tick: &mut PlantTick, arrived: Instant) {
        let (_, state) = tick.outputs();
        let robot = thesis();
        let n = robot.cable_count();
        let names = robot
            .cables
            .iter()
            .map(|c| c.name.clone())
            .collect::<Vec<_>>();
        tick.rail(RailCommand {
            header: Header::new(tick.stamp(), ""),
            name: names.clone(),
            height: robot.home_heights(),
        })
        .unwrap();
        tick.winch(
            WinchCommand {
                header: Header::new(tick.stamp(), ""),
                name: names,
                length: state.position[..n].to_vec(),
                velocity: vec![0.0; n],
            },
            arrived,
            0,
        )
        .unwrap();
    }

    #[test]
    fn commands_older_than_the_live_timeout_stop_the_plant_and_say_so() {
        let start = Instant::now();
        let mut tick = PlantTick::new(thesis(), &realtime(), START).unwrap();
        stand_still(&mut tick, start);
        assert_eq!(
            tick.step(start, tick.next_on_schedule()).outcome,
            TickOutcome::Moved
        );
        let late = tick.step(start + Duration::from_millis(600), tick.next_on_schedule());
        assert!(
            matches!(late.outcome, TickOutcome::Stopped(StopCause::LostCommands { age_s }) if age_s > 0.5),
            "{late:?}"
        );
        assert_eq!(late.notice.unwrap().reason, late.outcome.to_string());
        assert_eq!(late.status.level, Level::Error);

        // The same, with command_timeout_s raised to 1 s while running: it moves on.
        let mut tick = PlantTick::new(thesis(), &realtime(), START).unwrap();
        tick.reconfigure(&PlantConfig {
            command_timeout_s: 1.0,
            ..realtime()
        });
        stand_still(&mut tick, start);
        assert_eq!(
            tick.step(start, tick.next_on_schedule()).outcome,
            TickOutcome::Moved
        );
        let late = tick.step(start + Duration::from_millis(600), tick.next_on_schedule());
        assert_eq!(late.outcome, TickOutcome::Moved, "{late:?}");
    }

    #[test]
    fn an_estop_stops_the_plant_and_a_lockstep_tick_waits_for_both_commands() {
        let now = Instant::now();
        let lockstep = PlantConfig {
            mode: PlantMode::Lockstep,
            ..realtime()
        };
        let mut tick = PlantTick::new(thesis(), &lockstep, Time::default()).unwrap();
        assert!(!tick.ready());
        assert_eq!(tick.missing(), ["winch_cmd", "rail_cmd"]);
        stand_still(&mut tick, now);
        assert!(tick.ready() && tick.missing().is_empty());
        tick.estop(true);
        let stopped = tick.step(now, tick.next_on_schedule());
        assert_eq!(stopped.outcome, TickOutcome::Stopped(StopCause::Estop));
        assert_eq!(stopped.notice.unwrap().reason, "stopped: estop");
        assert_eq!(tick.stamp(), Time::from_nanos(100_000_000), "on to tick 1");
        assert!(!tick.ready(), "tick 1's commands have not come");
    }

    /// Lengths for the platform at `position`, the carriages at home.
    fn lengths_at(position: [f64; 3]) -> Vec<f64> {
        let robot = thesis();
        let mut geometry = cdpm_core::CableGeometry::new(&robot);
        let pose = cdpm_core::Pose::from_xyz_rpy(position, [0.0; 3]);
        geometry.update(&robot, &pose, &robot.home_heights());
        geometry.lengths.clone()
    }

    /// The largest winch travel of a tick ending at `next` that commands the platform 2 m
    /// along x, from rest at the start.
    fn winch_travel_until(next: Time) -> f64 {
        let mut tick = PlantTick::new(thesis(), &realtime(), START).unwrap();
        let now = Instant::now();
        stand_still(&mut tick, now);
        let (_, before) = tick.outputs();
        let far = lengths_at([5.0, 3.5, 4.0]);
        let names = thesis().cables.iter().map(|c| c.name.clone()).collect();
        tick.winch(
            WinchCommand {
                header: Header::new(tick.stamp(), ""),
                name: names,
                velocity: vec![0.0; far.len()],
                length: far,
            },
            now,
            0,
        )
        .unwrap();
        assert_eq!(tick.step(now, next).outcome, TickOutcome::Moved);
        assert_eq!(tick.stamp(), next, "on to the tick stamped `next`");
        let (_, after) = tick.outputs();
        (0..8)
            .map(|i| (after.position[i] - before.position[i]).abs())
            .fold(0.0, f64::max)
    }

    #[test]
    fn a_realtime_tick_integrates_the_time_until_the_next_tick_started() {
        // The move needs more winch travel than a tick allows at 5 m/s, even a late one.
        let needed = (0..8)
            .map(|i| (lengths_at([5.0, 3.5, 4.0])[i] - lengths_at([3.0, 3.5, 4.0])[i]).abs())
            .fold(0.0, f64::max);
        assert!(needed > 0.8, "{needed}");
        let on_time = Time::from_nanos(START.to_nanos() + 100_000_000);
        let late = Time::from_nanos(START.to_nanos() + 150_000_000);
        // At 5 m/s: at most 0.5 m in a tick on time; in a late one, more than a period
        // allows, up to 0.75 m in the 0.15 s that really passed.
        let on_time = winch_travel_until(on_time);
        let late = winch_travel_until(late);
        assert!(
            on_time <= 0.5 * (1.0 + 1e-9) && on_time > 0.4,
            "{on_time} m"
        );
        assert!(late <= 0.75 * (1.0 + 1e-9) && late > 0.6, "{late} m");
    }

    #[test]
    fn an_estop_before_any_command_says_the_platform_stands_at_the_first_tick() {
        let mut tick = PlantTick::new(thesis(), &realtime(), START).unwrap();
        assert_eq!(tick.stamp(), START);
        let (clock, state) = tick.outputs();
        assert_eq!((clock.clock, state.header.stamp), (START, START));
        tick.estop(true);
        let now = Instant::now();
        let first = tick.step(now, tick.next_on_schedule()).notice.unwrap();
        assert!(first.hold);
        assert_eq!(
            first.header.stamp, START,
            "not time zero: the run's first tick"
        );
    }

    /// Five ticks of second-order carriages climbing 3 cm with the lengths held, from `start`.
    fn climbing_from(start: Time) -> Vec<Vec<f64>> {
        let config = PlantConfig {
            rail_model: cdpm_core::carriages::RailModelKind::SecondOrder,
            ..realtime()
        };
        let mut tick = PlantTick::new(thesis(), &config, start).unwrap();
        let robot = thesis();
        let names: Vec<String> = robot.cables.iter().map(|c| c.name.clone()).collect();
        let now = Instant::now();
        let mut states = Vec::new();
        for _ in 0..5 {
            let (_, state) = tick.outputs();
            let header = Header::new(tick.stamp(), "");
            let height = robot.home_heights().iter().map(|z| z + 0.03).collect();
            tick.rail(RailCommand {
                header: header.clone(),
                name: names.clone(),
                height,
            })
            .unwrap();
            let length = state.position[..8].to_vec();
            let velocity = vec![0.0; 8];
            let command = WinchCommand {
                header,
                name: names.clone(),
                length,
                velocity,
            };
            tick.winch(command, now, 0).unwrap();
            assert_eq!(
                tick.step(now, tick.next_on_schedule()).outcome,
                TickOutcome::Moved
            );
            states.push([state.position, state.velocity].concat());
        }
        states
    }

    #[test]
    fn on_the_system_clock_the_plant_moves_exactly_as_from_time_zero() {
        assert_eq!(climbing_from(START), climbing_from(Time::default()));
    }
}
