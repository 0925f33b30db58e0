//! Before a node runs: the DDS participant it joins, and its name and parameters resolved from
//! the command line (a bad one stops the process without touching the network).

use std::collections::HashSet;
use std::sync::Arc;

use cdpm_msgs::rcl_interfaces::Log;
use ros2_client::dds::rustdds::RTPSEntity;
use ros2_client::{Context, NodeName, NodeOptions};
use tokio::sync::watch;

use crate::args::{LogLevel, RosArgs};
use crate::clock::RosClock;
use crate::diagnostics::Diagnostics;
use crate::discovery::DdsEnvironment;
use crate::local::LocalBus;
use crate::logging::NodeLog;
use crate::names::{self, NameResolver};
use crate::param_services::{ParameterServices, ParameterState};
use crate::params::{NodeConfig, Parameters};
use crate::writers::LocalWriters;

use super::{RosNode, StartError};

/// One DDS participant, shared by every node of a process; its nodes also hear each other
/// (see [`local`](crate::local)).
#[derive(Clone)]
pub struct RosContext {
    pub(super) context: Context,
    pub(super) environment: DdsEnvironment,
    pub(super) bus: Arc<LocalBus>,
    /// The GUID prefix of the participant's entities.
    pub(super) participant: [u8; 12],
    /// Composed nodes wait here, their publishers created, before they subscribe.
    pub(super) publishers_gate: Option<Arc<tokio::sync::Barrier>>,
    /// Which of this participant's nodes owns each of its writers.
    pub(super) local_writers: LocalWriters,
}

impl RosContext {
    /// A participant for the ROS 2 environment of this process.
    pub fn from_process_environment() -> Result<Self, StartError> {
        Self::new(DdsEnvironment::from_process()?)
    }

    /// A participant for `environment`.
    pub fn new(environment: DdsEnvironment) -> Result<Self, StartError> {
        let participant = environment
            .participant()
            .map_err(|e| StartError::Dds(e.to_string()))?;
        let guid: ros2_client::Gid = RTPSEntity::guid(&participant).into();
        let mut prefix = [0; 12];
        prefix.copy_from_slice(&guid.as_bytes()[..12]);
        let context = Context::from_domain_participant(participant)
            .map_err(|e| StartError::Dds(e.to_string()))?;
        Ok(Self {
            context,
            environment,
            bus: Arc::default(),
            participant: prefix,
            publishers_gate: None,
            local_writers: LocalWriters::default(),
        })
    }

    /// This participant for `nodes` nodes composed on it, each of which calls
    /// [`RosNode::publishers_ready`] once its publishers exist (see [`crate::local`]).
    pub fn composing(&self, nodes: usize) -> Self {
        Self {
            publishers_gate: Some(Arc::new(tokio::sync::Barrier::new(nodes))),
            ..self.clone()
        }
    }

    /// Domain and discovery range in use.
    pub fn environment(&self) -> DdsEnvironment {
        self.environment
    }

    /// The ros2-client context, for what this crate does not wrap.
    pub fn inner(&self) -> &Context {
        &self.context
    }
}

/// A node whose name and parameters are resolved and valid, before any DDS traffic: a bad
/// command line or params file stops the process without touching the network.
pub struct NodeSetup<C> {
    node_name: NodeName,
    names: NameResolver,
    config: C,
    parameters: Parameters,
    args: RosArgs,
    graph_events: bool,
    /// Said once the node logs: the wildcard-block parameters it ignored.
    ignored_warning: Option<String>,
}

/// The name of the node `default_name` started with `args` (its `__node` and `__ns` remaps
/// applied), without resolving its parameters.
pub fn node_name(default_name: &str, args: &RosArgs) -> Result<NodeName, StartError> {
    let base_name = args.node_name_for(default_name).unwrap_or(default_name);
    let namespace = args.namespace_for(default_name).unwrap_or("/");
    NodeName::new(namespace, base_name).map_err(|e| {
        StartError::Name(format!(
            "node {namespace}/{base_name}: {}",
            crate::args::describe_name_error(&e)
        ))
    })
}

impl<C: NodeConfig> NodeSetup<C> {
    /// Resolves the node's name, namespace, remaps and parameters.
    pub fn resolve(default_name: &str, args: &RosArgs) -> Result<Self, StartError> {
        let node_name = node_name(default_name, args)?;
        let base_name = node_name.base_name();
        let namespace = node_name.namespace();
        let resolved =
            crate::args::resolve_parameters::<C>(&node_name.fully_qualified_name(), args)?;
        let ignored_warning = resolved.ignored_warning();
        let crate::args::Resolved {
            config, parameters, ..
        } = resolved;
        let names = NameResolver::new(namespace, base_name, &args.remaps);
        Ok(Self {
            node_name,
            names,
            config,
            parameters,
            args: args.clone(),
            graph_events: false,
            ignored_warning,
        })
    }

    /// Also runs ros2-client's spinner, which tracks the graph (publisher and subscriber
    /// counts, `wait_for_service`), for tools and tests that ask about it. Off for the cdpm
    /// nodes: they need none of it, and the spinner puts a second reader on `/clock`, typed
    /// builtin_interfaces/Time instead of rosgraph_msgs/Clock, that ROS 2 tools would see.
    pub fn graph_events(self, on: bool) -> Self {
        Self {
            graph_events: on,
            ..self
        }
    }

    /// Fully qualified node name.
    pub fn fully_qualified_name(&self) -> String {
        self.node_name.fully_qualified_name()
    }

    /// Creates the node on `context` and starts its background tasks.
    pub fn start(self, context: &RosContext) -> Result<RosNode<C>, StartError> {
        let Self {
            node_name,
            names,
            config,
            parameters,
            args,
            graph_events,
            ignored_warning,
        } = self;
        let fqn = node_name.fully_qualified_name();
        let clock = RosClock::new(parameters.use_sim_time());
        let (config_tx, config_rx) = watch::channel(config);
        // Our own parameter services and rosout publisher replace ros2-client's (see
        // `param_services`; ours also reaches the other nodes of the process).
        let options = NodeOptions::new()
            .enable_rosout(false)
            .start_parameter_services(false);
        let mut node = context
            .context
            .new_node(node_name, options)
            .map_err(|e| StartError::Dds(e.to_string()))?;
        let services =
            ParameterServices::create(&mut node, &context.context.get_parameter_events_topic())
                .map_err(StartError::Dds)?;
        let qos_overrides = parameters.qos_overrides().clone();
        let joint_states_writer = parameters.joint_states_writer().map(str::to_owned);
        let state = Arc::new(ParameterState::new(
            &fqn,
            parameters,
            config_tx,
            clock.clone(),
        ));
        let logger = fqn.trim_start_matches('/').replace('/', ".");
        let level = args.log_level_for(&logger).unwrap_or(LogLevel::Info);
        let log = NodeLog::new(&fqn, level, args.stdout_logs, None, clock.clone());
        let mut started = RosNode {
            node,
            names,
            config: config_rx,
            clock: clock.clone(),
            log,
            diagnostics: Diagnostics::new(&fqn),
            tasks: Vec::new(),
            following_clock: false,
            writer_owners: None,
            qos_overrides,
            qos_overrides_said: HashSet::new(),
            joint_states_writer,
            context: context.clone(),
        };
        if args.rosout_logs {
            let rosout = started.publisher::<Log>(&names::ROSOUT)?;
            started.log = NodeLog::new(&fqn, level, args.stdout_logs, Some(rosout), clock);
        }
        if let Some(warning) = ignored_warning {
            started.log.warn(warning);
        }
        if graph_events {
            let spinner = started
                .node
                .spinner()
                .map_err(|e| StartError::Dds(e.to_string()))?;
            let spin_log = started.log.clone();
            // Not among `tasks`: ros2-client stops the spinner itself when the node drops.
            tokio::spawn(async move {
                if let Err(e) = spinner.spin().await {
                    spin_log.error(format!("ros2-client spinner stopped: {e:?}"));
                }
            });
        }
        started.spawn(services.serve(state, started.log.clone()));
        started.serve_diagnostics()?;
        Ok(started)
    }
}
