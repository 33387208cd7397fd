//! Lateness of our fixed-rate clock vs a bare absolute-deadline loop, in the same run.
//!
//! Lateness = release time − deadline, for deadlines `start + k·period`. Both loops use the same
//! hybrid wait (sleep to `deadline − margin`, then spin); a third row shows a sleep-only loop.
//! Segments of each variant alternate so host load (2 shared cores) hits them alike.
//!
//! `cargo bench -p fracsim-transport --bench clock_lateness` (≈25 s). Prints a markdown table.
#![forbid(unsafe_code)]

use std::time::{Duration, Instant};

use fracsim_transport::clock::{FixedRateClock, OverrunPolicy, SystemClock, DEFAULT_SPIN_MARGIN_US};
use hdrhistogram::Histogram;

/// Segments per variant and rate.
const SEGMENTS: u32 = 10;
/// Seconds of ticking per segment at 1 kHz and at 10 kHz.
const SEGMENT_S: [(f64, f64); 2] = [(1_000.0, 0.5), (10_000.0, 0.25)];

type BoxErr = Box<dyn std::error::Error>;

fn hist() -> Result<Histogram<u64>, BoxErr> {
    Ok(Histogram::new_with_bounds(1, 10_000_000_000, 3)?)
}

/// The bare loop: absolute deadlines, hybrid or sleep-only wait, lateness into `h`.
fn bare(period: Duration, margin: Option<Duration>, ticks: u64, h: &mut Histogram<u64>, overruns: &mut u64) {
    let start = Instant::now();
    for k in 0..ticks {
        let deadline = start + period * k as u32;
        if Instant::now() > deadline {
            *overruns += 1;
        }
        let released = loop {
            let now = Instant::now();
            if now >= deadline {
                break now;
            }
            let left = deadline - now;
            match margin {
                Some(m) if left <= m => std::hint::spin_loop(),
                Some(m) => std::thread::sleep(left - m),
                None => std::thread::sleep(left),
            }
        };
        h.saturating_record((released - deadline).as_nanos() as u64);
    }
}

fn ours(
    period: Duration,
    margin: Duration,
    ticks: u64,
    h: &mut Histogram<u64>,
    overruns: &mut u64,
) -> Result<(), BoxErr> {
    let mut clock = FixedRateClock::new(SystemClock::new(), period, margin, OverrunPolicy::CatchUp)?;
    for _ in 0..ticks {
        let tick = clock.wait();
        h.saturating_record(tick.lateness.as_nanos() as u64);
    }
    *overruns += clock.stats().overruns();
    Ok(())
}

fn main() -> Result<(), BoxErr> {
    let margin = Duration::from_micros(DEFAULT_SPIN_MARGIN_US);
    println!("\nLateness (release − deadline) of a fixed-rate loop, spin margin {DEFAULT_SPIN_MARGIN_US} µs, {SEGMENTS} alternating segments per variant\n");
    println!("| rate | loop | ticks | p50 (µs) | p99 (µs) | max (µs) | overruns | p99 / bare |");
    println!("|---:|---|---:|---:|---:|---:|---:|---:|");
    for (rate, seg_s) in SEGMENT_S {
        let period = Duration::from_nanos((1e9 / rate) as u64);
        let ticks = (rate * seg_s) as u64;
        let (mut h_ours, mut h_bare, mut h_sleep) = (hist()?, hist()?, hist()?);
        let (mut o_ours, mut o_bare, mut o_sleep) = (0, 0, 0);
        for seg in 0..SEGMENTS {
            if seg % 2 == 0 {
                ours(period, margin, ticks, &mut h_ours, &mut o_ours)?;
                bare(period, Some(margin), ticks, &mut h_bare, &mut o_bare);
            } else {
                bare(period, Some(margin), ticks, &mut h_bare, &mut o_bare);
                ours(period, margin, ticks, &mut h_ours, &mut o_ours)?;
            }
            if rate <= 1_000.0 {
                bare(period, None, ticks, &mut h_sleep, &mut o_sleep);
            }
        }
        let us = |h: &Histogram<u64>, q: f64| h.value_at_quantile(q) as f64 * 1e-3;
        let bare_p99 = us(&h_bare, 0.99);
        let mut rows = vec![
            ("our `FixedRateClock` (hybrid)", &h_ours, o_ours),
            ("bare absolute-deadline loop (hybrid)", &h_bare, o_bare),
        ];
        if rate <= 1_000.0 {
            rows.push(("bare loop, sleep only", &h_sleep, o_sleep));
        }
        for (name, h, o) in rows {
            println!(
                "| {:.0} Hz | {name} | {} | {:.2} | {:.1} | {:.0} | {o} | {:.2} |",
                rate,
                h.len(),
                us(h, 0.5),
                us(h, 0.99),
                h.max() as f64 * 1e-3,
                us(h, 0.99) / bare_p99
            );
        }
    }
    println!("\nTarget: our clock's p99 lateness within 1.5× of the bare loop.");
    Ok(())
}
