//! fracsim transport: ports over iceoryx2, ROS 2 and crossbeam, and the fixed-rate clock.
//!
//! Every transport implements the same two small traits, [`Publisher`] and [`Subscriber`], for
//! every message type of `fracsim-msgs`; nodes pick transports by configuration
//! ([`config::TransportConfig`]) and open fan-out publishers / merging subscribers through
//! [`ports::Transports`].

#![forbid(unsafe_code)]

pub mod cli;
pub mod clock;
mod error;
pub mod iox;
pub mod local;
pub mod lockstep;
pub mod log;
pub mod matching;
pub mod port_message;
pub mod ports;
pub mod preflight;
pub mod realtime_knobs;
pub mod report;
pub mod ros2;
mod seq_gap;
pub mod shutdown;

pub use error::TransportError;
/// The `[transport]` settings and the tick clock's knobs (the `fracsim-transport-config` crate).
pub use fracsim_transport_config as config;
pub use seq_gap::SeqGapCounter;

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use fracsim_msgs::Message;

/// Polls this long with a spin hint before [`Subscriber::recv_timeout`]'s default falls back to
/// yielding and short sleeps (a 1 kHz producer's sample usually lands within this window).
pub const RECV_SPIN_US: u64 = 50;
/// With [`set_fast_lockstep_wait`]: how long [`poll_until`] polls, yielding the CPU between
/// polls, before it falls back to short sleeps. A lockstep tick at pace max takes ~25 µs, so a
/// reply lands within it; a sleep instead costs ≥ 60 µs per hop (the kernel's timer slack),
/// which made the closed loop 3.3× slower (measured, quarter-car-active over iceoryx2).
pub const FAST_LOCKSTEP_POLL_US: u64 = 1000;
/// With [`set_fast_lockstep_wait`]: how long [`poll_until`] first spins (a spin hint between
/// polls, no system call) before it starts yielding. A partner running on the other CPU
/// answers within this (a crossbeam hop is well under 1 µs); each yield is a system call and
/// often a context switch. Yielding from the first poll, an in-process quarter-car-active
/// closed loop ran at 84 000 ticks/s; spinning first, at 98 000 (release, 2 CPUs).
pub const FAST_LOCKSTEP_SPIN_US: u64 = 5;

/// Whether [`poll_until`] yields for [`FAST_LOCKSTEP_POLL_US`] (a lockstep run at pace max: as
/// fast as the graph allows, CPU no object) instead of spinning for [`RECV_SPIN_US`].
static FAST_LOCKSTEP_WAIT: AtomicBool = AtomicBool::new(false);

/// Makes every wait of this process ([`poll_until`], the default [`Subscriber::recv_timeout`])
/// poll for [`FAST_LOCKSTEP_POLL_US`], yielding between polls, before sleeping: for the nodes
/// of a lockstep run at pace max, whose every tick waits for the others. Real-time runs keep
/// the short spin, which leaves the CPU to the sim's deadline loop.
pub fn set_fast_lockstep_wait(on: bool) {
    FAST_LOCKSTEP_WAIT.store(on, Ordering::Relaxed);
}

/// Whether [`set_fast_lockstep_wait`] is on in this process.
pub fn fast_lockstep_wait() -> bool {
    FAST_LOCKSTEP_WAIT.load(Ordering::Relaxed)
}
/// Longest sleep between polls in [`Subscriber::recv_timeout`]'s default implementation.
pub const RECV_MAX_SLEEP_US: u64 = 100;

/// The system clock now, ns since the UNIX epoch (the send time transports stamp on samples);
/// 0 if the clock is before the epoch. Reads the clock only: no allocation.
pub fn unix_time_ns() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| u64::try_from(d.as_nanos()).unwrap_or(u64::MAX))
}

/// Sends messages of one type on one topic.
pub trait Publisher<M: Message>: Send {
    /// Publishes one sample. Never blocks on a slow consumer: transports that cannot keep up drop
    /// and count instead (see [`Publisher::dropped`]).
    fn publish(&mut self, msg: &M) -> Result<(), TransportError>;
    /// Samples dropped by this publisher since it was created.
    fn dropped(&self) -> u64 {
        0
    }
    /// Samples not sent to keep a mirror to its rate (ROS 2 mirrors:
    /// `[transport.ros2] mirror_rate_hz`); never a loss of the recording.
    fn decimated(&self) -> u64 {
        0
    }
    /// Subscriptions matched by DDS discovery (ROS 2 ports); `None` for transports without
    /// discovery. See [`matching`].
    fn matched_subscribers(&self) -> Option<usize> {
        None
    }
    /// Hands the subscribers that opened since the last publish what the transport keeps for
    /// late joiners ([`fracsim_msgs::Message::KEEPS_LAST`]: iceoryx2's history); ROS 2, which
    /// keeps nothing for volatile readers, writes the newest sample again every
    /// [`ros2::REPEAT_NEWEST_EVERY_MS`] (a subscriber delivers the repeat once). For a
    /// publisher that has nothing new to send and must still reach newcomers, or a reader whose
    /// best-effort copy was lost (the sim waiting for its first inputs).
    fn update_connections(&self) -> Result<(), TransportError> {
        Ok(())
    }
    /// Waits (not for the real-time thread) until every sample published so far has left this
    /// process's queue for the transport, at most `timeout`; `false` if some had not. Ports that
    /// write directly (iceoryx2, crossbeam) have nothing queued.
    fn flush(&self, _timeout: Duration) -> bool {
        true
    }
}

/// A received sample with the time its publisher sent it, where the transport carries one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Timed<M> {
    /// The sample.
    pub msg: M,
    /// When the publisher sent it: ns since the UNIX epoch on the sender's system clock
    /// (DDS source timestamp, iceoryx2 user header); `None` if the transport does not say.
    pub send_time_ns: Option<u64>,
}

/// Receives messages of one type from one topic.
pub trait Subscriber<M: Message>: Send {
    /// The next received sample, if any; never blocks.
    fn try_recv(&mut self) -> Result<Option<M>, TransportError>;

    /// Like [`Subscriber::try_recv`], with the sample's send time. The default reports no send
    /// time; transports that carry one override it.
    fn try_recv_timed(&mut self) -> Result<Option<Timed<M>>, TransportError> {
        Ok(self.try_recv()?.map(|msg| Timed { msg, send_time_ns: None }))
    }

    /// The next sample, waiting at most `timeout` for it (`Ok(None)` when none came).
    ///
    /// The default polls [`Subscriber::try_recv`]: spinning for [`RECV_SPIN_US`], then yielding
    /// and sleeping at most [`RECV_MAX_SLEEP_US`] between polls. Transports with a blocking
    /// receive override it.
    fn recv_timeout(&mut self, timeout: Duration) -> Result<Option<M>, TransportError> {
        poll_until(timeout, || self.try_recv())
    }

    /// Samples known to be lost before reaching this subscriber (gaps in `seq`, overwritten
    /// buffer slots), counted since it was created. Transports that cannot tell return 0.
    fn missed(&self) -> u64 {
        0
    }

    /// Tells the subscriber that its topic is sent every `stride_ticks` ticks (the sim status),
    /// so [`Subscriber::missed`] counts lost samples on that period, not every tick between
    /// two samples. The default ignores it (for transports that count nothing).
    fn set_seq_stride(&mut self, _stride_ticks: u64) {}
}

/// Calls `try_recv` until it yields a sample or `timeout` passes: spinning for [`RECV_SPIN_US`]
/// (yielding for [`FAST_LOCKSTEP_POLL_US`] after [`set_fast_lockstep_wait`]), then sleeping at
/// most [`RECV_MAX_SLEEP_US`] between calls.
pub fn poll_until<M>(
    timeout: Duration,
    try_recv: impl FnMut() -> Result<Option<M>, TransportError>,
) -> Result<Option<M>, TransportError> {
    let fast = fast_lockstep_wait();
    let spin = Duration::from_micros(if fast { FAST_LOCKSTEP_POLL_US } else { RECV_SPIN_US });
    poll_paced(timeout, spin, Duration::from_micros(RECV_MAX_SLEEP_US), try_recv)
}

/// [`poll_until`] with its own spin and longest sleep: for a real-time node whose samples come
/// faster than [`RECV_MAX_SLEEP_US`] (a controller at 10 kHz spins 10 µs and sleeps a quarter
/// tick at most, so it wakes in time for the next state without holding a CPU).
pub fn poll_paced<M>(
    timeout: Duration,
    spin: Duration,
    max_sleep: Duration,
    mut try_recv: impl FnMut() -> Result<Option<M>, TransportError>,
) -> Result<Option<M>, TransportError> {
    let start = Instant::now();
    let fast = fast_lockstep_wait();
    loop {
        if let Some(msg) = try_recv()? {
            return Ok(Some(msg));
        }
        let waited = start.elapsed();
        if waited >= timeout {
            return Ok(None);
        }
        if waited < spin {
            if fast && waited >= Duration::from_micros(FAST_LOCKSTEP_SPIN_US) {
                std::thread::yield_now();
            } else {
                std::hint::spin_loop();
            }
        } else {
            std::thread::sleep((timeout - waited).min(max_sleep));
        }
    }
}

impl<M: Message> Publisher<M> for Box<dyn Publisher<M>> {
    fn publish(&mut self, msg: &M) -> Result<(), TransportError> {
        (**self).publish(msg)
    }
    fn dropped(&self) -> u64 {
        (**self).dropped()
    }
    fn decimated(&self) -> u64 {
        (**self).decimated()
    }
    fn matched_subscribers(&self) -> Option<usize> {
        (**self).matched_subscribers()
    }
    fn update_connections(&self) -> Result<(), TransportError> {
        (**self).update_connections()
    }
    fn flush(&self, timeout: Duration) -> bool {
        (**self).flush(timeout)
    }
}

impl<M: Message> Subscriber<M> for Box<dyn Subscriber<M>> {
    fn try_recv(&mut self) -> Result<Option<M>, TransportError> {
        (**self).try_recv()
    }
    fn try_recv_timed(&mut self) -> Result<Option<Timed<M>>, TransportError> {
        (**self).try_recv_timed()
    }
    fn recv_timeout(&mut self, timeout: Duration) -> Result<Option<M>, TransportError> {
        (**self).recv_timeout(timeout)
    }
    fn missed(&self) -> u64 {
        (**self).missed()
    }
    fn set_seq_stride(&mut self, stride_ticks: u64) {
        (**self).set_seq_stride(stride_ticks);
    }
}
