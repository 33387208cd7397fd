//! fracsim's transport settings as plain data: the `[transport]` section every node's scenario
//! carries ([`TransportConfig`]), the tick clock's knobs ([`OverrunPolicy`]) and the ROS 2
//! naming rules the settings are checked by. No I/O and no transport code: the scenario reads
//! and validates these, `fracsim-transport` opens ports and clocks from them (and re-exports
//! this crate as `fracsim_transport::config`).

#![forbid(unsafe_code)]

mod ros2_names;
mod tick;
mod transport;

pub use ros2_names::{ros_topic_name, validate_namespace};
pub use tick::{OverrunPolicy, DEFAULT_SPIN_MARGIN_US};
pub use transport::*;

use serde::{Deserialize, Serialize};

/// A setting out of range; the message names it as `section.field`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("transport config: {field} = {value}: {reason}")]
pub struct ConfigError {
    /// The setting (`transport.iceoryx2.subscriber_buffer`).
    pub field: &'static str,
    /// The value given, as text.
    pub value: String,
    /// Why it is rejected (the allowed range, where there is one).
    pub reason: String,
}

/// Delivery guarantee of a ROS 2 topic (`"best_effort"` / `"reliable"` in config files).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Delivery {
    /// Samples may be lost; nothing is retransmitted.
    BestEffort,
    /// Lost samples are retransmitted (within the history depth).
    Reliable,
}
