//! Seed 003: roots and stability of the amplitude–frequency equation (eq. 39, eqs. 49–50), the
//! trivial solution's instability band, and a simulation that locks onto the stable branch.

use std::f64::consts::PI;

use fracsim_dynamics::analysis::amplitude_frequency::{
    residual, stationary_amplitudes, trivial_instability_band, trivial_stability, AMPLITUDE_SCAN_MAX,
    AMPLITUDE_SCAN_POINTS,
};
use fracsim_dynamics::analysis::steady_state_amplitude;
use fracsim_dynamics::models::{ThirdOrder, ThirdOrderParams};

/// Eq. 40 as printed (the expanded quartic), an independent transcription of eq. 39: it equals
/// 144π²·W(a).
fn eq40(p: &ThirdOrderParams, eta: f64, a: f64) -> f64 {
    let (w, al, d, k, h, h2, c) = (p.omega, p.alpha, p.delta_p, p.k, p.h, p.h2, p.c);
    let s = w * w * (1.0 - eta * eta) / p.epsilon;
    let (cp, sp) = ((p.p * PI / 2.0).cos(), (p.p * PI / 2.0).sin());
    let pi2 = PI * PI;
    81.0 * pi2 * (k * k + w.powi(6) * h * h) * a.powi(4)
        + 576.0 * w.powi(5) * h * PI * h2 * a.powi(3)
        + (216.0 * pi2 * al * s * k
            + 216.0 * pi2 * d * k * w.powf(p.p) * cp
            + 216.0 * pi2 * w.powi(4) * s * h
            + 216.0 * pi2 * w.powf(p.p + 3.0) * h * d * sp
            + 1024.0 * w.powi(4) * h2 * h2)
            * a
            * a
        + 768.0 * PI * h2 * w.powi(3) * (s + w.powf(p.p - 1.0) * d * sp) * a
        + 144.0 * pi2 * s * s * (al * al + w * w)
        + 144.0 * pi2 * w.powf(2.0 * p.p) * d * d
        + 288.0 * pi2 * s * d * w.powf(p.p) * (al * cp + w * sp)
        - 36.0 * c * c * pi2
}

/// What the paper's amplitude–frequency figures show for Section 4's parameters (Fig. 7 has the
/// same shape with h₂ = 0.005): a single resonance branch over η ≈ 0.994…1.012, stable (solid)
/// from its peak a ≈ 0.60 near η = 1 down to a → 0 at the right edge of the trivial-instability
/// band, and bending left past the left edge into a fold where it meets an unstable (dashed)
/// lower branch that ends on a = 0 at the band's left edge. So: η = 1.000 and 1.006 each have
/// exactly one root, stable; η = 0.994 (just left of the band) has two, lower one unstable.
#[test]
fn eq39_roots_and_their_stability() {
    let p = ThirdOrderParams::default();
    for (eta, count) in [(1.000, 1), (1.006, 1), (0.994, 2)] {
        let roots = stationary_amplitudes(&p, eta, AMPLITUDE_SCAN_MAX, AMPLITUDE_SCAN_POINTS).unwrap();
        for r in &roots {
            println!(
                "eta = {eta}: a = {:.10}, W = {:.1e}, eq49 = {:.3e}, eq50 = {:.3e}, stable = {}",
                r.a, r.residual, r.trace_eq49, r.slope_eq50, r.stable
            );
        }
        assert_eq!(roots.len(), count, "eta = {eta}: {roots:?}");
        for r in &roots {
            // Bisection to machine precision: |W| ~ 1e-18; 1e-9 is the brief's bound. Eq. 40
            // (printed expansion, = 144π²W) vanishes too, to its rounding (terms ~1e-2 → 1e-14).
            assert!(r.residual.abs() < 1e-9 && residual(&p, eta, r.a).abs() < 1e-9);
            assert!(eq40(&p, eta, r.a).abs() < 1e-12, "eq40 = {}", eq40(&p, eta, r.a));
            // Eq. 49 holds on the whole branch here: 3(k − αω²h)a³ < 0, the δ_p term vanishes
            // (cos π/4 = sin π/4 with α = ω) and the h₂ term is negative.
            assert!(r.trace_eq49 < 0.0);
        }
        assert!(roots.windows(2).all(|w| w[0].a < w[1].a));
        let stable: Vec<bool> = roots.iter().map(|r| r.stable).collect();
        match count {
            1 => assert_eq!(stable, [true], "eta = {eta}"),
            _ => assert_eq!(stable, [false, true], "eta = {eta}: lower branch unstable, upper stable"),
        }
    }
    // The peak of the stable branch is near η = 1 and the amplitude falls towards the right
    // band edge: a(1.000) > a(1.006) > 0.
    let a = |eta| stationary_amplitudes(&p, eta, 10.0, 20_000).unwrap().last().map(|r| r.a).unwrap();
    assert!(a(1.0) > a(1.006) && a(1.006) > 0.3);
}

/// The trivial solution is unstable exactly inside the band where W(0) < 0; well outside it the
/// first-approximation growth rate is 0 (f₀ = 0 at α = ω, p = ½): not unstable.
#[test]
fn trivial_solution_band() {
    let p = ThirdOrderParams::default();
    let (lo, hi) = trivial_instability_band(&p).unwrap().unwrap();
    println!("trivial solution unstable for {lo:.6} < eta < {hi:.6}");
    // Band edges are the roots of W(0; η) (to rounding of the quadratic, 1e-15).
    assert!(residual(&p, lo, 0.0).abs() < 1e-15 && residual(&p, hi, 0.0).abs() < 1e-15);
    // η² = 1 − εσ ± …: the band straddles η = 1, shifted by the δ_p terms (eq. 53).
    assert!(lo < 1.0 && hi > 1.0 && hi - lo > 0.01 && hi - lo < 0.03);
    for eta in [1.000, 1.006, 0.5 * (lo + hi)] {
        let t = trivial_stability(&p, eta).unwrap();
        // Inside: κ√(q² − g₀²) with κ = ½, q = c√2/4 ≈ 0.0177, |g₀| < q: about 5e-3..9e-3 1/s.
        assert!(t.unstable && t.growth_rate_per_s > 1e-3, "eta = {eta}: {t:?}");
    }
    for eta in [0.95, 0.98, 1.03, 1.1] {
        let t = trivial_stability(&p, eta).unwrap();
        assert!(!t.unstable && t.growth_rate_per_s.abs() < 1e-15, "eta = {eta}: {t:?}");
    }
}

#[test]
fn validate_rejects_bad_values_naming_the_field() {
    let base = ThirdOrderParams::default();
    assert!(base.validate().is_ok());
    let cases = [
        ("omega", ThirdOrderParams { omega: 0.0, ..base }),
        ("alpha", ThirdOrderParams { alpha: f64::NAN, ..base }),
        ("epsilon", ThirdOrderParams { epsilon: -1.0, ..base }),
        ("delta_p", ThirdOrderParams { delta_p: f64::INFINITY, ..base }),
        ("p", ThirdOrderParams { p: 1.0, ..base }),
        ("p", ThirdOrderParams { p: 0.0, ..base }),
        ("k", ThirdOrderParams { k: f64::NAN, ..base }),
        ("h", ThirdOrderParams { h: f64::NEG_INFINITY, ..base }),
        ("h2", ThirdOrderParams { h2: -0.01, ..base }),
        ("c", ThirdOrderParams { c: f64::NAN, ..base }),
        ("eta", ThirdOrderParams { eta: 0.0, ..base }),
    ];
    for (field, p) in cases {
        let err = p.validate().unwrap_err();
        assert_eq!((err.owner, err.field), ("third_order", field));
        assert_eq!(ThirdOrder::with_l1(p, 0.01, [0.1, 0.0, 0.0]).unwrap_err().field, field);
    }
    assert_eq!(ThirdOrder::with_l1(base, 0.01, [f64::NAN, 0.0, 0.0]).unwrap_err().field, "x0");
    assert_eq!(stationary_amplitudes(&base, 1.0, -1.0, 100).unwrap_err().field, "a_max");
}

/// Direct simulation (seed 003's Fig. 7 compares it with the analysis): at η = 1, started
/// from x = 0.45 cos t (between 0 and the stable root), the oscillator grows onto the stable
/// branch and locks to Ω/2.
#[test]
fn simulation_settles_on_the_stable_branch() {
    const STEP_S: f64 = 0.025;
    const DURATION_S: f64 = 600.0;
    let p = ThirdOrderParams::default();
    let a0 = stationary_amplitudes(&p, p.eta, 10.0, 20_000).unwrap()[0].a;
    let mut osc = ThirdOrder::with_l1(p, STEP_S, [0.45, 0.0, -0.45]).unwrap();
    let n = (DURATION_S / STEP_S).round() as usize;
    let mut x = Vec::with_capacity(n);
    for _ in 0..n {
        osc.step();
        x.push(osc.state()[0]);
    }
    let period = p.response_period_s();
    let window = (60.0 / period).floor() * period;
    let amp = steady_state_amplitude(&x, STEP_S, window).unwrap();
    let earlier = steady_state_amplitude(&x[..n - (window / STEP_S) as usize], STEP_S, window).unwrap();
    // Zero crossings (linearly interpolated) over the window give the response frequency.
    let start = n - (window / STEP_S) as usize;
    let crossings: Vec<f64> = (start..n - 1)
        .filter(|&i| (x[i] < 0.0) != (x[i + 1] < 0.0))
        .map(|i| (i as f64 + x[i] / (x[i] - x[i + 1]) + 1.0) * STEP_S)
        .collect();
    let (first, last) = (crossings[0], crossings[crossings.len() - 1]);
    let freq = PI * (crossings.len() - 1) as f64 / (last - first);
    let half_omega = p.big_omega_rad_s() / 2.0;
    println!(
        "a0 (eq. 39) = {a0:.4}, simulated amplitude {amp:.4} (previous window {earlier:.4}), \
         response {freq:.5} rad/s vs Omega/2 = {half_omega:.5}"
    );
    // First approximation: the neglected terms are O(ε·(c, δ_p, k a², h a²)) ≈ 5 % of the
    // first-order ones, and the growth from 0.45 runs at ~1e-2 1/s (600 s ≈ 6 time constants,
    // the last two windows still differ by ~4e-4): 2 % covers both (measured 5e-4).
    assert!((amp / a0 - 1.0).abs() < 0.02, "simulated {amp} vs eq. 39 {a0}");
    assert!(earlier > 0.45 && (amp - earlier).abs() < 0.01 * a0, "still moving: {earlier} -> {amp}");
    // Locked to Ω/2: interpolated crossings over ~9 periods resolve the frequency to ~1e-4.
    assert!((freq / half_omega - 1.0).abs() < 1e-3, "response {freq} vs {half_omega}");
}
