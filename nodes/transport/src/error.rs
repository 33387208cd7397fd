//! Transport errors: each names the topic (and, for lockstep, the tick) it concerns.

/// What can go wrong opening or using a port.
#[derive(Debug, thiserror::Error)]
pub enum TransportError {
    /// The topic exists with another payload type (iceoryx2 `IncompatibleTypes`, or a ROS 2 type
    /// clash).
    #[error(
        "topic {topic}: {} is already using it (we use {our_type})",
        .other_type.map_or_else(|| "another payload type".to_string(), |t| format!("type {t}"))
    )]
    IncompatibleTypes {
        /// Topic name.
        topic: String,
        /// Our type name.
        our_type: &'static str,
        /// The type already on the topic, where the transport can tell (ROS 2).
        other_type: Option<&'static str>,
    },
    /// A port could not be opened.
    #[error("topic {topic}: cannot open {what}: {detail}")]
    Open {
        /// Topic name.
        topic: String,
        /// What was being opened (service, publisher, subscriber, node).
        what: &'static str,
        /// The transport's own error text.
        detail: String,
    },
    /// Sending failed.
    #[error("topic {topic}: send failed: {detail}")]
    Send {
        /// Topic name.
        topic: String,
        /// The transport's own error text.
        detail: String,
    },
    /// Receiving failed.
    #[error("topic {topic}: receive failed: {detail}")]
    Receive {
        /// Topic name.
        topic: String,
        /// The transport's own error text.
        detail: String,
    },
    /// Lockstep: the sample for a tick did not arrive in time.
    #[error("topic {topic}: no sample for tick {tick} within {timeout_ms} ms")]
    Timeout {
        /// Topic name.
        topic: String,
        /// The tick waited for.
        tick: u64,
        /// The timeout (ms).
        timeout_ms: u64,
    },
    /// Before the first sample: the graph's subscribers of a ROS 2 topic did not all match.
    #[error(
        "ROS 2 topic {topic}: {matched} of {expected_count} expected subscribers ({expected}) matched \
         within {timeout_ms} ms; are those nodes running, in this ROS_DOMAIN_ID and namespace, \
         with DDS discovery reaching them (multicast, firewall)? (wait: transport.ros2.match_timeout_ms)"
    )]
    Unmatched {
        /// Topic name (namespace included).
        topic: String,
        /// Subscriptions matched when the wait ended.
        matched: usize,
        /// The nodes expected to subscribe.
        expected: String,
        /// How many.
        expected_count: usize,
        /// The wait (ms).
        timeout_ms: u64,
    },
    /// The other side went away (channel closed, node shut down).
    #[error("topic {topic}: disconnected")]
    Disconnected {
        /// Topic name.
        topic: String,
    },
    /// A transport setting is out of range.
    #[error("transport config: {field} = {value}: {reason}")]
    InvalidConfig {
        /// The setting (`section.field`).
        field: &'static str,
        /// The value given, as text.
        value: String,
        /// Why it is rejected (the allowed range, where there is one).
        reason: String,
    },
    /// A transport was asked for in the config but is not available in this process.
    #[error("topic {topic}: transport {transport} was selected but is not available: {detail}")]
    Unavailable {
        /// Topic name.
        topic: String,
        /// The transport (`iceoryx2`, `ros2`, `crossbeam`).
        transport: &'static str,
        /// Why it is not available.
        detail: String,
    },
}

impl From<crate::config::ConfigError> for TransportError {
    fn from(e: crate::config::ConfigError) -> Self {
        Self::InvalidConfig { field: e.field, value: e.value, reason: e.reason }
    }
}
