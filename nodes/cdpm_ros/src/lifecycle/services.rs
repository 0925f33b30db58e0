//! A managed node's lifecycle on DDS: `~/change_state`, `~/get_state`,
//! `~/get_available_states`, `~/get_available_transitions`, `~/get_transition_graph` (the
//! request–reply mapping of our parameter services, which `ros2 lifecycle` uses) and
//! `~/transition_event` (reliable, volatile, depth 10, as rcl publishes it).
//!
//! One task owns the [`Machine`] and answers the queries at once; a `change_state` that may go
//! on becomes a [`Pending`] for the node's body, which carries the step out and reports how it
//! went. Requests come one at a time: another `change_state` while a callback runs is refused,
//! as rclcpp refuses one from a transition state. Unlike Jazzy's rcl, each event carries its
//! transition and a timestamp (ns of the node's clock).

use std::collections::VecDeque;

use cdpm_msgs::RosMessage;
use cdpm_msgs::lifecycle_msgs::{
    ChangeStateRequest, ChangeStateResponse, EmptyRequest, GetAvailableStatesResponse,
    GetAvailableTransitionsResponse, GetStateResponse, Transition, TransitionEvent, service_type,
};
use futures::StreamExt;
use ros2_client::RmwRequestId;
use ros2_client::dds::Server;
use tokio::sync::{mpsc, oneshot};

use super::{Edge, GRAPH, Machine, STATES, Step};
use crate::clock::RosClock;
use crate::logging::NodeLog;
use crate::param_services::private_server;
use crate::qos::Purpose;
use crate::throttle::Throttle;

/// A transition for the node's body to carry out.
#[derive(Debug)]
pub struct Pending {
    step: Step,
    /// The transition's label, e.g. `configure`.
    label: &'static str,
    /// Asked by the node's own `autostart`, not by a request.
    autostart: bool,
    outcome: oneshot::Sender<Result<(), String>>,
}

impl Pending {
    /// What to do.
    pub fn step(&self) -> Step {
        self.step
    }

    /// Reports how it went. A failure under `autostart` is the node's end, since it cannot come
    /// up by itself: returned as the error; a requested transition that failed is answered
    /// `success: false` and the node waits for the next.
    pub fn finish(self, outcome: Result<(), String>) -> Result<(), String> {
        let fatal = match (&outcome, self.autostart) {
            (Err(e), true) => Some(format!("{}: {e}", self.label)),
            _ => None,
        };
        // The services' task ends only with the node.
        self.outcome.send(outcome).ok();
        fatal.map_or(Ok(()), Err)
    }
}

/// What a node's body holds of its lifecycle: the transitions it is to carry out.
#[derive(Debug)]
pub struct Lifecycle {
    pending: mpsc::Receiver<Pending>,
}

impl Lifecycle {
    /// The next transition; `None` once the services are gone.
    ///
    /// Cancel-safe: a `select!` branch may drop it without losing a transition.
    pub async fn next(&mut self) -> Option<Pending> {
        self.pending.recv().await
    }
}

type Servers = (
    Server<ChangeStateRequest, ChangeStateResponse>,
    Server<EmptyRequest, GetStateResponse>,
    Server<EmptyRequest, GetAvailableStatesResponse>,
    Server<EmptyRequest, GetAvailableTransitionsResponse>,
    Server<EmptyRequest, GetAvailableTransitionsResponse>,
);

/// Creates the services and `~/transition_event` of `node`: the body's handle, and the task
/// that serves them. With `autostart` the task configures and activates the node at once, as a
/// lifecycle manager with autostart would.
pub(crate) fn create(
    node: &mut ros2_client::Node,
    autostart: bool,
    clock: RosClock,
    log: NodeLog,
) -> Result<(Lifecycle, impl Future<Output = ()> + Send + 'static), String> {
    let servers: Servers = (
        private_server(node, "change_state", &service_type("ChangeState"))?,
        private_server(node, "get_state", &service_type("GetState"))?,
        private_server(
            node,
            "get_available_states",
            &service_type("GetAvailableStates"),
        )?,
        private_server(
            node,
            "get_available_transitions",
            &service_type("GetAvailableTransitions"),
        )?,
        private_server(
            node,
            "get_transition_graph",
            &service_type("GetAvailableTransitions"),
        )?,
    );
    let name = ros2_client::Name::new(&node.fully_qualified_name(), "transition_event")
        .map_err(|e| format!("~/transition_event: {e:?}"))?;
    // rcl's default publisher QoS: reliable, volatile, keep-last 10.
    let qos = Purpose::Command.publisher();
    let topic = node
        .create_topic(&name, TransitionEvent::type_name(), &qos)
        .map_err(|e| format!("~/transition_event: {e}"))?;
    let events = node
        .create_publisher(&topic, Some(qos))
        .map_err(|e| format!("~/transition_event: {e}"))?;
    let (to_body, pending) = mpsc::channel(1);
    let autostart = match autostart {
        true => VecDeque::from(["configure", "activate"]),
        false => VecDeque::new(),
    };
    let task = Task {
        machine: Machine::default(),
        events,
        to_body,
        clock,
        log,
        autostart,
    };
    Ok((Lifecycle { pending }, task.serve(servers)))
}

/// A transition whose callback runs: who asked (none: autostart), and its outcome to come.
struct InFlight {
    asked_by: Option<RmwRequestId>,
    outcome: oneshot::Receiver<Result<(), String>>,
}

struct Task {
    machine: Machine,
    events: ros2_client::Publisher<TransitionEvent>,
    to_body: mpsc::Sender<Pending>,
    clock: RosClock,
    log: NodeLog,
    /// Transitions `autostart` still has to ask for.
    autostart: VecDeque<&'static str>,
}

impl Task {
    async fn serve(mut self, servers: Servers) {
        let (change, get, states, transitions, graph) = &servers;
        let mut change_requests = change.receive_request_stream();
        let mut get_requests = get.receive_request_stream();
        let mut states_requests = states.receive_request_stream();
        let mut transitions_requests = transitions.receive_request_stream();
        let mut graph_requests = graph.receive_request_stream();
        // Anyone may ask anything at any rate: what is said of bad requests is throttled.
        let mut warnings = Throttle::default();
        let mut in_flight: Option<InFlight> = None;
        loop {
            if in_flight.is_none()
                && let Some(label) = self.autostart.pop_front()
            {
                let asked = Transition {
                    id: 0,
                    label: label.to_owned(),
                };
                in_flight = self.begin(&asked, None).await.ok();
            }
            let sent = tokio::select! {
                request = change_requests.next() => match request {
                    Some(Ok((id, request))) => match in_flight {
                        Some(_) => {
                            warnings.warn(&self.log, format_args!("~/change_state refused: a transition is in progress"));
                            change.async_send_response(id, ChangeStateResponse { success: false }).await
                        }
                        None => match self.begin(&request.transition, Some(id)).await {
                            Ok(started) => { in_flight = Some(started); Ok(()) }
                            Err(refused) => {
                                warnings.warn(&self.log, format_args!("~/change_state refused: {refused}"));
                                change.async_send_response(id, ChangeStateResponse { success: false }).await
                            }
                        },
                    },
                    Some(Err(e)) => { warnings.warn(&self.log, format_args!("~/change_state: {e}")); Ok(()) }
                    None => break,
                },
                request = get_requests.next() => match request {
                    Some(Ok((id, _))) => get.async_send_response(id, GetStateResponse { current_state: self.machine.state().message() }).await,
                    Some(Err(e)) => { warnings.warn(&self.log, format_args!("~/get_state: {e}")); Ok(()) }
                    None => break,
                },
                request = states_requests.next() => match request {
                    Some(Ok((id, _))) => states.async_send_response(id, GetAvailableStatesResponse { available_states: STATES.iter().map(|s| s.message()).collect() }).await,
                    Some(Err(e)) => { warnings.warn(&self.log, format_args!("~/get_available_states: {e}")); Ok(()) }
                    None => break,
                },
                request = transitions_requests.next() => match request {
                    Some(Ok((id, _))) => transitions.async_send_response(id, GetAvailableTransitionsResponse { available_transitions: self.machine.available().map(Edge::description).collect() }).await,
                    Some(Err(e)) => { warnings.warn(&self.log, format_args!("~/get_available_transitions: {e}")); Ok(()) }
                    None => break,
                },
                request = graph_requests.next() => match request {
                    Some(Ok((id, _))) => graph.async_send_response(id, GetAvailableTransitionsResponse { available_transitions: GRAPH.iter().map(Edge::description).collect() }).await,
                    Some(Err(e)) => { warnings.warn(&self.log, format_args!("~/get_transition_graph: {e}")); Ok(()) }
                    None => break,
                },
                outcome = async { (&mut in_flight.as_mut().expect("guarded").outcome).await }, if in_flight.is_some() => {
                    let asked_by = in_flight.take().and_then(|f| f.asked_by);
                    // A body that dropped the transition did not carry it out.
                    let outcome = outcome.unwrap_or_else(|_| Err("the node did not carry it out".into()));
                    let success = self.end(outcome);
                    match asked_by {
                        Some(id) => change.async_send_response(id, ChangeStateResponse { success }).await,
                        None => Ok(()),
                    }
                }
            };
            if let Err(e) = sent {
                warnings.warn(
                    &self.log,
                    format_args!("lifecycle service: the answer was not sent: {e:?}"),
                );
            }
        }
    }

    /// Starts `asked`: into its transition state, said on `~/transition_event`, and handed to
    /// the body; or why not.
    async fn begin(
        &mut self,
        asked: &Transition,
        asked_by: Option<RmwRequestId>,
    ) -> Result<InFlight, String> {
        let (edge, step) = self.machine.begin(asked)?;
        self.announce(&edge);
        let (outcome_sender, outcome) = oneshot::channel();
        let pending = Pending {
            step,
            label: edge.label,
            autostart: asked_by.is_none(),
            outcome: outcome_sender,
        };
        // A body that is gone drops the outcome's sender: the transition fails when it is read.
        self.to_body.send(pending).await.ok();
        Ok(InFlight { asked_by, outcome })
    }

    /// Ends the transition in progress with `outcome`; whether it succeeded.
    fn end(&mut self, outcome: Result<(), String>) -> bool {
        let success = outcome.is_ok();
        let Some(edge) = self.machine.finish(success) else {
            return false;
        };
        self.announce(&edge);
        let asked = GRAPH
            .iter()
            .find(|e| e.goal == edge.start)
            .map_or("", |e| e.label);
        match outcome {
            Ok(()) => self.log.info(format!("{asked}: {}", edge.goal.label())),
            Err(e) => {
                // Autostart asks no more once a step of it failed.
                self.autostart.clear();
                self.log
                    .warn(format!("{asked} failed: {e}; {}", edge.goal.label()));
            }
        }
        success
    }

    fn announce(&self, edge: &Edge) {
        let now = u64::try_from(self.clock.now().to_nanos()).unwrap_or(0);
        if let Err(e) = self.events.publish(edge.event(now)) {
            self.log
                .debug(format!("~/transition_event not published: {e:?}"));
        }
    }
}
