//! Seed 003 numerically: the steady-state amplitude of the third-order oscillator (Section 4
//! parameters, h = 0.01, fast L1 operator, integrated until the amplitude settles) against the
//! stable root of the paper's first-approximation amplitude–frequency equation (eq. 39).

use fracsim_dynamics::analysis::amplitude_frequency::trivial_instability_band;
use fracsim_dynamics::models::ThirdOrderParams;
use fracsim_sweep::analytic::roots_at;
use fracsim_sweep::numeric::{third_order_amplitude, OperatorChoice};
use fracsim_sweep::settle::SettleConfig;
use fracsim_sweep::sweep::GROWTH_FACTOR;

/// Step of the paper-comparison runs (s).
const STEP_S: f64 = 0.01;
/// Initial amplitude of the comparison runs: x = 0.5 sin t, between the trivial solution and
/// the stable root (0.52–0.60 at these η), inside the band where a = 0 is unstable, so the
/// response can only go to the stable branch.
const IC_AMPLITUDE: f64 = 0.5;

/// Runs η and returns (numeric amplitude, stable root of eq. 39).
fn numeric_and_analytic(eta: f64) -> (f64, f64) {
    let params = ThirdOrderParams { eta, ..ThirdOrderParams::default() };
    let roots = roots_at(&params, eta).unwrap();
    assert_eq!(roots.stable.len(), 1, "one stable root expected at η = {eta}: {roots:?}");
    let out =
        third_order_amplitude(params, STEP_S, IC_AMPLITUDE, OperatorChoice::Fast, &SettleConfig::default())
            .unwrap();
    assert!(out.settled, "η = {eta} did not settle: {out:?}");
    println!(
        "η = {eta}: numeric {:.5} (settled at t = {:.0} s), eq. 39 {:.5}",
        out.amplitude, out.time_s, roots.stable[0]
    );
    (out.amplitude, roots.stable[0])
}

/// Eq. 39 is the asymptotic method's first approximation (ε = 1 here, corrections O(ε) in the
/// harmonics u₁); the issue asks for agreement within 2 %. The numerical side is far tighter:
/// RK4 at h = 0.01 and the L1 operator's O(h^(2−p)) error are < 1e-4 of the amplitude and
/// the settling test leaves < 1e-3 drift.
const TOLERANCE_REL: f64 = 0.02;

fn check(eta: f64) {
    let (numeric, analytic) = numeric_and_analytic(eta);
    let rel = (numeric - analytic).abs() / analytic;
    assert!(rel < TOLERANCE_REL, "η = {eta}: numeric {numeric} vs eq. 39 {analytic} ({:.2} %)", 100.0 * rel);
}

#[test]
fn steady_amplitude_at_eta_0_997_matches_eq39() {
    check(0.997);
}

#[test]
fn steady_amplitude_at_eta_1_000_matches_eq39() {
    check(1.000);
}

#[test]
fn steady_amplitude_at_eta_1_006_matches_eq39() {
    check(1.006);
}

/// The band where the trivial solution is unstable, seen numerically: from x = 0.01 sin t the
/// response grows onto the stable branch at η = 1 (inside eq. 39's band (0.9947, 1.0123)) and
/// does not grow at η = 0.98 and 1.02 (outside it; there x = 0 is only marginally stable to
/// first order, so the small oscillation lingers near its initial size instead of decaying —
/// it stays below the GROWTH_FACTOR × a₀ threshold the sweep uses).
#[test]
fn small_ic_grows_only_inside_the_band() {
    let params = ThirdOrderParams::default();
    let (lo, hi) = trivial_instability_band(&params).unwrap().unwrap();
    assert!(lo < 1.0 && hi > 1.0 && lo > 0.98 && hi < 1.02, "band ({lo}, {hi})");
    let small = 0.01;
    let run = |eta: f64| {
        let p = ThirdOrderParams { eta, ..params };
        third_order_amplitude(p, STEP_S, small, OperatorChoice::Fast, &SettleConfig::default()).unwrap()
    };
    let inside = run(1.0);
    let root = roots_at(&params, 1.0).unwrap().stable[0];
    assert!(inside.settled && (inside.amplitude - root).abs() < TOLERANCE_REL * root, "{inside:?} vs {root}");
    for eta in [0.98, 1.02] {
        let outside = run(eta);
        assert!(outside.amplitude < GROWTH_FACTOR * small, "η = {eta}: {outside:?}");
    }
}

/// The numerical amplitude is step-size converged: halving h to 0.005 moves it by < 1e-4
/// relative (RK4 is O(h⁴), the L1 operator O(h^(2−p)) = O(h^1.5) with a δ_p = 0.01 weight, and
/// the settling drift is common to both runs at this level), so the 2 % budget above is the
/// first approximation's, not the integrator's.
#[test]
fn amplitude_is_converged_in_the_step() {
    let params = ThirdOrderParams::default();
    let cfg = SettleConfig::default();
    let coarse = third_order_amplitude(params, STEP_S, IC_AMPLITUDE, OperatorChoice::Fast, &cfg).unwrap();
    let fine = third_order_amplitude(params, STEP_S / 2.0, IC_AMPLITUDE, OperatorChoice::Fast, &cfg).unwrap();
    println!("h = {STEP_S}: {coarse:?}\nh = {}: {fine:?}", STEP_S / 2.0);
    let rel = (coarse.amplitude - fine.amplitude).abs() / fine.amplitude;
    assert!(rel < 1e-4, "{rel:e}");
}
