//! Managed (lifecycle) nodes, as rclcpp_lifecycle makes them: the default state machine of
//! `rcl_lifecycle` here, with no DDS; its five services and `~/transition_event` in
//! [`services`]. ros2-client has none of it.
//!
//! A node starts unconfigured. `configure` loads what it needs, `activate` lets it move the
//! robot, `deactivate` stops it (the robot holds), `cleanup` forgets the configuration, and
//! `shutdown` (from any of those) finalizes it. Each public transition passes through its
//! transition state while the node's callback runs; the callback's success or failure picks the
//! goal, as in rcl (a failed `configure` goes back to unconfigured, a failed `activate` to
//! inactive, a `shutdown` always ends finalized).

use cdpm_msgs::lifecycle_msgs as msgs;

use crate::params::{ParamSpec, ParamValue};

pub mod services;

pub use services::{Lifecycle, Pending};

/// The parameter of a managed node that brings it up by itself.
pub const AUTOSTART: &str = "autostart";

/// `autostart`, declared by each managed node's config.
pub fn autostart_spec(default: bool) -> ParamSpec {
    ParamSpec::new(
        AUTOSTART,
        ParamValue::Bool(default),
        "configure and activate at start, as a lifecycle manager with autostart would (false: \
         wait unconfigured for ~/change_state, as rclcpp's managed nodes do; cdpm_launch brings \
         its nodes up itself)",
    )
}

/// A state of the machine; the discriminant is its id in `lifecycle_msgs/msg/State`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum State {
    /// Not a state the machine is ever in (id 0).
    Unknown = 0,
    /// Started, not configured.
    Unconfigured = 1,
    /// Configured, not moving anything.
    Inactive = 2,
    /// Running.
    Active = 3,
    /// Shut down.
    Finalized = 4,
    /// `configure`'s callback runs.
    Configuring = 10,
    /// `cleanup`'s callback runs.
    CleaningUp = 11,
    /// `shutdown`'s callback runs.
    ShuttingDown = 12,
    /// `activate`'s callback runs.
    Activating = 13,
    /// `deactivate`'s callback runs.
    Deactivating = 14,
    /// A callback's error is handled (ours fail, they never err: never entered).
    ErrorProcessing = 15,
}

/// Every state, in the order `~/get_available_states` lists them (rcl's).
pub const STATES: [State; 11] = [
    State::Unknown,
    State::Unconfigured,
    State::Inactive,
    State::Active,
    State::Finalized,
    State::Configuring,
    State::CleaningUp,
    State::ShuttingDown,
    State::Activating,
    State::Deactivating,
    State::ErrorProcessing,
];

impl State {
    /// The state of id `id`, if there is one.
    pub fn from_id(id: u8) -> Option<Self> {
        STATES.into_iter().find(|s| *s as u8 == id)
    }

    /// Its label, as rcl spells it.
    pub fn label(self) -> &'static str {
        match self {
            Self::Unknown => "unknown",
            Self::Unconfigured => "unconfigured",
            Self::Inactive => "inactive",
            Self::Active => "active",
            Self::Finalized => "finalized",
            Self::Configuring => "configuring",
            Self::CleaningUp => "cleaningup",
            Self::ShuttingDown => "shuttingdown",
            Self::Activating => "activating",
            Self::Deactivating => "deactivating",
            Self::ErrorProcessing => "errorprocessing",
        }
    }

    /// As a message.
    pub fn message(self) -> msgs::State {
        msgs::State {
            id: self as u8,
            label: self.label().to_owned(),
        }
    }
}

/// What the node does in a transition: rclcpp_lifecycle's `on_configure` … `on_shutdown`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Step {
    /// Load the configuration.
    Configure,
    /// Forget it.
    Cleanup,
    /// Start moving.
    Activate,
    /// Stop moving.
    Deactivate,
    /// Finish.
    Shutdown,
}

/// A transition of the default machine.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Edge {
    /// Its id in `lifecycle_msgs/msg/Transition`.
    pub id: u8,
    /// Its label.
    pub label: &'static str,
    /// Where it starts.
    pub start: State,
    /// Where it goes.
    pub goal: State,
}

impl Edge {
    /// As the message `~/get_available_transitions` lists.
    pub fn description(&self) -> msgs::TransitionDescription {
        msgs::TransitionDescription {
            transition: self.transition(),
            start_state: self.start.message(),
            goal_state: self.goal.message(),
        }
    }

    /// The transition alone.
    pub fn transition(&self) -> msgs::Transition {
        msgs::Transition {
            id: self.id,
            label: self.label.to_owned(),
        }
    }

    /// As `~/transition_event` publishes it, at `timestamp_ns`.
    pub fn event(&self, timestamp_ns: u64) -> msgs::TransitionEvent {
        msgs::TransitionEvent {
            timestamp: timestamp_ns,
            transition: self.transition(),
            start_state: self.start.message(),
            goal_state: self.goal.message(),
        }
    }
}

const SUCCESS: &str = "transition_success";
const FAILURE: &str = "transition_failure";
const ERROR: &str = "transition_error";

const fn edge(id: u8, label: &'static str, start: State, goal: State) -> Edge {
    Edge {
        id,
        label,
        start,
        goal,
    }
}

use State::{
    Activating, Active, CleaningUp, Configuring, Deactivating, ErrorProcessing, Finalized,
    Inactive, ShuttingDown, Unconfigured,
};

/// rcl_lifecycle's default machine, in its order of registration (`~/get_transition_graph`'s).
pub const GRAPH: [Edge; 25] = [
    edge(1, "configure", Unconfigured, Configuring),
    edge(10, SUCCESS, Configuring, Inactive),
    edge(11, FAILURE, Configuring, Unconfigured),
    edge(12, ERROR, Configuring, ErrorProcessing),
    edge(2, "cleanup", Inactive, CleaningUp),
    edge(20, SUCCESS, CleaningUp, Unconfigured),
    edge(21, FAILURE, CleaningUp, Inactive),
    edge(22, ERROR, CleaningUp, ErrorProcessing),
    edge(3, "activate", Inactive, Activating),
    edge(30, SUCCESS, Activating, Active),
    edge(31, FAILURE, Activating, Inactive),
    edge(32, ERROR, Activating, ErrorProcessing),
    edge(4, "deactivate", Active, Deactivating),
    edge(40, SUCCESS, Deactivating, Inactive),
    edge(41, FAILURE, Deactivating, Active),
    edge(42, ERROR, Deactivating, ErrorProcessing),
    edge(5, "shutdown", Unconfigured, ShuttingDown),
    edge(6, "shutdown", Inactive, ShuttingDown),
    edge(7, "shutdown", Active, ShuttingDown),
    edge(50, SUCCESS, ShuttingDown, Finalized),
    edge(51, FAILURE, ShuttingDown, Finalized),
    edge(52, ERROR, ShuttingDown, ErrorProcessing),
    edge(60, SUCCESS, ErrorProcessing, Unconfigured),
    edge(61, FAILURE, ErrorProcessing, Finalized),
    edge(62, ERROR, ErrorProcessing, Finalized),
];

/// The machine of one node.
#[derive(Debug)]
pub struct Machine {
    state: State,
}

impl Default for Machine {
    fn default() -> Self {
        Self {
            state: Unconfigured,
        }
    }
}

impl Machine {
    /// The state now.
    pub fn state(&self) -> State {
        self.state
    }

    /// The transitions from the state now (`~/get_available_transitions`).
    pub fn available(&self) -> impl Iterator<Item = &'static Edge> + '_ {
        GRAPH.iter().filter(|e| e.start == self.state)
    }

    /// Starts the transition `asked` (by its label when it has one, as rclcpp_lifecycle does,
    /// since `ros2 service call` leaves the id 0): the step into its transition state and what
    /// the node is to do; or why not.
    pub fn begin(&mut self, asked: &msgs::Transition) -> Result<(Edge, Step), String> {
        let found = match asked.label.is_empty() {
            true => self.available().find(|e| e.id == asked.id),
            false => self.available().find(|e| e.label == asked.label),
        };
        let edge = *found.ok_or_else(|| {
            let asked = match asked.label.is_empty() {
                true => format!("transition {}", asked.id),
                false => format!("'{}'", asked.label),
            };
            let valid: Vec<String> = self
                .available()
                .map(|e| format!("{} [{}]", e.label, e.id))
                .collect();
            format!(
                "no {asked} from {} (valid: {})",
                self.state.label(),
                match valid.is_empty() {
                    true => "none".to_owned(),
                    false => valid.join(", "),
                }
            )
        })?;
        let step = match edge.goal {
            Configuring => Step::Configure,
            CleaningUp => Step::Cleanup,
            Activating => Step::Activate,
            Deactivating => Step::Deactivate,
            ShuttingDown => Step::Shutdown,
            // From a primary state only public transitions lead on, and each to one of those.
            _ => return Err(format!("'{}' is not a public transition", edge.label)),
        };
        self.state = edge.goal;
        Ok((edge, step))
    }

    /// Ends the transition in progress with its callback's outcome: the step to its goal.
    /// Outside a transition there is nothing to end.
    pub fn finish(&mut self, succeeded: bool) -> Option<Edge> {
        let label = if succeeded { SUCCESS } else { FAILURE };
        let edge = *self.available().find(|e| e.label == label)?;
        self.state = edge.goal;
        Some(edge)
    }
}

/// What a managed node holds through its transitions: what its `configure` made, and whether it
/// is active. The steps every managed node takes alike; a node adds only what is its own (the
/// plant runs its ticks while active, the guard stops the hardware when deactivated).
#[derive(Debug)]
pub struct Managed<T> {
    configured: Option<T>,
    active: bool,
}

impl<T> Default for Managed<T> {
    fn default() -> Self {
        Self {
            configured: None,
            active: false,
        }
    }
}

impl<T> Managed<T> {
    /// What `configure` made, while the node is active.
    pub fn active(&mut self) -> Option<&mut T> {
        self.configured.as_mut().filter(|_| self.active)
    }

    /// What `configure` made, active or not.
    pub fn configured(&mut self) -> Option<&mut T> {
        self.configured.as_mut()
    }

    /// Carries out `step` (`configure` makes what configure makes), or says why it fails: what
    /// the step concerns, for the node to add its own part. Configure: what it made.
    /// Cleanup: nothing. Activate: what becomes active (not configured: an error). Deactivate
    /// and shutdown: what was active, to be stopped, if anything was.
    pub fn step(
        &mut self,
        step: Step,
        configure: impl FnOnce() -> Result<T, String>,
    ) -> Result<Option<&mut T>, String> {
        match step {
            Step::Configure => {
                self.active = false;
                Ok(Some(self.configured.insert(configure()?)))
            }
            Step::Cleanup => {
                self.active = false;
                self.configured = None;
                Ok(None)
            }
            Step::Activate => {
                let configured = self.configured.as_mut().ok_or("not configured")?;
                self.active = true;
                Ok(Some(configured))
            }
            Step::Deactivate | Step::Shutdown => Ok(self.leave_active()),
        }
    }

    /// Deactivates (or shuts down): what was active, to be stopped, if anything was.
    pub fn leave_active(&mut self) -> Option<&mut T> {
        let was_active = std::mem::take(&mut self.active);
        self.configured.as_mut().filter(|_| was_active)
    }
}

#[cfg(test)]
mod tests;
