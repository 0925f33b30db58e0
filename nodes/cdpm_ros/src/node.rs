//! A ROS 2 node on ros2-client with the cdpm conventions: name and namespace from the command
//! line, typed config from parameters, topics from the table with their QoS, our clock, logging,
//! diagnostics and the background tasks that serve them.

use std::collections::HashSet;
use std::sync::Arc;
use std::time::Duration;

use cdpm_msgs::RosMessage;
use cdpm_msgs::diagnostic_msgs::DiagnosticArray;
use cdpm_msgs::rcl_interfaces::Log;
use cdpm_msgs::rosgraph_msgs::Clock;
use cdpm_msgs::std_msgs::Header;
use futures::StreamExt;
use ros2_client::dds::rustdds::RTPSEntity;
use ros2_client::{Context, NodeName, NodeOptions};
use thiserror::Error;
use tokio::sync::watch;
use tokio::task::JoinHandle;

use crate::args::{LogLevel, RosArgs};
use crate::clock::RosClock;
use crate::contract;
use crate::diagnostics::Diagnostics;
use crate::discovery::{DdsEnvironment, EnvError};
use crate::external::{ExternalSubscription, Readers};
use crate::local::{LocalBus, Publisher, Subscription};
use crate::logging::NodeLog;
use crate::names::{self, NameResolver, TopicSpec};
use crate::param_services::{ParameterServices, ParameterState};
use crate::params::{NodeConfig, ParamError, Parameters};
use crate::qos::Purpose;
use crate::qos::overrides::{Entity, QosOverrides};
use crate::writers::{self, LocalWriters, TickSubscription, WriterOwners};

/// How often the diagnostics status is published when nothing changes.
pub const DIAGNOSTICS_PERIOD: Duration = Duration::from_secs(1);

/// Why a node could not start. Each names what was wrong.
#[derive(Debug, Error)]
pub enum StartError {
    /// An environment variable.
    #[error(transparent)]
    Environment(#[from] EnvError),
    /// A parameter.
    #[error(transparent)]
    Parameter(#[from] ParamError),
    /// The node or topic name.
    #[error("{0}")]
    Name(String),
    /// DDS refused to create something.
    #[error("DDS: {0}")]
    Dds(String),
}

/// Node bodies report failures as text; a start error converts with `?`.
impl From<StartError> for String {
    fn from(error: StartError) -> Self {
        error.to_string()
    }
}

/// One DDS participant, shared by every node of a process; its nodes also hear each other
/// (see [`local`](crate::local)).
#[derive(Clone)]
pub struct RosContext {
    context: Context,
    environment: DdsEnvironment,
    bus: Arc<LocalBus>,
    /// The GUID prefix of the participant's entities.
    participant: [u8; 12],
    /// Composed nodes wait here, their publishers created, before they subscribe.
    publishers_gate: Option<Arc<tokio::sync::Barrier>>,
    /// Which of this participant's nodes owns each of its writers.
    local_writers: LocalWriters,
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

/// A running node with its typed config `C`.
pub struct RosNode<C: NodeConfig> {
    node: ros2_client::Node,
    names: NameResolver,
    config: watch::Receiver<C>,
    clock: RosClock,
    log: NodeLog,
    diagnostics: Diagnostics,
    tasks: Vec<JoinHandle<()>>,
    /// Whether [`Self::publishers_ready`] has run.
    following_clock: bool,
    /// Who owns the graph's writers, once a tick subscription asks.
    writer_owners: Option<WriterOwners>,
    /// The `qos_overrides` parameters, applied to every publisher and subscription.
    qos_overrides: QosOverrides,
    /// The overrides already said in the log (a topic may have several subscriptions).
    qos_overrides_said: HashSet<String>,
    /// The driver whose `joint_states` are taken, if not the plant.
    joint_states_writer: Option<String>,
    /// Declared last so it drops last: the participant outlives every entity of the node.
    context: RosContext,
}

impl<C: NodeConfig> RosNode<C> {
    /// Starts the node `default_name` (unless `-r __node:=` renames it) in the namespace of
    /// `-r __ns:=` (default `/`), with parameters resolved and validated. Needs a tokio runtime.
    pub fn start(
        context: &RosContext,
        default_name: &str,
        args: &RosArgs,
    ) -> Result<Self, StartError> {
        NodeSetup::resolve(default_name, args)?.start(context)
    }

    /// Call once this node's publishers exist, before it subscribes (see [`crate::local`] for
    /// why): on a context [`RosContext::composing`] several nodes it waits until all of them are
    /// that far. Then the node follows `/clock` (it may publish it itself, as the plant does).
    pub async fn publishers_ready(&mut self) -> Result<(), StartError> {
        if self.following_clock {
            return Ok(());
        }
        if let Some(gate) = self.context.publishers_gate.take() {
            gate.wait().await;
        }
        self.following_clock = true;
        self.serve_clock()
    }

    /// Fully qualified node name, e.g. `/cdpm/cdpm_plant`.
    pub fn fully_qualified_name(&self) -> String {
        self.node.fully_qualified_name()
    }

    /// The current config (after any live parameter change).
    pub fn config(&self) -> C {
        self.config.borrow().clone()
    }

    /// A receiver that sees every accepted live parameter change.
    pub fn config_updates(&self) -> watch::Receiver<C> {
        self.config.clone()
    }

    /// The node's clock (sim time under `use_sim_time`).
    pub fn clock(&self) -> &RosClock {
        &self.clock
    }

    /// The node's logger.
    pub fn log(&self) -> &NodeLog {
        &self.log
    }

    /// The node's `/diagnostics` status.
    pub fn diagnostics(&self) -> &Diagnostics {
        &self.diagnostics
    }

    /// A header stamped now (sim time under `use_sim_time`).
    pub fn header(&self, frame_id: &str) -> Header {
        Header::new(self.clock.now(), frame_id)
    }

    /// The name `topic` resolves to for this node (namespace and remaps applied).
    pub fn resolve(&self, topic: &str) -> String {
        self.names.resolve(topic)
    }

    /// The topic `spec` names for this node, its resolved name, and `qos` with this node's
    /// `qos_overrides` for `entity` on it applied (each said once, at info).
    fn topic<M: RosMessage>(
        &mut self,
        spec: &TopicSpec,
        entity: Entity,
        qos: ros2_client::QosProfile,
    ) -> Result<
        (
            ros2_client::dds::rustdds::Topic,
            String,
            ros2_client::QosProfile,
        ),
        StartError,
    > {
        if spec.interface != M::interface_name() {
            return Err(StartError::Name(format!(
                "topic {} carries {}, not {}",
                spec.name,
                spec.interface,
                M::interface_name()
            )));
        }
        let name = self
            .names
            .resolve_name(spec.name)
            .map_err(StartError::Name)?;
        let resolved = name.to_string();
        let (qos, applied) = self.qos_overrides.apply(&resolved, entity, qos);
        for applied in applied {
            if self.qos_overrides_said.insert(applied.clone()) {
                self.log.info(format!("QoS override: {applied}"));
            }
        }
        let topic = self
            .node
            .create_topic(&name, M::type_name(), &qos)
            .map_err(|e| StartError::Dds(format!("topic {}: {e}", spec.name)))?;
        Ok((topic, resolved, qos))
    }

    /// How many readers of `spec`'s topic (as this node resolves it) other participants have
    /// announced, as discovery found them so far.
    pub fn discovered_readers(&self, spec: &TopicSpec) -> Result<usize, StartError> {
        let name = self
            .names
            .resolve_name(spec.name)
            .map_err(StartError::Name)?;
        Ok(self.node.subscription_count(&name.to_string()))
    }

    /// A publisher on `spec`'s topic with its purpose's QoS.
    pub fn publisher<M: RosMessage>(
        &mut self,
        spec: &TopicSpec,
    ) -> Result<Publisher<M>, StartError> {
        self.publisher_as(spec, spec.purpose)
    }

    /// A publisher on `spec`'s topic with the QoS of another `purpose` (a simulated tracker's
    /// `/tf`, transient-local so that a lockstep run loses none).
    pub fn publisher_as<M: RosMessage>(
        &mut self,
        spec: &TopicSpec,
        purpose: Purpose,
    ) -> Result<Publisher<M>, StartError> {
        let (topic, name, qos) = self.topic::<M>(spec, Entity::Publisher, purpose.publisher())?;
        let dds = self
            .node
            .create_publisher(&topic, Some(qos))
            .map_err(|e| StartError::Dds(format!("publisher on {}: {e}", spec.name)))?;
        let publisher =
            Publisher::new(dds, &self.context.bus, &name, purpose).map_err(StartError::Name)?;
        let fqn = self.fully_qualified_name();
        writers::record_local(&self.context.local_writers, publisher.gid(), &fqn);
        if contract::writer_of(spec).is_some() {
            // Readers take a per-tick topic only from writers known to be the contract's
            // node's: this participant's announcement is repeated so that every one learns it
            // (a node that writes per-tick topics and reads none, a tool or a test's stand-in,
            // would otherwise announce only in ros2-client's one burst at start).
            self.writer_owners()?;
        }
        Ok(publisher)
    }

    /// A subscription to `spec`'s topic with its purpose's QoS.
    pub fn subscription<M: RosMessage>(
        &mut self,
        spec: &TopicSpec,
    ) -> Result<Subscription<M>, StartError> {
        self.subscription_as(spec, spec.purpose)
    }

    /// The hardware driver whose `joint_states` this node takes, if not the plant.
    pub fn joint_states_writer(&self) -> Option<&str> {
        self.joint_states_writer.as_deref()
    }

    /// A subscription to a per-tick topic, taken only from the node the tick contract names as
    /// its writer, in this node's namespace ([`crate::writers`]); any other writer is reported
    /// and ignored. A topic without a per-tick writer is an error.
    pub fn tick_subscription<M: RosMessage>(
        &mut self,
        spec: &TopicSpec,
    ) -> Result<TickSubscription<M>, StartError> {
        let writer = contract::writer_of(spec).ok_or_else(|| {
            StartError::Name(format!("{}: no node writes it per tick", spec.name))
        })?;
        let owners = self.writer_owners()?;
        // `joint_states_writer` names a driver outside the graph: its joint_states, at any QoS.
        if *spec == names::JOINT_STATES
            && let Some(driver) = self.joint_states_writer.clone()
        {
            return Ok(TickSubscription {
                readers: Readers::AnyPublisher(Box::new(self.external_subscription(spec)?)),
                expected: driver,
                owners,
            });
        }
        let expected = format!("{}/{writer}", self.node.namespace().trim_end_matches('/'));
        Ok(TickSubscription {
            readers: Readers::Graph(Box::new(self.subscription(spec)?)),
            expected,
            owners,
        })
    }

    /// Who wrote what, from discovery, with this participant's own announcement repeated:
    /// started by the node's first per-tick subscription or publisher.
    fn writer_owners(&mut self) -> Result<WriterOwners, StartError> {
        if let Some(owners) = &self.writer_owners {
            return Ok(owners.clone());
        }
        let (owners, serve) = WriterOwners::start(
            &self.context.context,
            Arc::clone(&self.context.local_writers),
            self.log.clone(),
        )
        .map_err(StartError::Dds)?;
        self.spawn(serve);
        self.writer_owners = Some(owners.clone());
        Ok(owners)
    }

    /// A subscription to `spec`'s topic from outside the graph, which hears every publisher:
    /// reliable or best effort, volatile or transient-local (with its history), each sample
    /// once ([`crate::external`]).
    pub fn external_subscription<M: RosMessage>(
        &mut self,
        spec: &TopicSpec,
    ) -> Result<ExternalSubscription<M>, StartError> {
        Ok(ExternalSubscription::new([
            self.subscription_as(spec, Purpose::Lockstep)?,
            self.subscription_as(spec, Purpose::Command)?,
            self.subscription_as(spec, Purpose::Sensor)?,
        ]))
    }

    /// A subscription to `spec`'s topic with the QoS of `purpose` (a simulated tracker's `/tf`
    /// read transient-local, so that a lockstep run loses none).
    pub fn subscription_as<M: RosMessage>(
        &mut self,
        spec: &TopicSpec,
        purpose: Purpose,
    ) -> Result<Subscription<M>, StartError> {
        let (topic, name, qos) =
            self.topic::<M>(spec, Entity::Subscription, purpose.subscription())?;
        let dds = self
            .node
            .create_subscription(&topic, Some(qos))
            .map_err(|e| StartError::Dds(format!("subscription to {}: {e}", spec.name)))?;
        Subscription::new(
            dds,
            &self.context.bus,
            &name,
            purpose,
            self.context.participant,
        )
        .map_err(StartError::Name)
    }

    /// A client of the service `service` (fully qualified), in the mapping of [`RosNode::service`].
    pub fn client<
        Req: ros2_client::Message + Clone + 'static,
        Resp: ros2_client::Message + 'static,
    >(
        &mut self,
        service: &str,
        type_name: &ros2_client::ServiceTypeName,
    ) -> Result<ros2_client::dds::Client<Req, Resp>, StartError> {
        let name = ros2_client::Name::parse(service)
            .map_err(|e| StartError::Name(format!("{service}: {e:?}")))?;
        let qos = Purpose::Status.publisher();
        self.node
            .create_client(
                ros2_client::ServiceMapping::Enhanced,
                &name,
                type_name,
                qos.clone(),
                qos,
            )
            .map_err(|e| StartError::Dds(format!("client of {service}: {e}")))
    }

    /// A server of the node's own service `~/<service>` of type `type_name`, in the request–reply
    /// mapping `ros2 service call` uses with Fast DDS, ROS 2's default middleware.
    pub fn service<
        Req: ros2_client::Message + Clone + 'static,
        Resp: ros2_client::Message + 'static,
    >(
        &mut self,
        service: &str,
        type_name: &ros2_client::ServiceTypeName,
    ) -> Result<ros2_client::dds::Server<Req, Resp>, StartError> {
        crate::param_services::private_server(&mut self.node, service, type_name)
            .map_err(StartError::Dds)
    }

    /// The underlying ros2-client node, for what this crate does not wrap.
    pub fn inner(&mut self) -> &mut ros2_client::Node {
        &mut self.node
    }

    /// Keeps `task` running as long as the node, and stops it with the node.
    pub fn spawn(&mut self, task: impl Future<Output = ()> + Send + 'static) {
        self.tasks.push(tokio::spawn(task));
    }

    fn serve_clock(&mut self) -> Result<(), StartError> {
        let subscription = self.subscription::<Clock>(&names::CLOCK)?;
        let (clock, log) = (self.clock.clone(), self.log.clone());
        self.spawn(async move {
            let mut clocks = std::pin::pin!(subscription.decoded(&log));
            while let Some((message, _)) = clocks.next().await {
                clock.on_clock(message.clock);
            }
        });
        Ok(())
    }

    fn serve_diagnostics(&mut self) -> Result<(), StartError> {
        let publisher = self.publisher::<DiagnosticArray>(&names::DIAGNOSTICS)?;
        let (diagnostics, clock, log) = (
            self.diagnostics.clone(),
            self.clock.clone(),
            self.log.clone(),
        );
        self.spawn(async move {
            let mut period = tokio::time::interval(DIAGNOSTICS_PERIOD);
            loop {
                tokio::select! {
                    _ = period.tick() => {}
                    _ = diagnostics.level_changed() => {}
                }
                let array = DiagnosticArray {
                    header: Header::new(clock.now(), ""),
                    status: vec![diagnostics.snapshot()],
                };
                if let Err(e) = publisher.publish(array) {
                    log.debug(format!("/diagnostics not published: {e}"));
                }
            }
        });
        Ok(())
    }
}

impl<C: NodeConfig> RosNode<C> {
    /// Stops the background tasks and waits until they are gone, then leaves the graph: their
    /// publishers and subscriptions close before the participant does, so peers see an orderly
    /// exit.
    pub async fn shutdown(mut self) {
        for task in std::mem::take(&mut self.tasks) {
            task.abort();
            // A cancelled task reports `Err(JoinError::Cancelled)`; nothing to do about it.
            task.await.ok();
        }
    }
}

impl<C: NodeConfig> Drop for RosNode<C> {
    fn drop(&mut self) {
        // Our tasks stop here; ros2-client stops its spinner when `node` drops.
        for task in &self.tasks {
            task.abort();
        }
    }
}
