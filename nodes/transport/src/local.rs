//! In-process ports over bounded crossbeam channels (tests, single-process graphs, and the hand-off
//! between a real-time thread and slow consumers).
//!
//! A [`LocalBus`] maps topics to subscriber lists; cloning it shares the same topics. Each
//! subscriber owns a bounded channel of `capacity` samples. A publisher never blocks: when a
//! subscriber's channel is full the sample is dropped for that subscriber and counted in
//! [`Publisher::dropped`] (the subscriber keeps the older samples it has not read yet). Like
//! iceoryx2 with history 0 and ROS 2 volatile QoS, a late subscriber gets only samples published
//! after it joined.

use std::any::Any;
use std::collections::HashMap;
use std::sync::{Arc, Mutex, PoisonError, RwLock};
use std::time::Duration;

use crossbeam_channel::{Receiver, RecvTimeoutError, Sender, TryRecvError, TrySendError};
use fracsim_msgs::Message;

use crate::seq_gap::SeqGapCounter;
use crate::{Publisher, Subscriber, TransportError};

type SenderList<M> = Arc<RwLock<Vec<Sender<M>>>>;

/// A set of in-process topics shared by every clone.
#[derive(Clone, Default)]
pub struct LocalBus {
    topics: Arc<Mutex<HashMap<String, Box<dyn Any + Send>>>>,
    capacity: usize,
}

impl std::fmt::Debug for LocalBus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LocalBus").field("capacity", &self.capacity).finish_non_exhaustive()
    }
}

impl LocalBus {
    /// A bus whose subscribers each queue `capacity` samples (at least 1).
    pub fn new(capacity: usize) -> Self {
        Self { topics: Arc::default(), capacity: capacity.max(1) }
    }

    /// Samples each subscriber queues.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    fn senders<M: Message>(&self, topic: &str) -> Result<SenderList<M>, TransportError> {
        let mut topics = self.topics.lock().unwrap_or_else(PoisonError::into_inner);
        let entry = topics
            .entry(topic.to_string())
            .or_insert_with(|| Box::new(SenderList::<M>::default()) as Box<dyn Any + Send>);
        match entry.downcast_ref::<SenderList<M>>() {
            Some(list) => Ok(Arc::clone(list)),
            None => Err(TransportError::IncompatibleTypes {
                topic: topic.to_string(),
                our_type: core::any::type_name::<M>(),
            }),
        }
    }

    /// A publisher of `M` on `topic`.
    pub fn publisher<M: Message>(&self, topic: &str) -> Result<LocalPublisher<M>, TransportError> {
        Ok(LocalPublisher { topic: topic.to_string(), subscribers: self.senders(topic)?, dropped: 0 })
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
        for tx in subscribers.iter() {
            match tx.try_send(*msg) {
                Ok(()) | Err(TrySendError::Disconnected(_)) => {}
                Err(TrySendError::Full(_)) => self.dropped += 1,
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
    rx: Receiver<M>,
    gaps: SeqGapCounter,
}

impl<M: Message> LocalSubscriber<M> {
    /// The topic this subscriber listens to.
    pub fn topic(&self) -> &str {
        &self.topic
    }

    fn got(&mut self, msg: M) -> Option<M> {
        self.gaps.observe(msg.seq());
        Some(msg)
    }

    fn disconnected(&self) -> TransportError {
        TransportError::Disconnected { topic: self.topic.clone() }
    }
}

impl<M: Message> Subscriber<M> for LocalSubscriber<M> {
    fn try_recv(&mut self) -> Result<Option<M>, TransportError> {
        match self.rx.try_recv() {
            Ok(msg) => Ok(self.got(msg)),
            Err(TryRecvError::Empty) => Ok(None),
            Err(TryRecvError::Disconnected) => Err(self.disconnected()),
        }
    }

    fn recv_timeout(&mut self, timeout: Duration) -> Result<Option<M>, TransportError> {
        match self.rx.recv_timeout(timeout) {
            Ok(msg) => Ok(self.got(msg)),
            Err(RecvTimeoutError::Timeout) => Ok(None),
            Err(RecvTimeoutError::Disconnected) => Err(self.disconnected()),
        }
    }

    fn missed(&self) -> u64 {
        self.gaps.missed()
    }
}
