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
        let fqn = node.fully_qualified_name();
        let qos = crate::qos::Purpose::Status.publisher();
        let name =
            |service: &str| Name::new(&fqn, service).map_err(|e| format!("{service}: {e:?}"));
        macro_rules! server {
            ($service:literal, $type:literal) => {
                node.create_server(
                    ServiceMapping::Enhanced,
                    &name($service)?,
                    &ServiceTypeName::new("rcl_interfaces", $type),
                    qos.clone(),
                    qos.clone(),
                )
                .map_err(|e| format!("{}: {e}", $service))?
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
mod tests {
    use super::*;
    use crate::params::test_config::Demo;

    fn state() -> (ParameterState<Demo>, watch::Receiver<Demo>) {
        let parameters = Parameters::defaults(Demo::default().declare());
        let (tx, rx) = watch::channel(Demo::default());
        (
            ParameterState::new("/cdpm/demo", parameters, tx, RosClock::new(false)),
            rx,
        )
    }

    fn change(name: &str, value: ParamValue) -> raw::Parameter {
        raw::Parameter {
            name: name.to_owned(),
            value: WireValue::from(value).into(),
        }
    }

    #[test]
    fn a_live_parameter_changes_and_the_config_follows() {
        let (state, config) = state();
        let results = state.set(&[change("rate_hz", ParamValue::Double(250.0))]);
        assert!(results[0].successful, "{}", results[0].reason);
        assert_eq!(config.borrow().rate_hz, 250.0);
        assert_eq!(state.get(&["rate_hz".into()])[0].double_value, 250.0);
    }

    #[test]
    fn fixed_unknown_and_bad_values_are_refused_with_the_reason() {
        let (state, config) = state();
        let results = state.set(&[
            change("mode", ParamValue::String("realtime".into())),
            change("speed", ParamValue::Double(1.0)),
            change("rate_hz", ParamValue::Double(5000.0)),
            change("rate_hz", ParamValue::String("fast".into())),
        ]);
        let reasons: Vec<&str> = results.iter().map(|r| r.reason.as_str()).collect();
        assert_eq!(
            reasons,
            [
                "parameter 'mode' is fixed while /cdpm/demo runs; set it at start (-p or --params-file)",
                "parameter 'speed' is not declared by /cdpm/demo",
                "parameter service: parameter 'rate_hz': 5000 is outside [0.1, 2000]",
                "parameter service: parameter 'rate_hz': expected double, got string",
            ]
        );
        assert!(results.iter().all(|r| !r.successful));
        assert_eq!(*config.borrow(), Demo::default(), "nothing changed");
    }

    #[test]
    fn the_whole_config_is_rebuilt_so_relations_between_parameters_hold() {
        let parameters = {
            let mut p = Parameters::defaults(Demo::default().declare());
            p.set("-p", "/d", "mode", ParamValue::String("realtime".into()))
                .unwrap();
            p
        };
        let (tx, _rx) = watch::channel(Demo::default());
        let state = ParameterState::new("/d", parameters, tx, RosClock::new(false));
        let result = state.set(&[change("rate_hz", ParamValue::Double(1500.0))]);
        assert_eq!(
            result[0].reason,
            "config: parameter 'rate_hz': realtime mode runs at most 1000 Hz, not 1500"
        );
    }

    #[test]
    fn a_live_change_the_config_refuses_changes_neither_config_nor_values() {
        let (state, config) = state();
        let result = state.set(&[change("rate_hz", ParamValue::Double(4.0))]);
        assert!(!result[0].successful);
        assert_eq!(
            result[0].reason,
            "config: parameter 'rate_hz': a live change at most halves it, not 10 to 4"
        );
        let result = state.set_atomically(&[
            change("use_sim_time", ParamValue::Bool(true)),
            change("rate_hz", ParamValue::Double(4.0)),
        ]);
        assert_eq!(
            result.reason,
            "config: parameter 'rate_hz': a live change at most halves it, not 10 to 4"
        );
        assert_eq!(*config.borrow(), Demo::default(), "the config is as it was");
        assert_eq!(state.get(&["rate_hz".into()])[0].double_value, 10.0);
        assert!(!state.get(&["use_sim_time".into()])[0].boolean_value);
        assert!(!state.clock.uses_sim_time());
    }

    #[test]
    fn a_live_change_is_checked_against_the_config_running_then() {
        let (state, config) = state();
        let results = state.set(&[
            change("rate_hz", ParamValue::Double(6.0)),
            change("rate_hz", ParamValue::Double(4.0)),
        ]);
        assert!(results.iter().all(|r| r.successful), "{results:?}");
        assert_eq!(config.borrow().rate_hz, 4.0, "4 is more than half of 6");
        assert_eq!(state.get(&["rate_hz".into()])[0].double_value, 4.0);
    }

    #[test]
    fn atomic_sets_apply_all_or_nothing() {
        let (state, config) = state();
        let result = state.set_atomically(&[
            change("rate_hz", ParamValue::Double(20.0)),
            change("io.retries", ParamValue::Integer(4)),
        ]);
        assert!(!result.successful);
        assert_eq!(
            config.borrow().rate_hz,
            10.0,
            "the good change was not applied either"
        );
        let result = state.set_atomically(&[
            change("rate_hz", ParamValue::Double(20.0)),
            change("use_sim_time", ParamValue::Bool(true)),
        ]);
        assert!(result.successful, "{}", result.reason);
        assert_eq!(config.borrow().rate_hz, 20.0);
        assert!(state.clock.uses_sim_time());
    }

    #[test]
    fn describe_reports_description_range_choices_and_read_only() {
        let (state, _) = state();
        let names = ["rate_hz", "mode", "io.retries", "use_sim_time"].map(String::from);
        let d = state.describe(&names);
        assert_eq!(
            (d[0].description.as_str(), d[0].read_only),
            ("tick rate, Hz", false)
        );
        assert_eq!(
            (
                d[0].floating_point_range[0].from_value,
                d[0].floating_point_range[0].to_value
            ),
            (0.1, 2000.0)
        );
        assert_eq!(d[1].additional_constraints, "one of: lockstep, realtime");
        assert!(d[1].read_only);
        assert_eq!(
            (
                d[2].integer_range[0].from_value,
                d[2].integer_range[0].to_value
            ),
            (0, 10)
        );
        assert_eq!(d[2].r#type, raw::ParameterType::INTEGER);
        assert!(!d[3].read_only, "use_sim_time may change live");
        assert_eq!(state.types(&names), [3, 4, 2, 1]);
        let with_unknown = ["rate_hz".to_owned(), "nope".to_owned()];
        assert!(
            state.describe(&with_unknown).is_empty(),
            "as rclcpp: nothing for an undeclared name"
        );
        assert!(state.get(&with_unknown).is_empty() && state.types(&with_unknown).is_empty());
    }

    #[test]
    fn list_follows_prefixes_and_depth() {
        let (state, _) = state();
        let all = state.list(&[], 0);
        assert_eq!(
            all.names,
            [
                "cables",
                "io.retries",
                "live_parameters",
                "mode",
                "rate_hz",
                "use_sim_time"
            ]
        );
        assert_eq!(all.prefixes, ["io"]);
        assert_eq!(
            state.list(&[], 1).names,
            [
                "cables",
                "live_parameters",
                "mode",
                "rate_hz",
                "use_sim_time"
            ]
        );
        // rclcpp counts the `.` after the prefix: depth 2 reaches `io.retries`, 1 and 0 do not.
        assert_eq!(state.list(&["io".into()], 2).names, ["io.retries"]);
        assert!(state.list(&["io".into()], 1).names.is_empty());
        assert!(state.list(&["io".into()], 0).names.is_empty());
        assert_eq!(state.list(&["mode".into()], 0).names, ["mode"]);
    }

    /// A node with one safety parameter.
    #[derive(Clone, Debug, Default, PartialEq)]
    struct Guarded {
        timeout_s: f64,
    }

    impl NodeConfig for Guarded {
        fn declare(&self) -> Vec<crate::params::ParamSpec> {
            vec![
                crate::params::ParamSpec::new("timeout_s", ParamValue::Double(0.5), "timeout, s")
                    .double_range(0.01, 2.0)
                    .safety(),
            ]
        }

        fn from_parameters(p: &Parameters) -> Result<Self, crate::params::ParamError> {
            Ok(Self {
                timeout_s: p.double("timeout_s")?,
            })
        }
    }

    fn guarded(live: &[&str]) -> (ParameterState<Guarded>, watch::Receiver<Guarded>) {
        let mut parameters = Parameters::defaults(Guarded::default().declare());
        let named = ParamValue::StringArray(live.iter().map(|n| n.to_string()).collect());
        parameters
            .set("-p", "/g", "live_parameters", named)
            .unwrap();
        let config = Guarded::from_parameters(&parameters).unwrap();
        let (tx, rx) = watch::channel(config);
        (
            ParameterState::new("/cdpm/guard", parameters, tx, RosClock::new(false)),
            rx,
        )
    }

    #[test]
    fn a_safety_parameter_changes_live_only_when_named_at_start_and_within_its_hard_bounds() {
        let (fixed, config) = guarded(&[]);
        let refused = fixed.set(&[change("timeout_s", ParamValue::Double(1.0))]);
        assert_eq!(
            refused[0].reason,
            "parameter 'timeout_s' is a safety parameter, fixed while /cdpm/guard runs; to \
             change it live, name it in live_parameters at start"
        );
        assert!(fixed.describe(&["timeout_s".into()])[0].read_only);
        assert_eq!(config.borrow().timeout_s, 0.5);
        let (named, config) = guarded(&["timeout_s"]);
        assert!(!named.describe(&["timeout_s".into()])[0].read_only);
        let accepted = named.set(&[change("timeout_s", ParamValue::Double(1.0))]);
        assert!(accepted[0].successful, "{}", accepted[0].reason);
        assert_eq!(config.borrow().timeout_s, 1.0);
        let too_long = named.set(&[change("timeout_s", ParamValue::Double(3600.0))]);
        assert_eq!(
            too_long[0].reason,
            "parameter service: parameter 'timeout_s': 3600 is outside [0.01, 2]"
        );
        // live_parameters itself is fixed, and names only safety parameters.
        let widen = named.set(&[change(
            "live_parameters",
            ParamValue::StringArray(vec!["timeout_s".into()]),
        )]);
        assert!(!widen[0].successful);
        let mut parameters = Parameters::defaults(Demo::default().declare());
        let not_safety = ParamValue::StringArray(vec!["rate_hz".into()]);
        assert_eq!(
            parameters
                .set("-p", "/d", "live_parameters", not_safety)
                .unwrap_err()
                .to_string(),
            "-p: parameter 'live_parameters': 'rate_hz' is not a safety parameter of this node \
             (they are: none)"
        );
    }
}
