//! One realtime input (road, command or reference): samples kept by the tick they are for, the
//! tick's own sample applied when it has arrived, else the newest earlier one held (zero-order
//! hold) and counted — never a sample of a later tick, never one of another time in its place.
//!
//! The input is *lost* once no sample has arrived for `lost_after` (its publisher stopped or
//! went away; real time only) and *resumed* when one arrives again. A stream whose seq jumps far back (a
//! publisher restarted with its own count) is a new stream: its samples are kept by their seq
//! like any other, so they are applied only at the ticks they name.

use std::time::Duration;

use fracsim_msgs::Message;

use crate::input_account::{InputAccount, InputSummary};

/// Samples kept per input, by `seq % INPUT_RING` (the road node runs up to
/// `road.lookahead_ticks` ≤ 63 ahead; the rest is room for late ones).
pub const INPUT_RING: usize = 128;

/// What happened to an input, for the node's log (sent off the tick thread).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InputEvent {
    /// No sample of `topic` arrived for the loss timeout; `last_seq` was the newest one.
    Lost {
        /// The input's topic.
        topic: &'static str,
        /// The tick at which the loss was noticed.
        tick: u64,
        /// Seq of the newest sample received before (if any).
        last_seq: Option<u64>,
    },
    /// A sample of a lost input arrived again.
    Resumed {
        /// The input's topic.
        topic: &'static str,
        /// The tick at which it arrived.
        tick: u64,
        /// Its seq.
        seq: u64,
    },
    /// The input's seq jumped back by more than [`INPUT_RING`]: a new stream.
    NewStream {
        /// The input's topic.
        topic: &'static str,
        /// The tick at which it arrived.
        tick: u64,
        /// The newest seq of the previous stream.
        from: u64,
        /// The first seq of the new one.
        to: u64,
    },
}

/// The sample picked for one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Picked<M> {
    /// The sample applied (`None` before any arrived: the input's defaults apply).
    pub sample: Option<M>,
    /// It is not the tick's own sample.
    pub held: bool,
    /// Due tick − its seq (due + 1 when there is none).
    pub age: i64,
}

/// One input's samples by seq, the sample applied last, and its accounting.
pub struct HeldInput<M: Message> {
    topic: &'static str,
    ring: Box<[Option<M>; INPUT_RING]>,
    applied: Option<M>,
    newest_seq: Option<u64>,
    last_arrival: Option<Duration>,
    lost: bool,
    lost_after: Option<Duration>,
    account: InputAccount,
}

impl<M: Message> HeldInput<M> {
    /// An input of `topic`, lost after `lost_after` without a sample (`None`: never, as in
    /// lockstep, where a missing sample is a timeout). Allocates its ring here, once.
    pub fn new(topic: &'static str, lost_after: Option<Duration>) -> Self {
        Self {
            topic,
            ring: Box::new([None; INPUT_RING]),
            applied: None,
            newest_seq: None,
            last_arrival: None,
            lost: false,
            lost_after,
            account: InputAccount::new(),
        }
    }

    /// The input's topic.
    pub fn topic(&self) -> &'static str {
        self.topic
    }

    /// Takes a sample received at loop time `now`, while tick `due` is the next one to apply.
    pub fn receive(&mut self, sample: M, due: u64, now: Duration, event: &mut dyn FnMut(InputEvent)) {
        let seq = sample.seq();
        self.last_arrival = Some(now);
        if self.lost {
            self.lost = false;
            self.account.record_resumed();
            event(InputEvent::Resumed { topic: self.topic, tick: due, seq });
        }
        match self.newest_seq {
            Some(newest) if seq.saturating_add(INPUT_RING as u64) <= newest => {
                event(InputEvent::NewStream { topic: self.topic, tick: due, from: newest, to: seq });
                self.newest_seq = Some(seq);
            }
            Some(newest) => self.newest_seq = Some(newest.max(seq)),
            None => self.newest_seq = Some(seq),
        }
        if seq < due {
            self.account.record_late();
        }
        // Too old to be held (nothing older than the ring can be): not worth a slot.
        if seq.saturating_add(INPUT_RING as u64) <= due {
            return;
        }
        let slot = &mut self.ring[(seq % INPUT_RING as u64) as usize];
        // A slot keeps the newer of two samples that share it, unless that one is stale.
        if slot.is_none_or(|old| old.seq() <= seq || old.seq().saturating_add(INPUT_RING as u64) <= due) {
            *slot = Some(sample);
        }
    }

    /// The sample of `seq` if it has arrived (no accounting: the start of step 0).
    pub fn exact(&self, seq: u64) -> Option<M> {
        self.ring[(seq % INPUT_RING as u64) as usize].filter(|s| s.seq() == seq)
    }

    /// Picks the sample for tick `due` at loop time `now`: its own sample if it has arrived,
    /// else the newest one since the last applied and before `due`, else the last applied
    /// (held; counted as missing). Also notices the input going silent. What the plant then
    /// gets, after the faults, is recorded with [`HeldInput::record_applied`].
    pub fn pick(&mut self, due: u64, now: Duration, event: &mut dyn FnMut(InputEvent)) -> Picked<M> {
        let since = now.saturating_sub(self.last_arrival.unwrap_or(Duration::ZERO));
        if !self.lost && self.lost_after.is_some_and(|after| since > after) {
            self.lost = true;
            self.account.record_lost();
            event(InputEvent::Lost { topic: self.topic, tick: due, last_seq: self.newest_seq });
        }
        let held = match self.exact(due) {
            Some(own) => {
                self.applied = Some(own);
                false
            }
            None => {
                let floor =
                    self.applied.map_or(0, |a| a.seq() + 1).max(due.saturating_sub(INPUT_RING as u64 - 1));
                if let Some(newer) = (floor..due).rev().find_map(|seq| self.exact(seq)) {
                    self.applied = Some(newer);
                }
                true
            }
        };
        if held {
            self.account.record_missing();
        }
        // Signed: a sample of a later tick would show as a negative age (it is never picked).
        let age = crate::faults::age_of(due, self.applied.map(|a| a.seq()));
        Picked { sample: self.applied, held, age }
    }

    /// Records what the plant got at one tick: the age of its values (the tick minus the seq
    /// they came from) and whether they are not the tick's own sample.
    pub fn record_applied(&mut self, age: i64, held: bool) {
        self.account.record(age, held);
    }

    /// How long ago (loop time) the last sample arrived; `now` itself if none ever did.
    pub fn since_arrival(&self, now: Duration) -> Duration {
        now.saturating_sub(self.last_arrival.unwrap_or(Duration::ZERO))
    }

    /// Whether the input is lost now.
    pub fn is_lost(&self) -> bool {
        self.lost
    }

    /// Ticks whose own sample was missing so far (without the percentiles of
    /// [`HeldInput::summary`]: cheap enough for every tick).
    pub fn missing(&self) -> u64 {
        self.account.missing()
    }

    /// The counters so far.
    pub fn summary(&self) -> InputSummary {
        self.account.summary()
    }
}

#[cfg(test)]
mod tests {
    use fracsim_msgs::RoadInput;

    use super::*;

    const LOST_AFTER: Option<Duration> = Some(Duration::from_millis(100));

    fn road(seq: u64) -> RoadInput {
        RoadInput { seq, u1: seq as f64, ..RoadInput::default() }
    }

    fn ms(t: u64) -> Duration {
        Duration::from_millis(t)
    }

    /// Picks the sample of `due` and records it as applied unchanged (no faults).
    fn take<M: Message>(
        input: &mut HeldInput<M>,
        due: u64,
        now: Duration,
        event: &mut dyn FnMut(InputEvent),
    ) -> Picked<M> {
        let p = input.pick(due, now, event);
        input.record_applied(p.age, p.held);
        p
    }

    fn no_event(e: InputEvent) {
        panic!("unexpected {e:?}");
    }

    #[test]
    fn a_samples_own_tick_is_applied_and_early_ones_wait_for_theirs() {
        let mut input = HeldInput::new("/r", LOST_AFTER);
        for seq in 0..40 {
            input.receive(road(seq), 0, ms(0), &mut no_event);
        }
        for due in 0..40 {
            let p = take(&mut input, due, ms(due), &mut no_event);
            assert_eq!((p.sample.map(|s| s.seq), p.held, p.age), (Some(due), false, 0));
        }
        let s = input.summary();
        assert_eq!((s.age_max, s.held, s.late), (0, 0, 0));
    }

    #[test]
    fn a_missing_sample_holds_the_newest_earlier_one_never_a_later_one() {
        let mut input = HeldInput::new("/r", LOST_AFTER);
        for seq in [0, 1, 2, 5, 6] {
            input.receive(road(seq), 0, ms(0), &mut no_event);
        }
        let picks: Vec<(u64, i64)> = (0..7)
            .map(|due| {
                let p = take(&mut input, due, ms(1), &mut no_event);
                (p.sample.unwrap().seq, p.age)
            })
            .collect();
        // Ticks 3 and 4 hold sample 2 (ages 1, 2); 5 is applied at 5, not at 3.
        assert_eq!(picks, vec![(0, 0), (1, 0), (2, 0), (2, 1), (2, 2), (5, 0), (6, 0)]);
        let s = input.summary();
        assert_eq!((s.held, s.age_max, s.age_p50), (2, 2, 0));
    }

    #[test]
    fn a_late_sample_is_counted_and_held_from_when_it_arrives() {
        let mut input = HeldInput::new("/r", LOST_AFTER);
        input.receive(road(0), 0, ms(0), &mut no_event);
        assert_eq!(take(&mut input, 0, ms(0), &mut no_event).age, 0);
        assert_eq!(take(&mut input, 1, ms(1), &mut no_event).age, 1);
        // Sample 1 comes after its tick: held from tick 2 on (newest ≤ due), counted late.
        input.receive(road(1), 2, ms(2), &mut no_event);
        let p = take(&mut input, 2, ms(2), &mut no_event);
        assert_eq!((p.sample.unwrap().seq, p.held, p.age), (1, true, 1));
        assert_eq!(input.summary().late, 1);
    }

    #[test]
    fn nothing_yet_means_defaults_aged_from_before_the_run() {
        let mut input: HeldInput<RoadInput> = HeldInput::new("/r", LOST_AFTER);
        let p = take(&mut input, 0, ms(0), &mut no_event);
        assert_eq!((p.sample, p.held, p.age), (None, true, 1));
    }

    #[test]
    fn silence_is_a_loss_and_a_new_stream_at_seq_0_is_applied_only_at_its_own_ticks() {
        let mut events = Vec::new();
        let mut log = |e: InputEvent| events.push(e);
        let mut input = HeldInput::new("/r", LOST_AFTER);
        for k in 0..=5000 {
            input.receive(road(k), k, ms(k), &mut log);
            take(&mut input, k, ms(k), &mut log);
        }
        // The publisher stops: held from tick 5001, lost 100 ms after its last sample.
        for k in 5001..=5200 {
            let p = take(&mut input, k, ms(k), &mut log);
            assert_eq!((p.sample.unwrap().seq, p.held), (5000, true));
        }
        assert!(input.is_lost());
        // A publisher that counts from 0 again: a new stream, resumed, but its samples name
        // ticks long past — never applied in place of tick 5201.
        input.receive(road(0), 5201, ms(5201), &mut log);
        let p = take(&mut input, 5201, ms(5201), &mut log);
        assert_eq!((p.sample.unwrap().seq, p.age), (5000, 201));
        // One that follows the sim's ticks again is applied at once.
        input.receive(road(5202), 5202, ms(5202), &mut log);
        assert_eq!(take(&mut input, 5202, ms(5202), &mut log).age, 0);
        assert_eq!(
            events,
            vec![
                InputEvent::Lost { topic: "/r", tick: 5101, last_seq: Some(5000) },
                InputEvent::Resumed { topic: "/r", tick: 5201, seq: 0 },
                InputEvent::NewStream { topic: "/r", tick: 5201, from: 5000, to: 0 },
            ]
        );
        let s = input.summary();
        assert_eq!((s.lost, s.resumed, s.held, s.late), (1, 1, 201, 1));
        assert_eq!(s.missing, 201, "every held tick lacked its own sample");
        assert_eq!(s.age_max, 201);
    }
}
