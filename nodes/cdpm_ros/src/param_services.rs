//! The six ROS 2 parameter services (`ros2 param get/set/list/describe/dump` talk to them) and
//! `/parameter_events`, served from the node's typed parameters.
//!
//! We serve them ourselves rather than through ros2-client's, so that `describe` reports each
//! parameter's description, range, choices and whether it is read-only, and so that every set is
//! checked like a start-up value and rebuilds the whole config, which must pass as an update of
//! the running one ([`NodeConfig::validate_as_update`]) before anything changes. Only parameters
//! declared `live` (and `use_sim_time`) may change while the node runs; the others answer why not.

use std::sync::{Arc, Mutex};

use futures::StreamExt;
use ros2_client::dds::rustdds::Topic;
use ros2_client::dds::{Publisher, Server, ServiceMapping};
use ros2_client::parameters::raw;
use ros2_client::rcl_interfaces::{
    DescribeParametersRequest, DescribeParametersResponse, GetParameterTypesRequest,
    GetParameterTypesResponse, GetParametersRequest, GetParametersResponse, ListParametersRequest,
    ListParametersResponse, ListParametersResult, SetParametersAtomicallyResponse,
    SetParametersRequest, SetParametersResponse,
};
use ros2_client::{Name, ParameterValue as WireValue, ServiceTypeName};
use tokio::sync::watch;

use crate::clock::RosClock;
use crate::logging::NodeLog;
use crate::params::{NodeConfig, ParamValue, Parameters, Range};

/// A node's parameters as the services see them, with the config they build.
pub struct ParameterState<C> {
    node: String,
    parameters: Mutex<Parameters>,
    config: watch::Sender<C>,
    clock: RosClock,
}

fn wire(value: Option<ParamValue>) -> raw::ParameterValue {
    value.map_or(WireValue::NotSet, WireValue::from).into()
}

fn outcome(result: Result<(), String>) -> raw::SetParametersResult {
    match result {
        Ok(()) => raw::SetParametersResult {
            successful: true,
            reason: String::new(),
        },
        Err(reason) => raw::SetParametersResult {
            successful: false,
            reason,
        },
    }
}

impl<C: NodeConfig> ParameterState<C> {
    /// The state of node `node` (fully qualified name), starting from `parameters`.
    pub fn new(
        node: &str,
        parameters: Parameters,
        config: watch::Sender<C>,
        clock: RosClock,
    ) -> Self {
        Self {
            node: node.to_owned(),
            parameters: Mutex::new(parameters),
            config,
            clock,
        }
    }

    fn current(&self) -> Parameters {
        self.parameters
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clone()
    }

    /// Values of `names`, or none at all if one is not declared (rclcpp answers an undeclared
    /// name with an empty response).
    pub fn get(&self, names: &[String]) -> Vec<raw::ParameterValue> {
        let current = self.current();
        names
            .iter()
            .map(|name| current.value(name).map(|v| wire(Some(v))))
            .collect::<Option<_>>()
            .unwrap_or_default()
    }

    /// Type codes of `names`, or none at all if one is not declared.
    pub fn types(&self, names: &[String]) -> Vec<u8> {
        self.get(names).into_iter().map(|v| v.ptype).collect()
    }

    /// `parameters` with the changes applied and the config they make, checked as an update of
    /// the running config; or why not.
    fn changed(
        &self,
        mut parameters: Parameters,
        changes: &[raw::Parameter],
    ) -> Result<(Parameters, C), String> {
        for change in changes {
            let name = change.name.as_str();
            if parameters.value(name).is_none() {
                return Err(format!(
                    "parameter '{name}' is not declared by {}",
                    self.node
                ));
            }
            if parameters.is_safety(name) && !parameters.is_live(name) {
                return Err(format!(
                    "parameter '{name}' is a safety parameter, fixed while {} runs; to change it \
                     live, name it in live_parameters at start",
                    self.node
                ));
            }
            if !parameters.is_live(name) {
                return Err(format!(
                    "parameter '{name}' is fixed while {} runs; set it at start (-p or --params-file)",
                    self.node
                ));
            }
            let value = ParamValue::try_from(WireValue::from(change.value.clone()))?;
            parameters
                .set("parameter service", &self.node, name, value)
                .map_err(|e| e.to_string())?;
        }
        let config = C::from_parameters(&parameters).map_err(|e| e.to_string())?;
        config
            .validate_as_update(&self.config.borrow())
            .map_err(|e| e.to_string())?;
        Ok((parameters, config))
    }

    fn commit(&self, parameters: Parameters, config: C) {
        self.clock.set_use_sim_time(parameters.use_sim_time());
        *self.parameters.lock().unwrap_or_else(|e| e.into_inner()) = parameters;
        self.config.send_replace(config);
    }

    /// Sets each parameter on its own, as `SetParameters` does; returns one result per change.
    pub fn set(&self, changes: &[raw::Parameter]) -> Vec<raw::SetParametersResult> {
        changes
            .iter()
            .map(|change| {
                outcome(
                    self.changed(self.current(), std::slice::from_ref(change))
                        .map(|(parameters, config)| self.commit(parameters, config)),
                )
            })
            .collect()
    }

    /// Sets all or none.
    pub fn set_atomically(&self, changes: &[raw::Parameter]) -> raw::SetParametersResult {
        outcome(
            self.changed(self.current(), changes)
                .map(|(p, c)| self.commit(p, c)),
        )
    }

    /// Names as rclcpp lists them: with no prefixes, those with fewer than `depth` `.`
    /// separators (`depth` 0: all); with prefixes, each prefix itself and the names under it
    /// whose rest, its leading `.` included, has fewer than `depth` separators.
    pub fn list(&self, prefixes: &[String], depth: u64) -> ListParametersResult {
        let current = self.current();
        let recursive = prefixes.is_empty() && depth == 0;
        let within = |rest: &str| recursive || (rest.matches('.').count() as u64) < depth;
        let mut result = ListParametersResult {
            names: vec![],
            prefixes: vec![],
        };
        for name in current.names() {
            let listed = if prefixes.is_empty() {
                within(name)
            } else {
                prefixes.iter().any(|prefix| {
                    name == prefix
                        || name
                            .strip_prefix(prefix.as_str())
                            .filter(|rest| rest.starts_with('.'))
                            .is_some_and(within)
                })
            };
            if listed {
                result.names.push(name.to_owned());
                if let Some((prefix, _)) = name.rsplit_once('.')
                    && !result.prefixes.iter().any(|p| p == prefix)
                {
                    result.prefixes.push(prefix.to_owned());
                }
            }
        }
        result
    }

    /// Descriptors of `names`: type, description, range, choices, read-only; none at all if
    /// one is not declared.
    pub fn describe(&self, names: &[String]) -> Vec<raw::ParameterDescriptor> {
        let current = self.current();
        if names.iter().any(|name| current.value(name).is_none()) {
            return Vec::new();
        }
        names
            .iter()
            .map(|name| {
                let spec = current.specs().iter().find(|s| s.name == name);
                let mut descriptor = raw::ParameterDescriptor {
                    name: name.clone(),
                    r#type: wire(current.value(name)).ptype,
                    description: String::new(),
                    additional_constraints: String::new(),
                    read_only: !current.is_live(name),
                    dynamic_typing: false,
                    floating_point_range: vec![],
                    integer_range: vec![],
                };
                match spec {
                    None if name == crate::params::USE_SIM_TIME => {
                        descriptor.description = "run on /clock instead of wall time".to_owned();
                    }
                    None if name == crate::params::LIVE_PARAMETERS => {
                        descriptor.description =
                            "the safety parameters that may change while the node runs".to_owned();
                    }
                    None if name == crate::params::JOINT_STATES_WRITER => {
                        descriptor.description = "the node whose joint_states are taken per \
                            tick, from any publisher (empty: the plant)"
                            .to_owned();
                    }
                    None => {}
                    Some(spec) => {
                        descriptor.description = spec.description.to_owned();
                        if !spec.choices.is_empty() {
                            descriptor.additional_constraints =
                                format!("one of: {}", spec.choices.join(", "));
                        }
                        match spec.range {
                            Some(Range::Double { min, max }) => {
                                descriptor.floating_point_range = vec![raw::FloatingPointRange {
                                    from_value: min,
                                    to_value: max,
                                    step: 0.0,
                                }];
                            }
                            Some(Range::Integer { min, max }) => {
                                descriptor.integer_range = vec![raw::IntegerRange {
                                    from_value: min,
                                    to_value: max,
                                    step: 0,
                                }];
                            }
                            None => {}
                        }
                    }
                }
                descriptor
            })
            .collect()
    }
}

/// A server of `node`'s own service `~/<service>` of type `type_name`, in the request–reply
/// mapping `ros2 service call` uses with Fast DDS, ROS 2's default middleware.
pub(crate) fn private_server<Req, Resp>(
    node: &mut ros2_client::Node,
    service: &str,
    type_name: &ServiceTypeName,
) -> Result<Server<Req, Resp>, String>
where
    Req: ros2_client::Message + Clone + 'static,
    Resp: ros2_client::Message + 'static,
{
    let name = Name::new(&node.fully_qualified_name(), service)
        .map_err(|e| format!("service ~/{service}: {e:?}"))?;
    let qos = crate::qos::Purpose::Status.publisher();
    node.create_server(ServiceMapping::Enhanced, &name, type_name, qos.clone(), qos)
        .map_err(|e| format!("service ~/{service}: {e}"))
}

/// The six servers and the events publisher of one node.
pub struct ParameterServices {
    get: Server<GetParametersRequest, GetParametersResponse>,
    types: Server<GetParameterTypesRequest, GetParameterTypesResponse>,
    set: Server<SetParametersRequest, SetParametersResponse>,
    set_atomically: Server<SetParametersRequest, SetParametersAtomicallyResponse>,
    list: Server<ListParametersRequest, ListParametersResponse>,
    describe: Server<DescribeParametersRequest, DescribeParametersResponse>,
    events: Publisher<raw::ParameterEvent>,
}

impl ParameterServices {
    /// Creates the services `<node>/get_parameters` … `<node>/describe_parameters`.
    pub fn create(node: &mut ros2_client::Node, events_topic: &Topic) -> Result<Self, String> {
        macro_rules! server {
            ($service:literal, $type:literal) => {
                private_server(
                    node,
                    $service,
                    &ServiceTypeName::new("rcl_interfaces", $type),
                )?
            };
        }
        let get = server!("get_parameters", "GetParameters");
        let types = server!("get_parameter_types", "GetParameterTypes");
        let set = server!("set_parameters", "SetParameters");
        let set_atomically = server!("set_parameters_atomically", "SetParametersAtomically");
        let list = server!("list_parameters", "ListParameters");
        let describe = server!("describe_parameters", "DescribeParameters");
        let events = node
            .create_publisher(events_topic, None)
            .map_err(|e| format!("/parameter_events: {e}"))?;
        Ok(Self {
            get,
            types,
            set,
            set_atomically,
            list,
            describe,
            events,
        })
    }

    /// Answers requests until the node stops. A request that cannot be answered is logged.
    pub async fn serve<C: NodeConfig>(self, state: Arc<ParameterState<C>>, log: NodeLog) {
        let mut get = self.get.receive_request_stream();
        let mut types = self.types.receive_request_stream();
        let mut set = self.set.receive_request_stream();
        let mut set_atomically = self.set_atomically.receive_request_stream();
        let mut list = self.list.receive_request_stream();
        let mut describe = self.describe.receive_request_stream();
        let failed = |service: &str, e: &dyn std::fmt::Display| log.warn(format!("{service}: {e}"));
        loop {
            let sent = futures::select! {
                request = get.select_next_some() => match request {
                    Ok((id, r)) => self.get.async_send_response(id, GetParametersResponse { values: state.get(&r.names) }).await,
                    Err(e) => { failed("get_parameters", &e); Ok(()) }
                },
                request = types.select_next_some() => match request {
                    Ok((id, r)) => self.types.async_send_response(id, GetParameterTypesResponse { values: state.types(&r.names) }).await,
                    Err(e) => { failed("get_parameter_types", &e); Ok(()) }
                },
                request = set.select_next_some() => match request {
                    Ok((id, r)) => {
                        let results = state.set(&r.parameter);
                        self.announce(&state, &r.parameter, &results);
                        self.set.async_send_response(id, SetParametersResponse { results }).await
                    }
                    Err(e) => { failed("set_parameters", &e); Ok(()) }
                },
                request = set_atomically.select_next_some() => match request {
                    Ok((id, r)) => {
                        let result = state.set_atomically(&r.parameter);
                        let results = vec![result.clone(); r.parameter.len()];
                        self.announce(&state, &r.parameter, &results);
                        self.set_atomically.async_send_response(id, SetParametersAtomicallyResponse { result }).await
                    }
                    Err(e) => { failed("set_parameters_atomically", &e); Ok(()) }
                },
                request = list.select_next_some() => match request {
                    Ok((id, r)) => self.list.async_send_response(id, ListParametersResponse { result: state.list(&r.prefixes, r.depth) }).await,
                    Err(e) => { failed("list_parameters", &e); Ok(()) }
                },
                request = describe.select_next_some() => match request {
                    Ok((id, r)) => self.describe.async_send_response(id, DescribeParametersResponse { values: state.describe(&r.names) }).await,
                    Err(e) => { failed("describe_parameters", &e); Ok(()) }
                },
                complete => break,
            };
            if let Err(e) = sent {
                failed("parameter service response", &format!("{e:?}"));
            }
        }
    }

    /// Publishes the accepted changes on `/parameter_events`.
    fn announce<C: NodeConfig>(
        &self,
        state: &ParameterState<C>,
        changes: &[raw::Parameter],
        results: &[raw::SetParametersResult],
    ) {
        let changed: Vec<raw::Parameter> = changes
            .iter()
            .zip(results)
            .filter(|(_, r)| r.successful)
            .map(|(change, _)| change.clone())
            .collect();
        if changed.is_empty() {
            return;
        }
        let stamp = ros2_client::builtin_interfaces::Time::from_nanos(state.clock.now().to_nanos());
        let event = raw::ParameterEvent {
            stamp,
            node: state.node.clone(),
            new_parameters: vec![],
            changed_parameters: changed,
            deleted_parameters: vec![],
        };
        self.events.publish(event).ok();
    }
}

#[cfg(test)]
mod tests;
