//! ROS 2 publisher: the caller only `try_send`s into a bounded channel; a DDS thread writes.
//!
//! A full channel discards its *oldest* sample to take the new one (keep-last, like the DDS
//! history behind it): the newest state always goes out, and each discarded sample is counted
//! here ([`Publisher::dropped`]) and shows as a `seq` gap at every subscriber.

use std::{
    sync::{
        atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering},
        Arc, Mutex,
    },
    thread,
    time::{Duration, Instant},
};

use crossbeam_channel::{Receiver, RecvTimeoutError, Sender, TryRecvError, TrySendError};
use fracsim_msgs::{Clock, Message, Time};
use serde::Serialize;

use crate::{Publisher, TransportError};

/// How often the DDS threads refresh their matched-peer counts (ms).
pub const MATCH_REFRESH_MS: u64 = 20;
/// How long the DDS thread of a publisher whose topic only outside tools read sleeps between
/// two batches while [`crate::fast_lockstep_wait`] is on (µs; see
/// [`super::Ros2Node::set_mirror_only`]). Blocked on its channel instead, the thread woke for
/// every sample, and crossbeam's receive spins and yields between samples that arrive every
/// few µs: the DDS threads took 41 % of the CPU samples of a closed-loop run at pace max
/// (`perf`, quarter-car-active over iceoryx2 + ROS 2, 17 500 ticks/s against 45 600 without
/// ROS 2); batched every 500 µs, 33 000–37 000; every 2 ms (and writing nothing unmatched, as
/// below), 43 000–54 000 against 54 000–67 000 without ROS 2, in three interleaved pairs.
/// 2 ms of bagley–torvik's 190 000 ticks/s is 380 samples, within the queue a run at pace max
/// gets (`config::DEFAULT_MAX_PACE_ROS2_QUEUE`, 4096). While no subscription is matched (refreshed every
/// [`MATCH_REFRESH_MS`]) such a publisher does not write at all: the topic is volatile, so DDS
/// would deliver the sample to no one, and RustDDS's write costs ~2 µs of CPU on its own thread
/// and its event loop's (the samples are counted in [`PublisherCounts::unmatched`]). Nor does
/// it queue them: [`Ros2Publisher::offer`] counts them, and the DDS thread, with nothing to
/// take, wakes every [`MATCH_REFRESH_MS`] only. Taking and discarding each sample on the
/// thread had kept six such threads busy for 7 % of a closed-loop run's CPU time (`perf sched`,
/// msd-state-feedback).
pub const MIRROR_BATCH_US: u64 = 2000;
/// Whether a publisher opened with `mirror_only` writes in batches now: while
/// [`crate::fast_lockstep_wait`] is on (see [`MIRROR_BATCH_US`]).
fn batches(mirror_only: bool) -> bool {
    mirror_only && crate::fast_lockstep_wait()
}

/// How often a publisher that has nothing new to send writes its newest sample again for
/// subscribers that may not have it ([`Publisher::update_connections`], ms): DDS volatile
/// topics keep no history for a reader that matches late, and a best-effort sample lost on the
/// way is gone. Subscribers deliver an identical repeat once ([`crate::ports::MergedSubscriber`]).
pub const REPEAT_NEWEST_EVERY_MS: u64 = 100;

/// How often `flush` and `wait_for_*` look at the counters (ms).
const WAIT_POLL_MS: u64 = 2;

/// Counters shared between a publisher handle and its DDS thread.
#[derive(Debug, Default)]
pub(crate) struct PublisherStats {
    /// Samples accepted into the channel and not discarded from it.
    pub(crate) queued: AtomicU64,
    /// Samples discarded (oldest first) because the channel was full.
    pub(crate) dropped_full: AtomicU64,
    /// Samples handed to DDS successfully.
    pub(crate) written: AtomicU64,
    /// Samples DDS refused (reliable window full past the wait, or other write errors).
    pub(crate) write_failures: AtomicU64,
    /// Samples of a batched mirror taken from the channel and not handed to DDS because no
    /// subscription was matched (see [`MIRROR_BATCH_US`]).
    pub(crate) unmatched_taken: AtomicU64,
    /// Samples of a batched mirror not queued because no subscription was matched.
    pub(crate) unmatched_offered: AtomicU64,
    /// Samples of a mirror not sent to keep to its rate (`mirror_rate_hz`).
    pub(crate) decimated: AtomicU64,
    /// Subscriptions currently matched to the DDS writer.
    pub(crate) matched: AtomicUsize,
    /// The DDS thread has ended.
    pub(crate) finished: AtomicBool,
}

/// A snapshot of a publisher's counters.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct PublisherCounts {
    /// Samples accepted into the channel and not discarded from it.
    pub queued: u64,
    /// Samples discarded because the channel was full (the DDS thread fell behind): the oldest
    /// queued one, so the newest goes out.
    pub dropped_full: u64,
    /// Samples written to DDS.
    pub written: u64,
    /// Samples DDS refused to write.
    pub write_failures: u64,
    /// Samples of a batched mirror not written because no subscription was matched (most of
    /// them never queued: see [`Ros2Publisher::offer`]).
    pub unmatched: u64,
    /// Samples of a mirror not sent to keep to `[transport.ros2] mirror_rate_hz`.
    pub decimated: u64,
}

/// Publishes messages of type `M` on one ROS 2 topic without ever blocking the caller.
///
/// `publish` puts a copy into a bounded channel (`try_send`); a dedicated thread writes it to DDS
/// (whose source timestamp is the send time subscribers see). When the channel is full the oldest
/// queued sample is discarded and counted ([`Publisher::dropped`]). Dropping the handle lets the
/// thread write what is still queued and end.
pub struct Ros2Publisher<M> {
    topic: String,
    tx: Option<Sender<M>>,
    /// The publisher's end for discarding the oldest queued sample of a full channel.
    evict: Receiver<M>,
    stats: Arc<PublisherStats>,
    /// Whether this is a batched mirror (see [`MIRROR_BATCH_US`]) while fast lockstep is on.
    mirror_only: bool,
    /// Per-tick samples go out every this many ticks (1: all; a mirror's
    /// `mirror_rate_hz`).
    every_ticks: u64,
    /// The newest sample published, for [`Publisher::update_connections`].
    newest: Option<M>,
    /// When `update_connections` last wrote `newest` again (first called: when it began).
    repeated_at: Mutex<Option<Instant>>,
}

impl<M: Serialize + Copy + Send + 'static> Ros2Publisher<M> {
    /// Starts the DDS thread that owns `writer`. `node` is only locked every
    /// [`MATCH_REFRESH_MS`] to refresh the matched-subscription count. With `mirror_only`, the
    /// thread writes in batches every [`MIRROR_BATCH_US`] while the process runs lockstep at
    /// pace max ([`crate::fast_lockstep_wait`]).
    pub(crate) fn start(
        topic: &str,
        writer: ros2_client::Publisher<M>,
        node: Arc<Mutex<ros2_client::Node>>,
        capacity: usize,
        mirror_only: bool,
        every_ticks: u64,
    ) -> Result<Self, TransportError> {
        let (tx, rx) = crossbeam_channel::bounded::<M>(capacity);
        let evict = rx.clone();
        let stats = Arc::new(PublisherStats::default());
        let thread_stats = Arc::clone(&stats);
        thread::Builder::new()
            .name(format!("ros2-pub{topic}"))
            .spawn(move || {
                let refresh = Duration::from_millis(MATCH_REFRESH_MS);
                let mut last_refresh: Option<Instant> = None;
                let batch = Duration::from_micros(MIRROR_BATCH_US);
                loop {
                    let batched = batches(mirror_only);
                    let next = if batched {
                        match rx.try_recv() {
                            Ok(msg) => Some(msg),
                            Err(TryRecvError::Empty) => {
                                // Unmatched, nothing is queued (see `offer`): wake only to
                                // refresh the matched count.
                                let unmatched = thread_stats.matched.load(Ordering::Relaxed) == 0;
                                thread::sleep(if unmatched { refresh } else { batch });
                                None
                            }
                            Err(TryRecvError::Disconnected) => break,
                        }
                    } else {
                        match rx.recv_timeout(refresh) {
                            Ok(msg) => Some(msg),
                            Err(RecvTimeoutError::Timeout) => None,
                            // Only after the channel is empty: everything queued was written.
                            Err(RecvTimeoutError::Disconnected) => break,
                        }
                    };
                    match next {
                        // Volatile, and nobody matched: DDS would deliver it to no one.
                        Some(_) if batched && thread_stats.matched.load(Ordering::Relaxed) == 0 => {
                            thread_stats.unmatched_taken.fetch_add(1, Ordering::Relaxed);
                        }
                        Some(msg) => {
                            let count = match writer.publish(msg) {
                                Ok(()) => &thread_stats.written,
                                Err(_) => &thread_stats.write_failures,
                            };
                            count.fetch_add(1, Ordering::Relaxed);
                        }
                        None => {}
                    }
                    if last_refresh.is_none_or(|t| t.elapsed() >= refresh) {
                        if let Ok(node) = node.lock() {
                            let n = writer.get_subscription_count(&node);
                            thread_stats.matched.store(n, Ordering::Relaxed);
                        }
                        last_refresh = Some(Instant::now());
                    }
                }
                thread_stats.finished.store(true, Ordering::Release);
            })
            .map_err(|e| TransportError::Open {
                topic: topic.to_string(),
                what: "ROS 2 publishing thread",
                detail: e.to_string(),
            })?;
        Ok(Self {
            topic: topic.to_string(),
            tx: Some(tx),
            evict,
            stats,
            mirror_only,
            every_ticks: every_ticks.max(1),
            newest: None,
            repeated_at: Mutex::new(None),
        })
    }

    /// Queues one sample for DDS; never blocks. A full queue discards its oldest sample to take
    /// this one and counts the loss (returns `Ok`); a dead DDS thread is an error. A batched
    /// mirror with no subscription matched counts the sample as unmatched and queues nothing,
    /// so its DDS thread has nothing to take and sleeps (see [`MIRROR_BATCH_US`]).
    pub fn offer(&self, msg: &M) -> Result<(), TransportError> {
        let disconnected = || TransportError::Disconnected { topic: self.topic.clone() };
        let Some(tx) = &self.tx else {
            return Err(disconnected());
        };
        if self.stats.finished.load(Ordering::Acquire) {
            return Err(disconnected());
        }
        if batches(self.mirror_only) && self.stats.matched.load(Ordering::Relaxed) == 0 {
            self.stats.unmatched_offered.fetch_add(1, Ordering::Relaxed);
            return Ok(());
        }
        let msg = match tx.try_send(*msg) {
            Ok(()) => {
                self.stats.queued.fetch_add(1, Ordering::Relaxed);
                return Ok(());
            }
            Err(TrySendError::Full(msg)) => msg,
            Err(TrySendError::Disconnected(_)) => return Err(disconnected()),
        };
        // Full: take the oldest out (unless the DDS thread just did) and retry once. Another
        // thread offering on the same handle may refill the slot; then this sample is the loss.
        if self.evict.try_recv().is_ok() {
            self.stats.queued.fetch_sub(1, Ordering::Relaxed);
            self.stats.dropped_full.fetch_add(1, Ordering::Relaxed);
        }
        match tx.try_send(msg) {
            Ok(()) => self.stats.queued.fetch_add(1, Ordering::Relaxed),
            Err(_) => self.stats.dropped_full.fetch_add(1, Ordering::Relaxed),
        };
        Ok(())
    }
}

impl<M> Ros2Publisher<M> {
    /// The ROS 2 topic name.
    pub fn topic(&self) -> &str {
        &self.topic
    }

    /// The counters so far.
    pub fn counts(&self) -> PublisherCounts {
        PublisherCounts {
            queued: self.stats.queued.load(Ordering::Relaxed),
            dropped_full: self.stats.dropped_full.load(Ordering::Relaxed),
            written: self.stats.written.load(Ordering::Relaxed),
            write_failures: self.stats.write_failures.load(Ordering::Relaxed),
            unmatched: self.stats.unmatched_taken.load(Ordering::Relaxed)
                + self.stats.unmatched_offered.load(Ordering::Relaxed),
            decimated: self.stats.decimated.load(Ordering::Relaxed),
        }
    }

    /// Samples that did not reach DDS: refused by a full queue or by DDS itself.
    pub fn lost(&self) -> u64 {
        let c = self.counts();
        c.dropped_full + c.write_failures
    }

    /// Subscriptions matched to this writer (refreshed every [`MATCH_REFRESH_MS`]).
    pub fn matched_subscriptions(&self) -> usize {
        self.stats.matched.load(Ordering::Relaxed)
    }

    /// Waits (sleeping, not for the real-time thread) until at least `n` subscriptions are
    /// matched; `false` on timeout. Samples published before matching are lost (volatile QoS).
    pub fn wait_for_subscriptions(&self, n: usize, timeout: Duration) -> bool {
        wait_until(timeout, || self.matched_subscriptions() >= n)
    }

    /// Waits until every queued sample has been handed to DDS; `false` on timeout.
    pub fn flush(&self, timeout: Duration) -> bool {
        wait_until(timeout, || {
            let c = self.counts();
            let taken_unmatched = self.stats.unmatched_taken.load(Ordering::Relaxed);
            c.written + c.write_failures + taken_unmatched >= c.queued
                || self.stats.finished.load(Ordering::Acquire)
        })
    }
}

impl<M> Drop for Ros2Publisher<M> {
    fn drop(&mut self) {
        // Closing the channel lets the DDS thread write what is queued and end; not joined, so
        // dropping never blocks on DDS.
        self.tx.take();
    }
}

impl<M: Message> Publisher<M> for Ros2Publisher<M> {
    /// Offers the sample ([`Ros2Publisher::offer`]), but for a mirror's per-tick sample whose
    /// seq is not a multiple of its stride: decimated and counted. Samples sent once per
    /// status period keep to the stride anyway; events (their seq says when) go out whole.
    fn publish(&mut self, msg: &M) -> Result<(), TransportError> {
        if self.every_ticks > 1
            && !msg.seq().is_multiple_of(self.every_ticks)
            && !fracsim_msgs::EVENT_TOPICS.contains(&M::TOPIC)
        {
            self.stats.decimated.fetch_add(1, Ordering::Relaxed);
            return Ok(());
        }
        self.newest = Some(*msg);
        self.offer(msg)
    }

    /// Writes the newest sample again, at most every [`REPEAT_NEWEST_EVERY_MS`]: a reader
    /// matched since, or one whose best-effort copy was lost, gets it.
    fn update_connections(&self) -> Result<(), TransportError> {
        let Some(newest) = &self.newest else { return Ok(()) };
        let Ok(mut at) = self.repeated_at.lock() else { return Ok(()) };
        // The first call starts the period: the sample was just written.
        let Some(last) = *at else {
            *at = Some(Instant::now());
            return Ok(());
        };
        if last.elapsed() < Duration::from_millis(REPEAT_NEWEST_EVERY_MS) {
            return Ok(());
        }
        *at = Some(Instant::now());
        self.offer(newest)
    }

    fn decimated(&self) -> u64 {
        self.stats.decimated.load(Ordering::Relaxed)
    }

    fn dropped(&self) -> u64 {
        self.lost()
    }

    fn matched_subscribers(&self) -> Option<usize> {
        Some(self.matched_subscriptions())
    }

    fn flush(&self, timeout: Duration) -> bool {
        Ros2Publisher::flush(self, timeout)
    }
}

/// The node's one `/clock` publisher (`rosgraph_msgs/msg/Clock`), fed with simulation time.
pub struct ClockPublisher {
    inner: Ros2Publisher<Clock>,
}

impl ClockPublisher {
    pub(crate) fn new(inner: Ros2Publisher<Clock>) -> Self {
        Self { inner }
    }

    /// Publishes the simulation time `now` on `/clock`; never blocks (see
    /// [`Ros2Publisher::offer`]).
    pub fn publish_time(&self, now: Time) -> Result<(), TransportError> {
        self.inner.offer(&Clock { clock: now })
    }

    /// The underlying publisher (counters, matching, flush).
    pub fn port(&self) -> &Ros2Publisher<Clock> {
        &self.inner
    }
}

/// Polls `done` every [`WAIT_POLL_MS`] until it holds or `timeout` passes.
pub(crate) fn wait_until(timeout: Duration, mut done: impl FnMut() -> bool) -> bool {
    let start = Instant::now();
    loop {
        if done() {
            return true;
        }
        if start.elapsed() >= timeout {
            return false;
        }
        thread::sleep(Duration::from_millis(WAIT_POLL_MS));
    }
}
