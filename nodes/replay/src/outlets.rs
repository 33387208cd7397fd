//! One type-erased outlet per played channel: it decodes the recorded CDR payload into the
//! matching `fracsim_msgs` struct and publishes it typed on the channel's topic. Dispatch is by
//! the channel's schema name over every message type (the recorder's `topics.rs` pattern).

use fracsim_msgs::{Clock, Message, RosMessage, Time};
use fracsim_transport::ports::{FanoutPublisher, PortMessage, PortOpener, Transports};
use fracsim_transport::ros2::{open_clock, ClockOpener, Ros2Publisher};
use fracsim_transport::{Publisher, TransportError};

use crate::recording::decode_cdr;

macro_rules! playable_types {
    ($($t:ty),*) => {
        [$(<$t as RosMessage>::ROS_TYPE,)* Clock::ROS_TYPE]
    };
}

/// Every schema name replay can play: the `fracsim_msgs` types
/// ([`fracsim_msgs::for_each_message_type`]) and `rosgraph_msgs/msg/Clock`.
pub const PLAYABLE_TYPES: [&str; fracsim_msgs::TOPICS.len() + 1] =
    fracsim_msgs::for_each_message_type!(playable_types);

/// Why an outlet could not play a payload.
#[derive(Debug, thiserror::Error)]
pub enum OutletError {
    /// The payload is not a CDR encoding of the channel's type.
    #[error("{0}")]
    Decode(String),
    /// Publishing failed.
    #[error(transparent)]
    Transport(#[from] TransportError),
}

/// Plays one channel.
pub trait Outlet: Send {
    /// The topic published on.
    fn topic(&self) -> &str;
    /// The ROS 2 type published.
    fn ros_type(&self) -> &'static str;
    /// Decodes `payload` (CDR with its encapsulation header) and publishes it; returns the
    /// message's simulation stamp (the clock time for `/clock`).
    fn play(&mut self, payload: &[u8]) -> Result<Time, OutletError>;
    /// Messages published.
    fn published(&self) -> u64;
    /// Samples the publishers dropped (a ROS 2 queue that was full).
    fn dropped(&self) -> u64;
    /// Whether this outlet is the recording's own `/clock` channel.
    fn is_clock(&self) -> bool {
        false
    }
}

struct TypedOutlet<M: Message> {
    topic: String,
    port: FanoutPublisher<M>,
    published: u64,
}

impl<M: Message> Outlet for TypedOutlet<M> {
    fn topic(&self) -> &str {
        &self.topic
    }
    fn ros_type(&self) -> &'static str {
        M::ROS_TYPE
    }
    fn play(&mut self, payload: &[u8]) -> Result<Time, OutletError> {
        let msg: M = decode_cdr(payload).map_err(OutletError::Decode)?;
        self.port.publish(&msg)?;
        self.published += 1;
        Ok(msg.stamp())
    }
    fn published(&self) -> u64 {
        self.published
    }
    fn dropped(&self) -> u64 {
        self.port.dropped()
    }
}

/// The recording's own `/clock` channel, published over ROS 2 only (like the sim's).
struct ClockOutlet {
    topic: String,
    port: Ros2Publisher<Clock>,
    published: u64,
}

impl Outlet for ClockOutlet {
    fn topic(&self) -> &str {
        &self.topic
    }
    fn ros_type(&self) -> &'static str {
        Clock::ROS_TYPE
    }
    fn play(&mut self, payload: &[u8]) -> Result<Time, OutletError> {
        let msg: Clock = decode_cdr(payload).map_err(OutletError::Decode)?;
        self.port.offer(&msg)?;
        self.published += 1;
        Ok(msg.clock)
    }
    fn published(&self) -> u64 {
        self.published
    }
    fn dropped(&self) -> u64 {
        self.port.lost()
    }
    fn is_clock(&self) -> bool {
        true
    }
}

fn typed<M: PortMessage, R: PortOpener>(
    transports: &Transports<R>,
    topic: &str,
) -> Result<Option<Box<dyn Outlet>>, TransportError> {
    let port = transports.publisher::<M>(topic)?;
    Ok(Some(Box::new(TypedOutlet { topic: topic.to_string(), port, published: 0 })))
}

/// An outlet publishing `schema_name` (one of [`PLAYABLE_TYPES`]) on `topic`. `Ok(None)` for a
/// `rosgraph_msgs/msg/Clock` channel without ROS 2 (there is nowhere to publish it) and for a
/// schema name that is not playable (the caller has rejected those already).
pub fn open_outlet<R: PortOpener + ClockOpener>(
    transports: &Transports<R>,
    schema_name: &str,
    topic: &str,
) -> Result<Option<Box<dyn Outlet>>, TransportError> {
    if schema_name == Clock::ROS_TYPE {
        return Ok(open_clock(transports)?.map(|port| {
            Box::new(ClockOutlet { topic: topic.to_string(), port, published: 0 }) as Box<dyn Outlet>
        }));
    }
    open_typed(transports, schema_name, topic)
}

/// Writes `open_typed`: the outlet of a schema name, for every type of
/// [`fracsim_msgs::for_each_message_type`] (the one list of our types).
macro_rules! open_typed {
    ($($t:ty),*) => {
        fn open_typed<R: PortOpener>(
            transports: &Transports<R>,
            schema_name: &str,
            topic: &str,
        ) -> Result<Option<Box<dyn Outlet>>, TransportError> {
            $(
                if schema_name == <$t as RosMessage>::ROS_TYPE {
                    return typed::<$t, R>(transports, topic);
                }
            )*
            Ok(None)
        }
    };
}

fracsim_msgs::for_each_message_type!(open_typed);
