//! A ROS 2 node on ros2-client with the cdpm conventions: name and namespace from the command
//! line, typed config from parameters, topics from the table with their QoS, our clock, logging,
//! diagnostics and the background tasks that serve them.

use std::collections::HashSet;
use std::sync::Arc;
use std::time::Duration;

use cdpm_msgs::RosMessage;
use cdpm_msgs::diagnostic_msgs::DiagnosticArray;
use cdpm_msgs::rosgraph_msgs::Clock;
use cdpm_msgs::std_msgs::Header;
use futures::StreamExt;
use thiserror::Error;
use tokio::sync::watch;
use tokio::task::JoinHandle;

use crate::args::RosArgs;
use crate::clock::RosClock;
use crate::contract;
use crate::diagnostics::Diagnostics;
use crate::discovery::EnvError;
use crate::external::{ExternalSubscription, Readers};
use crate::lifecycle::Lifecycle;
use crate::local::{Publisher, Subscription};
use crate::logging::NodeLog;
use crate::names::{self, NameResolver, TopicSpec};
use crate::params::{NodeConfig, ParamError};
use crate::qos::Purpose;
use crate::qos::overrides::{Entity, QosOverrides};
use crate::writers::{self, TickSubscription, WriterOwners};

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

mod setup;

pub use setup::{NodeSetup, RosContext, node_name};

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
        self.qos_overrides.check(&resolved)?;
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

    /// Makes this a managed node: its lifecycle services and `~/transition_event`, and the
    /// transitions its body is to carry out ([`crate::lifecycle`]). With `autostart` it
    /// configures and activates itself at once.
    pub fn lifecycle(&mut self, autostart: bool) -> Result<Lifecycle, StartError> {
        let (lifecycle, serve) = crate::lifecycle::services::create(
            &mut self.node,
            autostart,
            self.clock.clone(),
            self.log.clone(),
        )
        .map_err(StartError::Dds)?;
        self.spawn(serve);
        Ok(lifecycle)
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
