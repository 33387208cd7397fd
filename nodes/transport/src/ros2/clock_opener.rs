//! [`ClockOpener`]: the ROS 2 openers that can make a `/clock` publisher (the sim's and
//! replay's), so generic node code can ask for `/clock` whichever opener it was given.

use fracsim_msgs::{Clock, CLOCK_TOPIC};

use super::{Ros2Node, Ros2Publisher, TopicQos};
use crate::config::TransportKind;
use crate::ports::{NoRos2, PortOpener, Transports};
use crate::TransportError;

/// Depth of the queue between a node's loop and its `/clock` DDS thread (samples). At pace max
/// `/clock` goes out at `sim.max_pace_clock_rate_hz` of simulation time, up to 4 000 samples
/// per second of wall time at 400× real time, and the batched DDS thread takes them every
/// [`super::MIRROR_BATCH_US`]: with 16, bagley-torvik's sim dropped 11 and 21 of its 6 001
/// `/clock` samples in two of three runs at 190 000–240 000 ticks/s (16 samples are 4 ms at
/// 4 000/s, 7 ms at 2 400/s). 256 leave it 64 ms there, and 256 ms in real time at 1 kHz; a
/// subscriber keeps the newest only (keep-last 1), so a late burst of older times changes
/// nothing.
pub const CLOCK_QUEUE: usize = 256;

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
