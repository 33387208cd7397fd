//! Lockstep input: wait for the sample of tick `k` on a subscriber.
//!
//! The sim in lockstep mode steps tick `k` only once the controller's command (and the road
//! sample) for `k` has arrived. [`LockstepInput::wait_for`] discards samples older than `k`, keeps
//! newer ones for the ticks they belong to, and fails with [`TransportError::Timeout`] naming the
//! topic and tick.

use std::collections::VecDeque;
use std::time::{Duration, Instant};

use fracsim_msgs::Message;

use crate::{Subscriber, TransportError};

/// Samples newer than the tick waited for that are kept for later ticks (allocated up front).
pub const LOCKSTEP_PENDING: usize = 64;

/// A subscriber read tick by tick.
pub struct LockstepInput<M: Message, S: Subscriber<M>> {
    topic: String,
    sub: S,
    pending: VecDeque<M>,
    discarded: u64,
}

impl<M: Message, S: Subscriber<M>> LockstepInput<M, S> {
    /// Wraps `sub`, which receives `topic`.
    pub fn new(topic: &str, sub: S) -> Self {
        Self {
            topic: topic.to_string(),
            sub,
            pending: VecDeque::with_capacity(LOCKSTEP_PENDING),
            discarded: 0,
        }
    }

    /// The topic waited on.
    pub fn topic(&self) -> &str {
        &self.topic
    }

    /// Samples thrown away: older than the tick waited for, or pushed out of the pending queue.
    pub fn discarded(&self) -> u64 {
        self.discarded
    }

    /// Samples held for later ticks.
    pub fn pending(&self) -> usize {
        self.pending.len()
    }

    /// The wrapped subscriber.
    pub fn subscriber(&self) -> &S {
        &self.sub
    }

    /// The sample with `seq == tick`, waiting at most `timeout` for it.
    pub fn wait_for(&mut self, tick: u64, timeout: Duration) -> Result<M, TransportError> {
        while let Some(front) = self.pending.front() {
            if front.seq() > tick {
                break;
            }
            let is_it = front.seq() == tick;
            let msg = self.pending.pop_front();
            if let (true, Some(msg)) = (is_it, msg) {
                return Ok(msg);
            }
            self.discarded += 1;
        }
        let start = Instant::now();
        loop {
            let left = timeout.saturating_sub(start.elapsed());
            let msg = if left.is_zero() { self.sub.try_recv()? } else { self.sub.recv_timeout(left)? };
            let Some(msg) = msg else {
                return Err(TransportError::Timeout {
                    topic: self.topic.clone(),
                    tick,
                    timeout_ms: u64::try_from(timeout.as_millis()).unwrap_or(u64::MAX),
                });
            };
            match msg.seq().cmp(&tick) {
                std::cmp::Ordering::Equal => return Ok(msg),
                std::cmp::Ordering::Less => self.discarded += 1,
                std::cmp::Ordering::Greater => {
                    if self.pending.len() == LOCKSTEP_PENDING {
                        self.pending.pop_front();
                        self.discarded += 1;
                    }
                    self.pending.push_back(msg);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::local::LocalBus;
    use crate::Publisher;
    use fracsim_msgs::Command;

    fn cmd(seq: u64) -> Command {
        Command { seq, u1: seq as f64, ..Command::default() }
    }

    #[test]
    fn older_discarded_newer_kept_and_timeout_names_topic_and_tick() {
        let bus = LocalBus::new(16);
        let sub = bus.subscriber::<Command>("/t/cmd").unwrap();
        let mut publ = bus.publisher::<Command>("/t/cmd").unwrap();
        let mut input = LockstepInput::new("/t/cmd", sub);
        for s in [1, 2, 4, 5] {
            publ.publish(&cmd(s)).unwrap();
        }
        // Tick 2: sample 1 is older (discarded), 2 is it.
        assert_eq!(input.wait_for(2, Duration::from_millis(50)).unwrap().seq, 2);
        assert_eq!(input.discarded(), 1);
        // Tick 3 never comes: 4 and 5 are kept, and the error names topic and tick.
        let err = input.wait_for(3, Duration::from_millis(20)).unwrap_err();
        assert!(matches!(err, TransportError::Timeout { tick: 3, .. }), "{err}");
        let text = err.to_string();
        assert!(text.contains("/t/cmd") && text.contains("tick 3"), "{text}");
        assert_eq!(input.pending(), 2);
        // The kept samples serve their own ticks without touching the subscriber.
        assert_eq!(input.wait_for(4, Duration::ZERO).unwrap().u1, 4.0);
        assert_eq!(input.wait_for(5, Duration::ZERO).unwrap().u1, 5.0);
        assert_eq!(input.discarded(), 1);
    }

    #[test]
    fn waits_for_a_sample_published_later() {
        let bus = LocalBus::new(16);
        let mut input = LockstepInput::new("/t/c2", bus.subscriber::<Command>("/t/c2").unwrap());
        let mut publ = bus.publisher::<Command>("/t/c2").unwrap();
        let t = std::thread::spawn(move || {
            std::thread::sleep(Duration::from_millis(20));
            publ.publish(&cmd(7)).unwrap();
        });
        let start = Instant::now();
        assert_eq!(input.wait_for(7, Duration::from_secs(2)).unwrap().seq, 7);
        // It waited for the publisher's 20 ms sleep, and not for the 2 s timeout.
        let waited = start.elapsed();
        assert!(waited >= Duration::from_millis(19) && waited < Duration::from_secs(1), "{waited:?}");
        t.join().unwrap();
    }
}
