//! Lateness statistics of a fixed-rate loop: an HDR histogram plus overrun and skip counts.

use hdrhistogram::Histogram;

use crate::TransportError;

/// Largest lateness the histogram resolves (ns); larger values are recorded as this (10 s).
pub const LATENESS_MAX_NS: u64 = 10_000_000_000;
/// Significant decimal digits kept by the histogram (0.1 % resolution).
const SIGNIFICANT_DIGITS: u8 = 3;

/// Lateness of each tick (how long after its deadline it started), overruns and skipped ticks.
/// Recording never allocates (the histogram is sized up front).
#[derive(Debug, Clone)]
pub struct LatenessStats {
    hist: Histogram<u64>,
    ticks: u64,
    overruns: u64,
    skipped: u64,
}

/// A snapshot of [`LatenessStats`] in the units of `SimStatus` (µs).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct LatenessSummary {
    /// Ticks run.
    pub ticks: u64,
    /// Ticks whose deadline had already passed when the loop came to wait for them.
    pub overruns: u64,
    /// Ticks dropped by the `skip` policy.
    pub skipped: u64,
    /// Median lateness (µs).
    pub p50_us: f64,
    /// 99th-percentile lateness (µs).
    pub p99_us: f64,
    /// Largest lateness (µs).
    pub max_us: f64,
}

impl LatenessStats {
    /// Empty statistics (the histogram, ≈0.4 MB, is allocated here, never while recording).
    pub fn new() -> Result<Self, TransportError> {
        let hist = Histogram::new_with_bounds(1, LATENESS_MAX_NS, SIGNIFICANT_DIGITS).map_err(|e| {
            TransportError::InvalidConfig {
                field: "clock.lateness_histogram",
                value: format!("1..={LATENESS_MAX_NS} ns, {SIGNIFICANT_DIGITS} digits: {e:?}"),
                reason: "hdrhistogram rejected the bounds".into(),
            }
        })?;
        Ok(Self { hist, ticks: 0, overruns: 0, skipped: 0 })
    }

    /// Records one tick's lateness (ns) and whether it followed an overrun.
    pub fn record(&mut self, lateness_ns: u64, overrun: bool) {
        self.hist.saturating_record(lateness_ns.min(LATENESS_MAX_NS));
        self.ticks += 1;
        self.overruns += u64::from(overrun);
    }

    /// Adds ticks dropped by the `skip` policy.
    pub fn add_skipped(&mut self, n: u64) {
        self.skipped += n;
    }

    /// Ticks recorded.
    pub fn ticks(&self) -> u64 {
        self.ticks
    }

    /// Overruns counted.
    pub fn overruns(&self) -> u64 {
        self.overruns
    }

    /// Ticks skipped.
    pub fn skipped(&self) -> u64 {
        self.skipped
    }

    /// Lateness at quantile `q` in 0..=1 (ns).
    pub fn quantile_ns(&self, q: f64) -> u64 {
        self.hist.value_at_quantile(q)
    }

    /// Largest lateness recorded (ns, at histogram resolution).
    pub fn max_ns(&self) -> u64 {
        self.hist.max()
    }

    /// p50 / p99 / max in µs with the counts.
    pub fn summary(&self) -> LatenessSummary {
        let us = |ns: u64| ns as f64 * 1e-3;
        LatenessSummary {
            ticks: self.ticks,
            overruns: self.overruns,
            skipped: self.skipped,
            p50_us: us(self.quantile_ns(0.5)),
            p99_us: us(self.quantile_ns(0.99)),
            max_us: us(self.max_ns()),
        }
    }

    /// Clears the histogram (for a new reporting window); counts are kept.
    pub fn reset_histogram(&mut self) {
        self.hist.reset();
    }
}
