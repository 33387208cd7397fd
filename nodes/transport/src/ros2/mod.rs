//! ROS 2 ports over ros2-client (RustDDS): CDR on `rt/...` topics with ROS 2 type names.
//!
//! A [`Ros2Node`] is one ROS 2 node `fracsim_<node>` in the domain `ROS_DOMAIN_ID` (or one given
//! explicitly). It runs the ros2-client spinner on a background thread (graph discovery and
//! matching only update while it spins). Each [`Ros2Publisher`] / [`Ros2Subscriber`] owns its own
//! DDS thread and talks to the caller through a bounded crossbeam channel, so the real-time
//! thread never blocks on DDS; whatever does not fit is dropped and counted. QoS follows
//! DESIGN §6 (see [`TopicQos`]).

mod clock_opener;
mod domain_claim;
mod parameters;
mod publisher;
mod qos;
mod subscriber;

use std::{
    collections::HashMap,
    sync::{Arc, Mutex, PoisonError},
    thread::{self, JoinHandle},
};

use fracsim_msgs::{Clock, Message, RosMessage, CLOCK_TOPIC};
use ros2_client::{Context, ContextOptions, MessageTypeName, Name, NodeName, NodeOptions};
use serde::{de::DeserializeOwned, Serialize};

pub use clock_opener::{open_clock, ClockOpener, CLOCK_QUEUE};
pub use domain_claim::{claim_domain, domain_lock_path, CLAIM_FIRST_DOMAIN};
pub use parameters::{
    parameters_with_changes, Accepted, NodeParameters, ParamFn, ParamValue, PENDING_CHANGES,
};
pub use publisher::{
    ClockPublisher, PublisherCounts, Ros2Publisher, MATCH_REFRESH_MS, MIRROR_BATCH_US, REPEAT_NEWEST_EVERY_MS,
};
pub use qos::{Delivery, TopicQos, CLOCK_DEPTH, COMMAND_DEPTH, RELIABLE_WRITE_WAIT_MS, STATE_DEPTH};
pub use subscriber::{Ros2Subscriber, SubscriberCounts};

pub use crate::config::{ros_topic_name, validate_namespace};
use crate::config::{Ros2Config, TransportKind, DEFAULT_ROS2_HISTORY_DEPTH};
use crate::port_message::PortMessage;
use crate::ports::PortOpener;
use crate::{Publisher, Subscriber, TransportError};

/// Environment variable that selects the DDS domain, as in ROS 2.
pub const DOMAIN_ID_ENV: &str = "ROS_DOMAIN_ID";
/// Largest domain id whose RTPS ports fit below 65535 with ROS 2's port mapping (ROS 2 docs).
pub const MAX_DOMAIN_ID: u16 = 232;
/// Default capacity of the channel between a port and its DDS thread (samples): 100 ms at 1 kHz.
pub const DEFAULT_QUEUE_CAPACITY: usize = 100;
/// Prefix of every fracsim ROS 2 node name.
pub const NODE_NAME_PREFIX: &str = "fracsim_";

/// The domain id from `ROS_DOMAIN_ID` (unset or empty → 0, as in ROS 2).
pub fn domain_id_from_env() -> Result<u16, TransportError> {
    match std::env::var(DOMAIN_ID_ENV) {
        Err(_) => Ok(0),
        Ok(v) if v.trim().is_empty() => Ok(0),
        Ok(v) => parse_domain_id(&v),
    }
}

/// The domain `config` selects: its `domain_id`, else `ROS_DOMAIN_ID`.
pub fn domain_id_of(config: &Ros2Config) -> Result<u16, TransportError> {
    match config.domain_id {
        Some(d) => Ok(d),
        None => domain_id_from_env(),
    }
}

/// Parses a domain id, `0..=MAX_DOMAIN_ID`.
pub fn parse_domain_id(text: &str) -> Result<u16, TransportError> {
    let bad = || TransportError::InvalidConfig {
        field: "environment ROS_DOMAIN_ID",
        value: format!("{text:?}"),
        reason: format!("must be an integer in 0..={MAX_DOMAIN_ID} (unset or empty: 0)"),
    };
    let id: u16 = text.trim().parse().map_err(|_| bad())?;
    if id > MAX_DOMAIN_ID {
        return Err(bad());
    }
    Ok(id)
}

/// One ROS 2 node `fracsim_<node>` with its spinner thread.
pub struct Ros2Node {
    name: String,
    domain_id: u16,
    node: Arc<Mutex<ros2_client::Node>>,
    /// The DDS participant's context (discovery data for the subscribers' type check).
    context: Context,
    spinner: Option<JoinHandle<()>>,
    clock_created: bool,
    queue_capacity: usize,
    /// Least keep-last depth of the DDS histories (`[transport.ros2] history_depth`).
    history_depth: usize,
    /// Delivery of the state/sensor streams (`[transport.ros2] stream_delivery`).
    stream_delivery: Delivery,
    /// ROS 2 only serves outside tools (the graph's nodes read each other over another
    /// transport): the publishers' DDS threads write in batches at pace max
    /// ([`MIRROR_BATCH_US`]).
    mirror_only: bool,
    /// With `mirror_only`: per-tick samples go out every this many ticks
    /// (`[transport.ros2] mirror_rate_hz`); the others are decimated and counted.
    mirror_every_ticks: u64,
    /// The run's namespace (`transport.namespace`): every topic is opened as
    /// `/<namespace><topic>`; empty for none.
    namespace: String,
    /// Topic name → ROS 2 type of every port opened on this node. RustDDS keys a participant's
    /// topics by name only, so a second type on the same name would otherwise open silently.
    topic_types: Mutex<HashMap<String, &'static str>>,
}

impl Ros2Node {
    /// Node `fracsim_<node>` in the domain of `ROS_DOMAIN_ID`.
    pub fn new(node: &str) -> Result<Self, TransportError> {
        Self::with_domain(node, domain_id_from_env()?)
    }

    /// Node `fracsim_<node>` in domain `domain_id` (RustDDS's same-host loopback stays on, so
    /// loopback-only hosts discover each other). No rosout writer and no parameter services
    /// (fewer DDS endpoints to discover); nodes with run-time parameters use
    /// [`Ros2Node::with_parameters`].
    pub fn with_domain(node: &str, domain_id: u16) -> Result<Self, TransportError> {
        Self::in_namespace(node, domain_id, "")
    }

    /// Node `/<namespace>/fracsim_<node>` in domain `domain_id`, opening every topic (`/clock`
    /// included) under `/<namespace>` (`namespace` empty: none; see [`validate_namespace`]).
    pub fn in_namespace(node: &str, domain_id: u16, namespace: &str) -> Result<Self, TransportError> {
        Self::with_parameters(node, domain_id, namespace, None)
    }

    /// [`Ros2Node::in_namespace`], offering `parameters` (when given) through the
    /// `rcl_interfaces` parameter services ([`NodeParameters`]).
    pub fn with_parameters(
        node: &str,
        domain_id: u16,
        namespace: &str,
        parameters: Option<NodeParameters>,
    ) -> Result<Self, TransportError> {
        validate_namespace(namespace)?;
        let name = format!("{NODE_NAME_PREFIX}{node}");
        let open_error =
            |what: &'static str, detail: String| TransportError::Open { topic: name.clone(), what, detail };
        if domain_id > MAX_DOMAIN_ID {
            return Err(open_error("ROS 2 context", format!("domain id {domain_id} > 232")));
        }
        let context = Context::with_options(ContextOptions::new().domain_id(domain_id))
            .map_err(|e| open_error("ROS 2 context", e.to_string()))?;
        let node_name = NodeName::new(&format!("/{namespace}"), &name)
            .map_err(|e| open_error("ROS 2 node", format!("{e:?}")))?;
        let options = NodeOptions::new().enable_rosout(false).start_parameter_services(false);
        let options = match parameters {
            Some(p) => p.into_options(options),
            None => options,
        };
        let mut ros_node =
            context.new_node(node_name, options).map_err(|e| open_error("ROS 2 node", format!("{e:?}")))?;
        let spinner = ros_node.spinner().map_err(|e| open_error("ROS 2 spinner", e.to_string()))?;
        let handle = thread::Builder::new()
            .name(format!("ros2-spin-{name}"))
            .spawn(move || {
                // Runs until the node is dropped (the node signals its spinner to stop).
                let _ = futures::executor::block_on(spinner.spin());
            })
            .map_err(|e| open_error("ROS 2 spinner thread", e.to_string()))?;
        Ok(Self {
            name,
            domain_id,
            node: Arc::new(Mutex::new(ros_node)),
            context,
            spinner: Some(handle),
            clock_created: false,
            queue_capacity: DEFAULT_QUEUE_CAPACITY,
            history_depth: DEFAULT_ROS2_HISTORY_DEPTH,
            stream_delivery: Delivery::BestEffort,
            mirror_only: false,
            mirror_every_ticks: 1,
            namespace: namespace.to_string(),
            topic_types: Mutex::default(),
        })
    }

    /// The ROS 2 node name, `fracsim_<node>`.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The DDS domain id this node lives in.
    pub fn domain_id(&self) -> u16 {
        self.domain_id
    }

    /// Node `fracsim_<node>` in the run's `namespace` (see [`Ros2Node::in_namespace`]),
    /// configured by the `[transport.ros2]` section: its domain (else
    /// `ROS_DOMAIN_ID`), the queue depth of the ports opened through [`PortOpener`], the
    /// least DDS history depth of every port and the streams' delivery. The values are
    /// validated.
    pub fn from_config(node: &str, config: &Ros2Config, namespace: &str) -> Result<Self, TransportError> {
        Self::from_config_with(node, config, namespace, None)
    }

    /// [`Ros2Node::from_config`], offering `parameters` (when given) through the
    /// `rcl_interfaces` parameter services.
    pub fn from_config_with(
        node: &str,
        config: &Ros2Config,
        namespace: &str,
        parameters: Option<NodeParameters>,
    ) -> Result<Self, TransportError> {
        let domain = domain_id_of(config)?;
        if config.history_depth == 0 {
            return Err(TransportError::InvalidConfig {
                field: "transport.ros2.history_depth",
                value: "0".to_string(),
                reason: "must be at least 1".into(),
            });
        }
        let mut ros2 = Self::with_parameters(node, domain, namespace, parameters)?;
        ros2.queue_capacity = config.queue;
        ros2.history_depth = config.history_depth;
        ros2.stream_delivery = config.effective_stream_delivery();
        ros2.mirror_every_ticks = config.mirror_every_ticks.max(1);
        Ok(ros2)
    }

    /// Tells the node that ROS 2 only serves outside tools in this run (the graph's nodes read
    /// each other over iceoryx2 or crossbeam): while [`crate::fast_lockstep_wait`] is on, the
    /// DDS threads of the publishers opened afterwards write what queued every
    /// [`MIRROR_BATCH_US`] instead of waking for each sample. Nothing is lost or reordered;
    /// the samples reach DDS up to that much later, which no one in a run at pace max waits for.
    pub fn set_mirror_only(&mut self, mirror_only: bool) {
        self.mirror_only = mirror_only;
    }

    /// The QoS this node gives `M`'s topics: DESIGN §6's, the streams delivered as
    /// `[transport.ros2] stream_delivery` says ([`TopicQos::for_type_with`]).
    pub fn qos_of<M: RosMessage>(&self) -> TopicQos {
        TopicQos::for_type_with::<M>(self.stream_delivery)
    }

    /// A publisher on `M::TOPIC` with [`Self::qos_of`] and this node's queue capacity
    /// ([`DEFAULT_QUEUE_CAPACITY`] unless configured).
    pub fn publisher<M: Message>(&self) -> Result<Ros2Publisher<M>, TransportError> {
        self.create_publisher(M::TOPIC, self.qos_of::<M>(), self.queue_capacity)
    }

    /// A subscriber on `M::TOPIC` with [`Self::qos_of`] and this node's queue capacity.
    pub fn subscriber<M: Message>(&self) -> Result<Ros2Subscriber<M>, TransportError> {
        self.create_subscriber(M::TOPIC, self.qos_of::<M>(), self.queue_capacity)
    }

    /// [`Self::create_publisher`] on `topic` with `M`'s QoS, boxed (for [`PortMessage`]).
    pub(crate) fn boxed_publisher<M: Message>(
        &self,
        topic: &str,
    ) -> Result<Box<dyn Publisher<M>>, TransportError> {
        Ok(Box::new(self.create_publisher::<M>(topic, self.qos_of::<M>(), self.queue_capacity)?))
    }

    /// [`Self::create_subscriber`] on `topic` with `M`'s QoS, boxed (for [`PortMessage`]).
    pub(crate) fn boxed_subscriber<M: Message>(
        &self,
        topic: &str,
    ) -> Result<Box<dyn Subscriber<M>>, TransportError> {
        Ok(Box::new(self.create_subscriber::<M>(topic, self.qos_of::<M>(), self.queue_capacity)?))
    }

    /// A publisher on `topic` (absolute ROS 2 name) with `qos`; `capacity` samples may wait for
    /// the DDS thread before the oldest is discarded. The DDS writer keeps
    /// `max(qos.depth, history_depth)` samples (see [`Ros2Config::history_depth`]).
    pub fn create_publisher<M: RosMessage + Serialize + Copy + Send + 'static>(
        &self,
        topic: &str,
        qos: TopicQos,
        capacity: usize,
    ) -> Result<Ros2Publisher<M>, TransportError> {
        let topic = &self.ros_name(topic);
        let dds_topic = self.topic::<M>(topic, qos, capacity)?;
        let writer_qos = qos.offered(self.history_depth);
        let writer = self
            .lock(topic)?
            .create_publisher::<M>(&dds_topic, Some(writer_qos.profile()))
            .map_err(|e| open_failed(topic, "ROS 2 publisher", e.to_string()))?;
        let every = if self.mirror_only { self.mirror_every_ticks } else { 1 };
        Ros2Publisher::start(topic, writer, Arc::clone(&self.node), capacity, self.mirror_only, every)
    }

    /// A subscriber on `topic` (absolute ROS 2 name) with `qos`; `capacity` samples may wait for
    /// the caller before new ones are dropped.
    ///
    /// The DDS reader keeps `max(qos.depth, capacity, history_depth)` samples: history depth is not part of
    /// DDS QoS matching, and a reader cache of only 5 loses samples whenever the reader thread is
    /// descheduled for 5 ms (measured: ≈ 6 % of a 1 kHz stream on this VM, none with a deeper
    /// cache), although the channel behind it has room for them.
    pub fn create_subscriber<M: RosMessage + DeserializeOwned + Send + 'static>(
        &self,
        topic: &str,
        qos: TopicQos,
        capacity: usize,
    ) -> Result<Ros2Subscriber<M>, TransportError> {
        let topic = &self.ros_name(topic);
        let dds_topic = self.topic::<M>(topic, qos, capacity)?;
        let reader_qos = TopicQos { depth: qos.depth.max(capacity).max(self.history_depth), ..qos };
        let reader = self
            .lock(topic)?
            .create_subscription::<M>(&dds_topic, Some(reader_qos.profile()))
            .map_err(|e| open_failed(topic, "ROS 2 subscription", e.to_string()))?;
        let dds_type = fracsim_msgs::dds_type_name(M::ROS_TYPE).unwrap_or_default();
        let writers = subscriber::WriterTypes::new(self.context.clone(), dds_type);
        Ros2Subscriber::start(topic, reader, Arc::clone(&self.node), writers, capacity)
    }

    /// The ROS 2 name `topic` is opened under: `/<namespace><topic>`, or `topic` itself without a
    /// namespace. `/clock` too: two rigs in one domain must not drive each other's sim time; a
    /// ROS 2 node on a rig's sim time remaps it (`--ros-args -r /clock:=/<namespace>/clock`).
    pub fn ros_name(&self, topic: &str) -> String {
        ros_topic_name(&self.namespace, topic)
    }

    /// The node's `/clock` publisher (`rosgraph_msgs/msg/Clock`, [`TopicQos::CLOCK`]). DESIGN §3
    /// wants exactly one per graph: a second call on the same node is an error.
    pub fn clock_publisher(&mut self, capacity: usize) -> Result<ClockPublisher, TransportError> {
        if self.clock_created {
            return Err(open_failed(
                CLOCK_TOPIC,
                "ROS 2 publisher",
                "this node already has a /clock publisher".to_string(),
            ));
        }
        let port = self.create_publisher::<Clock>(CLOCK_TOPIC, TopicQos::CLOCK, capacity)?;
        self.clock_created = true;
        Ok(ClockPublisher::new(port))
    }

    /// Validates the port arguments, checks that `topic` carries no other type on this node
    /// ([`TransportError::IncompatibleTypes`] names both) and creates the DDS topic `rt/...` of
    /// type `pkg::msg::dds_::Name_`.
    fn topic<M: RosMessage>(
        &self,
        topic: &str,
        qos: TopicQos,
        capacity: usize,
    ) -> Result<ros2_client::dds::rustdds::Topic, TransportError> {
        if capacity == 0 {
            return Err(open_failed(topic, "ROS 2 port", "queue capacity must be ≥ 1".to_string()));
        }
        if !topic.starts_with('/') {
            return Err(open_failed(topic, "ROS 2 topic", "name must be absolute".to_string()));
        }
        let name = Name::parse(topic).map_err(|e| open_failed(topic, "ROS 2 topic", format!("{e:?}")))?;
        let mut parts = M::ROS_TYPE.split('/');
        let (Some(package), Some("msg"), Some(type_name), None) =
            (parts.next(), parts.next(), parts.next(), parts.next())
        else {
            return Err(open_failed(
                topic,
                "ROS 2 topic",
                format!("type {} is not pkg/msg/Name", M::ROS_TYPE),
            ));
        };
        let mut types = self.topic_types.lock().unwrap_or_else(PoisonError::into_inner);
        if let Some(&other) = types.get(topic) {
            if other != M::ROS_TYPE {
                return Err(TransportError::IncompatibleTypes {
                    topic: topic.to_string(),
                    our_type: M::ROS_TYPE,
                    other_type: Some(other),
                });
            }
        }
        let dds_topic = self
            .lock(topic)?
            .create_topic(&name, MessageTypeName::new(package, type_name), &qos.profile())
            .map_err(|e| open_failed(topic, "ROS 2 topic", e.to_string()))?;
        types.insert(topic.to_string(), M::ROS_TYPE);
        Ok(dds_topic)
    }

    fn lock(&self, topic: &str) -> Result<std::sync::MutexGuard<'_, ros2_client::Node>, TransportError> {
        self.node.lock().map_err(|_| open_failed(topic, "ROS 2 node", "node lock poisoned".to_string()))
    }
}

impl Drop for Ros2Node {
    fn drop(&mut self) {
        if let Ok(node) = self.node.lock() {
            node.stop_spinner();
        }
        if let Some(handle) = self.spinner.take() {
            let _ = handle.join();
        }
    }
}

fn open_failed(topic: &str, what: &'static str, detail: String) -> TransportError {
    TransportError::Open { topic: topic.to_string(), what, detail }
}

impl PortOpener for Ros2Node {
    fn kind(&self) -> TransportKind {
        TransportKind::Ros2
    }

    /// Opens on `topic` with the QoS DESIGN §6 gives `M` (state: best-effort keep-last 5;
    /// commands: reliable keep-last 10).
    fn open_publisher<M: PortMessage>(&self, topic: &str) -> Result<Box<dyn Publisher<M>>, TransportError> {
        M::ros2_publisher(self, topic)
    }

    fn open_subscriber<M: PortMessage>(&self, topic: &str) -> Result<Box<dyn Subscriber<M>>, TransportError> {
        M::ros2_subscriber(self, topic)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn domain_ids_are_validated() {
        assert_eq!(parse_domain_id("0").ok(), Some(0));
        assert_eq!(parse_domain_id(" 42 ").ok(), Some(42));
        assert_eq!(parse_domain_id("232").ok(), Some(232));
        assert!(parse_domain_id("233").is_err());
        assert!(parse_domain_id("-1").is_err());
        assert!(parse_domain_id("abc").is_err());
    }
}
