//! fracsim's message contract (DESIGN §9).
//!
//! Every message is a fixed-size `#[repr(C)]` `Copy` struct that can travel over iceoryx2 shared
//! memory as it is (`ZeroCopySend`, with an explicit type name so the type id does not depend on
//! the crate path) and over ROS 2 as CDR (serde, fields in declaration order). Each type carries
//! its ROS 2 type name, its default topic and its `.msg` definition (the files in `msg/`, which
//! also make this directory a ROS 2 interface package).
#![forbid(unsafe_code)]
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used, clippy::panic))]

mod controlled;
mod state;
mod time;
mod types;

pub use controlled::ControlledState;
pub use state::StateMessage;
pub use time::{Clock, Time, NANOS_PER_SECOND};
pub use types::*;

use iceoryx2::prelude::ZeroCopySend;

/// A type with a ROS 2 identity: its `pkg/msg/Name` type name and `.msg` definition text.
pub trait RosMessage {
    /// ROS 2 type name, `pkg/msg/Name`.
    const ROS_TYPE: &'static str;
    /// The `.msg` definition of this type (comments included), exactly as shipped in `msg/`.
    const MSG_DEFINITION: &'static str;
    /// ROS 2 types this definition refers to, in the order a `ros2msg` schema lists them.
    const DEPENDENCIES: &'static [(&'static str, &'static str)] = &[(Time::ROS_TYPE, Time::MSG_DEFINITION)];
}

/// A fracsim message: it starts with the simulation time stamp and the tick index it belongs to.
pub trait Message:
    RosMessage
    + Copy
    + Default
    + core::fmt::Debug
    + PartialEq
    + serde::Serialize
    + serde::de::DeserializeOwned
    + iceoryx2::prelude::ZeroCopySend
    + Send
    + Sync
    + 'static
{
    /// Default ROS 2 topic name (with the leading slash).
    const TOPIC: &'static str;
    /// Whether a subscriber that joins while the stream runs gets its newest sample at once
    /// (iceoryx2 keeps the last sample of the service): the model states, from which a road,
    /// a controller or a follower joining a run learns the tick the sim is at, even while the
    /// sim waits for its first inputs and publishes nothing new.
    const KEEPS_LAST: bool = false;
    /// Simulation time of the sample.
    fn stamp(&self) -> Time;
    /// Tick index of the sample.
    fn seq(&self) -> u64;
    /// Sets stamp and tick index.
    fn set_header(&mut self, stamp: Time, seq: u64);
}

/// Calls `$callback!(T, ...)` with every message type of the contract (DESIGN §9), in the order of
/// [`TOPICS`]: the one list of our types, for code that does something per type (port
/// constructors in fracsim-transport, [`TOPICS`] itself).
#[macro_export]
macro_rules! for_each_message_type {
    ($callback:ident) => {
        $callback! {
            $crate::RoadInput,
            $crate::HalfCarState,
            $crate::QuarterCarState,
            $crate::MsdState,
            $crate::VdpState,
            $crate::DacOutput,
            $crate::ThirdOrderState,
            $crate::BagleyTorvikState,
            $crate::Command,
            $crate::Reference,
            $crate::SimStatus,
            $crate::FaultStatus,
            $crate::ParameterChange
        }
    };
}

macro_rules! topics_of {
    ($($t:ty),*) => {
        [$(<$t as Message>::TOPIC),*]
    };
}

/// Every topic of the message contract (DESIGN §9) carrying one of our types, in type order
/// (besides [`CLOCK_TOPIC`], which carries rosgraph_msgs/Clock).
pub const TOPICS: &[&str] = &for_each_message_type!(topics_of);

/// Topics the sim publishes once per status period (`sim.status_rate_hz`), not every tick: their
/// seq advances by the status period, and they start at it.
pub const STATUS_PERIOD_TOPICS: [&str; 2] = [SimStatus::TOPIC, FaultStatus::TOPIC];

/// Topics sent on events, not on a tick grid (their seq says when the event took effect): no
/// seq gap is a loss.
pub const EVENT_TOPICS: [&str; 1] = [ParameterChange::TOPIC];

/// The state topics a controller can read, each with the topic of its *measured* state: the
/// state as the controller's sensors report it, published beside the true state (same type,
/// same seq) when `[faults.state]` spoils it, so the recording keeps both.
pub const MEASURED_STATE_TOPICS: [(&str, &str); 3] = [
    (HalfCarState::TOPIC, "/fracsim/half_car/measured_state"),
    (QuarterCarState::TOPIC, "/fracsim/quarter_car/measured_state"),
    (MsdState::TOPIC, "/fracsim/msd/measured_state"),
];

/// The measured-state topic of `state_topic` ([`MEASURED_STATE_TOPICS`]), if a controller can
/// read that state.
pub fn measured_topic_of(state_topic: &str) -> Option<&'static str> {
    MEASURED_STATE_TOPICS.iter().find(|(s, _)| *s == state_topic).map(|(_, m)| *m)
}

/// The topic whose message type `topic` carries: the state topic for a measured-state topic,
/// else `topic` itself.
pub fn typed_topic_of(topic: &str) -> &str {
    MEASURED_STATE_TOPICS.iter().find(|(_, m)| *m == topic).map_or(topic, |(s, _)| *s)
}

/// The iceoryx2 user header of every fracsim sample: when its publisher sent it. It is part of
/// each service's static config, so a port of another program opening a fracsim service must
/// declare it too (iceoryx2 refuses the service otherwise, `IncompatibleTypes`); its type name
/// keeps the crate it was first defined in.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, ZeroCopySend)]
#[type_name("fracsim_transport::SendHeader")]
#[repr(C)]
pub struct SendHeader {
    /// The publisher's system clock at send, ns since the UNIX epoch (0: not set).
    pub send_time_ns: u64,
}

/// ROS 2 topic name of the simulation clock.
pub const CLOCK_TOPIC: &str = "/clock";
/// ROS 2 package name of our interfaces.
pub const PACKAGE: &str = "fracsim_msgs";

/// iceoryx2 service name for a ROS 2 topic: the topic without its leading slash.
pub fn service_name(topic: &str) -> &str {
    topic.strip_prefix('/').unwrap_or(topic)
}

/// DDS topic name for a ROS 2 topic: `/x/y` → `rt/x/y`.
pub fn dds_topic_name(topic: &str) -> String {
    format!("rt/{}", service_name(topic))
}

/// DDS type name for a ROS 2 type: `pkg/msg/Name` → `pkg::msg::dds_::Name_`.
/// Returns `None` if the name is not of the form `pkg/msg/Name`.
pub fn dds_type_name(ros_type: &str) -> Option<String> {
    let mut parts = ros_type.split('/');
    let (pkg, kind, name) = (parts.next()?, parts.next()?, parts.next()?);
    if parts.next().is_some() || pkg.is_empty() || kind.is_empty() || name.is_empty() {
        return None;
    }
    Some(format!("{pkg}::{kind}::dds_::{name}_"))
}

/// The full `ros2msg` schema text of a type as MCAP and rosbag2 expect it: the definition, then
/// each dependency after a line of 80 `=` and `MSG: pkg/msg/Dep`.
pub fn ros2msg_schema<M: RosMessage>() -> String {
    let mut text = M::MSG_DEFINITION.trim_end().to_string();
    text.push('\n');
    for (name, definition) in M::DEPENDENCIES {
        text.push_str(&"=".repeat(80));
        text.push('\n');
        text.push_str("MSG: ");
        text.push_str(name);
        text.push('\n');
        text.push_str(definition.trim_end());
        text.push('\n');
    }
    text
}
