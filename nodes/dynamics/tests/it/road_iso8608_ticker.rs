//! The phasor ticker against exact evaluation of the ISO 8608 road.

use fracsim_dynamics::road::iso8608_ticker::TICKER_RESYNC_TICKS;
use fracsim_dynamics::road::{Iso8608Params, Iso8608Road, Iso8608Ticker, RoadProfile};

#[test]
fn ticker_matches_exact_evaluation() {
    let params = Iso8608Params::default();
    let road = Iso8608Road::new(params).unwrap();
    let h = 1e-4; // 10 kHz, the fastest sim rate
    let mut ticker = Iso8608Ticker::new(road.clone(), h).unwrap();
    // Rounding: each rotation adds ≲ 2ε to a unit phasor and the rotation itself carries a
    // phase error ≲ ε·|k v h| per tick, so after up to R = TICKER_RESYNC_TICKS ticks a phasor is
    // off by ≲ R·3ε; summed over amplitudes (and a_i k_i v for the rate), with a factor 4 margin.
    let v = params.speed_m_s;
    let sum_a: f64 = road.harmonics().iter().map(|x| x.amplitude_m).sum();
    let sum_ak: f64 = road
        .harmonics()
        .iter()
        .map(|x| x.amplitude_m * 2.0 * std::f64::consts::PI * x.frequency_cycles_m * v)
        .sum();
    let drift = 4.0 * TICKER_RESYNC_TICKS as f64 * 3.0 * f64::EPSILON;
    let (tol_u, tol_du) = (drift * sum_a + 1e-15, drift * sum_ak + 1e-13);
    let (mut worst_u, mut worst_du): (f64, f64) = (0.0, 0.0);
    for k in 0..30_000u64 {
        assert_eq!(ticker.tick(), k);
        let t = k as f64 * h;
        let (fast, exact) = (ticker.sample(), road.sample(t));
        worst_u = worst_u.max((fast.u1 - exact.u1).abs()).max((fast.u2 - exact.u2).abs());
        worst_du = worst_du.max((fast.du1 - exact.du1).abs()).max((fast.du2 - exact.du2).abs());
        ticker.advance();
    }
    println!("ticker vs exact over 3 s at 10 kHz: |Δu| ≤ {worst_u:.2e} m (tol {tol_u:.1e}), |Δdu| ≤ {worst_du:.2e} m/s (tol {tol_du:.1e})");
    assert!(worst_u <= tol_u && worst_du <= tol_du);
    assert_eq!(Iso8608Ticker::new(road, 0.0).unwrap_err().field, "step_s");
}
