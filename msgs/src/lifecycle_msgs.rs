//! `lifecycle_msgs`: the states and transitions of a managed node, its `transition_event`, and
//! the requests and responses of its five lifecycle services (ROS 2 Jazzy).

use serde::{Deserialize, Serialize};

use crate::ros_message;

/// `lifecycle_msgs/msg/State`: a state of the lifecycle machine (ids as in `State.msg`).
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct State {
    /// One of the `PRIMARY_STATE_*` or `TRANSITION_STATE_*` ids.
    pub id: u8,
    /// Its label, e.g. `unconfigured`.
    pub label: String,
}

/// `lifecycle_msgs/msg/Transition`: a transition between states (ids as in `Transition.msg`).
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Transition {
    /// One of the `TRANSITION_*` ids.
    pub id: u8,
    /// Its label, e.g. `configure`; in a request, when not empty, it wins over the id.
    pub label: String,
}

/// `lifecycle_msgs/msg/TransitionDescription`: a transition with where it starts and ends.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct TransitionDescription {
    /// The transition.
    pub transition: Transition,
    /// The state it leaves.
    pub start_state: State,
    /// The state it reaches.
    pub goal_state: State,
}

/// `lifecycle_msgs/msg/TransitionEvent`: one step of the machine, on `~/transition_event`.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct TransitionEvent {
    /// When, in ns of the node's clock.
    pub timestamp: u64,
    /// The transition that made the step.
    pub transition: Transition,
    /// The state left.
    pub start_state: State,
    /// The state reached.
    pub goal_state: State,
}

ros_message!(State, "lifecycle_msgs", "State");
ros_message!(Transition, "lifecycle_msgs", "Transition");
ros_message!(
    TransitionDescription,
    "lifecycle_msgs",
    "TransitionDescription"
);
ros_message!(TransitionEvent, "lifecycle_msgs", "TransitionEvent");

/// An empty service request, which ROS 2 carries as one unused byte (an IDL struct needs a
/// member): `GetState`, `GetAvailableStates` and `GetAvailableTransitions` ask with it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct EmptyRequest {
    /// Always 0.
    pub structure_needs_at_least_one_member: u8,
}

/// `lifecycle_msgs/srv/ChangeState` request.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct ChangeStateRequest {
    /// The transition asked for.
    pub transition: Transition,
}

/// `lifecycle_msgs/srv/ChangeState` response.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct ChangeStateResponse {
    /// Whether the transition was made and its callback succeeded.
    pub success: bool,
}

/// `lifecycle_msgs/srv/GetState` response.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct GetStateResponse {
    /// The state now.
    pub current_state: State,
}

/// `lifecycle_msgs/srv/GetAvailableStates` response.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct GetAvailableStatesResponse {
    /// Every state of the machine.
    pub available_states: Vec<State>,
}

/// `lifecycle_msgs/srv/GetAvailableTransitions` response (also `~/get_transition_graph`'s).
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct GetAvailableTransitionsResponse {
    /// The transitions.
    pub available_transitions: Vec<TransitionDescription>,
}

impl ros2_client::Message for EmptyRequest {}
impl ros2_client::Message for ChangeStateRequest {}
impl ros2_client::Message for ChangeStateResponse {}
impl ros2_client::Message for GetStateResponse {}
impl ros2_client::Message for GetAvailableStatesResponse {}
impl ros2_client::Message for GetAvailableTransitionsResponse {}

/// The service type `lifecycle_msgs/srv/<name>`, as ros2-client needs it.
pub fn service_type(name: &str) -> ros2_client::ServiceTypeName {
    ros2_client::ServiceTypeName::new("lifecycle_msgs", name)
}
