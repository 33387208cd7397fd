//! [`ClockOpener`]: the ROS 2 openers that can make a `/clock` publisher (the sim's and
//! replay's), so generic node code can ask for `/clock` whichever opener it was given.

use fracsim_msgs::{Clock, CLOCK_TOPIC};

use super::{Ros2Node, Ros2Publisher, TopicQos};
use crate::config::TransportKind;
use crate::ports::{NoRos2, PortOpener, Transports};
use crate::TransportError;

/// Depth of the queue between a node's loop and its `/clock` DDS thread (samples).
pub const CLOCK_QUEUE: usize = 16;

/// A ROS 2 opener that can make a `/clock` publisher (`None` without a ROS 2 context).
pub trait ClockOpener {
    /// The `/clock` publisher (`rosgraph_msgs/msg/Clock`, [`TopicQos::CLOCK`], a queue of
    /// [`CLOCK_QUEUE`] samples), or `None`.
    fn open_clock(&self) -> Result<Option<Ros2Publisher<Clock>>, TransportError>;
}

impl ClockOpener for Ros2Node {
    fn open_clock(&self) -> Result<Option<Ros2Publisher<Clock>>, TransportError> {
        Ok(Some(self.create_publisher::<Clock>(CLOCK_TOPIC, TopicQos::CLOCK, CLOCK_QUEUE)?))
    }
}

impl ClockOpener for NoRos2 {
    fn open_clock(&self) -> Result<Option<Ros2Publisher<Clock>>, TransportError> {
        Ok(None)
    }
}

/// The `/clock` publisher of `transports` when ROS 2 is selected and available, else `None`.
pub fn open_clock<R: PortOpener + ClockOpener>(
    transports: &Transports<R>,
) -> Result<Option<Ros2Publisher<Clock>>, TransportError> {
    match transports.ros2() {
        Some(ros2) if transports.config().uses(TransportKind::Ros2) => ros2.open_clock(),
        _ => Ok(None),
    }
}
