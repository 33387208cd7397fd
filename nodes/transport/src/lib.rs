//! fracsim transport: ports over iceoryx2, ROS 2 and crossbeam, and the fixed-rate clock.
//!
//! Every transport implements the same two small traits, [`Publisher`] and [`Subscriber`], for
//! every message type of `fracsim-msgs`; nodes pick transports by configuration.

#![deny(unsafe_code)]

mod error;
pub mod ros2;

pub use error::TransportError;

use fracsim_msgs::Message;

/// Sends messages of one type on one topic.
pub trait Publisher<M: Message>: Send {
    /// Publishes one sample. Never blocks on a slow consumer: transports that cannot keep up drop
    /// and count instead (see [`Publisher::dropped`]).
    fn publish(&mut self, msg: &M) -> Result<(), TransportError>;
    /// Samples dropped by this publisher since it was created.
    fn dropped(&self) -> u64 {
        0
    }
}

/// Receives messages of one type from one topic.
pub trait Subscriber<M: Message>: Send {
    /// The next received sample, if any; never blocks.
    fn try_recv(&mut self) -> Result<Option<M>, TransportError>;
}
