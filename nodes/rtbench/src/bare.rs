//! The control: a bare absolute-deadline loop doing nothing but wait, with the same hybrid wait
//! as the sim's clock (sleep to `deadline − margin`, then spin) and the same lateness histogram,
//! written out here rather than through `FixedRateClock` so it shares none of our loop's code.

use std::time::{Duration, Instant};

use fracsim_transport::clock::LatenessStats;
use fracsim_transport::realtime_knobs;
use serde::Serialize;

/// Lateness of a fixed-rate loop (µs) and its overruns.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LoopStats {
    /// Ticks run.
    pub ticks: u64,
    /// Ticks whose deadline had passed when the loop came to wait for them.
    pub overruns: u64,
    /// Median start lateness (µs).
    pub lateness_p50_us: f64,
    /// 99th percentile (µs).
    pub lateness_p99_us: f64,
    /// Largest (µs).
    pub lateness_max_us: f64,
}

/// Runs the bare loop at `rate_hz` for `duration`, spinning the last `margin` before each
/// deadline, on a thread of its own with the timer slack of the sim's tick thread
/// ([`realtime_knobs::tight_timer_slack`]) and, when `priority` > 0, on SCHED_FIFO at it (as
/// `sim.priority` puts the tick thread).
pub fn run(rate_hz: f64, duration: Duration, margin: Duration, priority: u8) -> anyhow::Result<LoopStats> {
    std::thread::spawn(move || {
        realtime_knobs::tight_timer_slack().map_err(anyhow::Error::msg)?;
        if priority > 0 {
            realtime_knobs::fifo_knob("--control-priority", priority).map_err(anyhow::Error::msg)?;
        }
        run_here(rate_hz, duration, margin)
    })
    .join()
    .map_err(|_| anyhow::anyhow!("the bare loop's thread panicked"))?
}

fn run_here(rate_hz: f64, duration: Duration, margin: Duration) -> anyhow::Result<LoopStats> {
    let ticks = (duration.as_secs_f64() * rate_hz).round() as u64;
    let period = Duration::from_secs_f64(1.0 / rate_hz);
    let mut stats = LatenessStats::new()?;
    let mut deadline = Instant::now();
    for _ in 0..ticks {
        deadline += period;
        let overrun = Instant::now() > deadline;
        let released = loop {
            let now = Instant::now();
            if now >= deadline {
                break now;
            }
            let left = deadline - now;
            if left > margin {
                std::thread::sleep(left - margin);
            } else {
                std::hint::spin_loop();
            }
        };
        stats.record(u64::try_from((released - deadline).as_nanos()).unwrap_or(u64::MAX), overrun);
    }
    let s = stats.summary();
    Ok(LoopStats {
        ticks: s.ticks,
        overruns: s.overruns,
        lateness_p50_us: s.p50_us,
        lateness_p99_us: s.p99_us,
        lateness_max_us: s.max_us,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_short_loop_runs_every_tick() {
        let s = run(1000.0, Duration::from_millis(50), Duration::from_micros(200), 0).unwrap();
        assert_eq!(s.ticks, 50);
        assert!(s.lateness_p50_us <= s.lateness_p99_us && s.lateness_p99_us <= s.lateness_max_us, "{s:?}");
    }
}
