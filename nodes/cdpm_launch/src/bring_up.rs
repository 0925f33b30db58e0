//! The launcher resets the plant's e-stop when the run starts, as an operator presses reset
//! after power-up, and says so. It does it from a participant of its own: a participant does
//! not hear its own samples, and composed nodes share the launcher's.

use std::time::Duration;

use cdpm_msgs::sensor_msgs::JointState;
use cdpm_msgs::std_srvs::{TriggerRequest, TriggerResponse, trigger_type};
use cdpm_nodes::plant::STILL_LISTENING;
use cdpm_ros::args::RosArgs;
use cdpm_ros::{RosContext, RosNode, names};
use futures::StreamExt;

/// How long the plant's reset service may take to appear and answer.
const RESET_LIMIT: Duration = Duration::from_secs(30);
/// How long one request may go unanswered before it is sent again.
const RESET_RETRY: Duration = Duration::from_millis(500);

/// Calls `<plant>/reset_estop` once the plant serves it; what the plant answered, or why
/// there was no answer.
pub async fn reset_estop(namespace: &str, plant: &str) -> Result<String, String> {
    let context = RosContext::from_process_environment().map_err(|e| e.to_string())?;
    let mut node = RosNode::<()>::start(&context, "cdpm_launch", &RosArgs::in_namespace(namespace))
        .map_err(|e| e.to_string())?;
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
                answered = tokio::time::timeout(RESET_RETRY, call) => match answered {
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
                _ = tokio::time::sleep(RESET_RETRY) => {}
                _ = ticking.next() => break None,
            }
        }
    };
    let result = match tokio::time::timeout(RESET_LIMIT, asking).await {
        Err(_) => Err(format!(
            "{service} did not answer within {} s{}",
            RESET_LIMIT.as_secs(),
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
    };
    node.shutdown().await;
    result
}
