//! ROS 2 subscriber: a DDS reader thread feeds a bounded channel; the caller `try_recv`s.

use std::{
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
use serde::de::DeserializeOwned;

use super::publisher::{wait_until, MATCH_REFRESH_MS};
use crate::{Subscriber, TransportError};

/// Counters shared between a subscriber handle and its reader thread.
#[derive(Debug, Default)]
struct SubscriberStats {
    /// Samples put into the channel.
    received: AtomicU64,
    /// Samples dropped because the channel was full (the consumer fell behind).
    dropped_full: AtomicU64,
    /// Samples DDS delivered that could not be decoded.
    decode_errors: AtomicU64,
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
    /// Samples dropped because the channel was full.
    pub dropped_full: u64,
    /// Samples that could not be decoded.
    pub decode_errors: u64,
}

/// Receives messages of type `M` from one ROS 2 topic without ever blocking the caller.
///
/// A reader thread waits on the DDS reader, decodes each sample and `try_send`s it into a bounded
/// channel; when the channel is full the sample is dropped and counted. Dropping the handle stops
/// the thread within [`MATCH_REFRESH_MS`].
pub struct Ros2Subscriber<M> {
    topic: String,
    rx: Receiver<M>,
    stats: Arc<SubscriberStats>,
}

impl<M: DeserializeOwned + Send + 'static> Ros2Subscriber<M> {
    /// Starts the reader thread that owns `reader`. `node` is only locked every
    /// [`MATCH_REFRESH_MS`] to refresh the matched-publisher count.
    pub(crate) fn start(
        topic: &str,
        reader: ros2_client::Subscription<M>,
        node: Arc<Mutex<ros2_client::Node>>,
        capacity: usize,
    ) -> Result<Self, TransportError> {
        let open_error = |detail: String| TransportError::Open {
            topic: topic.to_string(),
            what: "ROS 2 reader thread",
            detail,
        };
        let (tx, rx) = crossbeam_channel::bounded::<M>(capacity);
        let stats = Arc::new(SubscriberStats::default());
        let thread_stats = Arc::clone(&stats);
        let mut poll = Poll::new().map_err(|e| open_error(e.to_string()))?;
        let mut reader = reader;
        poll.registry()
            .register(&mut reader, Token(0), Interest::READABLE)
            .map_err(|e| open_error(e.to_string()))?;
        thread::Builder::new()
            .name(format!("ros2-sub{topic}"))
            .spawn(move || read_loop(&reader, &mut poll, &tx, &thread_stats, &node))
            .map_err(|e| open_error(e.to_string()))?;
        Ok(Self { topic: topic.to_string(), rx, stats })
    }
}

/// The reader thread: wake on data (or every [`MATCH_REFRESH_MS`]), drain the reader into the
/// channel, refresh the matched count; end on `stop` or when the handle is gone.
fn read_loop<M: DeserializeOwned + 'static>(
    reader: &ros2_client::Subscription<M>,
    poll: &mut Poll,
    tx: &Sender<M>,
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
                Ok(Some((msg, _info))) => match tx.try_send(msg) {
                    Ok(()) => {
                        stats.received.fetch_add(1, Ordering::Relaxed);
                    }
                    Err(TrySendError::Full(_)) => {
                        stats.dropped_full.fetch_add(1, Ordering::Relaxed);
                    }
                    Err(TrySendError::Disconnected(_)) => return,
                },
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

impl<M> Ros2Subscriber<M> {
    /// The ROS 2 topic name.
    pub fn topic(&self) -> &str {
        &self.topic
    }

    /// The next sample, if one is queued; never blocks. `Disconnected` once the reader thread
    /// has ended and the queue is empty.
    pub fn poll_next(&self) -> Result<Option<M>, TransportError> {
        match self.rx.try_recv() {
            Ok(m) => Ok(Some(m)),
            Err(TryRecvError::Empty) => Ok(None),
            Err(TryRecvError::Disconnected) => {
                Err(TransportError::Disconnected { topic: self.topic.clone() })
            }
        }
    }

    /// Waits up to `timeout` for the next sample (for tests and lockstep helpers, not for the
    /// real-time thread); `Ok(None)` on timeout.
    pub fn recv_timeout(&self, timeout: Duration) -> Result<Option<M>, TransportError> {
        match self.rx.recv_timeout(timeout) {
            Ok(m) => Ok(Some(m)),
            Err(RecvTimeoutError::Timeout) => Ok(None),
            Err(RecvTimeoutError::Disconnected) => {
                Err(TransportError::Disconnected { topic: self.topic.clone() })
            }
        }
    }

    /// The counters so far.
    pub fn counts(&self) -> SubscriberCounts {
        SubscriberCounts {
            received: self.stats.received.load(Ordering::Relaxed),
            dropped_full: self.stats.dropped_full.load(Ordering::Relaxed),
            decode_errors: self.stats.decode_errors.load(Ordering::Relaxed),
        }
    }

    /// Samples lost on our side: dropped by a full queue or undecodable.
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
}
