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

use super::estop::{Estop, Latched};
use super::inputs::Inputs;
use super::latency::CommandLatency;
use super::notice::StopNotice;
use super::{PlantConfig, PlantMode};
use crate::joints::Measured;

/// Why the plant is stopped: it says so on `plant_hold`, and moves again only on a command for
/// where the platform stands.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StopCause {
    /// The e-stop is latched: pressed, not reset since start, or its heartbeat lost.
    Estop(Latched),
    /// No winch command for longer than `command_timeout_s`.
    LostCommands {
        /// The last command's age, s.
        age_s: f64,
    },
    /// Guarding a real robot: the state its driver measured is out of limits.
    StateOutOfLimits,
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
            Self::Stopped(StopCause::Estop(latched)) => write!(f, "stopped: {latched}"),
            Self::Stopped(StopCause::LostCommands { age_s }) => {
                write!(f, "stopped: the last winch command is {age_s:.3} s old")
            }
            Self::Stopped(StopCause::StateOutOfLimits) => {
                write!(f, "stopped: the measured joint_states are out of limits")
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
    estop: Estop,
    latency: CommandLatency,
    notice: StopNotice,
    /// The stamp of the winch command last applied, and of the last one carried out (the
    /// platform stands where it put it).
    last_applied: Option<Time>,
    carried_out: Option<Time>,
    /// Guarding a real robot: why the state its driver measured for this tick is out of limits.
    state_fault: Option<String>,
    /// The tick being run.
    k: i64,
    not_moved: u64,
    /// Ticks refused, by the kind of refusal (in the order of [`Refusal::KINDS`]).
    refused: [u64; Refusal::KINDS.len()],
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
        let mut plant = Plant::new(&robot, model, config.initial_pose, &heights)
            .map_err(|e| format!("initial_pose: {e}"))?;
        plant.set_fk_tolerance(config.fk_residual_tolerance_m);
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
            estop: Estop::new(config.estop_heartbeat_s),
            latency: CommandLatency::new(),
            notice: StopNotice::default(),
            last_applied: None,
            carried_out: None,
            state_fault: None,
            k: 0,
            not_moved: 0,
            refused: [0; Refusal::KINDS.len()],
            misses: 0,
            old_commands: 0,
        })
    }

    /// Runs the next tick at `start` instead: when the plant starts ticking after a reset
    /// (the time it stood still is no motion to integrate).
    pub fn restart_at(&mut self, start: Time) {
        if self.k == 0 {
            self.start = start;
        }
        self.stamp = start;
    }

    /// Deactivated (a managed node's `deactivate`): the e-stop latches, so the plant moves
    /// again only once reset after it is activated again.
    pub fn deactivate(&mut self) {
        self.estop.deactivated();
    }

    /// Guarding a real robot: runs the tick stamped `stamp` from the state its driver measured,
    /// instead of the simulated one. A state out of limits (not read, or with lengths that fit
    /// no pose within `residual_tolerance_m`, …) stops the robot.
    pub fn track(
        &mut self,
        stamp: Time,
        measured: Result<&Measured, String>,
        residual_tolerance_m: f64,
    ) {
        if self.k == 0 {
            self.start = stamp;
        }
        self.stamp = stamp;
        self.state_fault = measured
            .and_then(|measured| {
                self.plant.track(
                    &measured.lengths,
                    &measured.heights,
                    &measured.height_rates,
                    residual_tolerance_m,
                )
            })
            .err();
    }

    /// The robot's lengths and carriages after the last step: the commanded ones carried out,
    /// or where it stands when the step did not move it.
    pub fn positions(&self) -> (&[f64], &[f64]) {
        let state = self.plant.state();
        (&state.lengths, &state.heights)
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
        let stamp = self.stamp();
        if self
            .inputs
            .add_winch(command, &self.robot, stamp, arrived)?
        {
            self.latency
                .winch_received(self.inputs.newest_winch_stamp(), arrived_ns);
        } else {
            self.old_commands += 1;
        }
        Ok(())
    }

    /// A `rail_cmd`, or why it was refused.
    pub fn rail(&mut self, command: RailCommand) -> Result<(), String> {
        let stamp = self.stamp();
        self.inputs.add_rail(command, &self.robot, stamp)
    }

    /// An `estop` that came at `now`: true latches the e-stop; false releases nothing (it is
    /// the dead-man's heartbeat).
    pub fn estop(&mut self, stop: bool, now: Instant) {
        self.estop.sample(stop, now);
    }

    /// `~/reset_estop` at `now`: what it did, or why it was refused.
    pub fn reset_estop(&mut self, now: Instant) -> Result<String, String> {
        self.estop.reset(now)
    }

    /// Refuses resets until `until`: long enough for discovery to bring an e-stop published
    /// before the plant started.
    pub fn listen_for_standing_estop(&mut self, until: Instant) {
        self.estop.listen_until(until);
    }

    /// Why the e-stop is latched at `now`, if it is: the plant starts so, and moves only once
    /// reset.
    pub fn estop_latched(&mut self, now: Instant) -> Option<Latched> {
        self.estop.latched(now)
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
                let message = match (&outcome, &self.state_fault) {
                    (TickOutcome::Stopped(StopCause::StateOutOfLimits), Some(fault)) => {
                        format!("{outcome}: {fault}")
                    }
                    _ => outcome.to_string(),
                };
                (Level::Error, message)
            }
        };
        if let TickOutcome::Refused(refusal) = outcome {
            self.refused[refusal.kind_index()] += 1;
        }
        let mut values = vec![
            KeyValue::new("tick", k),
            KeyValue::new("holds", self.not_moved),
            KeyValue::new("missed_ticks", self.misses),
            KeyValue::new("old_winch_commands_ignored", self.old_commands),
            KeyValue::new("fk_residual_max_m", self.plant.largest_fk_residual_m()),
        ];
        values.extend(
            Refusal::KINDS
                .iter()
                .zip(self.refused)
                .map(|(kind, count)| KeyValue::new(format!("refused_{kind}"), count)),
        );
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
        if let Some(latched) = self.estop.latched(now) {
            return TickOutcome::Stopped(StopCause::Estop(latched));
        }
        if self.state_fault.is_some() {
            return TickOutcome::Stopped(StopCause::StateOutOfLimits);
        }
        // The tick's own commands refused (a winch command refused is not kept).
        if let Some(refusal) = self.inputs.refusal(stamp) {
            return TickOutcome::Refused(refusal);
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
        if let Some(refusal) = self.inputs.refusal(command.header.stamp) {
            return TickOutcome::Refused(refusal);
        }
        // A command applied for the first time follows its tick's rail command, even late;
        // applied again (realtime, no newer one came), its carriages stop rather than move on
        // past where its lengths were computed for.
        let fresh = self.last_applied < Some(command.header.stamp);
        // A command that keeps every winch where it is (the interlock's hold) keeps the
        // carriages too: lengths for carriages that move would have changed with them.
        let winches_held = command.length == self.plant.state().lengths;
        let carriages = match self.inputs.rail_for(command) {
            Some(rail) if fresh && !winches_held => CarriageMotion::Follow(&rail.height),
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

    /// The run's last line: ticks, ticks not moved, misses, the largest FK residual of the
    /// lengths carried out and the command latency.
    pub fn summary(&self) -> String {
        let timing = match self.latency.summary() {
            Some([p50, p99, max]) => format!(
                "; pose_cmd to winch_cmd latency p50 {p50:.3} ms, p99 {p99:.3} ms, max {max:.3} ms"
            ),
            None => String::new(),
        };
        format!(
            "ran {} ticks; done: {} held, {} missed; largest FK residual {:.1e} m{timing}",
            self.k,
            self.not_moved,
            self.misses,
            self.plant.largest_fk_residual_m()
        )
    }
}

impl crate::Reconfigure<PlantConfig> for PlantTick {
    fn reconfigure(&mut self, config: &PlantConfig) {
        self.command_timeout_s = config.command_timeout_s;
        self.estop.set_heartbeat(config.estop_heartbeat_s);
        self.plant.set_fk_tolerance(config.fk_residual_tolerance_m);
    }
}

#[cfg(test)]
mod tests;
