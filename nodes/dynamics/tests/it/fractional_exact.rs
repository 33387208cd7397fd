//! The full-memory operators against exact fractional derivatives (DESIGN §5), and seed 000's
//! eq. 7 as printed against the corrected one.

use crate::common::{d_sin, d_square, feed, sine, square};
use fracsim_dynamics::fractional::soe::SoeConfig;
use fracsim_dynamics::fractional::{build_operator, Definition, OperatorKind, OperatorParams, Sample};
use fracsim_dynamics::special::gamma;

const ALPHAS: [f64; 3] = [0.3, 0.5, 0.7];
const TIMES_S: [f64; 2] = [1.0, 2.0];

/// D^α f(t) from `kind` on step h = 1/steps_per_s (t on the grid; θ = 0 at the last sample).
fn grid_derivative(kind: OperatorKind, alpha: f64, steps_per_s: usize, f: fn(f64) -> Sample, t: f64) -> f64 {
    let h = 1.0 / steps_per_s as f64;
    let mut op =
        build_operator(kind, OperatorParams::new("test", alpha, h).unwrap(), &SoeConfig::default()).unwrap();
    feed(op.as_mut(), f, (t * steps_per_s as f64).round() as usize);
    op.evaluate(0.0, f(t))
}

/// A test function: name, f with its derivatives, and the exact D^α f(α, t).
type Case = (&'static str, fn(f64) -> Sample, fn(f64, f64) -> f64);

/// The functions with f(0) = 0 (Caputo = Riemann–Liouville) and their exact derivatives.
fn cases() -> [Case; 2] {
    [("t^2", square, d_square), ("sin t", sine, d_sin)]
}

/// L1 and the corrected trapezoid are of order 2 − α with leading error C h^(2−α); for t² the
/// constant is 2|ζ(α−1)|/Γ(2−α) (generalised Euler–Maclaurin), ≈ 0.65 at α = 0.7, the worst
/// case here. h = 1/40000 s then gives 0.65·(2.5e-5)^1.3 ≈ 7e-7 < 1e-6 (sin t has a smaller
/// constant), with no extrapolation.
#[test]
fn l1_and_trapezoid_match_exact_caputo_results_to_1e6() {
    const STEPS_PER_S: usize = 40_000;
    for kind in [OperatorKind::L1, OperatorKind::Trapezoid] {
        for alpha in ALPHAS {
            for (name, f, exact) in cases() {
                for t in TIMES_S {
                    let got = grid_derivative(kind, alpha, STEPS_PER_S, f, t);
                    let want = exact(alpha, t);
                    let err = (got - want).abs();
                    println!(
                        "{kind:?} α={alpha} D^α {name} at t={t}: {got:.9} vs {want:.9}, error {err:.2e}"
                    );
                    assert!(err <= 1e-6, "{kind:?} α={alpha} {name} t={t}: error {err:e}");
                }
            }
        }
    }
}

/// Grünwald–Letnikov is first order: its error expansion is −(α/2) D^(α+1)f · h + c₂h² + … for
/// these smooth f with f(0) = 0, so one Richardson step 2·D(h/2) − D(h) is second order (this test
/// uses it, on purpose). |(α/2) D^(α+1)f| < 1 here, so the raw error is below h (≈ 3e-4); with
/// Richardson the c₂h² term is ≈ 1e-8, well inside 1e-6.
#[test]
fn grunwald_letnikov_with_one_richardson_step_matches_exact_results_to_1e6() {
    const STEPS_PER_S: usize = 1_600;
    for alpha in ALPHAS {
        for (name, f, exact) in cases() {
            for t in TIMES_S {
                let coarse = grid_derivative(OperatorKind::GrunwaldLetnikov, alpha, STEPS_PER_S, f, t);
                let fine = grid_derivative(OperatorKind::GrunwaldLetnikov, alpha, 2 * STEPS_PER_S, f, t);
                let want = exact(alpha, t);
                let raw_err = (fine - want).abs();
                let err = (2.0 * fine - coarse - want).abs();
                println!("GL α={alpha} D^α {name} at t={t}: raw error {raw_err:.2e}, Richardson {err:.2e}");
                // First order without extrapolation: error below h (leading constant < 1).
                let h = 0.5 / STEPS_PER_S as f64;
                assert!(raw_err <= h, "{name} α={alpha} t={t}: {raw_err:e}");
                assert!(err <= 1e-6, "{name} α={alpha} t={t}: Richardson error {err:e}");
            }
        }
    }
}

/// Seed 000's eq. 7 as printed (ḟ in the sum) misses D^α f by O(1) — the sum is a different
/// quantity — and does not improve as h shrinks; the corrected one (f̈) is within its
/// O(h^(2−α)) error (0.65·(1/1600)^1.3 ≈ 4.5e-5 at worst; bound 1e-4).
#[test]
fn printed_seed000_formula_disagrees_with_exact_derivatives_corrected_agrees() {
    for alpha in ALPHAS {
        for (name, f, exact) in cases() {
            for t in TIMES_S {
                let want = exact(alpha, t);
                let corrected = (grid_derivative(OperatorKind::Trapezoid, alpha, 1_600, f, t) - want).abs();
                let printed =
                    (grid_derivative(OperatorKind::TrapezoidPrinted, alpha, 1_600, f, t) - want).abs();
                let printed_fine =
                    (grid_derivative(OperatorKind::TrapezoidPrinted, alpha, 3_200, f, t) - want).abs();
                println!("α={alpha} {name} t={t}: corrected {corrected:.2e}, printed {printed:.3} (h/2: {printed_fine:.3})");
                assert!(corrected <= 1e-4, "corrected error {corrected:e}");
                // Measured 0.5–2.6; anything above 0.1 is a plain disagreement.
                assert!(printed > 0.1, "printed formula unexpectedly close: {printed:e}");
                // No convergence: halving h changes the error by under 1 %.
                assert!((printed_fine / printed - 1.0).abs() < 0.01, "{printed} vs {printed_fine}");
            }
        }
    }
}

/// With f(0) ≠ 0 the definitions differ: for f = 1 + t, Riemann–Liouville gives
/// t^(−α)/Γ(1−α) + t^(1−α)/Γ(2−α) and Caputo only the second term. The trapezoid is exact on it
/// (f̈ = 0), L1 is exact on linear f, and GL converges at first order (error ≤ h here).
#[test]
fn operators_compute_the_definition_they_state() {
    let (alpha, steps_per_s, t): (f64, usize, f64) = (0.4, 1_000, 1.5);
    let h = 1.0 / steps_per_s as f64;
    let caputo = t.powf(1.0 - alpha) / gamma(2.0 - alpha);
    let rl = t.powf(-alpha) / gamma(1.0 - alpha) + caputo;
    let affine = |t: f64| Sample { value: 1.0 + t, rate: 1.0, accel: 0.0 };
    for (kind, definition, want, tol) in [
        (OperatorKind::Trapezoid, Definition::RiemannLiouville, rl, 1e-12),
        (OperatorKind::GrunwaldLetnikov, Definition::RiemannLiouville, rl, h),
        (OperatorKind::L1, Definition::Caputo, caputo, 1e-12),
    ] {
        let mut op =
            build_operator(kind, OperatorParams::new("test", alpha, h).unwrap(), &SoeConfig::default())
                .unwrap();
        assert_eq!(op.definition(), definition, "{kind:?}");
        let n = (t * steps_per_s as f64).round() as usize;
        for i in 0..=n {
            op.push(affine(i as f64 * h));
        }
        let got = op.evaluate(0.0, affine(t));
        println!("{kind:?}: D^α(1 + t) at {t} = {got:.9}, want {want:.9}");
        assert!((got - want).abs() <= tol, "{kind:?}: {got} vs {want}");
    }
}
