//! A fixed-rate clock on absolute deadlines with hybrid sleep and an overrun policy.

use std::time::Duration;

use super::{duration_ns, LatenessStats, MonotonicClock};
use crate::TransportError;

pub use crate::config::{OverrunPolicy, DEFAULT_SPIN_MARGIN_US};

/// One tick handed out by [`FixedRateClock::wait`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Tick {
    /// Deadline index `k` (deadline = start + k·period); with `Skip` it jumps over skipped ticks.
    pub index: u64,
    /// The deadline, on the clock's time axis.
    pub deadline: Duration,
    /// How long after the deadline the tick was released.
    pub lateness: Duration,
    /// The deadline had already passed when the loop came to wait for it.
    pub overrun: bool,
    /// Ticks skipped just before this one (`Skip` policy only).
    pub skipped: u64,
}

/// Releases ticks on absolute deadlines `start + k·period` (no drift: the error of one wait never
/// carries into the next), sleeping until `spin_margin` before each and spinning the rest.
#[derive(Debug)]
pub struct FixedRateClock<C: MonotonicClock> {
    clock: C,
    period_ns: u64,
    spin_margin_ns: u64,
    policy: OverrunPolicy,
    start_ns: u64,
    next_index: u64,
    stats: LatenessStats,
}

impl<C: MonotonicClock> FixedRateClock<C> {
    /// A clock with the given period, starting now: tick 0's deadline is the current time.
    pub fn new(
        clock: C,
        period: Duration,
        spin_margin: Duration,
        policy: OverrunPolicy,
    ) -> Result<Self, TransportError> {
        let period_ns = duration_ns(period);
        if period_ns == 0 {
            return Err(TransportError::InvalidConfig {
                field: "clock.period",
                value: format!("{period:?}"),
                reason: "must be positive".into(),
            });
        }
        let start_ns = duration_ns(clock.now());
        Ok(Self {
            clock,
            period_ns,
            spin_margin_ns: duration_ns(spin_margin),
            policy,
            start_ns,
            next_index: 0,
            stats: LatenessStats::new()?,
        })
    }

    /// A clock ticking at `rate_hz` (period rounded to the nanosecond).
    pub fn with_rate(
        clock: C,
        rate_hz: f64,
        spin_margin: Duration,
        policy: OverrunPolicy,
    ) -> Result<Self, TransportError> {
        if !(rate_hz.is_finite() && rate_hz > 0.0 && rate_hz <= 1e9) {
            return Err(TransportError::InvalidConfig {
                field: "clock.rate_hz",
                value: rate_hz.to_string(),
                reason: "must be finite and in (0, 1e9]".into(),
            });
        }
        Self::new(clock, Duration::from_nanos((1e9 / rate_hz).round() as u64), spin_margin, policy)
    }

    /// Restarts the grid: tick 0's deadline becomes now (statistics are kept).
    pub fn restart(&mut self) {
        self.start_ns = duration_ns(self.clock.now());
        self.next_index = 0;
    }

    /// The period.
    pub fn period(&self) -> Duration {
        Duration::from_nanos(self.period_ns)
    }

    /// The overrun policy.
    pub fn policy(&self) -> OverrunPolicy {
        self.policy
    }

    /// The underlying time source.
    pub fn clock(&self) -> &C {
        &self.clock
    }

    /// Deadline of tick `k`.
    pub fn deadline(&self, k: u64) -> Duration {
        Duration::from_nanos(self.deadline_ns(k))
    }

    fn deadline_ns(&self, k: u64) -> u64 {
        self.start_ns.saturating_add(k.saturating_mul(self.period_ns))
    }

    /// Lateness statistics so far.
    pub fn stats(&self) -> &LatenessStats {
        &self.stats
    }

    /// Mutable statistics (e.g. to reset the histogram per reporting window).
    pub fn stats_mut(&mut self) -> &mut LatenessStats {
        &mut self.stats
    }

    /// Waits for the next deadline and releases that tick. Never allocates.
    pub fn wait(&mut self) -> Tick {
        let mut index = self.next_index;
        let mut deadline = self.deadline_ns(index);
        let arrived = duration_ns(self.clock.now());
        let overrun = arrived > deadline;
        let mut skipped = 0;
        let released = if !overrun {
            self.wait_until(deadline)
        } else {
            match self.policy {
                OverrunPolicy::CatchUp => arrived,
                OverrunPolicy::Skip => {
                    // The first deadline strictly after `arrived` (deadlines at or before it
                    // are missed).
                    let next = (arrived - self.start_ns) / self.period_ns + 1;
                    skipped = next - index;
                    index = next;
                    deadline = self.deadline_ns(index);
                    self.stats.add_skipped(skipped);
                    self.wait_until(deadline)
                }
            }
        };
        let lateness_ns = released.saturating_sub(deadline);
        self.stats.record(lateness_ns, overrun);
        self.next_index = index + 1;
        Tick {
            index,
            deadline: Duration::from_nanos(deadline),
            lateness: Duration::from_nanos(lateness_ns),
            overrun,
            skipped,
        }
    }

    /// Sleeps until `spin_margin` before `deadline_ns`, then spins; returns the release time.
    fn wait_until(&self, deadline_ns: u64) -> u64 {
        loop {
            let now = duration_ns(self.clock.now());
            if now >= deadline_ns {
                return now;
            }
            let left = deadline_ns - now;
            if left > self.spin_margin_ns {
                self.clock.sleep(Duration::from_nanos(left - self.spin_margin_ns));
            } else {
                self.clock.spin();
            }
        }
    }
}
