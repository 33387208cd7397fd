//! How long the recorder rests between two passes over its subscribers.
//!
//! A pass costs the same whether it finds one sample per topic or a hundred. At pace max the
//! recorder that passed again at once found a sample or two each time and never left the CPU,
//! which the 2-CPU machine's busy sim, road and controller threads needed. After a pass it now
//! rests for as long as its subscriber queues take to fill to a quarter at the rate the pass
//! just saw (at most [`IDLE_SLEEP_US`], its rest when a pass found nothing), so it drains many
//! samples per pass without ever letting a queue fill: a back-pressured publisher in lockstep
//! never waits for it, and a real-time one never overwrites.
//!
//! Measured (release, 60 s at 1 kHz, pace max, two interleaved rounds against the recorder
//! that rested only after empty passes): quarter-car-active in-process 142 000 and 127 000
//! ticks/s against 123 000 and 124 000; over iceoryx2 61 000 and 53 000 against 52 000 and
//! 50 000; half-car in-process and bagley-torvik over iceoryx2 unchanged within the noise.

use std::time::Duration;

use crate::IDLE_SLEEP_US;

/// Shortest rest worth taking (µs): a sleep on this VM wakes ≈60–100 µs late, so a shorter one
/// would only hand the CPU away and come back late.
pub const MIN_REST_US: u64 = 50;

/// The fraction of a subscriber queue a rest may let fill: one quarter, leaving room for the
/// rest's own lateness (a sleep that ends twice as late fills half).
pub const REST_QUEUE_FRACTION: f64 = 0.25;

/// The rest after a pass that drained at most `most` samples from one subscriber, `since` the
/// previous pass began, with subscriber queues `queue_depth` samples deep: [`IDLE_SLEEP_US`]
/// after an empty pass, else the time for a quarter of the queue to fill at `most / since`,
/// capped at [`IDLE_SLEEP_US`]; `None` (pass again at once) when that is under
/// [`MIN_REST_US`].
pub fn rest_after_pass(most: usize, since: Duration, queue_depth: usize) -> Option<Duration> {
    let idle = Duration::from_micros(IDLE_SLEEP_US);
    if most == 0 {
        return Some(idle);
    }
    let rate_per_s = most as f64 / since.as_secs_f64().max(1e-9);
    let fill_s = REST_QUEUE_FRACTION * queue_depth as f64 / rate_per_s;
    let rest = Duration::from_secs_f64(fill_s.min(idle.as_secs_f64()));
    (rest >= Duration::from_micros(MIN_REST_US)).then_some(rest)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rest_lets_a_quarter_of_the_queue_fill_at_the_rate_seen() {
        let us = Duration::from_micros;
        // Nothing found: the idle rest.
        assert_eq!(rest_after_pass(0, us(10), 64), Some(us(IDLE_SLEEP_US)));
        // 1 kHz (1 sample in 1 ms): a quarter of 64 takes 16 ms, capped at the idle rest.
        assert_eq!(rest_after_pass(1, us(1000), 64), Some(us(IDLE_SLEEP_US)));
        // 200 000 samples/s (4 in 20 µs) into the in-process queue of 1024: 256 take 1.28 ms,
        // capped; into iceoryx2's 64: 16 take 80 µs.
        assert_eq!(rest_after_pass(4, us(20), 1024), Some(us(IDLE_SLEEP_US)));
        let rest = rest_after_pass(4, us(20), 64).unwrap();
        assert!((rest.as_secs_f64() - 80e-6).abs() < 1e-9, "{rest:?}");
        // 1 000 000 samples/s into 64: 16 µs, too short to sleep.
        assert_eq!(rest_after_pass(10, us(10), 64), None);
    }
}
