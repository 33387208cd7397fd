//! The `/clock` tap: the sim's `rosgraph_msgs/msg/Clock` (ROS 2 only, DESIGN §3) recorded as
//! channel `/clock` with the `/clock` QoS ([`TopicQos::CLOCK`]).
//!
//! Clock has no `seq`; its tick is the stamp divided by the scenario's step
//! ([`TickSource::Stamp`], the sim stamps tick k at k · step), so missing ticks count as gaps
//! exactly as a `seq` jump does on the other topics. Log time = receive time, publish time = the
//! DDS source timestamp, as for the other topics.

use fracsim_msgs::{Clock, CLOCK_TOPIC};
use fracsim_transport::config::TransportKind;
use fracsim_transport::ports::{NoRos2, PortOpener, Transports};
use fracsim_transport::ros2::{Ros2Node, Ros2Subscriber, TopicQos};
use fracsim_transport::{SeqGapCounter, Timed, TransportError};

use crate::rotation::RotatingSink;
use crate::sink::TopicHandle;
use crate::summary::TickSource;
use crate::topics::{Drained, Tap, MAX_DRAIN_PER_PASS};
use crate::NodeError;
use fracsim_transport::unix_time_ns;

/// A ROS 2 opener that can subscribe to `/clock` (`None` without a ROS 2 context).
pub trait ClockSubscriberOpener {
    /// A `/clock` subscriber with [`TopicQos::CLOCK`] whose queue holds `capacity` samples, or
    /// `None` when there is no ROS 2 context.
    fn open_clock_subscriber(&self, capacity: usize)
        -> Result<Option<Ros2Subscriber<Clock>>, TransportError>;
}

impl ClockSubscriberOpener for Ros2Node {
    /// The DDS reader keeps `max(capacity, [transport.ros2] history_depth)` samples (see
    /// `Ros2Node::create_subscriber`): keep-last 1 matches the sim's writer, but a one-deep reader
    /// cache would lose every sample the reader thread is too late for.
    fn open_clock_subscriber(
        &self,
        capacity: usize,
    ) -> Result<Option<Ros2Subscriber<Clock>>, TransportError> {
        Ok(Some(self.create_subscriber::<Clock>(CLOCK_TOPIC, TopicQos::CLOCK, capacity)?))
    }
}

impl ClockSubscriberOpener for NoRos2 {
    fn open_clock_subscriber(
        &self,
        _capacity: usize,
    ) -> Result<Option<Ros2Subscriber<Clock>>, TransportError> {
        Ok(None)
    }
}

/// The recorded `/clock`: its subscriber, its channel and the gaps of its derived ticks.
pub struct ClockTap {
    sub: Ros2Subscriber<Clock>,
    handle: Option<TopicHandle>,
    tick: TickSource,
    gaps: SeqGapCounter,
}

impl ClockTap {
    /// Subscribes to `/clock` over ROS 2 (queue of `[transport.ros2] queue` samples); ticks are
    /// `stamp / step_ns`. Fails naming the topic when ROS 2 is not selected or not available.
    pub fn open<R: PortOpener + ClockSubscriberOpener>(
        transports: &Transports<R>,
        step_ns: u64,
    ) -> Result<Self, NodeError> {
        let unavailable = |detail: &str| TransportError::Unavailable {
            topic: CLOCK_TOPIC.to_string(),
            transport: TransportKind::Ros2.name(),
            detail: detail.to_string(),
        };
        if !transports.config().uses(TransportKind::Ros2) {
            return Err(unavailable("/clock is published on ROS 2 only, and ros2 is not selected").into());
        }
        let capacity = transports.config().ros2.queue;
        let opened = match transports.ros2() {
            Some(ros2) => ros2.open_clock_subscriber(capacity)?,
            None => None,
        };
        let sub = opened.ok_or_else(|| unavailable("no ROS 2 context"))?;
        Ok(Self { sub, handle: None, tick: TickSource::Stamp { step_ns }, gaps: SeqGapCounter::new() })
    }

    /// The subscriber (match counts, counters).
    pub fn subscriber(&self) -> &Ros2Subscriber<Clock> {
        &self.sub
    }
}

impl Tap for ClockTap {
    fn topic(&self) -> &'static str {
        CLOCK_TOPIC
    }

    fn register(&mut self, sink: &mut RotatingSink) -> Result<(), NodeError> {
        self.handle = Some(sink.add_topic_ticked::<Clock>(CLOCK_TOPIC, self.tick)?);
        Ok(())
    }

    fn drain(&mut self, sink: &mut RotatingSink) -> Result<Drained, NodeError> {
        let Some(handle) = self.handle else {
            return Err(NodeError::Encode {
                topic: CLOCK_TOPIC.to_string(),
                detail: "tap not registered".into(),
            });
        };
        let mut drained = Drained::default();
        while drained.samples < MAX_DRAIN_PER_PASS {
            let Some(Timed { msg, send_time_ns }) = self.sub.poll_next_unsequenced_timed()? else { break };
            let tick = self.tick.tick_of_stamp_ns(msg.clock.as_nanos()).unwrap_or(0);
            sink.write_sequenced(handle, &msg, tick, unix_time_ns(), send_time_ns)?;
            self.gaps.observe(tick);
            drained.samples += 1;
        }
        Ok(drained)
    }

    /// Ticks missing between consecutive samples (the derived ticks' gaps).
    fn missed(&self) -> u64 {
        self.gaps.missed()
    }
}
