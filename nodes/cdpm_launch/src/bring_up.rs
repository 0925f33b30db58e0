//! The launcher brings the graph up as an operator does after power-up: each managed node
//! configured and activated through its lifecycle services (`cdpm_kinematics` first, then the
//! plant or the command guard, so that nothing is missed when the robot starts), then the
//! simulated plant's e-stop reset; it says what it did. A real robot's guard stays latched
//! for a person who sees the robot. It does it from a participant of its own: a participant
//! does not hear its own samples, and composed nodes share the launcher's.

use std::time::Duration;

use cdpm_msgs::lifecycle_msgs::{
    ChangeStateRequest, ChangeStateResponse, EmptyRequest, GetStateResponse, Transition,
    service_type,
};
use cdpm_msgs::sensor_msgs::JointState;
use cdpm_msgs::std_srvs::{TriggerRequest, TriggerResponse, trigger_type};
use cdpm_nodes::plant::STILL_LISTENING;
use cdpm_ros::args::RosArgs;
use cdpm_ros::lifecycle::State;
use cdpm_ros::{RosContext, RosNode, names};
use futures::StreamExt;

/// How long a node's services may take to appear and bring it up, and the plant's reset.
const LIMIT: Duration = Duration::from_secs(30);
/// How long one request may go unanswered before it is sent again.
const RETRY: Duration = Duration::from_millis(500);

/// What bringing the graph up did.
pub struct BroughtUp {
    /// What the plant said to its reset, or why it did not answer; none without a reset.
    pub reset: Option<Result<String, String>>,
}

/// Activates `nodes` (fully qualified), one after the other, then resets the e-stop of
/// `reset_plant` if given. An error names the node that did not come up.
pub async fn bring_up(
    namespace: &str,
    nodes: &[String],
    reset_plant: Option<&str>,
) -> Result<BroughtUp, String> {
    let context = RosContext::from_process_environment().map_err(|e| e.to_string())?;
    let mut node = RosNode::<()>::start(&context, "cdpm_launch", &RosArgs::in_namespace(namespace))
        .map_err(|e| e.to_string())?;
    let result = async {
        for target in nodes {
            activate(&mut node, target).await?;
        }
        let reset = match reset_plant {
            Some(plant) => Some(reset_estop(&mut node, plant).await),
            None => None,
        };
        Ok(BroughtUp { reset })
    }
    .await;
    node.shutdown().await;
    result
}

/// Configures and activates `target` from whatever primary state it is in.
async fn activate(node: &mut RosNode<()>, target: &str) -> Result<(), String> {
    let get_state = node.client::<EmptyRequest, GetStateResponse>(
        &format!("{target}/get_state"),
        &service_type("GetState"),
    )?;
    let change_state = node.client::<ChangeStateRequest, ChangeStateResponse>(
        &format!("{target}/change_state"),
        &service_type("ChangeState"),
    )?;
    let state_now = async || loop {
        match tokio::time::timeout(RETRY, get_state.async_call_service(EmptyRequest::default()))
            .await
        {
            Ok(Ok(answer)) => return State::from_id(answer.current_state.id),
            Ok(Err(_)) => tokio::time::sleep(RETRY).await,
            // Unanswered (one end may not have matched the other yet): asked again.
            Err(_) => {}
        }
    };
    let asking = async {
        // Once discovery has matched both services, so that little is lost; what is (an answer
        // written before the node matched us) is asked again, each change only after the state
        // says it is still to make, so a lost answer is no second transition.
        get_state.wait_for_service(node.inner()).await;
        change_state.wait_for_service(node.inner()).await;
        loop {
            let from = state_now().await;
            let label = match from {
                Some(State::Unconfigured) => "configure",
                Some(State::Inactive) => "activate",
                Some(State::Active) => return Ok(()),
                Some(State::Finalized) => return Err(format!("{target} is finalized")),
                // A transition runs: its end is asked for again shortly.
                _ => {
                    tokio::time::sleep(RETRY / 10).await;
                    continue;
                }
            };
            let request = ChangeStateRequest {
                transition: Transition {
                    id: 0,
                    label: label.to_owned(),
                },
            };
            let answer =
                tokio::time::timeout(RETRY, change_state.async_call_service(request)).await;
            // A refusal counts only if the node is still where it was asked from: a request
            // sent again while the first was still on its way is refused once that one is made.
            if let Ok(Ok(ChangeStateResponse { success: false })) = answer
                && state_now().await == from
            {
                return Err(format!("{target}: {label} failed (its log says why)"));
            }
        }
    };
    tokio::time::timeout(LIMIT, asking).await.map_err(|_| {
        format!(
            "{target} did not come up within {} s: are its lifecycle services there?",
            LIMIT.as_secs()
        )
    })?
}

/// Calls `<plant>/reset_estop` once the plant serves it; what the plant answered, or why
/// there was no answer.
async fn reset_estop(node: &mut RosNode<()>, plant: &str) -> Result<String, String> {
    let service = format!("{plant}/reset_estop");
    let client = node.client::<TriggerRequest, TriggerResponse>(&service, &trigger_type())?;
    // The plant ticks only once reset: its first joint_states says a reset landed.
    let ticks = node.subscription::<JointState>(&names::JOINT_STATES)?;
    let mut ticking = std::pin::pin!(ticks.decoded(node.log()));
    // A request sent while discovery is still matching the plant's reader with ours is lost
    // or refused by DDS: asked again until it answers, and again while the plant still listens
    // for a standing e-stop. Never once the plant ticks: an answer lost on the way, asked
    // again then, could release an e-stop an operator has pressed since.
    let mut last_error = None;
    let asking = async {
        loop {
            let call = client.async_call_service(TriggerRequest::default());
            tokio::select! {
                answered = tokio::time::timeout(RETRY, call) => match answered {
                    Ok(Ok(answer)) if !answer.message.starts_with(STILL_LISTENING) => {
                        break Some(answer);
                    }
                    Ok(Ok(_)) => {}
                    Ok(Err(e)) => last_error = Some(format!("{e:?}")),
                    Err(_) => continue, // no answer within the retry period: ask again now
                },
                _ = ticking.next() => break None,
            }
            tokio::select! {
                _ = tokio::time::sleep(RETRY) => {}
                _ = ticking.next() => break None,
            }
        }
    };
    match tokio::time::timeout(LIMIT, asking).await {
        Err(_) => Err(format!(
            "{service} did not answer within {} s{}",
            LIMIT.as_secs(),
            last_error.map_or(String::new(), |e| format!(" (last error: {e})"))
        )),
        Ok(None) => Ok("released (the plant ticks; its answer did not come)".into()),
        Ok(Some(TriggerResponse {
            success: true,
            message,
        })) => Ok(message),
        Ok(Some(TriggerResponse {
            success: false,
            message,
        })) => Err(message),
    }
}
