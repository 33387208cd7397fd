//! Time sources and the fixed-rate clock of the real-time loop.
//!
//! [`MonotonicClock`] is what the loop reads and sleeps on: [`SystemClock`] in nodes,
//! [`MockClock`] in tests (its sleeps advance mock time exactly, so deadlines, overruns and both
//! overrun policies can be checked to the nanosecond). [`FixedRateClock`] ticks on absolute
//! deadlines `start + k·period`.

mod fixed_rate;
mod lateness;

pub use fixed_rate::{FixedRateClock, OverrunPolicy, Tick, DEFAULT_SPIN_MARGIN_US};
pub use lateness::{LatenessStats, LatenessSummary, LATENESS_MAX_NS};

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// A monotonic time source the fixed-rate clock can read, sleep on and spin on.
pub trait MonotonicClock: Send {
    /// Time since this clock's epoch.
    fn now(&self) -> Duration;
    /// Sleeps about `d` (real clocks may oversleep; never undersleeps on purpose).
    fn sleep(&self, d: Duration);
    /// One step of a busy wait.
    fn spin(&self) {
        std::hint::spin_loop();
    }
}

/// The host's monotonic clock (`CLOCK_MONOTONIC` through [`Instant`]).
#[derive(Debug, Clone, Copy)]
pub struct SystemClock {
    epoch: Instant,
}

impl SystemClock {
    /// A clock whose epoch is now.
    pub fn new() -> Self {
        Self { epoch: Instant::now() }
    }
}

impl Default for SystemClock {
    fn default() -> Self {
        Self::new()
    }
}

impl MonotonicClock for SystemClock {
    fn now(&self) -> Duration {
        self.epoch.elapsed()
    }
    fn sleep(&self, d: Duration) {
        std::thread::sleep(d);
    }
}

/// Mock time step one [`MonotonicClock::spin`] of a [`MockClock`] advances by default (ns).
pub const MOCK_SPIN_STEP_NS: u64 = 1_000;

/// A manual clock for tests: time moves only when slept on, spun on, or advanced. Clones share
/// the same time, so a test can hand one clone to the loop and advance another to model work.
#[derive(Debug, Clone)]
pub struct MockClock {
    now_ns: Arc<AtomicU64>,
    spin_step_ns: u64,
}

impl MockClock {
    /// A mock clock at time 0 whose spins advance [`MOCK_SPIN_STEP_NS`].
    pub fn new() -> Self {
        Self::with_spin_step(MOCK_SPIN_STEP_NS)
    }

    /// A mock clock at time 0 whose spins advance `spin_step_ns` (at least 1).
    pub fn with_spin_step(spin_step_ns: u64) -> Self {
        Self { now_ns: Arc::default(), spin_step_ns: spin_step_ns.max(1) }
    }

    /// Moves time forward by `d` (models work done by the loop body).
    pub fn advance(&self, d: Duration) {
        self.now_ns.fetch_add(duration_ns(d), Ordering::SeqCst);
    }

    /// Current mock time in nanoseconds.
    pub fn now_ns(&self) -> u64 {
        self.now_ns.load(Ordering::SeqCst)
    }
}

impl Default for MockClock {
    fn default() -> Self {
        Self::new()
    }
}

impl MonotonicClock for MockClock {
    fn now(&self) -> Duration {
        Duration::from_nanos(self.now_ns())
    }
    fn sleep(&self, d: Duration) {
        self.advance(d);
    }
    fn spin(&self) {
        self.now_ns.fetch_add(self.spin_step_ns, Ordering::SeqCst);
    }
}

/// `d` in nanoseconds, saturating at `u64::MAX` (≈584 years).
pub fn duration_ns(d: Duration) -> u64 {
    u64::try_from(d.as_nanos()).unwrap_or(u64::MAX)
}
