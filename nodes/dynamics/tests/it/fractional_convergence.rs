//! Measured convergence orders of the full-memory operators, on the grid and off it (θ = ½, the
//! RK4 mid-stage of seed 000), and of the bounded-memory fast L1 on the grid.

use crate::common::{d_sin, d_square, feed, orders, sci, sine, square};
use fracsim_dynamics::fractional::soe::SoeConfig;
use fracsim_dynamics::fractional::{build_operator, OperatorKind, OperatorParams, Sample};

const ALPHAS: [f64; 3] = [0.3, 0.5, 0.7];
/// h, h/2, h/4 with h = 1/100 s: fine enough that the leading error term dominates (the next
/// term is a full order smaller, so the measured order is within a few hundredths of the
/// asymptotic one), coarse enough to stay far above rounding.
const STEPS_PER_S: [usize; 3] = [100, 200, 400];
/// h/4, h/8, h/16 for the off-grid orders: GL's off-grid value carries the extrapolation error
/// θ(1−θ)f''·h^(2−α)/2 beside its O(h) term, whose constant (α/2)·D^(1+α)f is small for sin t
/// near t = 1 (≈ 0.01–0.07), so the O(h) term only dominates at these finer steps.
const STEPS_PER_S_OFF_GRID: [usize; 3] = [400, 800, 1600];
/// Allowed deviation of a measured order from the theoretical one.
const ORDER_TOL: f64 = 0.1;

/// The theoretical order of `kind` for smooth f with f(0) = 0.
fn theoretical_order(kind: OperatorKind, alpha: f64) -> f64 {
    match kind {
        OperatorKind::GrunwaldLetnikov => 1.0,
        _ => 2.0 - alpha,
    }
}

/// Errors of D^α f at t = 1 + θh (t_n = 1 s) at each step h = 1/steps_per_s, the candidate
/// being the exact f(t_n + θh).
fn errors(
    kind: OperatorKind,
    alpha: f64,
    theta: f64,
    steps_per_s: &[usize],
    f: fn(f64) -> Sample,
    exact: fn(f64, f64) -> f64,
) -> Vec<f64> {
    steps_per_s
        .iter()
        .map(|&steps| {
            let h = 1.0 / steps as f64;
            let mut op =
                build_operator(kind, OperatorParams::new("test", alpha, h).unwrap(), &SoeConfig::default())
                    .unwrap();
            feed(op.as_mut(), f, steps);
            let t = 1.0 + theta * h;
            (op.evaluate(theta, f(t)) - exact(alpha, t)).abs()
        })
        .collect()
}

/// Checks every measured order against the theory and prints them.
fn check_orders(kind: OperatorKind, alpha: f64, label: &str, errs: &[f64]) {
    let want = theoretical_order(kind, alpha);
    let measured = orders(errs);
    println!("{kind:?} α={alpha} {label}: errors {}, orders {measured:.3?} (theory {want:.2})", sci(errs));
    for order in measured {
        assert!((order - want).abs() <= ORDER_TOL, "{kind:?} α={alpha} {label}: order {order} vs {want}");
    }
}

/// On t² (f(0) = 0) at grid points: GL ≈ 1, L1, the fast L1 and the corrected trapezoid ≈ 2 − α
/// (for t² the L1 error is C h^(2−α) + O(h²), so the asymptotic order is exactly 2 − α; the fast
/// L1 adds its kernel error ε = 1e-8 relative, orders of magnitude below the L1 errors printed).
#[test]
fn grid_orders_on_t_squared() {
    for kind in
        [OperatorKind::GrunwaldLetnikov, OperatorKind::L1, OperatorKind::Fast, OperatorKind::Trapezoid]
    {
        for alpha in ALPHAS {
            check_orders(
                kind,
                alpha,
                "t² on grid",
                &errors(kind, alpha, 0.0, &STEPS_PER_S, square, d_square),
            );
        }
    }
}

/// The same orders on sin t (f(0) = 0), a function whose f̈ is not constant.
#[test]
fn grid_orders_on_sine() {
    for kind in
        [OperatorKind::GrunwaldLetnikov, OperatorKind::L1, OperatorKind::Fast, OperatorKind::Trapezoid]
    {
        for alpha in ALPHAS {
            check_orders(kind, alpha, "sin on grid", &errors(kind, alpha, 0.0, &STEPS_PER_S, sine, d_sin));
        }
    }
}

/// At t_n + h/2 every operator converges to the exact derivative there at its own order: L1 and
/// the trapezoid integrate over the partial last interval, GL interpolates between t_n and
/// t_{n+1} (its interpolation/extrapolation errors are O(h^(2−α)), below its O(h)).
#[test]
fn half_step_orders() {
    for kind in [OperatorKind::GrunwaldLetnikov, OperatorKind::L1, OperatorKind::Trapezoid] {
        for alpha in ALPHAS {
            check_orders(
                kind,
                alpha,
                "t² at θ=½",
                &errors(kind, alpha, 0.5, &STEPS_PER_S_OFF_GRID, square, d_square),
            );
            check_orders(
                kind,
                alpha,
                "sin at θ=½",
                &errors(kind, alpha, 0.5, &STEPS_PER_S_OFF_GRID, sine, d_sin),
            );
        }
    }
}

/// Off-grid values are small errors, not just convergent ones: at h = 1/400 the error at
/// t_n + h/2 is below C h^p with the grid constant C (≤ 0.65 for L1/trapezoid at p = 2 − α,
/// ≤ 1 for GL at p = 1, see fractional_exact.rs), at any θ in [0, 1].
#[test]
fn off_grid_errors_are_within_the_grid_error_bound() {
    let steps = 400;
    let h = 1.0 / steps as f64;
    for kind in [OperatorKind::GrunwaldLetnikov, OperatorKind::L1, OperatorKind::Trapezoid] {
        for alpha in ALPHAS {
            let (constant, p) = match kind {
                OperatorKind::GrunwaldLetnikov => (1.0, 1.0),
                _ => (0.65, 2.0 - alpha),
            };
            let bound = constant * h.powf(p);
            let mut op =
                build_operator(kind, OperatorParams::new("test", alpha, h).unwrap(), &SoeConfig::default())
                    .unwrap();
            feed(op.as_mut(), sine, steps);
            for theta in [0.0, 0.25, 0.5, 0.75, 1.0] {
                let t = 1.0 + theta * h;
                let err = (op.evaluate(theta, sine(t)) - d_sin(alpha, t)).abs();
                assert!(err <= bound, "{kind:?} α={alpha} θ={theta}: {err:e} > {bound:e}");
            }
        }
    }
}
