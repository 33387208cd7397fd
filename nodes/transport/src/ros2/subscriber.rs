//! ROS 2 subscriber: a DDS reader thread feeds a bounded channel; the caller `try_recv`s.
//!
//! Each sample travels with its DDS source timestamp (the writer's clock when it was written,
//! ns since the UNIX epoch). When the channel is full the reader thread discards the *oldest*
//! queued sample to make room (keep-last, like the DDS history it drains): the consumer always
//! sees the newest data, and every sample lost anywhere on the way (publisher queue, DDS writer
//! history, network, this channel) shows as a `seq` gap in [`Subscriber::missed`].

use std::{
    cell::Cell,
    collections::HashMap,
    sync::{
        atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering},
        Arc, Mutex,
    },
    thread,
    time::{Duration, Instant},
};

use crossbeam_channel::{Receiver, RecvTimeoutError, Sender, TryRecvError, TrySendError};
use fracsim_msgs::Message;
use ros2_client::dds::rustdds::mio1::{Events, Interest, Poll, Token};
use ros2_client::{dds::rustdds::GUID, gid::Gid};
use serde::de::DeserializeOwned;

use super::publisher::{wait_until, MATCH_REFRESH_MS};
use crate::seq_gap::SeqGapCounter;
use crate::{Subscriber, Timed, TransportError};

/// A decoded sample and its DDS source timestamp (ns since the UNIX epoch), as queued.
type Stamped<M> = (M, Option<u64>);

/// Counters shared between a subscriber handle and its reader thread.
#[derive(Debug, Default)]
struct SubscriberStats {
    /// Samples put into the channel.
    received: AtomicU64,
    /// Queued samples discarded to make room for newer ones (the consumer fell behind).
    dropped_full: AtomicU64,
    /// Samples DDS delivered that could not be decoded.
    decode_errors: AtomicU64,
    /// Samples discarded because their writer announced another type on our topic name.
    wrong_type: AtomicU64,
    /// Publishers currently matched to the DDS reader.
    matched: AtomicUsize,
    /// Asks the reader thread to end.
    stop: AtomicBool,
}

/// A snapshot of a subscriber's counters.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SubscriberCounts {
    /// Samples put into the channel.
    pub received: u64,
    /// Queued samples discarded (oldest first) because the channel was full.
    pub dropped_full: u64,
    /// Samples that could not be decoded.
    pub decode_errors: u64,
    /// Samples discarded because their writer announced another DDS type name on our topic:
    /// RustDDS 0.15 matches endpoints by topic name only (`dp_event_loop.rs`), so without this
    /// check a same-layout type from another process would decode as ours.
    pub wrong_type: u64,
}

/// Receives messages of type `M` from one ROS 2 topic without ever blocking the caller.
///
/// A reader thread waits on the DDS reader, decodes each sample and `try_send`s it into a bounded
/// channel; when the channel is full the oldest queued sample is discarded and counted. Dropping
/// the handle stops the thread within [`MATCH_REFRESH_MS`].
pub struct Ros2Subscriber<M> {
    topic: String,
    rx: Receiver<Stamped<M>>,
    stats: Arc<SubscriberStats>,
    /// `seq` gaps seen by the consumer (a `Cell`: the receive methods take `&self`).
    gaps: Cell<SeqGapCounter>,
}

impl<M: DeserializeOwned + Send + 'static> Ros2Subscriber<M> {
    /// Starts the reader thread that owns `reader`. `node` is only locked every
    /// [`MATCH_REFRESH_MS`] to refresh the matched-publisher count.
    ///
    /// `writers` looks up the type remote writers announce; samples of a writer whose DDS type
    /// name is not `dds_type` are discarded and counted as [`SubscriberCounts::wrong_type`].
    pub(crate) fn start(
        topic: &str,
        reader: ros2_client::Subscription<M>,
        node: Arc<Mutex<ros2_client::Node>>,
        writers: WriterTypes,
        capacity: usize,
    ) -> Result<Self, TransportError> {
        let open_error = |detail: String| TransportError::Open {
            topic: topic.to_string(),
            what: "ROS 2 reader thread",
            detail,
        };
        let (tx, rx) = crossbeam_channel::bounded::<Stamped<M>>(capacity);
        let evict = rx.clone();
        let stats = Arc::new(SubscriberStats::default());
        let thread_stats = Arc::clone(&stats);
        let mut poll = Poll::new().map_err(|e| open_error(e.to_string()))?;
        let mut reader = reader;
        poll.registry()
            .register(&mut reader, Token(0), Interest::READABLE)
            .map_err(|e| open_error(e.to_string()))?;
        thread::Builder::new()
            .name(format!("ros2-sub{topic}"))
            .spawn(move || {
                let mut writers = writers;
                read_loop(&reader, &mut poll, &Channel { tx, evict }, &mut writers, &thread_stats, &node)
            })
            .map_err(|e| open_error(e.to_string()))?;
        Ok(Self { topic: topic.to_string(), rx, stats, gaps: Cell::new(SeqGapCounter::new()) })
    }
}

/// Which remote writers send our type: a cache over the participant's discovery data.
pub(crate) struct WriterTypes {
    context: ros2_client::Context,
    dds_type: String,
    known: HashMap<Gid, bool>,
}

impl WriterTypes {
    /// Checks writers against `dds_type` (`pkg::msg::dds_::Name_`).
    pub(crate) fn new(context: ros2_client::Context, dds_type: String) -> Self {
        Self { context, dds_type, known: HashMap::new() }
    }

    /// Whether the writer `gid` sends our type: `false` only if discovery says it announced
    /// another type name (a writer not in the discovery data, e.g. in this participant, is
    /// taken as ours: this node's own topic registry already refuses other types). Looked up
    /// once per writer, on the reader thread.
    fn accepts(&mut self, gid: Gid) -> bool {
        let (context, dds_type) = (&self.context, &self.dds_type);
        *self.known.entry(gid).or_insert_with(|| {
            let guid = GUID::from(gid);
            context
                .domain_participant()
                .discovered_writers()
                .iter()
                .find(|w| w.writer_proxy.remote_writer_guid == guid)
                .is_none_or(|w| w.publication_topic_data.type_name == *dds_type)
        })
    }
}

/// The reader thread's ends of the channel: `tx` to queue, `evict` to discard the oldest.
struct Channel<M> {
    tx: Sender<Stamped<M>>,
    evict: Receiver<Stamped<M>>,
}

impl<M> Channel<M> {
    /// Queues `sample`, discarding the oldest queued sample if the channel is full; `false` when
    /// the subscriber handle is gone.
    fn push(&self, sample: Stamped<M>, stats: &SubscriberStats) -> bool {
        match self.tx.try_send(sample) {
            Ok(()) => {}
            Err(TrySendError::Full(sample)) => {
                // Only this thread sends, so after taking one out there is room.
                if self.evict.try_recv().is_ok() {
                    stats.dropped_full.fetch_add(1, Ordering::Relaxed);
                }
                if self.tx.try_send(sample).is_err() {
                    stats.dropped_full.fetch_add(1, Ordering::Relaxed);
                    return !stats.stop.load(Ordering::Relaxed);
                }
            }
            Err(TrySendError::Disconnected(_)) => return false,
        }
        stats.received.fetch_add(1, Ordering::Relaxed);
        true
    }
}

/// The reader thread: wake on data (or every [`MATCH_REFRESH_MS`]), drain the reader into the
/// channel, refresh the matched count; end on `stop` or when the handle is gone.
fn read_loop<M: DeserializeOwned + 'static>(
    reader: &ros2_client::Subscription<M>,
    poll: &mut Poll,
    channel: &Channel<M>,
    writers: &mut WriterTypes,
    stats: &SubscriberStats,
    node: &Mutex<ros2_client::Node>,
) {
    let refresh = Duration::from_millis(MATCH_REFRESH_MS);
    let mut events = Events::with_capacity(4);
    let mut last_refresh: Option<Instant> = None;
    while !stats.stop.load(Ordering::Relaxed) {
        // Interrupted or failed polls just fall through to a drain; the timeout bounds the wait.
        let _ = poll.poll(&mut events, Some(refresh));
        // Edge-triggered: take everything that has arrived.
        loop {
            match reader.take() {
                Ok(Some((_, info))) if !writers.accepts(info.publisher_gid()) => {
                    stats.wrong_type.fetch_add(1, Ordering::Relaxed);
                }
                Ok(Some((msg, info))) => {
                    let sent_ns = info.source_timestamp().and_then(|t| u64::try_from(t.to_nanos()).ok());
                    if !channel.push((msg, sent_ns), stats) {
                        return;
                    }
                }
                Ok(None) => break,
                Err(_) => {
                    // The failed sample was taken; the rest is drained on the next round.
                    stats.decode_errors.fetch_add(1, Ordering::Relaxed);
                    break;
                }
            }
        }
        if last_refresh.is_none_or(|t| t.elapsed() >= refresh) {
            if let Ok(node) = node.lock() {
                stats.matched.store(reader.get_publisher_count(&node), Ordering::Relaxed);
            }
            last_refresh = Some(Instant::now());
        }
    }
}

impl<M: Message> Ros2Subscriber<M> {
    /// The next sample with its DDS source timestamp, if one is queued; never blocks. Notes its
    /// `seq` for [`Subscriber::missed`]. `Disconnected` once the reader thread has ended and the
    /// queue is empty.
    pub fn poll_next_timed(&self) -> Result<Option<Timed<M>>, TransportError> {
        match self.rx.try_recv() {
            Ok((msg, send_time_ns)) => Ok(Some(self.got(msg, send_time_ns))),
            Err(TryRecvError::Empty) => Ok(None),
            Err(TryRecvError::Disconnected) => {
                Err(TransportError::Disconnected { topic: self.topic.clone() })
            }
        }
    }

    /// The next sample, if one is queued; never blocks (see [`Self::poll_next_timed`]).
    pub fn poll_next(&self) -> Result<Option<M>, TransportError> {
        Ok(self.poll_next_timed()?.map(|t| t.msg))
    }

    /// Waits up to `timeout` for the next sample (for tests and lockstep helpers, not for the
    /// real-time thread); `Ok(None)` on timeout.
    pub fn recv_timeout(&self, timeout: Duration) -> Result<Option<M>, TransportError> {
        match self.rx.recv_timeout(timeout) {
            Ok((msg, send_time_ns)) => Ok(Some(self.got(msg, send_time_ns).msg)),
            Err(RecvTimeoutError::Timeout) => Ok(None),
            Err(RecvTimeoutError::Disconnected) => {
                Err(TransportError::Disconnected { topic: self.topic.clone() })
            }
        }
    }

    fn got(&self, msg: M, send_time_ns: Option<u64>) -> Timed<M> {
        let mut gaps = self.gaps.get();
        gaps.observe(msg.seq());
        self.gaps.set(gaps);
        Timed { msg, send_time_ns }
    }
}

impl<M> Ros2Subscriber<M> {
    /// The next sample of a type without a `seq` (`/clock`: rosgraph_msgs/Clock), if one is
    /// queued; never blocks, counts no gaps (see [`Self::poll_next`] for our message types).
    pub fn poll_next_unsequenced(&self) -> Result<Option<M>, TransportError> {
        Ok(self.poll_next_unsequenced_timed()?.map(|t| t.msg))
    }

    /// Like [`Self::poll_next_unsequenced`], with the sample's DDS source timestamp (ns since
    /// the UNIX epoch, the writer's clock) for recorders that keep the send time.
    pub fn poll_next_unsequenced_timed(&self) -> Result<Option<Timed<M>>, TransportError> {
        match self.rx.try_recv() {
            Ok((msg, send_time_ns)) => Ok(Some(Timed { msg, send_time_ns })),
            Err(TryRecvError::Empty) => Ok(None),
            Err(TryRecvError::Disconnected) => {
                Err(TransportError::Disconnected { topic: self.topic.clone() })
            }
        }
    }

    /// The ROS 2 topic name.
    pub fn topic(&self) -> &str {
        &self.topic
    }

    /// The counters so far.
    pub fn counts(&self) -> SubscriberCounts {
        SubscriberCounts {
            received: self.stats.received.load(Ordering::Relaxed),
            dropped_full: self.stats.dropped_full.load(Ordering::Relaxed),
            decode_errors: self.stats.decode_errors.load(Ordering::Relaxed),
            wrong_type: self.stats.wrong_type.load(Ordering::Relaxed),
        }
    }

    /// Samples lost on our side: discarded from a full queue or undecodable (samples of another
    /// type are not ours and counted apart, in [`SubscriberCounts::wrong_type`]).
    pub fn dropped(&self) -> u64 {
        let c = self.counts();
        c.dropped_full + c.decode_errors
    }

    /// Publishers matched to this reader (refreshed every [`MATCH_REFRESH_MS`]).
    pub fn matched_publishers(&self) -> usize {
        self.stats.matched.load(Ordering::Relaxed)
    }

    /// Waits (sleeping) until at least `n` publishers are matched; `false` on timeout.
    pub fn wait_for_publishers(&self, n: usize, timeout: Duration) -> bool {
        wait_until(timeout, || self.matched_publishers() >= n)
    }
}

impl<M> Drop for Ros2Subscriber<M> {
    fn drop(&mut self) {
        self.stats.stop.store(true, Ordering::Relaxed);
    }
}

impl<M: Message> Subscriber<M> for Ros2Subscriber<M> {
    fn try_recv(&mut self) -> Result<Option<M>, TransportError> {
        self.poll_next()
    }

    fn try_recv_timed(&mut self) -> Result<Option<Timed<M>>, TransportError> {
        self.poll_next_timed()
    }

    fn recv_timeout(&mut self, timeout: Duration) -> Result<Option<M>, TransportError> {
        Ros2Subscriber::recv_timeout(self, timeout)
    }

    /// Every sample lost before this subscriber's consumer got it, seen as a `seq` gap: dropped
    /// or overwritten in the publisher's queue or the DDS writer's keep-last history, lost on the
    /// network, or discarded from this subscriber's full channel.
    fn missed(&self) -> u64 {
        self.gaps.get().missed()
    }

    fn set_seq_stride(&mut self, stride_ticks: u64) {
        self.gaps.get_mut().set_stride(stride_ticks);
    }
}
