//! One live tap per served topic: its subscriber, its Foxglove channel (`ros2msg` schema, `cdr`
//! encoding, the same schema and channel as the recording's) and its counts.

use std::sync::Arc;

use foxglove::{ChannelBuilder, Context, PartialMetadata, RawChannel, Schema};
use fracsim_msgs::{ros2msg_schema, Message, SimStatus};
use fracsim_recording::cdr::encode_cdr_into;
use fracsim_transport::ports::{MergedSubscriber, PortMessage, PortOpener, Transports};
use fracsim_transport::shutdown::status_stop;
use fracsim_transport::{unix_time_ns, Subscriber, Timed};

use crate::NodeError;

/// Most samples taken from one topic in one pass, so a flood on one topic cannot hold back the
/// others for long.
pub const MAX_DRAIN_PER_PASS: usize = 4096;
/// Schema encoding of every channel: the ROS 2 `.msg` text with its dependencies.
pub const SCHEMA_ENCODING: &str = "ros2msg";
/// Message encoding of every channel: the CDR encapsulation header, then little-endian CDR.
pub const MESSAGE_ENCODING: &str = "cdr";

/// What one pass over a tap found.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Drained {
    /// Samples taken from the subscriber.
    pub samples: usize,
    /// A sample was the sim's final status (FINISHED, STOPPED, DIVERGED or FAILED).
    pub final_status: bool,
}

/// Per-topic counts of a live tap.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct TopicCounts {
    /// The topic.
    pub topic: &'static str,
    /// Samples received from the transport.
    pub received: u64,
    /// Samples handed to the server while at least one client was subscribed to the topic.
    pub served: u64,
    /// Samples lost before they reached this node (the publisher overwrote them unread, or a
    /// transport lost them): gaps in `seq`.
    pub lost_before: u64,
    /// Samples not served to keep to `foxglove.rate_hz` (their seq is no multiple of the
    /// stride; the recording has them all).
    pub decimated: u64,
}

/// One served topic.
pub trait LiveTap: Send {
    /// The topic.
    fn topic(&self) -> &'static str;
    /// Takes every waiting sample (at most [`MAX_DRAIN_PER_PASS`]) and hands each to the
    /// subscribed clients, if any.
    fn drain(&mut self) -> Result<Drained, NodeError>;
    /// The counts so far.
    fn counts(&self) -> TopicCounts;
    /// The topic is sent every `stride_ticks` ticks: count losses on that period.
    fn set_seq_stride(&mut self, stride_ticks: u64);
    /// Serve the sample of every `every_ticks` ticks only (seq a multiple of it).
    fn set_decimation(&mut self, every_ticks: u64);
}

struct TypedLiveTap<M: Message> {
    topic: &'static str,
    sub: MergedSubscriber<M>,
    channel: Arc<RawChannel>,
    buf: Vec<u8>,
    received: u64,
    served: u64,
    decimate_every: u64,
    decimated: u64,
    is_final: fn(&M) -> bool,
}

fn never<M>(_: &M) -> bool {
    false
}

fn final_status(status: &SimStatus) -> bool {
    status_stop(status).is_some()
}

impl<M: Message> LiveTap for TypedLiveTap<M> {
    fn topic(&self) -> &'static str {
        self.topic
    }

    fn drain(&mut self) -> Result<Drained, NodeError> {
        let mut drained = Drained::default();
        while drained.samples < MAX_DRAIN_PER_PASS {
            let Some(Timed { msg, .. }) = self.sub.try_recv_timed()? else { break };
            drained.samples += 1;
            self.received += 1;
            drained.final_status |= (self.is_final)(&msg);
            if !msg.seq().is_multiple_of(self.decimate_every) {
                self.decimated += 1;
                continue;
            }
            // Encoding costs only while somebody watches.
            if !self.channel.has_sinks() {
                continue;
            }
            encode_cdr_into(&mut self.buf, &msg)
                .map_err(|detail| NodeError::Encode { topic: self.topic.to_string(), detail })?;
            self.channel.log_with_meta(&self.buf, PartialMetadata::with_log_time(unix_time_ns()));
            self.served += 1;
        }
        Ok(drained)
    }

    fn counts(&self) -> TopicCounts {
        TopicCounts {
            topic: self.topic,
            received: self.received,
            served: self.served,
            lost_before: self.sub.missed(),
            decimated: self.decimated,
        }
    }

    fn set_seq_stride(&mut self, stride_ticks: u64) {
        self.sub.set_seq_stride(stride_ticks);
    }

    fn set_decimation(&mut self, every_ticks: u64) {
        self.decimate_every = every_ticks.max(1);
    }
}

/// The Foxglove channel of `topic` carrying `M`: its `ros2msg` schema (name `fracsim_msgs/msg/X`,
/// text as in the recording) and the `cdr` message encoding.
pub fn channel_of<M: Message>(context: &Arc<Context>, topic: &str) -> Result<Arc<RawChannel>, NodeError> {
    let schema = Schema::new(M::ROS_TYPE, SCHEMA_ENCODING, ros2msg_schema::<M>().into_bytes());
    ChannelBuilder::new(topic)
        .context(context)
        .schema(schema)
        .message_encoding(MESSAGE_ENCODING)
        .build_raw()
        .map_err(|e| NodeError::Channel { topic: topic.to_string(), detail: e.to_string() })
}

fn live_tap<M: PortMessage, R: PortOpener>(
    transports: &Transports<R>,
    context: &Arc<Context>,
    topic: &'static str,
    is_final: fn(&M) -> bool,
) -> Result<Box<dyn LiveTap>, NodeError> {
    let sub = transports.fastest_subscriber::<M>(topic)?;
    let channel = channel_of::<M>(context, topic)?;
    Ok(Box::new(TypedLiveTap {
        topic,
        sub,
        channel,
        buf: Vec::with_capacity(512),
        received: 0,
        served: 0,
        decimate_every: 1,
        decimated: 0,
        is_final,
    }))
}

/// Writes [`open_tap`] from every type of [`fracsim_msgs::for_each_message_type`] (the one
/// list of our types).
macro_rules! open_tap {
    ($($t:ty),*) => {
        /// Subscribes to `topic` (one of the graph's, or a measured-state topic, which carries
        /// its state topic's type) over the fastest configured transport and advertises its
        /// channel in `context`.
        pub fn open_tap<R: PortOpener>(
            transports: &Transports<R>,
            context: &Arc<Context>,
            topic: &'static str,
        ) -> Result<Box<dyn LiveTap>, NodeError> {
            let ty = fracsim_msgs::typed_topic_of(topic);
            if ty == SimStatus::TOPIC {
                return live_tap::<SimStatus, R>(transports, context, topic, final_status);
            }
            $(
                if ty == <$t as Message>::TOPIC {
                    return live_tap::<$t, R>(transports, context, topic, never);
                }
            )*
            Err(NodeError::UnknownTopic(topic.to_string()))
        }
    };
}

fracsim_msgs::for_each_message_type!(open_tap);
