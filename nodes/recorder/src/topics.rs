//! One type-erased tap per recorded topic that drains its subscriber into the MCAP file. Which
//! topics a scenario's graph carries and records is [`fracsim_scenario::graph`]'s (re-exported
//! here).

use fracsim_msgs::{
    Message, SimStatus, CLOCK_TOPIC, STATUS_FLAG_DIVERGED, STATUS_FLAG_FAILED, STATUS_FLAG_FINISHED,
    STATUS_FLAG_STOPPED,
};
pub use fracsim_scenario::graph::{graph_topics, recorded_topics, state_topic};
use fracsim_scenario::ScenarioError;
use fracsim_transport::ports::{MergedSubscriber, PortMessage, PortOpener, Transports};
use fracsim_transport::{unix_time_ns, Subscriber, Timed};

use crate::clock_tap::{ClockSubscriberOpener, ClockTap};
use crate::rotation::RotatingSink;
use crate::sink::TopicHandle;
use crate::summary::StopReason;
use crate::NodeError;

/// Most samples taken from one topic in one pass, so a flood on one topic cannot hold back the
/// others or the flush deadline for long (≈ 4 ms of a 1 MHz stream).
pub const MAX_DRAIN_PER_PASS: usize = 4096;

/// Every fracsim message topic of the contract (DESIGN §9) that the recorder can record
/// (besides [`CLOCK_TOPIC`], which is ROS 2 only).
pub const ALL_TOPICS: &[&str] = fracsim_msgs::TOPICS;

/// What one pass over a tap found.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Drained {
    /// Samples written.
    pub samples: usize,
    /// Set when a sample asks the recording to end (a final SimStatus).
    pub stop: Option<StopReason>,
}

/// One recorded topic: its subscriber and its channel in the file.
pub trait Tap: Send {
    /// The topic.
    fn topic(&self) -> &'static str;
    /// Adds the topic's schema and channel to the file.
    fn register(&mut self, sink: &mut RotatingSink) -> Result<(), NodeError>;
    /// Writes every waiting sample (at most [`MAX_DRAIN_PER_PASS`]).
    fn drain(&mut self, sink: &mut RotatingSink) -> Result<Drained, NodeError>;
    /// Samples the subscriber reported lost in transport.
    fn missed(&self) -> u64;
    /// The topic is sent every `stride_ticks` ticks: count transport losses on that period.
    fn set_seq_stride(&mut self, _stride_ticks: u64) {}
}

struct TypedTap<M: Message> {
    topic: &'static str,
    sub: MergedSubscriber<M>,
    handle: Option<TopicHandle>,
    stop_on: fn(&M) -> Option<StopReason>,
}

fn never<M>(_: &M) -> Option<StopReason> {
    None
}

/// FINISHED, DIVERGED, FAILED or STOPPED in a SimStatus ends the recording.
fn final_status(status: &SimStatus) -> Option<StopReason> {
    if status.flags & STATUS_FLAG_DIVERGED != 0 {
        Some(StopReason::Diverged)
    } else if status.flags & STATUS_FLAG_FAILED != 0 {
        Some(StopReason::SimFailed)
    } else if status.flags & STATUS_FLAG_STOPPED != 0 {
        Some(StopReason::SimStopped)
    } else if status.flags & STATUS_FLAG_FINISHED != 0 {
        Some(StopReason::Finished)
    } else {
        None
    }
}

impl<M: Message> Tap for TypedTap<M> {
    fn topic(&self) -> &'static str {
        self.topic
    }

    fn register(&mut self, sink: &mut RotatingSink) -> Result<(), NodeError> {
        self.handle = Some(sink.add_topic::<M>(self.topic)?);
        Ok(())
    }

    fn drain(&mut self, sink: &mut RotatingSink) -> Result<Drained, NodeError> {
        let Some(handle) = self.handle else {
            return Err(NodeError::Encode {
                topic: self.topic.to_string(),
                detail: "tap not registered".into(),
            });
        };
        let mut drained = Drained::default();
        while drained.samples < MAX_DRAIN_PER_PASS {
            let Some(Timed { msg, send_time_ns }) = self.sub.try_recv_timed()? else { break };
            sink.write_timed(handle, &msg, unix_time_ns(), send_time_ns)?;
            drained.samples += 1;
            if drained.stop.is_none() {
                drained.stop = (self.stop_on)(&msg);
            }
        }
        Ok(drained)
    }

    fn missed(&self) -> u64 {
        self.sub.missed()
    }

    fn set_seq_stride(&mut self, stride_ticks: u64) {
        self.sub.set_seq_stride(stride_ticks);
    }
}

fn tap<M: PortMessage, R: PortOpener>(
    transports: &Transports<R>,
    topic: &'static str,
    stop_on: fn(&M) -> Option<StopReason>,
) -> Result<Box<dyn Tap>, NodeError> {
    let sub = transports.fastest_subscriber::<M>(topic)?;
    Ok(Box::new(TypedTap { topic, sub, handle: None, stop_on }))
}

/// Subscribes to `topic` (one of [`graph_topics`]) over the fastest configured transport;
/// [`CLOCK_TOPIC`] over ROS 2, its ticks being `stamp / step_ns` ([`ClockTap`]).
pub fn open_tap<R: PortOpener + ClockSubscriberOpener>(
    transports: &Transports<R>,
    topic: &'static str,
    step_ns: u64,
) -> Result<Box<dyn Tap>, NodeError> {
    match topic {
        CLOCK_TOPIC => Ok(Box::new(ClockTap::open(transports, step_ns)?)),
        _ => open_typed(transports, topic),
    }
}

/// Writes `open_typed`: the tap of a topic by the type it carries (a measured-state topic
/// carries its state topic's type), for every type of [`fracsim_msgs::for_each_message_type`]
/// (the one list of our types). A final SimStatus ends the recording.
macro_rules! open_typed {
    ($($t:ty),*) => {
        fn open_typed<R: PortOpener>(
            transports: &Transports<R>,
            topic: &'static str,
        ) -> Result<Box<dyn Tap>, NodeError> {
            let ty = fracsim_msgs::typed_topic_of(topic);
            if ty == SimStatus::TOPIC {
                return tap::<SimStatus, R>(transports, topic, final_status);
            }
            $(
                if ty == <$t as Message>::TOPIC {
                    return tap::<$t, R>(transports, topic, never);
                }
            )*
            Err(ScenarioError::invalid("recorder", "topics", topic, "no message type for this topic").into())
        }
    };
}

fracsim_msgs::for_each_message_type!(open_typed);
