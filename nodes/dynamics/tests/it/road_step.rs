//! Road step: final height, ramp duration, finite rate integrating to the height, ideal step,
//! rear delay.

use std::f64::consts::PI;

use fracsim_dynamics::road::{RoadProfile, StepParams, StepRoad};

fn step(rise_s: f64) -> (StepParams, StepRoad) {
    let p = StepParams { height_m: 0.04, start_s: 0.2, rise_s, speed_m_s: 12.0, wheelbase_m: 2.35 };
    (p, StepRoad::new(p).unwrap())
}

#[test]
fn ramp_reaches_the_height_after_the_rise_time() {
    let (p, road) = step(0.02);
    let (t0, rise, h) = (p.start_s, p.rise_s, p.height_m);
    for t in [-1.0, 0.0, 0.1, t0] {
        assert_eq!(road.front(t), (0.0, 0.0), "before the step, t = {t}");
    }
    for t in [0.5, 3.0, 100.0] {
        assert_eq!(road.front(t), (h, 0.0), "after the ramp, t = {t}");
    }
    // At t₀ + T itself, (t − t₀)/T rounds to 1 − O(ε): u = H and du = 0 to rounding
    // (du ≈ peak·π·ε-sized, peak = πH/(2T) ≈ 3.1 m/s).
    let (u_end, du_end) = road.front(t0 + rise);
    assert!((u_end - h).abs() < 1e-17 && du_end.abs() < 1e-13, "({u_end}, {du_end})");
    // Strictly inside the ramp: 0 < u < H, monotone, H/2 at the midpoint.
    let mut last = 0.0;
    for k in 1..100 {
        let u = road.front(t0 + rise * k as f64 / 100.0).0;
        assert!(u > last && u < h, "k = {k}: {u}");
        last = u;
    }
    assert!((road.front(t0 + 0.5 * rise).0 - 0.5 * h).abs() < 1e-16);
}

#[test]
fn rate_is_finite_continuous_and_integrates_to_the_height() {
    let (p, road) = step(0.02);
    let (t0, rise, h) = (p.start_s, p.rise_s, p.height_m);
    let peak = PI * h / (2.0 * rise);
    assert!((road.peak_rate_m_s() - peak).abs() < 1e-15);
    // Largest rate at the midpoint, πH/(2T) = 3.14 m/s here; never above it.
    assert!((road.front(t0 + 0.5 * rise).1 - peak).abs() < 1e-12 * peak);
    for k in 0..=1000 {
        let du = road.front(t0 - 0.001 + (rise + 0.002) * k as f64 / 1000.0).1;
        assert!(du.is_finite() && (0.0..=peak * (1.0 + 1e-12)).contains(&du), "{du}");
    }
    // Continuous at both ends: |du| ≤ peak·π ε/T just inside (sin of a small angle).
    let eps = 1e-9;
    for t_end in [t0, t0 + rise] {
        for t in [t_end - eps, t_end + eps] {
            assert!(road.front(t).1.abs() <= peak * PI * eps / rise * 1.000_001, "t = {t}");
        }
    }
    // ∫ du dt over the ramp = H. Composite Simpson with M = 40 intervals on a half period of a
    // sine: error ≤ T·(T/M)⁴/180·max|du⁗| = T (T/M)⁴/180 · peak (π/T)⁴ ≈ 1.5e-8 · H.
    let m = 40;
    let dt = rise / m as f64;
    let integral = (0..=m)
        .map(|i| {
            let w = if i == 0 || i == m {
                1.0
            } else if i % 2 == 1 {
                4.0
            } else {
                2.0
            };
            w * road.front(t0 + i as f64 * dt).1
        })
        .sum::<f64>()
        * dt
        / 3.0;
    let bound = rise * dt.powi(4) / 180.0 * peak * (PI / rise).powi(4);
    assert!((integral - h).abs() <= bound, "∫du = {integral}, H = {h}, bound {bound}");
    // The u it integrates to is the one reported: u(t₀ + T) − u(t₀) = H (to rounding).
    assert!((road.front(t0 + rise).0 - road.front(t0).0 - h).abs() < 1e-17);
}

#[test]
fn ideal_step_jumps_with_zero_rate() {
    let (p, road) = step(0.0);
    assert_eq!(road.peak_rate_m_s(), 0.0);
    assert_eq!(road.front(p.start_s - 1e-12), (0.0, 0.0));
    assert_eq!(road.front(p.start_s), (p.height_m, 0.0));
    assert_eq!(road.front(p.start_s + 1.0), (p.height_m, 0.0));
}

#[test]
fn rear_wheel_steps_wheelbase_over_v_later() {
    let (p, road) = step(0.02);
    let tau = p.wheelbase_m / p.speed_m_s;
    assert_eq!(road.rear_delay_s(), tau);
    let s = road.sample(p.start_s + p.rise_s + tau + 1e-9);
    assert_eq!((s.u1, s.u2), (p.height_m, p.height_m));
    // (t₀ + τ) − τ rounds to t₀ ± ε, so probe just before it.
    let s = road.sample(p.start_s + tau - 1e-9);
    assert_eq!((s.u2, s.du2), (0.0, 0.0));
    let s = road.sample(p.start_s + 0.5 * p.rise_s + tau);
    assert!((s.u2 - 0.5 * p.height_m).abs() < 1e-15, "{s:?}");
    assert_eq!(road.sample(0.5 * tau).u2, 0.0);
}
