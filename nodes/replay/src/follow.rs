//! `--follow-sim`: replay feeding a live sim on the sim's time base, as the road node does. A
//! recorded input sample of tick j (road, command, reference) goes out once the live sim's state
//! stream has reached j − lookahead; one whose tick the sim has already stepped past is not sent
//! (counted); the replay ends with the sim's final status. So the sim applies recorded sample k
//! at its tick k, whenever the replay was started, instead of samples paced by a clock of their
//! own.

use std::time::Duration;

use fracsim_msgs::{Command, Message, Reference, RoadInput, SimStatus};
use fracsim_transport::clock::MonotonicClock;
use fracsim_transport::ports::{MergedSubscriber, PortMessage, PortOpener, Transports};
use fracsim_transport::shutdown::{status_stop, Shutdown};
use fracsim_transport::{Subscriber, TransportError};

/// Topics replay may feed a live sim with: its inputs. Anything the sim publishes itself
/// (states, status, `/clock`) would collide with it.
pub const INPUT_TOPICS: [&str; 3] = [RoadInput::TOPIC, Command::TOPIC, Reference::TOPIC];
/// Default lookahead (ticks), the road node's default.
pub const DEFAULT_LOOKAHEAD_TICKS: u64 = 32;
/// Largest lookahead (ticks): the sim keeps input samples up to this far ahead.
pub const MAX_LOOKAHEAD_TICKS: u64 = 63;
/// Pause between looks at the state stream while a sample waits (µs).
pub const POLL_US: u64 = 500;

/// The `seq` of a recorded fracsim message: every one starts with `stamp` (sec i32, nanosec
/// u32) then `seq` (u64), so after the 4-byte CDR encapsulation header it is bytes 12..20, in
/// the byte order the header names. `None` for a payload too short or of another encoding.
pub fn header_seq(payload: &[u8]) -> Option<u64> {
    let bytes: [u8; 8] = payload.get(12..20)?.try_into().ok()?;
    match payload.get(..2)? {
        [0x00, 0x01] => Some(u64::from_le_bytes(bytes)),
        [0x00, 0x00] => Some(u64::from_be_bytes(bytes)),
        _ => None,
    }
}

type SeqPoll = Box<dyn FnMut() -> Result<Option<u64>, TransportError> + Send>;

fn seq_poll<M: PortMessage, R: PortOpener>(transports: &Transports<R>) -> Result<SeqPoll, TransportError> {
    let mut sub = transports.fastest_subscriber::<M>(M::TOPIC)?;
    Ok(Box::new(move || Ok(sub.try_recv()?.map(|m| m.seq()))))
}

/// What to do with one recorded sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Gate {
    /// Its tick is within the lookahead of the sim's: send it.
    Send,
    /// The sim has stepped past its tick: drop it.
    Past,
    /// The sim sent its final status.
    SimEnded,
    /// Shutdown was requested while waiting.
    Shutdown,
}

/// A seq poll of every model's state topic ([`fracsim_scenario::for_each_model`]).
macro_rules! state_polls {
    ($(($kind:ident, $name:ident, $model:ty, $state:ty, $controlled:tt, $doc:literal)),+ $(,)?) => {
        fn state_polls<R: PortOpener>(transports: &Transports<R>) -> Result<Vec<SeqPoll>, TransportError> {
            Ok(vec![$(seq_poll::<$state, R>(transports)?),+])
        }
    };
}
fracsim_scenario::for_each_model!(state_polls);

/// The live sim's progress, from every model's state topic (whichever the sim publishes).
pub struct SimFollower {
    states: Vec<SeqPoll>,
    status: MergedSubscriber<SimStatus>,
    last_seen: Option<u64>,
    lookahead: u64,
    ended: bool,
    skipped: u64,
}

impl SimFollower {
    /// Subscribes to the model state topics and the status, `lookahead` ticks ahead.
    pub fn open<R: PortOpener>(transports: &Transports<R>, lookahead: u64) -> Result<Self, TransportError> {
        Ok(Self {
            states: state_polls(transports)?,
            status: transports.fastest_subscriber::<SimStatus>(SimStatus::TOPIC)?,
            last_seen: None,
            lookahead,
            ended: false,
            skipped: 0,
        })
    }

    /// Samples not sent because the sim had stepped past their tick.
    pub fn skipped(&self) -> u64 {
        self.skipped
    }

    /// The newest state seq seen.
    pub fn last_seen(&self) -> Option<u64> {
        self.last_seen
    }

    fn poll(&mut self) -> Result<(), TransportError> {
        for poll in &mut self.states {
            while let Some(seq) = poll()? {
                self.last_seen = Some(self.last_seen.map_or(seq, |s| s.max(seq)));
            }
        }
        while let Some(st) = self.status.try_recv()? {
            self.ended |= status_stop(&st).is_some();
        }
        Ok(())
    }

    /// Waits (sleeping on `clock`) until the sample of tick `seq` may go out.
    pub fn gate<C: MonotonicClock>(
        &mut self,
        seq: u64,
        clock: &C,
        shutdown: &Shutdown,
    ) -> Result<Gate, TransportError> {
        loop {
            self.poll()?;
            if self.ended {
                return Ok(Gate::SimEnded);
            }
            if let Some(seen) = self.last_seen {
                // State `seen` is out: the sim's next step needs the samples of seen + 1 on
                // (of 0 too at the very start).
                let from = if seen == 0 { 0 } else { seen + 1 };
                if seq < from {
                    self.skipped += 1;
                    return Ok(Gate::Past);
                }
                if seq <= seen.saturating_add(self.lookahead) {
                    return Ok(Gate::Send);
                }
            }
            if shutdown.requested() {
                return Ok(Gate::Shutdown);
            }
            clock.sleep(Duration::from_micros(POLL_US));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_seq_is_read_from_the_cdr_header_in_either_byte_order() {
        let mut le = vec![0x00, 0x01, 0, 0];
        le.extend_from_slice(&7i32.to_le_bytes());
        le.extend_from_slice(&5u32.to_le_bytes());
        le.extend_from_slice(&1234u64.to_le_bytes());
        assert_eq!(header_seq(&le), Some(1234));
        let mut be = vec![0x00, 0x00, 0, 0];
        be.extend_from_slice(&[0; 8]);
        be.extend_from_slice(&1234u64.to_be_bytes());
        assert_eq!(header_seq(&be), Some(1234));
        assert_eq!(header_seq(&le[..19]), None);
        assert_eq!(header_seq(&[0x00, 0x02, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0]), None);
    }
}
