//! The launcher resets the plant's e-stop when the run starts, as an operator presses reset
//! after power-up, and says so. It does it from a participant of its own: a participant does
//! not hear its own samples, and composed nodes share the launcher's.

use std::time::Duration;

use cdpm_msgs::std_srvs::{TriggerRequest, TriggerResponse, trigger_type};
use cdpm_ros::args::RosArgs;
use cdpm_ros::node::NodeSetup;
use cdpm_ros::{RosContext, RosNode};

/// How long the plant's reset service may take to appear and answer.
const RESET_LIMIT: Duration = Duration::from_secs(30);
/// How long one request may go unanswered before it is sent again.
const RESET_RETRY: Duration = Duration::from_millis(500);

/// Calls `<plant>/reset_estop` once the plant serves it; what the plant answered, or why
/// there was no answer.
pub async fn reset_estop(namespace: &str, plant: &str) -> Result<String, String> {
    let context = RosContext::from_process_environment().map_err(|e| e.to_string())?;
    // With graph events: `wait_for_service` needs them.
    let mut node: RosNode<()> =
        NodeSetup::resolve("cdpm_launch", &RosArgs::in_namespace(namespace))
            .and_then(|setup| setup.graph_events(true).start(&context))
            .map_err(|e| e.to_string())?;
    let service = format!("{plant}/reset_estop");
    let client = node.client::<TriggerRequest, TriggerResponse>(&service, &trigger_type())?;
    // A request sent while discovery is still matching the plant's reader with ours can be
    // lost; asked again until it answers (a second reset of a released e-stop does nothing).
    let answer = tokio::time::timeout(RESET_LIMIT, async {
        client.wait_for_service(node.inner()).await;
        loop {
            let call = client.async_call_service(TriggerRequest::default());
            if let Ok(answer) = tokio::time::timeout(RESET_RETRY, call).await {
                break answer;
            }
        }
    })
    .await;
    let result = match answer {
        Err(_) => Err(format!(
            "{service} did not answer within {} s",
            RESET_LIMIT.as_secs()
        )),
        Ok(Err(e)) => Err(format!("{service}: {e:?}")),
        Ok(Ok(TriggerResponse {
            success: true,
            message,
        })) => Ok(message),
        Ok(Ok(TriggerResponse {
            success: false,
            message,
        })) => Err(message),
    };
    node.shutdown().await;
    result
}
