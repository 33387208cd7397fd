//! In-process ports over bounded crossbeam channels (tests, single-process graphs, and the hand-off
//! between a real-time thread and slow consumers).
//!
//! A [`LocalBus`] maps topics to subscriber lists; cloning it shares the same topics. Each
//! subscriber owns a bounded channel of `capacity` samples. A publisher never blocks: when a
//! subscriber's channel is full the sample is dropped for that subscriber and counted in
//! [`Publisher::dropped`] (the subscriber keeps the older samples it has not read yet), unless
//! the bus was made with [`LocalBus::with_backpressure`]: then the publisher waits for room, up
//! to a timeout, as an iceoryx2 publisher with back-pressure does (lockstep runs in one
//! process, where nothing may be lost however far the recorder falls behind). Like
//! iceoryx2 with history 0 and ROS 2 volatile QoS, a late subscriber gets only samples published
//! after it joined. Each sample carries its send time (the publisher's system clock).

use std::any::Any;
use std::collections::HashMap;
use std::sync::{Arc, Mutex, PoisonError, RwLock};
use std::time::Duration;

use crossbeam_channel::{Receiver, RecvTimeoutError, SendTimeoutError, Sender, TryRecvError, TrySendError};
use fracsim_msgs::Message;

use crate::seq_gap::SeqGapCounter;
use crate::{unix_time_ns, Publisher, Subscriber, Timed, TransportError};

/// A queued sample and its send time (ns since the UNIX epoch).
type Stamped<M> = (M, u64);
type SenderList<M> = Arc<RwLock<Vec<Sender<Stamped<M>>>>>;
/// One topic: its payload type name and its `SenderList` (type-erased).
type TopicEntry = (&'static str, Box<dyn Any + Send>);

/// A set of in-process topics shared by every clone.
#[derive(Clone, Default)]
pub struct LocalBus {
    /// Topic → (payload type name, its `SenderList`).
    topics: Arc<Mutex<HashMap<String, TopicEntry>>>,
    capacity: usize,
    /// With back-pressure: the longest a publisher waits for room in one full channel.
    backpressure: Option<Duration>,
}

impl std::fmt::Debug for LocalBus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LocalBus")
            .field("capacity", &self.capacity)
            .field("backpressure", &self.backpressure)
            .finish_non_exhaustive()
    }
}

impl LocalBus {
    /// A bus whose subscribers each queue `capacity` samples (at least 1).
    pub fn new(capacity: usize) -> Self {
        Self { topics: Arc::default(), capacity: capacity.max(1), backpressure: None }
    }

    /// This bus, its publishers waiting up to `timeout` for room in a full subscriber channel
    /// before they drop that subscriber's copy (and count it).
    pub fn with_backpressure(mut self, timeout: Duration) -> Self {
        self.backpressure = Some(timeout);
        self
    }

    /// Samples each subscriber queues.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    fn senders<M: Message>(&self, topic: &str) -> Result<SenderList<M>, TransportError> {
        let mut topics = self.topics.lock().unwrap_or_else(PoisonError::into_inner);
        let (type_name, entry) = topics.entry(topic.to_string()).or_insert_with(|| {
            (core::any::type_name::<M>(), Box::new(SenderList::<M>::default()) as Box<dyn Any + Send>)
        });
        match entry.downcast_ref::<SenderList<M>>() {
            Some(list) => Ok(Arc::clone(list)),
            None => Err(TransportError::IncompatibleTypes {
                topic: topic.to_string(),
                our_type: core::any::type_name::<M>(),
                other_type: Some(*type_name),
            }),
        }
    }

    /// A publisher of `M` on `topic`.
    pub fn publisher<M: Message>(&self, topic: &str) -> Result<LocalPublisher<M>, TransportError> {
        Ok(LocalPublisher {
            topic: topic.to_string(),
            subscribers: self.senders(topic)?,
            backpressure: self.backpressure,
            dropped: 0,
        })
    }

    /// A subscriber of `M` on `topic` with its own channel of [`LocalBus::capacity`] samples.
    pub fn subscriber<M: Message>(&self, topic: &str) -> Result<LocalSubscriber<M>, TransportError> {
        let list = self.senders::<M>(topic)?;
        let (tx, rx) = crossbeam_channel::bounded(self.capacity);
        list.write().unwrap_or_else(PoisonError::into_inner).push(tx);
        Ok(LocalSubscriber { topic: topic.to_string(), rx, gaps: SeqGapCounter::new() })
    }
}

/// Publishes `M` to every in-process subscriber of its topic.
pub struct LocalPublisher<M: Message> {
    topic: String,
    subscribers: SenderList<M>,
    backpressure: Option<Duration>,
    dropped: u64,
}

impl<M: Message> LocalPublisher<M> {
    /// The topic this publisher serves.
    pub fn topic(&self) -> &str {
        &self.topic
    }
}

impl<M: Message> Publisher<M> for LocalPublisher<M> {
    fn publish(&mut self, msg: &M) -> Result<(), TransportError> {
        let subscribers = self.subscribers.read().unwrap_or_else(PoisonError::into_inner);
        let sent = unix_time_ns();
        for tx in subscribers.iter() {
            match (tx.try_send((*msg, sent)), self.backpressure) {
                (Ok(()) | Err(TrySendError::Disconnected(_)), _) => {}
                (Err(TrySendError::Full(sample)), Some(timeout)) => {
                    if let Err(SendTimeoutError::Timeout(_)) = tx.send_timeout(sample, timeout) {
                        self.dropped += 1;
                    }
                }
                (Err(TrySendError::Full(_)), None) => self.dropped += 1,
            }
        }
        Ok(())
    }

    fn dropped(&self) -> u64 {
        self.dropped
    }
}

/// Receives `M` from an in-process topic.
pub struct LocalSubscriber<M: Message> {
    topic: String,
    rx: Receiver<Stamped<M>>,
    gaps: SeqGapCounter,
}

impl<M: Message> LocalSubscriber<M> {
    /// The topic this subscriber listens to.
    pub fn topic(&self) -> &str {
        &self.topic
    }

    fn got(&mut self, (msg, sent): Stamped<M>) -> Timed<M> {
        self.gaps.observe(msg.seq());
        Timed { msg, send_time_ns: Some(sent) }
    }

    fn disconnected(&self) -> TransportError {
        TransportError::Disconnected { topic: self.topic.clone() }
    }
}

impl<M: Message> Subscriber<M> for LocalSubscriber<M> {
    fn try_recv(&mut self) -> Result<Option<M>, TransportError> {
        Ok(self.try_recv_timed()?.map(|t| t.msg))
    }

    /// The sample with the time its publisher sent it.
    fn try_recv_timed(&mut self) -> Result<Option<Timed<M>>, TransportError> {
        match self.rx.try_recv() {
            Ok(sample) => Ok(Some(self.got(sample))),
            Err(TryRecvError::Empty) => Ok(None),
            Err(TryRecvError::Disconnected) => Err(self.disconnected()),
        }
    }

    /// Parks the thread on the channel until a sample or the timeout — except in a lockstep run
    /// at pace max ([`crate::fast_lockstep_wait`]), where it polls as every other port does
    /// ([`crate::poll_until`]): waking a parked thread costs the publisher a futex call and the
    /// receiver a scheduler wake-up at every hop; parked, an in-process closed loop
    /// (quarter-car-active, sim → controller → sim every tick) ran at 67 000 ticks/s, polling
    /// at 84 000 (release, 2 CPUs).
    fn recv_timeout(&mut self, timeout: Duration) -> Result<Option<M>, TransportError> {
        if crate::fast_lockstep_wait() {
            return crate::poll_until(timeout, || self.try_recv());
        }
        match self.rx.recv_timeout(timeout) {
            Ok(sample) => Ok(Some(self.got(sample).msg)),
            Err(RecvTimeoutError::Timeout) => Ok(None),
            Err(RecvTimeoutError::Disconnected) => Err(self.disconnected()),
        }
    }

    fn missed(&self) -> u64 {
        self.gaps.missed()
    }

    fn set_seq_stride(&mut self, stride_ticks: u64) {
        self.gaps.set_stride(stride_ticks);
    }
}
