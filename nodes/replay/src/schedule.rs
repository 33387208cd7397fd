//! When each message goes out: recorded log-time differences divided by the rate, against an
//! absolute monotonic deadline from the first message (no drift), and the option parsing that
//! feeds it (`--rate`, `--topics`).

use std::time::Duration;

use fracsim_transport::clock::MonotonicClock;

use crate::{OptionError, ReplayError};
/// The deadline wait sleeps until this close to the deadline, then spins (µs): the host's sleep
/// overshoots by tens of µs, spinning the last stretch keeps lateness at the µs level.
pub const SPIN_MARGIN_US: u64 = 200;
/// Longest single sleep while waiting (ms), so a shutdown request is seen promptly during the
/// long pauses of a slowed-down or sparse recording.
pub const MAX_SLEEP_MS: u64 = 20;

/// How fast to play.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Rate {
    /// Recorded time runs this many times faster than wall time (1.0: as recorded).
    Factor(f64),
    /// As fast as possible: no waiting at all.
    Max,
}

impl Rate {
    /// Parses `--rate`: a finite number ≥ 0 (0 means [`Rate::Max`]) or `max`.
    pub fn parse(text: &str) -> Result<Self, OptionError> {
        let text = text.trim();
        if text.eq_ignore_ascii_case("max") {
            return Ok(Self::Max);
        }
        match text.parse::<f64>() {
            Ok(value) if value.is_finite() && value >= 0.0 => {
                Ok(if value == 0.0 { Self::Max } else { Self::Factor(value) })
            }
            _ => Err(OptionError {
                option: "rate",
                value: text.to_string(),
                reason: "must be a finite number >= 0, or `max`",
            }),
        }
    }
}

/// Absolute deadlines for one pass over the recording.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Schedule {
    /// Clock time at which the first message is due.
    pub start: Duration,
    /// Log time of the first message (ns).
    pub first_log_ns: u64,
    /// The rate.
    pub rate: Rate,
}

impl Schedule {
    /// A pass that sends the message logged at `first_log_ns` at clock time `start`.
    pub fn new(start: Duration, first_log_ns: u64, rate: Rate) -> Self {
        Self { start, first_log_ns, rate }
    }

    /// When the message logged at `log_ns` is due: `start + (log_ns − first_log_ns) / rate`
    /// (a log time before the first one is due at `start`); `None` at [`Rate::Max`].
    pub fn due(&self, log_ns: u64) -> Option<Duration> {
        match self.rate {
            Rate::Max => None,
            Rate::Factor(rate) => {
                let offset_ns = log_ns.saturating_sub(self.first_log_ns) as f64 / rate;
                Some(self.start + Duration::from_nanos(offset_ns.round() as u64))
            }
        }
    }
}

/// Waits on `clock` until `deadline`: sleeps (at most [`MAX_SLEEP_MS`] at a time) until
/// [`SPIN_MARGIN_US`] before it, then spins. Returns `false` early when `stop()` turns true.
pub fn wait_until<C: MonotonicClock>(clock: &C, deadline: Duration, mut stop: impl FnMut() -> bool) -> bool {
    let margin = Duration::from_micros(SPIN_MARGIN_US);
    let max_sleep = Duration::from_millis(MAX_SLEEP_MS);
    loop {
        let now = clock.now();
        if now >= deadline {
            return true;
        }
        if stop() {
            return false;
        }
        let left = deadline - now;
        if left > margin {
            clock.sleep((left - margin).min(max_sleep));
        } else {
            clock.spin();
        }
    }
}

/// Parses `--topics /a,/b`: comma-separated absolute topic names, each once.
pub fn parse_topics(text: &str) -> Result<Vec<String>, ReplayError> {
    let mut topics: Vec<String> = Vec::new();
    for raw in text.split(',') {
        let topic = raw.trim();
        let bad = |reason: &str| ReplayError::Topics { value: raw.to_string(), reason: reason.to_string() };
        if topic.is_empty() {
            return Err(bad("empty topic name (use /a,/b)"));
        }
        if !topic.starts_with('/') {
            return Err(bad("topic names are absolute (start with '/')"));
        }
        if topics.iter().any(|t| t == topic) {
            return Err(bad("listed twice"));
        }
        topics.push(topic.to_string());
    }
    Ok(topics)
}
