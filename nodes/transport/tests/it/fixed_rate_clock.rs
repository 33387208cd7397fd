//! The fixed-rate clock against a mock clock: deadlines, overruns and both policies, exactly.
//!
//! The mock's sleeps advance time by exactly the requested amount and each spin by 1 µs, and all
//! deadlines here sit on a 1 µs grid, so every release time is exact (tolerance 0).

use std::time::Duration;

use fracsim_transport::clock::{FixedRateClock, MockClock, MonotonicClock, OverrunPolicy};

const PERIOD_NS: u64 = 1_000_000;
const MARGIN_NS: u64 = 100_000;

fn clock(policy: OverrunPolicy) -> (MockClock, FixedRateClock<MockClock>) {
    let mock = MockClock::new();
    mock.advance(Duration::from_nanos(5_000_000)); // a non-zero epoch: start = 5 ms
    let frc = FixedRateClock::new(
        mock.clone(),
        Duration::from_nanos(PERIOD_NS),
        Duration::from_nanos(MARGIN_NS),
        policy,
    )
    .unwrap();
    (mock, frc)
}

/// Work (ns) done in the body of tick `k`: tick 3 overruns by 2.5 periods, the rest take 0.3.
fn work_ns(k: u64) -> u64 {
    if k == 3 {
        3_500_000
    } else {
        300_000
    }
}

#[test]
fn deadlines_are_absolute_and_do_not_drift() {
    let (mock, mut frc) = clock(OverrunPolicy::CatchUp);
    let start = mock.now_ns();
    for k in 0..1000u64 {
        let tick = frc.wait();
        // Released exactly on start + k·period, whatever the (sub-period) work before it.
        assert_eq!(tick.index, k);
        assert_eq!(tick.deadline, Duration::from_nanos(start + k * PERIOD_NS));
        assert_eq!(mock.now_ns(), start + k * PERIOD_NS);
        assert_eq!(tick.lateness, Duration::ZERO);
        assert!(!tick.overrun);
        mock.advance(Duration::from_nanos(100_000 + (k % 7) * 100_000)); // 0.1..0.7 ms of work
    }
    let s = frc.stats().summary();
    assert_eq!((s.ticks, s.overruns, s.skipped), (1000, 0, 0));
    assert_eq!(s.max_us, 0.0);
}

#[test]
fn catch_up_runs_late_ticks_back_to_back() {
    let (mock, mut frc) = clock(OverrunPolicy::CatchUp);
    let start = mock.now_ns();
    // Reference: tick k is released at max(deadline_k, end of tick k−1's work).
    let mut free_at = start;
    let mut expected_overruns = 0;
    let mut expected_max_late = 0;
    for k in 0..12u64 {
        let deadline = start + k * PERIOD_NS;
        let release = free_at.max(deadline);
        let late = free_at > deadline;
        expected_overruns += u64::from(late);
        expected_max_late = expected_max_late.max(release - deadline);

        let tick = frc.wait();
        assert_eq!(tick.index, k, "catch_up never skips");
        assert_eq!(mock.now_ns(), release, "tick {k}");
        assert_eq!(tick.lateness, Duration::from_nanos(release - deadline), "tick {k}");
        assert_eq!(tick.overrun, late, "tick {k}");
        mock.advance(Duration::from_nanos(work_ns(k)));
        free_at = mock.now_ns();
    }
    // Tick 3 ends at 6.5 ms after start: ticks 4, 5, 6, 7 start late (2.5, 1.8, 1.1, 0.4 ms).
    assert_eq!(expected_overruns, 4);
    let s = frc.stats().summary();
    assert_eq!((s.ticks, s.overruns, s.skipped), (12, expected_overruns, 0));
    // The histogram keeps 3 significant digits: max within 0.1 %.
    assert!((s.max_us - expected_max_late as f64 / 1e3).abs() <= 1e-3 * s.max_us, "{s:?}");
}

#[test]
fn skip_drops_missed_ticks_and_realigns() {
    let (mock, mut frc) = clock(OverrunPolicy::Skip);
    let start = mock.now_ns();
    // Reference: if tick k's deadline has passed when we arrive at time t, every deadline ≤ t is
    // skipped and the next tick is j = ⌊(t − start)/period⌋ + 1, released on its deadline.
    let mut k = 0u64;
    let mut skipped_total = 0;
    let mut overruns = 0;
    let mut released = Vec::new();
    while released.len() < 10 {
        let arrived = mock.now_ns();
        let (index, skipped) = if arrived > start + k * PERIOD_NS {
            let j = (arrived - start) / PERIOD_NS + 1;
            (j, j - k)
        } else {
            (k, 0)
        };
        overruns += u64::from(skipped > 0);
        skipped_total += skipped;

        let tick = frc.wait();
        assert_eq!((tick.index, tick.skipped), (index, skipped));
        assert_eq!(mock.now_ns(), start + index * PERIOD_NS, "released on its deadline");
        assert_eq!(tick.lateness, Duration::ZERO);
        assert_eq!(tick.overrun, skipped > 0);
        released.push(tick.index);
        mock.advance(Duration::from_nanos(work_ns(tick.index)));
        k = index + 1;
    }
    // Tick 3 ends at 6.5 ms: ticks 4, 5, 6 are skipped and the loop resumes on tick 7's deadline.
    assert_eq!(released, [0, 1, 2, 3, 7, 8, 9, 10, 11, 12]);
    let s = frc.stats().summary();
    assert_eq!((s.ticks, s.overruns, s.skipped), (10, overruns, skipped_total));
    assert_eq!((overruns, skipped_total), (1, 3));
}

#[test]
fn hybrid_sleep_sleeps_to_the_margin_then_spins() {
    // Count what the loop asks of the clock: one sleep to deadline − margin, then 1 µs spins.
    #[derive(Clone)]
    struct Counting(MockClock, std::sync::Arc<std::sync::atomic::AtomicU64>);
    impl MonotonicClock for Counting {
        fn now(&self) -> Duration {
            self.0.now()
        }
        fn sleep(&self, d: Duration) {
            assert_eq!(d, Duration::from_nanos(PERIOD_NS - MARGIN_NS), "sleeps to deadline − margin");
            self.0.sleep(d);
        }
        fn spin(&self) {
            self.1.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
            self.0.spin();
        }
    }
    let spins = std::sync::Arc::default();
    let c = Counting(MockClock::new(), std::sync::Arc::clone(&spins));
    let mut frc = FixedRateClock::new(
        c,
        Duration::from_nanos(PERIOD_NS),
        Duration::from_nanos(MARGIN_NS),
        OverrunPolicy::Skip,
    )
    .unwrap();
    frc.wait(); // tick 0: immediate
    frc.wait(); // tick 1: sleep 0.9 ms, spin 100 × 1 µs
    assert_eq!(spins.load(std::sync::atomic::Ordering::SeqCst), MARGIN_NS / 1_000);
}

#[test]
fn bad_rates_are_rejected() {
    for rate in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let e = FixedRateClock::with_rate(MockClock::new(), rate, Duration::ZERO, OverrunPolicy::Skip);
        assert!(e.unwrap_err().to_string().contains("clock.rate_hz"));
    }
    let c =
        FixedRateClock::with_rate(MockClock::new(), 10_000.0, Duration::ZERO, OverrunPolicy::Skip).unwrap();
    assert_eq!(c.period(), Duration::from_micros(100));
}
