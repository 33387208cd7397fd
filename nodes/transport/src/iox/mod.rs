//! iceoryx2 ports: zero-copy shared memory between processes on this host.
//!
//! One [`IoxNode`] per process (or per test) opens services named
//! `"<namespace>/<topic without leading slash>"` with the capacities of
//! [`Iceoryx2Config`](crate::config::Iceoryx2Config). Publishers loan a sample in shared memory,
//! write it in place and send it; subscribers copy the (small, `Copy`) payload out and release the
//! slot at once. Subscribers queue `subscriber_buffer` samples; when a consumer falls further
//! behind, what happens is the service's delivery ([`IoxDelivery`]): with `overwrite_oldest`
//! (real time) the oldest sample is overwritten (iceoryx2 "safe overflow": a slow consumer sees
//! the newest data, never blocks the publisher) and the loss shows in [`Subscriber::missed`] as
//! a `seq` gap; with `backpressure` (lockstep) the publisher waits for room, at most
//! `backpressure_timeout_ms`, then drops that subscriber's copy and counts it in
//! [`Publisher::dropped`].
//!
//! A service's overflow behaviour is fixed by the node that creates it (in a graph, the first
//! node started: the recorder); nodes opening it later accept it as it is, so nodes with
//! different settings never fail to connect — [`IoxPublisher::delivery`] tells what is in
//! effect.
//!
//! Every service carries the user header [`SendHeader`] (the publisher's system clock at send),
//! which is part of the service's static config: every fracsim port of a service agrees on it,
//! and a foreign port opening the service without it gets `IncompatibleTypes`.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Duration;

use fracsim_msgs::Message;
use iceoryx2::port::backpressure_strategy::BackpressureStrategy;
use iceoryx2::port::publisher::Publisher as RawPublisher;
use iceoryx2::port::subscriber::Subscriber as RawSubscriber;
use iceoryx2::port::update_connections::UpdateConnections;
use iceoryx2::port::{BackpressureAction, BackpressureInfo};
use iceoryx2::prelude::{
    ipc_threadsafe, set_log_level_from_env_or, Config, FileName, LogLevel, Node, NodeBuilder, NodeName,
    SemanticString, ServiceName, SignalHandlingMode,
};
use iceoryx2::service::builder::publish_subscribe::{PublishSubscribeCreateError, PublishSubscribeOpenError};
use iceoryx2::service::port_factory::publish_subscribe::PortFactory;
use iceoryx2::service::port_factory::PortFactory as _;

use crate::config::{Iceoryx2Config, IoxDelivery};
use crate::seq_gap::SeqGapCounter;
use crate::{unix_time_ns, Publisher, Subscriber, Timed, TransportError};

pub use fracsim_msgs::SendHeader;

/// The iceoryx2 service flavour we use: inter-process, with thread-safe ports (so a port can be
/// moved to the thread that uses it; the uncontended lock costs tens of ns per send).
pub type IoxService = ipc_threadsafe::Service;

/// Attempts at opening a service that is briefly unavailable (being removed by its last user,
/// or created concurrently by another process).
pub const OPEN_RETRIES: u32 = 50;
/// Pause between those attempts (ms); `OPEN_RETRIES × OPEN_RETRY_MS` = 0.5 s at most.
pub const OPEN_RETRY_MS: u64 = 10;

/// Removes every file in [`IOX_SHM_DIR`](crate::preflight::IOX_SHM_DIR) whose name starts with
/// `prefix` and returns how many. iceoryx2 keeps a 16-byte management file per file prefix
/// (`<prefix>…global_mgmt`) after the prefix's last node has gone; a run with a prefix of its own
/// (a test, a benchmark) calls this once none of its nodes is alive. An empty prefix removes
/// nothing: it would match every file there.
pub fn remove_prefix_files(prefix: &str) -> usize {
    if prefix.is_empty() {
        return 0;
    }
    let Ok(entries) = std::fs::read_dir(crate::preflight::IOX_SHM_DIR) else { return 0 };
    entries
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().starts_with(prefix))
        .filter(|e| std::fs::remove_file(e.path()).is_ok())
        .count()
}

/// An iceoryx2 node: the entry point that owns this process's iceoryx2 resources.
#[derive(Debug)]
pub struct IoxNode {
    node: Node<IoxService>,
    namespace: String,
    settings: Iceoryx2Config,
    dead_nodes_cleaned: u64,
}

fn open_err(topic: &str, what: &'static str, detail: impl std::fmt::Debug) -> TransportError {
    TransportError::Open { topic: topic.to_string(), what, detail: format!("{detail:?}") }
}

impl IoxNode {
    /// Creates the node `name` (e.g. `fracsim_sim`), cleaning up the resources of dead nodes
    /// (processes killed without tearing down) first. Service names get the `namespace` prefix;
    /// an empty namespace means none.
    ///
    /// iceoryx2's own signal handling is disabled: SIGINT/SIGTERM keep their default effect
    /// unless the node installs handlers of its own.
    pub fn new(name: &str, namespace: &str, settings: &Iceoryx2Config) -> Result<Self, TransportError> {
        // iceoryx2 logs at info level by default (e.g. "no config file loaded"); keep errors
        // only unless IOX2_LOG_LEVEL says otherwise.
        set_log_level_from_env_or(LogLevel::Error);
        let mut config = Config::global_config().clone();
        if let Some(prefix) = &settings.file_prefix {
            config.global.prefix =
                FileName::new(prefix.as_bytes()).map_err(|e| open_err(name, "node (file prefix)", e))?;
        }
        // Clean up explicitly (instead of inside create) so we can count what was removed.
        config.global.node.cleanup_dead_nodes_on_creation = false;
        let node_name = NodeName::new(name).map_err(|e| open_err(name, "node (name)", e))?;
        let node = NodeBuilder::new()
            .name(&node_name)
            .config(&config)
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<IoxService>()
            .map_err(|e| open_err(name, "node", e))?;
        let cleaned = node.try_cleanup_dead_nodes();
        Ok(Self {
            node,
            namespace: namespace.to_string(),
            settings: settings.clone(),
            dead_nodes_cleaned: cleaned.cleanups,
        })
    }

    /// Dead nodes (of any process using the same file prefix) this node removed at start.
    pub fn dead_nodes_cleaned(&self) -> u64 {
        self.dead_nodes_cleaned
    }

    /// Removes the resources of dead nodes now; returns how many were cleaned.
    pub fn cleanup_dead_nodes(&self) -> u64 {
        self.node.try_cleanup_dead_nodes().cleanups
    }

    /// The settings services are opened with.
    pub fn settings(&self) -> &Iceoryx2Config {
        &self.settings
    }

    /// The iceoryx2 service name of a ROS 2 topic: `"<namespace>/fracsim/road"` for
    /// `/fracsim/road`.
    pub fn service_name(&self, topic: &str) -> String {
        let svc = fracsim_msgs::service_name(topic);
        if self.namespace.is_empty() {
            svc.to_string()
        } else {
            format!("{}/{svc}", self.namespace)
        }
    }

    fn open_service<M: Message>(
        &self,
        topic: &str,
    ) -> Result<PortFactory<IoxService, M, SendHeader>, TransportError> {
        let svc = self.service_name(topic);
        let name = ServiceName::new(&svc).map_err(|e| open_err(topic, "service (name)", e))?;
        let s = &self.settings;
        let builder = |history: usize| {
            self.node
                .service_builder(&name)
                .publish_subscribe::<M>()
                .user_header::<SendHeader>()
                .max_publishers(s.max_publishers)
                .max_subscribers(s.max_subscribers)
                .max_nodes(s.max_nodes)
                .subscriber_max_buffer_size(s.subscriber_buffer)
                .history_size(history)
        };
        // Open without requiring an overflow behaviour (the creator fixed it; see the module
        // docs), create with ours. A concurrent creator makes create fail: open again.
        let safe_overflow = s.effective_delivery() == IoxDelivery::OverwriteOldest;
        let mut attempt = 0;
        loop {
            let retry = match builder(s.history).open() {
                Ok(factory) => return Ok(factory),
                Err(PublishSubscribeOpenError::DoesNotExist) => {
                    match builder(history_of::<M>(s)).enable_safe_overflow(safe_overflow).create() {
                        Ok(factory) => return Ok(factory),
                        Err(
                            e @ (PublishSubscribeCreateError::AlreadyExists
                            | PublishSubscribeCreateError::IsBeingCreatedByAnotherInstance
                            | PublishSubscribeCreateError::HangsInCreation),
                        ) => format!("{e:?}"),
                        Err(e) => return Err(open_err(topic, "service (create)", e)),
                    }
                }
                Err(PublishSubscribeOpenError::IncompatibleTypes) => {
                    return Err(TransportError::IncompatibleTypes {
                        topic: topic.to_string(),
                        our_type: core::any::type_name::<M>(),
                        other_type: None,
                    })
                }
                Err(e) if is_transient(&e) => format!("{e:?}"),
                Err(e) => return Err(open_err(topic, "service", e)),
            };
            if attempt >= OPEN_RETRIES {
                return Err(open_err(topic, "service (still busy after retries)", retry));
            }
            attempt += 1;
            std::thread::sleep(Duration::from_millis(OPEN_RETRY_MS));
        }
    }

    /// A publisher of `M` on `topic`, delivering as `[transport.iceoryx2] delivery` says.
    pub fn publisher<M: Message>(&self, topic: &str) -> Result<IoxPublisher<M>, TransportError> {
        let service = self.open_service::<M>(topic)?;
        let dropped = Arc::new(AtomicU64::new(0));
        let builder = service.publisher_builder();
        let builder = match self.settings.effective_delivery() {
            // Only matters on a service created for back-pressure by another node: without
            // this, iceoryx2's default (retry until delivered) would block here for ever.
            IoxDelivery::OverwriteOldest => builder.backpressure_strategy(BackpressureStrategy::DiscardData),
            IoxDelivery::Backpressure => {
                let limit = Duration::from_millis(self.settings.backpressure_timeout_ms);
                let counter = Arc::clone(&dropped);
                builder
                    .backpressure_strategy(BackpressureStrategy::RetryUntilDelivered)
                    .set_backpressure_handler(move |info: &BackpressureInfo| {
                        if info.elapsed_time < limit {
                            BackpressureAction::Retry
                        } else {
                            counter.fetch_add(1, Ordering::Relaxed);
                            BackpressureAction::DiscardData
                        }
                    })
            }
        };
        let publisher = builder.create().map_err(|e| open_err(topic, "publisher", e))?;
        let delivery = if service.static_config().has_safe_overflow() {
            IoxDelivery::OverwriteOldest
        } else {
            self.settings.effective_delivery()
        };
        Ok(IoxPublisher { topic: topic.to_string(), publisher, dropped, delivery, _service: service })
    }

    /// A subscriber of `M` on `topic`, queueing `subscriber_buffer` samples.
    pub fn subscriber<M: Message>(&self, topic: &str) -> Result<IoxSubscriber<M>, TransportError> {
        let service = self.open_service::<M>(topic)?;
        let subscriber = service
            .subscriber_builder()
            .buffer_size(self.settings.subscriber_buffer)
            .create()
            .map_err(|e| open_err(topic, "subscriber", e))?;
        Ok(IoxSubscriber {
            topic: topic.to_string(),
            subscriber,
            gaps: SeqGapCounter::new(),
            _service: service,
        })
    }
}

/// The history a service of `M` is created with: `[transport.iceoryx2] history`, and at least
/// the newest sample for the types a late joiner needs at once ([`Message::KEEPS_LAST`]: the
/// model states). A subscriber gets it when it connects, which its publisher makes happen on
/// its next send or [`IoxPublisher::update_connections`].
pub fn history_of<M: Message>(settings: &Iceoryx2Config) -> usize {
    if M::KEEPS_LAST {
        settings.history.max(1)
    } else {
        settings.history
    }
}

fn is_transient(e: &PublishSubscribeOpenError) -> bool {
    use PublishSubscribeOpenError as O;
    matches!(e, O::IsMarkedForDestruction | O::HangsInCreation | O::ServiceInCorruptedState)
}

/// Publishes `M` over iceoryx2 shared memory.
#[derive(Debug)]
pub struct IoxPublisher<M: Message> {
    topic: String,
    publisher: RawPublisher<IoxService, M, SendHeader>,
    /// Subscriber copies dropped after waiting `backpressure_timeout_ms` (back-pressure only).
    dropped: Arc<AtomicU64>,
    delivery: IoxDelivery,
    _service: PortFactory<IoxService, M, SendHeader>,
}

impl<M: Message> IoxPublisher<M> {
    /// The topic this publisher serves.
    pub fn topic(&self) -> &str {
        &self.topic
    }

    /// How this publisher delivers in fact: [`IoxDelivery::OverwriteOldest`] on a service its
    /// creator made overflowing, whatever this node's config says.
    pub fn delivery(&self) -> IoxDelivery {
        self.delivery
    }

    /// Loans a sample in shared memory (default-initialised), lets `fill` write it in place and
    /// sends it with the send time in its [`SendHeader`]: no copy of the message at all.
    pub fn publish_with(&mut self, fill: impl FnOnce(&mut M)) -> Result<(), TransportError> {
        let mut sample = self.publisher.loan().map_err(|e| self.send_err(e))?;
        fill(sample.payload_mut());
        sample.user_header_mut().send_time_ns = unix_time_ns();
        sample.send().map_err(|e| self.send_err(e))?;
        Ok(())
    }

    /// Connects the subscribers that opened since the last send, handing each the samples the
    /// service keeps ([`history_of`]): what the sim does while it waits for its first inputs,
    /// so that a road or controller joining then sees state 0.
    pub fn update_connections(&self) -> Result<(), TransportError> {
        self.publisher.update_connections().map_err(|e| self.send_err(e))
    }

    fn send_err(&self, e: impl std::fmt::Debug) -> TransportError {
        TransportError::Send { topic: self.topic.clone(), detail: format!("{e:?}") }
    }
}

impl<M: Message> Publisher<M> for IoxPublisher<M> {
    fn publish(&mut self, msg: &M) -> Result<(), TransportError> {
        let mut sample = self.publisher.loan_uninit().map_err(|e| self.send_err(e))?;
        sample.user_header_mut().send_time_ns = unix_time_ns();
        sample.write_payload(*msg).send().map_err(|e| self.send_err(e))?;
        Ok(())
    }

    /// Subscriber copies dropped after a back-pressure wait timed out.
    fn dropped(&self) -> u64 {
        self.dropped.load(Ordering::Relaxed)
    }

    fn update_connections(&self) -> Result<(), TransportError> {
        IoxPublisher::update_connections(self)
    }
}

/// Receives `M` over iceoryx2 shared memory.
#[derive(Debug)]
pub struct IoxSubscriber<M: Message> {
    topic: String,
    subscriber: RawSubscriber<IoxService, M, SendHeader>,
    gaps: SeqGapCounter,
    _service: PortFactory<IoxService, M, SendHeader>,
}

impl<M: Message> IoxSubscriber<M> {
    /// The topic this subscriber listens to.
    pub fn topic(&self) -> &str {
        &self.topic
    }
}

impl<M: Message> Subscriber<M> for IoxSubscriber<M> {
    fn try_recv(&mut self) -> Result<Option<M>, TransportError> {
        Ok(self.try_recv_timed()?.map(|t| t.msg))
    }

    /// The sample with the send time from its [`SendHeader`].
    fn try_recv_timed(&mut self) -> Result<Option<Timed<M>>, TransportError> {
        match self.subscriber.receive() {
            Ok(Some(sample)) => {
                let msg = *sample.payload();
                let sent = sample.user_header().send_time_ns;
                self.gaps.observe(msg.seq());
                Ok(Some(Timed { msg, send_time_ns: (sent != 0).then_some(sent) }))
            }
            Ok(None) => Ok(None),
            Err(e) => Err(TransportError::Receive { topic: self.topic.clone(), detail: format!("{e:?}") }),
        }
    }

    fn missed(&self) -> u64 {
        self.gaps.missed()
    }

    fn set_seq_stride(&mut self, stride_ticks: u64) {
        self.gaps.set_stride(stride_ticks);
    }
}
