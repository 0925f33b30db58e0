//! The guard's step, no DDS: a driver's `joint_states` starts a tick; its commands, once in (or
//! the next state, if they never all come), are checked as the plant checks them and give the
//! hardware's set-points. Wall time is passed in.

use std::collections::VecDeque;
use std::time::Instant;

use cdpm_core::Robot;
use cdpm_msgs::builtin_interfaces::Time;
use cdpm_msgs::cdpm::{RailCommand, WinchCommand};
use cdpm_msgs::sensor_msgs::JointState;

use super::{GuardConfig, HardwareCommand, HardwareOutput};
use crate::joints::RateEstimate;
use crate::plant::{PlantConfig, PlantStep, PlantTick, StopCause, TickOutcome};

/// What one guarded tick gives to publish and log.
#[derive(Debug, Clone, PartialEq)]
pub struct GuardStep {
    /// The plant's checks' outcome, `plant_hold` and status.
    pub step: PlantStep,
    /// The set-points for the hardware: the commanded ones carried out, the measured ones on a
    /// stop (hold), none before the first command or when the measured state is out of limits.
    pub command: Option<HardwareCommand>,
}

/// How many commands stamped after the newest state are kept for when it comes.
const EARLY_LIMIT: usize = 16;

/// A command that came before its tick's state (each topic is its own DDS reader, so a
/// tick's command can overtake the state it was computed from).
#[derive(Debug)]
enum Early {
    Winch(WinchCommand, Instant, i64),
    Rail(RailCommand),
}

impl Early {
    fn stamp(&self) -> Time {
        match self {
            Self::Winch(command, ..) => command.header.stamp,
            Self::Rail(command) => command.header.stamp,
        }
    }
}

/// The guard's state: the plant's checks run on the measured robot.
#[derive(Debug)]
pub struct GuardTick {
    robot: Robot,
    plant: PlantTick,
    rates: RateEstimate,
    hardware: HardwareOutput,
    state_tolerance_m: f64,
    newest_state: Option<Time>,
    /// A tick started by its state, not yet stepped.
    pending: bool,
    early: VecDeque<Early>,
    warnings: Vec<String>,
}

impl GuardTick {
    /// The guard of `config` for `robot`; latched until its e-stop is reset, as the plant.
    pub fn new(robot: Robot, config: &GuardConfig) -> Result<Self, String> {
        let hardware = HardwareOutput::new(&robot, config)?;
        Ok(Self {
            plant: PlantTick::new(robot.clone(), &config.plant, Time::default())?,
            robot,
            rates: RateEstimate::default(),
            hardware,
            state_tolerance_m: config.state_residual_tolerance_m,
            newest_state: None,
            pending: false,
            early: VecDeque::new(),
            warnings: Vec::new(),
        })
    }

    /// The checks' state, for the e-stop and its reset.
    pub fn plant(&mut self) -> &mut PlantTick {
        &mut self.plant
    }

    /// The driver's `joint_states`: it starts a tick, after stepping the one before if its
    /// commands never all came, and steps it too if its commands came first. A state not after
    /// the newest is dropped with the reason; a malformed one or one out of limits stops the
    /// robot (its tick sends nothing).
    pub fn state(&mut self, state: &JointState, now: Instant) -> Result<Vec<GuardStep>, String> {
        let stamp = state.header.stamp;
        if let Some(newest) = self.newest_state.filter(|newest| stamp <= *newest) {
            return Err(format!(
                "joint_states stamped {} s, not after the newest ({} s): dropped",
                crate::stamp::seconds(stamp),
                crate::stamp::seconds(newest)
            ));
        }
        let measured = self.rates.measured(&self.robot, state);
        let mut steps: Vec<GuardStep> = self.step_now(now).into_iter().collect();
        self.newest_state = Some(stamp);
        self.plant.track(
            stamp,
            measured.as_ref().map_err(Clone::clone),
            self.state_tolerance_m,
        );
        self.pending = true;
        while self
            .early
            .front()
            .is_some_and(|early| early.stamp() <= stamp)
        {
            match self.early.pop_front() {
                Some(Early::Winch(command, arrived, arrived_ns)) => {
                    self.take_winch(command, arrived, arrived_ns);
                }
                Some(Early::Rail(command)) => self.take_rail(command),
                None => {}
            }
        }
        steps.extend(self.step_when_ready(now));
        Ok(steps)
    }

    /// A `winch_cmd` that came at `arrived` (wall time `arrived_ns`): the tick's step once all
    /// its commands are in.
    pub fn winch(
        &mut self,
        command: WinchCommand,
        arrived: Instant,
        arrived_ns: i64,
    ) -> Option<GuardStep> {
        if self.is_early(command.header.stamp) {
            self.keep_early(Early::Winch(command, arrived, arrived_ns));
            return None;
        }
        self.take_winch(command, arrived, arrived_ns);
        self.step_when_ready(arrived)
    }

    /// A `rail_cmd` that came at `now`: the tick's step once all its commands are in.
    pub fn rail(&mut self, command: RailCommand, now: Instant) -> Option<GuardStep> {
        if self.is_early(command.header.stamp) {
            self.keep_early(Early::Rail(command));
            return None;
        }
        self.take_rail(command);
        self.step_when_ready(now)
    }

    /// What was refused since the last call, to be said.
    pub fn take_warnings(&mut self) -> Vec<String> {
        std::mem::take(&mut self.warnings)
    }

    fn is_early(&self, stamp: Time) -> bool {
        self.newest_state.is_none_or(|newest| stamp > newest)
    }

    fn keep_early(&mut self, command: Early) {
        if self.early.len() == EARLY_LIMIT {
            self.early.pop_front();
        }
        // In stamp order, so that a state takes exactly those up to its own.
        let at = self.early.partition_point(|e| e.stamp() <= command.stamp());
        self.early.insert(at, command);
    }

    fn take_winch(&mut self, command: WinchCommand, arrived: Instant, arrived_ns: i64) {
        if let Err(e) = self.plant.winch(command, arrived, arrived_ns) {
            self.warnings.push(format!("winch_cmd refused: {e}"));
        }
    }

    fn take_rail(&mut self, command: RailCommand) {
        if let Err(e) = self.plant.rail(command) {
            self.warnings.push(format!("rail_cmd refused: {e}"));
        }
    }

    /// The tick's step once all its commands are in.
    fn step_when_ready(&mut self, now: Instant) -> Option<GuardStep> {
        if self.plant.ready() {
            self.step_now(now)
        } else {
            None
        }
    }

    /// The tick's step now, with what has come (an e-stop does not wait for commands).
    pub fn step_now(&mut self, now: Instant) -> Option<GuardStep> {
        if !std::mem::take(&mut self.pending) {
            return None;
        }
        let next = self.plant.next_on_schedule();
        let step = self.plant.step(now, next);
        let command = match step.outcome {
            TickOutcome::NoCommand | TickOutcome::Stopped(StopCause::StateOutOfLimits) => None,
            TickOutcome::Moved | TickOutcome::Refused(_) | TickOutcome::Stopped(_) => {
                let (lengths, heights) = self.plant.positions();
                Some(self.hardware.command(lengths, heights))
            }
        };
        Some(GuardStep { step, command })
    }

    /// Takes the plant's live parameters.
    pub(super) fn reconfigure_plant(&mut self, config: &PlantConfig) {
        crate::Reconfigure::reconfigure(&mut self.plant, config);
    }

    /// How nearly a measured state's lengths must fit a pose, m.
    pub(super) fn set_state_tolerance(&mut self, tolerance_m: f64) {
        self.state_tolerance_m = tolerance_m;
    }
}

#[cfg(test)]
mod tests;
