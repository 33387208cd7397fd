//! The facade nodes use: one publisher that fans out to every selected transport, one subscriber
//! that merges them, chosen by [`TransportConfig`].
//!
//! ```no_run
//! # use fracsim_transport::{config::TransportConfig, ports::Transports, Publisher};
//! # use fracsim_msgs::{Message, RoadInput};
//! # fn main() -> Result<(), fracsim_transport::TransportError> {
//! let cfg = TransportConfig::with_transports(&[fracsim_transport::config::TransportKind::Iceoryx2]);
//! let transports = Transports::open("fracsim_road", &cfg, None)?;
//! let mut road = transports.publisher::<RoadInput>(RoadInput::TOPIC)?;
//! road.publish(&RoadInput::default())?;
//! # Ok(()) }
//! ```
//!
//! ROS 2 plugs in through [`PortOpener`]: the ROS 2 context implements it and is passed to
//! [`Transports::with_ros2`].

use std::time::Duration;

use fracsim_msgs::Message;

use crate::config::{TransportConfig, TransportKind};
use crate::iox::IoxNode;
use crate::local::LocalBus;
pub use crate::port_message::PortMessage;
use crate::ros2::Ros2Node;
use crate::seq_gap::SeqGapCounter;
use crate::{poll_until, Publisher, Subscriber, Timed, TransportError};

/// Something that opens ports of any message type for one transport (iceoryx2 node, local bus,
/// ROS 2 context). The conformance suite is written against this trait too.
pub trait PortOpener {
    /// Which transport this is.
    fn kind(&self) -> TransportKind;
    /// A publisher of `M` on `topic`.
    fn open_publisher<M: PortMessage>(&self, topic: &str) -> Result<Box<dyn Publisher<M>>, TransportError>;
    /// A subscriber of `M` on `topic`.
    fn open_subscriber<M: PortMessage>(&self, topic: &str) -> Result<Box<dyn Subscriber<M>>, TransportError>;
}

impl PortOpener for IoxNode {
    fn kind(&self) -> TransportKind {
        TransportKind::Iceoryx2
    }
    fn open_publisher<M: PortMessage>(&self, topic: &str) -> Result<Box<dyn Publisher<M>>, TransportError> {
        M::iox_publisher(self, topic)
    }
    fn open_subscriber<M: PortMessage>(&self, topic: &str) -> Result<Box<dyn Subscriber<M>>, TransportError> {
        M::iox_subscriber(self, topic)
    }
}

impl PortOpener for LocalBus {
    fn kind(&self) -> TransportKind {
        TransportKind::Crossbeam
    }
    fn open_publisher<M: PortMessage>(&self, topic: &str) -> Result<Box<dyn Publisher<M>>, TransportError> {
        Ok(Box::new(self.publisher::<M>(topic)?))
    }
    fn open_subscriber<M: PortMessage>(&self, topic: &str) -> Result<Box<dyn Subscriber<M>>, TransportError> {
        Ok(Box::new(self.subscriber::<M>(topic)?))
    }
}

/// Stand-in ROS 2 opener for processes built without ROS 2: every open fails with
/// [`TransportError::Unavailable`].
#[derive(Debug, Clone, Copy, Default)]
pub struct NoRos2;

impl NoRos2 {
    fn unavailable(topic: &str) -> TransportError {
        TransportError::Unavailable {
            topic: topic.to_string(),
            transport: TransportKind::Ros2.name(),
            detail: "no ROS 2 context was given to Transports::with_ros2".to_string(),
        }
    }
}

impl PortOpener for NoRos2 {
    fn kind(&self) -> TransportKind {
        TransportKind::Ros2
    }
    fn open_publisher<M: PortMessage>(&self, topic: &str) -> Result<Box<dyn Publisher<M>>, TransportError> {
        Err(Self::unavailable(topic))
    }
    fn open_subscriber<M: PortMessage>(&self, topic: &str) -> Result<Box<dyn Subscriber<M>>, TransportError> {
        Err(Self::unavailable(topic))
    }
}

/// The transports of one node, opened from its [`TransportConfig`].
#[derive(Debug)]
pub struct Transports<R: PortOpener = NoRos2> {
    config: TransportConfig,
    iox: Option<IoxNode>,
    local: Option<LocalBus>,
    ros2: Option<R>,
}

impl Transports<NoRos2> {
    /// Opens the selected transports for node `node_name` without ROS 2 (selecting ros2 then makes
    /// every port open fail with [`TransportError::Unavailable`]). `local` shares an in-process
    /// bus with other nodes of this process; `None` makes a new one when crossbeam is selected.
    pub fn open(
        node_name: &str,
        config: &TransportConfig,
        local: Option<LocalBus>,
    ) -> Result<Self, TransportError> {
        Transports::with_ros2(node_name, config, local, None)
    }
}

impl Transports<Ros2Node> {
    /// Opens the selected transports for node `fracsim_<node_name>`, creating its ROS 2 node
    /// (domain from `[transport.ros2]` or `ROS_DOMAIN_ID`) when ros2 is selected.
    pub fn open_node(node_name: &str, config: &TransportConfig) -> Result<Self, TransportError> {
        Self::open_node_with(node_name, config, None)
    }

    /// [`Transports::open_node`], the ROS 2 node offering `parameters` (when given and ros2 is
    /// selected; without ROS 2 there is no parameter service and they stay as configured).
    pub fn open_node_with(
        node_name: &str,
        config: &TransportConfig,
        parameters: Option<crate::ros2::NodeParameters>,
    ) -> Result<Self, TransportError> {
        let ros2 = if config.uses(TransportKind::Ros2) {
            let mut ros2 =
                Ros2Node::from_config_with(node_name, &config.ros2, &config.namespace, parameters)?;
            ros2.set_mirror_only(config.between_nodes() != Some(TransportKind::Ros2));
            Some(ros2)
        } else {
            None
        };
        Transports::with_ros2(node_name, config, None, ros2)
    }
}

impl<R: PortOpener> Transports<R> {
    /// Opens the selected transports, with `ros2` as the ROS 2 port opener.
    pub fn with_ros2(
        node_name: &str,
        config: &TransportConfig,
        local: Option<LocalBus>,
        ros2: Option<R>,
    ) -> Result<Self, TransportError> {
        config.validate()?;
        let iox = if config.uses(TransportKind::Iceoryx2) {
            Some(IoxNode::new(node_name, &config.namespace, &config.iceoryx2)?)
        } else {
            None
        };
        let local = if config.uses(TransportKind::Crossbeam) {
            Some(local.unwrap_or_else(|| LocalBus::new(config.crossbeam.capacity)))
        } else {
            None
        };
        Ok(Self { config: config.clone(), iox, local, ros2 })
    }

    /// The config these transports were opened with.
    pub fn config(&self) -> &TransportConfig {
        &self.config
    }

    /// The iceoryx2 node, when selected.
    pub fn iox(&self) -> Option<&IoxNode> {
        self.iox.as_ref()
    }

    /// The in-process bus, when selected.
    pub fn local(&self) -> Option<&LocalBus> {
        self.local.as_ref()
    }

    /// The ROS 2 opener, when given.
    pub fn ros2(&self) -> Option<&R> {
        self.ros2.as_ref()
    }

    /// Opens a port with `open` on every selected transport that `wanted` accepts.
    fn each<T>(
        &self,
        topic: &str,
        wanted: impl Fn(TransportKind) -> bool,
        mut open: impl FnMut(Opener<'_, R>) -> Result<T, TransportError>,
    ) -> Result<Vec<(TransportKind, T)>, TransportError> {
        let mut out = Vec::with_capacity(self.config.transports.len());
        for kind in self.config.transports.iter().copied().filter(|&k| wanted(k)) {
            let opener = match kind {
                TransportKind::Iceoryx2 => self.iox.as_ref().map(Opener::Iox),
                TransportKind::Crossbeam => self.local.as_ref().map(Opener::Local),
                TransportKind::Ros2 => self.ros2.as_ref().map(Opener::Ros2),
            };
            let port = match opener {
                Some(o) => open(o)?,
                None if kind == TransportKind::Ros2 => return Err(NoRos2::unavailable(topic)),
                None => {
                    return Err(TransportError::Unavailable {
                        topic: topic.to_string(),
                        transport: kind.name(),
                        detail: "not opened".to_string(),
                    })
                }
            };
            out.push((kind, port));
        }
        Ok(out)
    }

    /// A publisher of `M` on `topic` that publishes to every selected transport.
    pub fn publisher<M: PortMessage>(&self, topic: &str) -> Result<FanoutPublisher<M>, TransportError> {
        let ports = self.each(topic, |_| true, |o| o.publisher::<M>(topic))?;
        Ok(FanoutPublisher { ports })
    }

    /// A subscriber of `M` on `topic` over the fastest selected transport only
    /// ([`TransportConfig::between_nodes`]): what nodes of one graph use between themselves,
    /// while they publish on every selected transport for outside consumers. No port is opened
    /// on the other transports: a ROS 2 reader opened and dropped at once stayed matched by the
    /// writers (still 5 s later, measured), so every node's ROS 2 writers put each sample
    /// through DDS for nobody, at every tick of a run at pace max.
    pub fn fastest_subscriber<M: PortMessage>(
        &self,
        topic: &str,
    ) -> Result<MergedSubscriber<M>, TransportError> {
        let fastest = self.config.between_nodes();
        let ports = self.each(topic, |k| Some(k) == fastest, |o| o.subscriber::<M>(topic))?;
        Ok(MergedSubscriber::from_ports(ports))
    }

    /// A subscriber of `M` on `topic` that merges every selected transport (duplicates of one
    /// sample arriving over several transports are delivered once).
    pub fn subscriber<M: PortMessage>(&self, topic: &str) -> Result<MergedSubscriber<M>, TransportError> {
        let ports = self.each(topic, |_| true, |o| o.subscriber::<M>(topic))?;
        Ok(MergedSubscriber::from_ports(ports))
    }
}

enum Opener<'a, R> {
    Iox(&'a IoxNode),
    Local(&'a LocalBus),
    Ros2(&'a R),
}

impl<R: PortOpener> Opener<'_, R> {
    fn publisher<M: PortMessage>(&self, topic: &str) -> Result<Box<dyn Publisher<M>>, TransportError> {
        match self {
            Self::Iox(o) => o.open_publisher(topic),
            Self::Local(o) => o.open_publisher(topic),
            Self::Ros2(o) => o.open_publisher(topic),
        }
    }
    fn subscriber<M: PortMessage>(&self, topic: &str) -> Result<Box<dyn Subscriber<M>>, TransportError> {
        match self {
            Self::Iox(o) => o.open_subscriber(topic),
            Self::Local(o) => o.open_subscriber(topic),
            Self::Ros2(o) => o.open_subscriber(topic),
        }
    }
}

/// Publishes each sample on every transport it was opened with.
pub struct FanoutPublisher<M: Message> {
    ports: Vec<(TransportKind, Box<dyn Publisher<M>>)>,
}

impl<M: Message> FanoutPublisher<M> {
    /// Builds a fan-out over ports opened elsewhere.
    pub fn from_ports(ports: Vec<(TransportKind, Box<dyn Publisher<M>>)>) -> Self {
        Self { ports }
    }

    /// The transports, in publishing order.
    pub fn kinds(&self) -> impl Iterator<Item = TransportKind> + '_ {
        self.ports.iter().map(|(k, _)| *k)
    }

    /// Before the node exits: when it publishes over ROS 2, waits until the DDS thread has
    /// written everything queued and keeps the port open for the rest of `linger`, so the last
    /// samples are not lost with the process (the DDS thread is not joined on drop) and a
    /// reliable writer can still repair what a subscriber missed. Without ROS 2, returns at once.
    /// `false` if samples were still queued after `linger`.
    pub fn linger(&self, linger: Duration) -> bool {
        if self.matched_subscribers().is_none() {
            return true;
        }
        let start = std::time::Instant::now();
        let flushed = self.flush(linger);
        std::thread::sleep(linger.saturating_sub(start.elapsed()));
        flushed
    }

    /// Drops counted by the port of `kind` (0 if not used).
    pub fn dropped_on(&self, kind: TransportKind) -> u64 {
        self.ports.iter().filter(|(k, _)| *k == kind).map(|(_, p)| p.dropped()).sum()
    }
}

impl<M: Message> Publisher<M> for FanoutPublisher<M> {
    /// Publishes on every transport, even if one fails; returns the first failure.
    fn publish(&mut self, msg: &M) -> Result<(), TransportError> {
        let mut first_err = None;
        for (_, port) in &mut self.ports {
            if let Err(e) = port.publish(msg) {
                first_err.get_or_insert(e);
            }
        }
        first_err.map_or(Ok(()), Err)
    }

    fn dropped(&self) -> u64 {
        self.ports.iter().map(|(_, p)| p.dropped()).sum()
    }

    fn decimated(&self) -> u64 {
        self.ports.iter().map(|(_, p)| p.decimated()).sum()
    }

    /// The count of the first port that has one (the ROS 2 port).
    fn matched_subscribers(&self) -> Option<usize> {
        self.ports.iter().find_map(|(_, p)| p.matched_subscribers())
    }

    fn update_connections(&self) -> Result<(), TransportError> {
        self.ports.iter().try_for_each(|(_, p)| p.update_connections())
    }

    fn flush(&self, timeout: Duration) -> bool {
        let start = std::time::Instant::now();
        self.ports.iter().all(|(_, p)| p.flush(timeout.saturating_sub(start.elapsed())))
    }
}

/// A sample whose `seq` is at most this many ticks behind the newest delivered one is taken as
/// a duplicate (the same sample over another transport); further behind, as a restarted
/// publisher counting from 0 again.
pub const DEDUP_WINDOW_TICKS: u64 = 1024;

/// Receives from every transport it was opened with, round-robin, delivering each `seq` once.
pub struct MergedSubscriber<M: Message> {
    ports: Vec<(TransportKind, Box<dyn Subscriber<M>>)>,
    next: usize,
    last_seq: Option<u64>,
    /// The sample delivered last (one port: [`MergedSubscriber::is_repeat`]).
    last: Option<M>,
    gaps: SeqGapCounter,
    duplicates: u64,
}

impl<M: Message> MergedSubscriber<M> {
    /// Builds a merge over ports opened elsewhere.
    pub fn from_ports(ports: Vec<(TransportKind, Box<dyn Subscriber<M>>)>) -> Self {
        Self { ports, next: 0, last_seq: None, last: None, gaps: SeqGapCounter::new(), duplicates: 0 }
    }

    /// Samples discarded as duplicates of an already delivered `seq`.
    pub fn duplicates(&self) -> u64 {
        self.duplicates
    }

    fn is_duplicate(&self, seq: u64) -> bool {
        self.last_seq.is_some_and(|last| seq <= last && last - seq <= DEDUP_WINDOW_TICKS)
    }

    /// One port: whether `msg` repeats the sample delivered last, whole (a publisher writing
    /// its newest sample again for newcomers: `Publisher::update_connections`), counted as a
    /// duplicate; otherwise it becomes the last. Two samples of one seq that differ (two
    /// parameter changes of a tick, two graphs on one namespace) are both delivered.
    fn is_repeat(&mut self, msg: &M) -> bool {
        if self.last.as_ref() == Some(msg) {
            self.duplicates += 1;
            return true;
        }
        self.last = Some(*msg);
        false
    }
}

impl<M: Message> Subscriber<M> for MergedSubscriber<M> {
    fn try_recv(&mut self) -> Result<Option<M>, TransportError> {
        if self.ports.len() == 1 {
            while let Some(msg) = self.ports[0].1.try_recv()? {
                if self.is_repeat(&msg) {
                    continue;
                }
                return Ok(Some(msg));
            }
            return Ok(None);
        }
        Ok(self.try_recv_timed()?.map(|timed| timed.msg))
    }

    fn try_recv_timed(&mut self) -> Result<Option<Timed<M>>, TransportError> {
        let n = self.ports.len();
        if n == 1 {
            while let Some(timed) = self.ports[0].1.try_recv_timed()? {
                if self.is_repeat(&timed.msg) {
                    continue;
                }
                return Ok(Some(timed));
            }
            return Ok(None);
        }
        for i in 0..n {
            let idx = (self.next + i) % n;
            while let Some(timed) = self.ports[idx].1.try_recv_timed()? {
                let seq = timed.msg.seq();
                if self.is_duplicate(seq) {
                    self.duplicates += 1;
                    continue;
                }
                self.last_seq = Some(seq);
                self.gaps.observe(seq);
                self.next = (idx + 1) % n;
                return Ok(Some(timed));
            }
        }
        Ok(None)
    }

    fn recv_timeout(&mut self, timeout: Duration) -> Result<Option<M>, TransportError> {
        if self.ports.len() == 1 {
            let start = std::time::Instant::now();
            loop {
                let left = timeout.saturating_sub(start.elapsed());
                let Some(msg) = self.ports[0].1.recv_timeout(left)? else { return Ok(None) };
                if !self.is_repeat(&msg) {
                    return Ok(Some(msg));
                }
                if left.is_zero() {
                    return Ok(None);
                }
            }
        }
        poll_until(timeout, || self.try_recv())
    }

    fn missed(&self) -> u64 {
        if self.ports.len() == 1 {
            self.ports[0].1.missed()
        } else {
            self.gaps.missed()
        }
    }

    fn set_seq_stride(&mut self, stride_ticks: u64) {
        self.gaps.set_stride(stride_ticks);
        for (_, port) in &mut self.ports {
            port.set_seq_stride(stride_ticks);
        }
    }
}
