//! The `[transport]` section: which transports the ports use, and their settings.
//!
//! ```toml
//! [transport]
//! transports = ["iceoryx2", "ros2"]   # any subset of iceoryx2, ros2, crossbeam
//! namespace = ""                      # the run's: iceoryx2 "<ns>/fracsim/road", ROS 2 "/<ns>/fracsim/road"
//! [transport.iceoryx2]
//! subscriber_buffer = 64
//! delivery = "backpressure"           # or "overwrite_oldest"; unset: chosen by the sim's mode
//! ```

use serde::{Deserialize, Serialize};

use crate::{validate_namespace, ConfigError, Delivery};

/// One transport a port can use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TransportKind {
    /// iceoryx2 shared memory (zero-copy, between processes on this host).
    Iceoryx2,
    /// ROS 2 via ros2-client / RustDDS (CDR over DDS).
    Ros2,
    /// crossbeam channels inside one process.
    Crossbeam,
}

impl TransportKind {
    /// The name used in config files and errors.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Iceoryx2 => "iceoryx2",
            Self::Ros2 => "ros2",
            Self::Crossbeam => "crossbeam",
        }
    }
}

/// Default publishers per iceoryx2 service: the producing node, a replay node, and two spare
/// (a test injector, a tool). iceoryx2's own default is 2.
pub const DEFAULT_MAX_PUBLISHERS: usize = 4;
/// Default subscribers per iceoryx2 service: sim, controller, recorder, ROS 2 bridge and tools.
pub const DEFAULT_MAX_SUBSCRIBERS: usize = 8;
/// Default nodes that may open one iceoryx2 service (publishers + subscribers + spares).
pub const DEFAULT_MAX_NODES: usize = 16;
/// Default subscriber queue depth (samples). iceoryx2's default of 2 loses samples whenever a
/// 1 kHz consumer is descheduled for 2 ms; DESIGN §8 measured VM stalls of 12–28 ms, so 64
/// covers a 64 ms stall at 1 kHz (6.4 ms at 10 kHz) for ≈70 kB of shared memory per publisher.
pub const DEFAULT_SUBSCRIBER_BUFFER: usize = 64;
/// Default in-process channel capacity (samples): 1 s at 1 kHz.
pub const DEFAULT_CROSSBEAM_CAPACITY: usize = 1024;
/// Default depth of the bounded queue feeding the ROS 2 publishing thread (samples).
pub const DEFAULT_ROS2_QUEUE: usize = 256;
/// [`Ros2Config::queue`] of a lockstep run at pace max unless the scenario sets it (samples;
/// the scenario loader applies it). A publisher whose topic only outside tools read writes
/// to DDS in batches then (`fracsim_transport::ros2::MIRROR_BATCH_US`), and its DDS thread
/// shares the 2 CPUs with the busy graph: with 256 (and 500 µs batches), bagley-torvik over
/// iceoryx2 + ROS 2 (150 000 ticks/s) dropped 670–14 000 state samples of 60 001 in five
/// runs; with 4096, none in two. 4096 samples of our largest message are 1.2 MB per publisher.
pub const DEFAULT_MAX_PACE_ROS2_QUEUE: usize = 4096;
/// Default least keep-last depth of every DDS writer and reader history (samples): 64 ms at
/// 1 kHz. RustDDS's writer history is also its buffer towards its event-loop thread; with the
/// QoS depth of 5 a 1 kHz stream lost samples after stalls of > 5 ms on our shared 2-core VM
/// (the conformance test `no_loss_at_1khz` failed), none with 64.
pub const DEFAULT_ROS2_HISTORY_DEPTH: usize = 64;

/// Default [`Ros2Config::match_timeout_ms`] (ms): how long a publisher whose subscribers in the
/// graph read over ROS 2 waits for them to match before its first sample. DDS discovery on one
/// host takes 0.1–2 s here; nodes started by hand (`run.sh --external`) may need longer.
pub const DEFAULT_MATCH_TIMEOUT_MS: u64 = 15_000;
/// Largest accepted [`Ros2Config::match_timeout_ms`] (ms): ten minutes.
pub const MAX_MATCH_TIMEOUT_MS: u64 = 600_000;

/// Default [`Iceoryx2Config::backpressure_timeout_ms`] (ms): how long a back-pressured
/// publisher waits for one full subscriber queue before it drops that subscriber's copy (and
/// counts it). Far beyond a recorder's slowest pass (a chunk write, ~1 ms; VM stalls of up to
/// ~30 ms, DESIGN §8), short enough that a subscriber that stopped reading (a killed process not
/// yet cleaned up) slows the run down visibly instead of hanging it.
pub const DEFAULT_BACKPRESSURE_TIMEOUT_MS: u64 = 1000;
/// Largest accepted [`Iceoryx2Config::backpressure_timeout_ms`] (ms).
pub const MAX_BACKPRESSURE_TIMEOUT_MS: u64 = 60_000;
/// Largest accepted iceoryx2 port and node count per service (`max_publishers`,
/// `max_subscribers`, `max_nodes`): far beyond a graph's few nodes; iceoryx2 sizes its shared
/// management segments by them.
pub const MAX_IOX_PORTS: usize = 256;
/// Largest accepted iceoryx2 `subscriber_buffer` (samples): 65 s at 1 kHz; the shared memory
/// of one publisher grows with it times `max_subscribers` times the sample size (≤ 304 bytes).
pub const MAX_IOX_SUBSCRIBER_BUFFER: usize = 1 << 16;
/// Largest accepted in-process queue depth (`crossbeam.capacity`, `ros2.queue`,
/// `ros2.history_depth`; samples): 17 min at 1 kHz, at most 304 MiB of our largest message (the sim status).
/// These queues are allocated whole when a port opens.
pub const MAX_QUEUE_SAMPLES: usize = 1 << 20;

/// What an iceoryx2 publisher does when a subscriber's queue is full.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum IoxDelivery {
    /// The oldest queued sample is overwritten (iceoryx2 "safe overflow"): the publisher never
    /// waits and a slow subscriber sees the newest data; what it lost shows as `seq` gaps. For
    /// real-time runs.
    OverwriteOldest,
    /// The publisher waits until the subscriber has room (iceoryx2 back-pressure), at most
    /// [`Iceoryx2Config::backpressure_timeout_ms`] per sample, then drops that subscriber's
    /// copy and counts it in the publisher's `dropped()` count. Lossless: for lockstep runs, where a
    /// publisher at pace max would otherwise outrun the recorder.
    Backpressure,
}

impl IoxDelivery {
    /// The name used in config files.
    pub const fn name(self) -> &'static str {
        match self {
            Self::OverwriteOldest => "overwrite_oldest",
            Self::Backpressure => "backpressure",
        }
    }
}

/// iceoryx2 service capacities and file prefix.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Iceoryx2Config {
    /// Publishers per service.
    pub max_publishers: usize,
    /// Subscribers per service.
    pub max_subscribers: usize,
    /// Nodes per service.
    pub max_nodes: usize,
    /// Samples each subscriber queues before the publisher overwrites or waits (see `delivery`).
    pub subscriber_buffer: usize,
    /// What a publisher does when a subscriber's queue is full. `None` (unset) means
    /// [`IoxDelivery::OverwriteOldest`] here; the scenario loader sets it from the sim's mode
    /// (lockstep: back-pressure). The process that creates a service fixes its overflow
    /// behaviour; see `fracsim_transport::iox::IoxNode`.
    pub delivery: Option<IoxDelivery>,
    /// With [`IoxDelivery::Backpressure`]: the longest a publisher waits for one full
    /// subscriber queue (ms) before dropping that subscriber's copy.
    pub backpressure_timeout_ms: u64,
    /// Samples a late-joining subscriber gets replayed (0: volatile, like ROS 2's default).
    pub history: usize,
    /// Prefix of every file iceoryx2 creates (`/dev/shm/<prefix>…`); `None` keeps `iox2_`.
    /// Processes only see each other with the same prefix; tests use it for isolation.
    pub file_prefix: Option<String>,
}

impl Default for Iceoryx2Config {
    fn default() -> Self {
        Self {
            max_publishers: DEFAULT_MAX_PUBLISHERS,
            max_subscribers: DEFAULT_MAX_SUBSCRIBERS,
            max_nodes: DEFAULT_MAX_NODES,
            subscriber_buffer: DEFAULT_SUBSCRIBER_BUFFER,
            delivery: None,
            backpressure_timeout_ms: DEFAULT_BACKPRESSURE_TIMEOUT_MS,
            history: 0,
            file_prefix: None,
        }
    }
}

impl Iceoryx2Config {
    /// The delivery in effect: the configured one, else [`IoxDelivery::OverwriteOldest`].
    pub fn effective_delivery(&self) -> IoxDelivery {
        self.delivery.unwrap_or(IoxDelivery::OverwriteOldest)
    }
}

/// In-process (crossbeam) channel settings.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CrossbeamConfig {
    /// Samples each subscriber's channel holds before the publisher drops (and counts).
    pub capacity: usize,
}

impl Default for CrossbeamConfig {
    fn default() -> Self {
        Self { capacity: DEFAULT_CROSSBEAM_CAPACITY }
    }
}

/// ROS 2 settings (used by the transport's ROS 2 ports).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Ros2Config {
    /// DDS domain; `None` honours `ROS_DOMAIN_ID` (0 when unset).
    pub domain_id: Option<u16>,
    /// Depth of the bounded queue between the real-time thread and the DDS thread (samples);
    /// [`DEFAULT_MAX_PACE_ROS2_QUEUE`] in a lockstep run at pace max unless set.
    pub queue: usize,
    /// Least keep-last depth of this node's DDS writer and reader histories (samples). The
    /// topics' declared QoS (DESIGN §6: state keep-last 5, commands 10, /clock 1) is what they
    /// are offered and recorded as; history depth is not part of DDS QoS matching, so a deeper
    /// local history stays compatible with every ROS 2 subscriber while bridging stalls of the
    /// DDS threads of up to `history_depth` ticks.
    pub history_depth: usize,
    /// Delivery of the state/sensor streams (model states, road, status, DAC output; commands
    /// are always reliable, `/clock` always best-effort). `None` (unset) means best-effort
    /// (DESIGN §6) here; the scenario loader sets it from the sim's mode (lockstep: reliable,
    /// where a lost sample would stall the graph or the recording). See `fracsim_transport::ros2::TopicQos::for_type_with`.
    pub stream_delivery: Option<Delivery>,
    /// How long a publisher waits, before its first sample, for the graph's subscribers that
    /// read it over ROS 2 to match (ms); then the node fails naming the topic. DDS topics are
    /// volatile: what is sent before a subscriber matched never reaches it.
    pub match_timeout_ms: u64,
    /// When ROS 2 only mirrors the run for outside tools (the nodes read each other over
    /// iceoryx2), per-tick topics go out on it at most this often, in Hz of simulation time:
    /// the sample of every [`Ros2Config::mirror_every_ticks`]-th tick; the rest is decimated
    /// and counted. `/clock`, the status and events go out whole; the recording has every
    /// sample. ROS 2 between the nodes is never decimated.
    pub mirror_rate_hz: u32,
    /// Every how many ticks a per-tick mirror sample goes out: set by the scenario loader from
    /// `mirror_rate_hz` and the tick rate (1: every tick). Not a setting of its own.
    #[serde(skip)]
    pub mirror_every_ticks: u64,
}

/// Default [`Ros2Config::mirror_rate_hz`] (Hz): every tick of a 1 kHz run; one in ten at
/// 10 kHz, where writing every sample through RustDDS would take the CPU the tick needs.
pub const DEFAULT_MIRROR_RATE_HZ: u32 = 1000;

impl Default for Ros2Config {
    fn default() -> Self {
        Self {
            domain_id: None,
            queue: DEFAULT_ROS2_QUEUE,
            history_depth: DEFAULT_ROS2_HISTORY_DEPTH,
            stream_delivery: None,
            match_timeout_ms: DEFAULT_MATCH_TIMEOUT_MS,
            mirror_rate_hz: DEFAULT_MIRROR_RATE_HZ,
            mirror_every_ticks: 1,
        }
    }
}

impl Ros2Config {
    /// The stream delivery in effect: the configured one, else [`Delivery::BestEffort`].
    pub fn effective_stream_delivery(&self) -> Delivery {
        self.stream_delivery.unwrap_or(Delivery::BestEffort)
    }
}

/// Which transports a node's ports use, and their settings.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TransportConfig {
    /// Transports every port of the node uses (publishers fan out, subscribers merge).
    pub transports: Vec<TransportKind>,
    /// The run's namespace: prefix of every iceoryx2 service name (`"<namespace>/fracsim/road"`)
    /// and of every ROS 2 topic, `/clock` included (`/<namespace>/fracsim/road`,
    /// `/<namespace>/clock`); empty for none.
    /// run.sh chooses one per run unless the scenario or `FRACSIM_NAMESPACE` sets it.
    pub namespace: String,
    /// iceoryx2 settings.
    pub iceoryx2: Iceoryx2Config,
    /// crossbeam settings.
    pub crossbeam: CrossbeamConfig,
    /// ROS 2 settings.
    pub ros2: Ros2Config,
}

impl Default for TransportConfig {
    fn default() -> Self {
        Self {
            transports: vec![TransportKind::Iceoryx2, TransportKind::Ros2],
            namespace: String::new(),
            iceoryx2: Iceoryx2Config::default(),
            crossbeam: CrossbeamConfig::default(),
            ros2: Ros2Config::default(),
        }
    }
}

fn invalid(field: &'static str, value: impl ToString, reason: impl Into<String>) -> ConfigError {
    ConfigError { field, value: value.to_string(), reason: reason.into() }
}

/// `value` must be in 1..=`max`.
fn require_count(field: &'static str, value: usize, max: usize) -> Result<(), ConfigError> {
    if value == 0 || value > max {
        return Err(invalid(field, value, format!("must be in 1..={max}")));
    }
    Ok(())
}

impl TransportConfig {
    /// A config using exactly `transports`, other settings default.
    pub fn with_transports(transports: &[TransportKind]) -> Self {
        Self { transports: transports.to_vec(), ..Self::default() }
    }

    /// Whether `kind` is selected.
    pub fn uses(&self, kind: TransportKind) -> bool {
        self.transports.contains(&kind)
    }

    /// The transport the nodes of one graph read each other over: the fastest selected
    /// (iceoryx2, else crossbeam, else ROS 2); the others serve outside consumers.
    pub fn between_nodes(&self) -> Option<TransportKind> {
        [TransportKind::Iceoryx2, TransportKind::Crossbeam, TransportKind::Ros2]
            .into_iter()
            .find(|&k| self.uses(k))
    }

    /// Samples a subscriber between the graph's nodes queues: the queue of the
    /// [`Self::between_nodes`] transport (iceoryx2's `subscriber_buffer`, crossbeam's
    /// `capacity`, ROS 2's `queue`).
    pub fn between_nodes_queue(&self) -> usize {
        match self.between_nodes() {
            Some(TransportKind::Crossbeam) => self.crossbeam.capacity,
            Some(TransportKind::Ros2) => self.ros2.queue,
            Some(TransportKind::Iceoryx2) | None => self.iceoryx2.subscriber_buffer,
        }
    }

    /// Checks every setting; the error names the field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.transports.is_empty() {
            return Err(invalid("transport.transports", "[]", "select at least one transport"));
        }
        for (i, kind) in self.transports.iter().enumerate() {
            if self.transports[..i].contains(kind) {
                return Err(invalid("transport.transports", kind.name(), "listed twice"));
            }
        }
        validate_namespace(&self.namespace)?;
        let i = &self.iceoryx2;
        require_count("transport.iceoryx2.max_publishers", i.max_publishers, MAX_IOX_PORTS)?;
        require_count("transport.iceoryx2.max_subscribers", i.max_subscribers, MAX_IOX_PORTS)?;
        require_count("transport.iceoryx2.max_nodes", i.max_nodes, MAX_IOX_PORTS)?;
        require_count(
            "transport.iceoryx2.subscriber_buffer",
            i.subscriber_buffer,
            MAX_IOX_SUBSCRIBER_BUFFER,
        )?;
        if i.history > i.subscriber_buffer {
            return Err(invalid(
                "transport.iceoryx2.history",
                i.history,
                "must not exceed subscriber_buffer",
            ));
        }
        if i.backpressure_timeout_ms == 0 || i.backpressure_timeout_ms > MAX_BACKPRESSURE_TIMEOUT_MS {
            return Err(invalid(
                "transport.iceoryx2.backpressure_timeout_ms",
                i.backpressure_timeout_ms,
                "must be in 1..=60000",
            ));
        }
        if let Some(p) = &i.file_prefix {
            if p.is_empty() || !p.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-') {
                return Err(invalid("transport.iceoryx2.file_prefix", p, "use 1+ of [A-Za-z0-9_-]"));
            }
        }
        require_count("transport.crossbeam.capacity", self.crossbeam.capacity, MAX_QUEUE_SAMPLES)?;
        require_count("transport.ros2.queue", self.ros2.queue, MAX_QUEUE_SAMPLES)?;
        require_count("transport.ros2.history_depth", self.ros2.history_depth, MAX_QUEUE_SAMPLES)?;
        let m = self.ros2.match_timeout_ms;
        if m == 0 || m > MAX_MATCH_TIMEOUT_MS {
            return Err(invalid(
                "transport.ros2.match_timeout_ms",
                m,
                format!("must be in 1..={MAX_MATCH_TIMEOUT_MS}"),
            ));
        }
        if self.ros2.mirror_rate_hz == 0 {
            return Err(invalid("transport.ros2.mirror_rate_hz", 0, "must be at least 1 Hz"));
        }
        if self.ros2.domain_id.is_some_and(|d| d > 232) {
            return Err(invalid("transport.ros2.domain_id", format!("{:?}", self.ros2.domain_id), "0..=232"));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_is_iceoryx2_and_ros2_and_valid() {
        let c = TransportConfig::default();
        assert_eq!(c.transports, [TransportKind::Iceoryx2, TransportKind::Ros2]);
        c.validate().unwrap();
        assert_eq!(c.between_nodes_queue(), DEFAULT_SUBSCRIBER_BUFFER);
        let local = TransportConfig::with_transports(&[TransportKind::Crossbeam, TransportKind::Ros2]);
        assert_eq!(local.between_nodes_queue(), DEFAULT_CROSSBEAM_CAPACITY);
        assert_eq!(
            TransportConfig::with_transports(&[TransportKind::Ros2]).between_nodes_queue(),
            DEFAULT_ROS2_QUEUE
        );
    }

    #[test]
    fn toml_subset_parses_and_unknown_keys_fail() {
        let c: TransportConfig = toml::from_str(
            "transports = [\"crossbeam\", \"iceoryx2\"]\nnamespace = \"t1\"\n[iceoryx2]\nsubscriber_buffer = 16\n",
        )
        .unwrap();
        assert!(c.uses(TransportKind::Crossbeam) && c.uses(TransportKind::Iceoryx2));
        assert!(!c.uses(TransportKind::Ros2));
        assert_eq!(c.iceoryx2.subscriber_buffer, 16);
        assert_eq!(c.iceoryx2.max_subscribers, DEFAULT_MAX_SUBSCRIBERS);
        assert_eq!(c.iceoryx2.delivery, None);
        assert_eq!(c.iceoryx2.effective_delivery(), IoxDelivery::OverwriteOldest);
        let c: TransportConfig = toml::from_str("[iceoryx2]\ndelivery = \"backpressure\"\n").unwrap();
        assert_eq!(c.iceoryx2.effective_delivery(), IoxDelivery::Backpressure);
        assert!(toml::from_str::<TransportConfig>("[iceoryx2]\ndelivery = \"block\"\n").is_err());
        assert!(toml::from_str::<TransportConfig>("transport = [\"ros2\"]").is_err());
        assert!(toml::from_str::<TransportConfig>("transports = [\"zenoh\"]").is_err());
    }

    #[test]
    fn a_namespace_is_ros2_name_tokens() {
        for ok in ["", "rig_a", "lab/rig_a", "_x", "run_123_456", "A1"] {
            let c = TransportConfig { namespace: ok.to_string(), ..TransportConfig::default() };
            assert!(c.validate().is_ok(), "{ok:?} refused");
        }
        for bad in ["a-b", "/a", "a/", "a//b", "1a", "a__b", "a b", "ü"] {
            let c = TransportConfig { namespace: bad.to_string(), ..TransportConfig::default() };
            let e = c.validate().unwrap_err().to_string();
            assert!(e.contains("transport.namespace") && e.contains("ROS 2 name tokens"), "{bad:?}: {e}");
        }
    }

    #[test]
    fn validation_names_the_field() {
        let mut c = TransportConfig::default();
        c.iceoryx2.subscriber_buffer = 0;
        let e = c.validate().unwrap_err().to_string();
        assert!(e.contains("transport.iceoryx2.subscriber_buffer"), "{e}");
        let c = TransportConfig::with_transports(&[TransportKind::Ros2, TransportKind::Ros2]);
        assert!(c.validate().unwrap_err().to_string().contains("listed twice"));
        let c = TransportConfig::with_transports(&[]);
        assert!(c.validate().is_err());
        let mut c = TransportConfig::default();
        c.ros2.history_depth = 0;
        assert!(c.validate().unwrap_err().to_string().contains("transport.ros2.history_depth"));
        let mut c = TransportConfig::default();
        c.iceoryx2.backpressure_timeout_ms = 0;
        let e = c.validate().unwrap_err().to_string();
        assert!(e.contains("transport.iceoryx2.backpressure_timeout_ms"), "{e}");
        let c: TransportConfig = toml::from_str("[ros2]\nhistory_depth = 5\n").unwrap();
        assert_eq!((c.ros2.history_depth, c.ros2.queue), (5, DEFAULT_ROS2_QUEUE));
    }

    /// Every size is bounded above, the bound named: `ros2.queue = i64::MAX` once panicked in
    /// crossbeam-channel and `1e12` aborted allocating 72 TB.
    #[test]
    fn sizes_beyond_their_bound_are_refused_with_the_range() {
        type Set = fn(&mut TransportConfig, usize);
        let fields: [(&str, usize, Set); 7] = [
            ("transport.ros2.queue", MAX_QUEUE_SAMPLES, |c, v| c.ros2.queue = v),
            ("transport.ros2.history_depth", MAX_QUEUE_SAMPLES, |c, v| c.ros2.history_depth = v),
            ("transport.crossbeam.capacity", MAX_QUEUE_SAMPLES, |c, v| c.crossbeam.capacity = v),
            ("transport.iceoryx2.subscriber_buffer", MAX_IOX_SUBSCRIBER_BUFFER, |c, v| {
                c.iceoryx2.subscriber_buffer = v
            }),
            ("transport.iceoryx2.max_publishers", MAX_IOX_PORTS, |c, v| c.iceoryx2.max_publishers = v),
            ("transport.iceoryx2.max_subscribers", MAX_IOX_PORTS, |c, v| c.iceoryx2.max_subscribers = v),
            ("transport.iceoryx2.max_nodes", MAX_IOX_PORTS, |c, v| c.iceoryx2.max_nodes = v),
        ];
        for (field, max, set) in fields {
            for bad in [max + 1, 1_000_000_000_000, i64::MAX as usize, usize::MAX] {
                let mut c = TransportConfig::default();
                set(&mut c, bad);
                let e = c.validate().unwrap_err().to_string();
                assert!(e.contains(&format!("{field} = {bad}")) && e.contains(&format!("1..={max}")), "{e}");
            }
            let mut c = TransportConfig::default();
            set(&mut c, max);
            c.validate().unwrap_or_else(|e| panic!("{field} = {max} is allowed: {e}"));
        }
    }
}
