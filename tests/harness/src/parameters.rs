//! A client of a node's parameter services, as `ros2 param` is (the rcl_interfaces services in
//! the "enhanced" request–reply mapping of Fast DDS, ROS 2's default middleware).

use std::time::Duration;

use ros2_client::dds::{Client, ServiceMapping};
use ros2_client::parameters::raw;
use ros2_client::rcl_interfaces::{SetParametersRequest, SetParametersResponse};
use ros2_client::{Message, Name, ParameterValue, QosProfile, ServiceTypeName};

/// How long a service may take to appear and answer.
const SERVICE_LIMIT: Duration = Duration::from_secs(20);

/// A client of the rcl_interfaces service `service` (fully qualified) of type `type_name`.
pub fn client<Req: Message + Clone + 'static, Resp: Message + 'static>(
    node: &mut ros2_client::Node,
    service: &str,
    type_name: &str,
) -> Client<Req, Resp> {
    let qos = QosProfile::publisher_default();
    node.create_client(
        ServiceMapping::Enhanced,
        &Name::parse(service).unwrap_or_else(|e| panic!("{service}: {e:?}")),
        &ServiceTypeName::new("rcl_interfaces", type_name),
        qos.clone(),
        qos,
    )
    .unwrap_or_else(|e| panic!("a client of {service}: {e}"))
}

/// How long one request may go unanswered before it is sent again.
const RETRY: Duration = Duration::from_millis(500);

/// The answer to `request`, once the service is there. Matched is not enough: a request sent
/// while discovery still completes the other side's match can be lost, so it is sent again
/// until answered (every request here is one that may be repeated).
pub async fn call<Req: Message + Clone + 'static, Resp: Message + 'static>(
    client: &Client<Req, Resp>,
    node: &ros2_client::Node,
    request: Req,
) -> Resp {
    tokio::time::timeout(SERVICE_LIMIT, async {
        client.wait_for_service(node).await;
        loop {
            let call = client.async_call_service(request.clone());
            match tokio::time::timeout(RETRY, call).await {
                Ok(Ok(answer)) => break answer,
                // Refused by DDS before the match is complete: a moment, then again.
                Ok(Err(_)) => tokio::time::sleep(RETRY).await,
                Err(_) => {}
            }
        }
    })
    .await
    .expect("service answered within 20 s")
}

/// Sets parameter `name` of the node `node_fqn` to `value`, as `ros2 param set` does; the
/// reason if it is refused.
pub async fn set(
    tool: &mut ros2_client::Node,
    node_fqn: &str,
    name: &str,
    value: ParameterValue,
) -> Result<(), String> {
    let set: Client<SetParametersRequest, SetParametersResponse> =
        client(tool, &format!("{node_fqn}/set_parameters"), "SetParameters");
    let parameter = vec![raw::Parameter {
        name: name.to_owned(),
        value: value.into(),
    }];
    let results = call(&set, tool, SetParametersRequest { parameter })
        .await
        .results;
    match &results[..] {
        [result] if result.successful => Ok(()),
        [result] => Err(result.reason.clone()),
        _ => Err(format!("{} results for one parameter", results.len())),
    }
}
