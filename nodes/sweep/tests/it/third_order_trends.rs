//! Seed 003's trends (Section 4, Figs. 1–3), from eq. 39 and from simulation: the amplitude
//! falls as the fractional order p rises and as the friction h₂ rises; δ_p does not raise the
//! amplitude but moves the curve: at p = 1/2, ω = α = 1 it is the δ_p = 0 curve shifted by
//! δ_p/√2 in η² (eq. 53; the paper says "in η", which is the same to first order).

use fracsim_dynamics::models::ThirdOrderParams;
use fracsim_sweep::analytic::{etas_at_amplitude, roots_at};
use fracsim_sweep::numeric::{third_order_amplitude, OperatorChoice};
use fracsim_sweep::settle::SettleConfig;

/// Step of the simulations (s), as in `third_order_numeric.rs`.
const STEP_S: f64 = 0.01;
/// Start of the simulations: x = 0.3 sin t, below every stable root here (0.39–0.64) and inside
/// the band where x = 0 is unstable at η = 1, so each run can only grow onto the stable branch.
const IC_AMPLITUDE: f64 = 0.3;
/// Eq. 39 is a first approximation: 2 %, as in `third_order_numeric.rs`.
const FIRST_APPROXIMATION_REL: f64 = 0.02;

/// The largest amplitude eq. 39 has at any η (the top of the resonance curve, where its two
/// frequencies meet): scanned in steps of 1e-3, then bisected to 1e-12.
fn peak_amplitude(p: &ThirdOrderParams) -> f64 {
    let has_solution = |a: f64| !etas_at_amplitude(p, a).is_empty();
    let mut a = 1e-3;
    while has_solution(a + 1e-3) {
        a += 1e-3;
    }
    let (mut lo, mut hi) = (a, a + 1e-3);
    while hi - lo > 1e-12 {
        let mid = 0.5 * (lo + hi);
        if has_solution(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

/// The simulated steady amplitude at η = 1 and the stable root of eq. 39 there.
fn simulated_and_eq39(p: ThirdOrderParams) -> (f64, f64) {
    let p = ThirdOrderParams { eta: 1.0, ..p };
    let roots = roots_at(&p, p.eta).unwrap();
    assert_eq!(roots.stable.len(), 1, "{p:?}: {roots:?}");
    let out = third_order_amplitude(p, STEP_S, IC_AMPLITUDE, OperatorChoice::Fast, &SettleConfig::default())
        .unwrap();
    assert!(out.settled, "{p:?}: {out:?}");
    (out.amplitude, roots.stable[0])
}

/// Checks that the simulated and eq. 39 amplitudes of `runs` fall strictly and that every simulated amplitude is within 2 % of eq. 39.
fn assert_falls(label: &str, settings: &[f64], runs: &[(f64, f64)]) {
    for (s, (sim, eq39)) in settings.iter().zip(runs) {
        println!(
            "{label} = {s}: simulated {sim:.5}, eq. 39 {eq39:.5} ({:+.2} %)",
            100.0 * (sim / eq39 - 1.0)
        );
        assert!((sim / eq39 - 1.0).abs() < FIRST_APPROXIMATION_REL, "{label} = {s}: {sim} vs {eq39}");
    }
    for w in runs.windows(2) {
        assert!(w[1].0 < w[0].0 && w[1].1 < w[0].1, "{label}: amplitude does not fall: {runs:?}");
    }
}

/// Fig. 2: the peak of the curve falls as p rises (δ_p = 0.01), and so does the simulated
/// amplitude at η = 1 (eq. 39: 0.635, 0.602, 0.562 for p = 0.3, 0.5, 0.7 — 6 % apart, three
/// times the first approximation's tolerance).
#[test]
fn amplitude_falls_as_the_fractional_order_rises() {
    let orders = [0.1, 0.3, 0.5, 0.7, 0.9];
    let peaks: Vec<f64> =
        orders.iter().map(|&p| peak_amplitude(&ThirdOrderParams { p, ..Default::default() })).collect();
    println!("peak amplitude for p = {orders:?}: {peaks:.4?}");
    assert!(peaks.windows(2).all(|w| w[1] < w[0]), "{peaks:?}");
    let simulated = [0.3, 0.5, 0.7];
    let runs: Vec<(f64, f64)> =
        simulated.iter().map(|&p| simulated_and_eq39(ThirdOrderParams { p, ..Default::default() })).collect();
    assert_falls("p", &simulated, &runs);
}

/// Fig. 3: the amplitude falls as the friction h₂ rises (eq. 39 at η = 1: 0.618, 0.602, 0.388 for
/// h₂ = 0.005, 0.01, 0.05).
#[test]
fn amplitude_falls_as_the_friction_rises() {
    let frictions = [0.005, 0.01, 0.05, 0.1];
    let peaks: Vec<f64> =
        frictions.iter().map(|&h2| peak_amplitude(&ThirdOrderParams { h2, ..Default::default() })).collect();
    println!("peak amplitude for h2 = {frictions:?}: {peaks:.4?}");
    assert!(peaks.windows(2).all(|w| w[1] < w[0]), "{peaks:?}");
    let simulated = [0.005, 0.01, 0.05];
    let runs: Vec<(f64, f64)> = simulated
        .iter()
        .map(|&h2| simulated_and_eq39(ThirdOrderParams { h2, ..Default::default() }))
        .collect();
    assert_falls("h2", &simulated, &runs);
}

/// Fig. 1 and eq. 53: at p = 1/2 every point of the curve moves by exactly δ_p·cos(π/4) in η²
/// and the peak stays where it is; the simulation at (δ_p = 0.01, η = 1) and at
/// (δ_p = 0, η₁ = √(1 − 0.005√2)) settles on the same amplitude.
#[test]
fn fractional_damping_shifts_the_curve_as_eq_53_says() {
    let base = ThirdOrderParams { delta_p: 0.0, ..Default::default() };
    let peak = peak_amplitude(&base);
    for delta_p in [0.005, 0.01, 0.05] {
        let moved = ThirdOrderParams { delta_p, ..base };
        let shift = delta_p * std::f64::consts::FRAC_1_SQRT_2;
        for i in 1..60 {
            let a = peak * i as f64 / 60.0;
            let (e0, e1) = (etas_at_amplitude(&base, a), etas_at_amplitude(&moved, a));
            assert_eq!(e0.len(), e1.len(), "δ_p {delta_p}, a {a}");
            for (x0, x1) in e0.iter().zip(&e1) {
                assert!((x1 * x1 - x0 * x0 - shift).abs() < 1e-12, "δ_p {delta_p}, a {a}: {x0} → {x1}");
            }
        }
        let moved_peak = peak_amplitude(&moved);
        assert!((moved_peak - peak).abs() < 1e-9, "δ_p {delta_p}: peak {peak} → {moved_peak}");
    }
    let settle = SettleConfig::default();
    let with = third_order_amplitude(
        ThirdOrderParams { eta: 1.0, ..Default::default() },
        STEP_S,
        IC_AMPLITUDE,
        OperatorChoice::Fast,
        &settle,
    )
    .unwrap();
    let eta1 = (1.0 - 0.005 * 2f64.sqrt()).sqrt();
    let without = third_order_amplitude(
        ThirdOrderParams { eta: eta1, ..base },
        STEP_S,
        IC_AMPLITUDE,
        OperatorChoice::Fast,
        &settle,
    )
    .unwrap();
    println!("δ_p 0.01 at η 1: {:.5}; δ_p 0 at η₁ {eta1:.6}: {:.5}", with.amplitude, without.amplitude);
    assert!(with.settled && without.settled);
    assert!((with.amplitude / without.amplitude - 1.0).abs() < 0.01, "{with:?} vs {without:?}");
}
