//! Solving equations with the full-memory operators.
//!
//! - Relaxation D^α y = −y, y(0) = 1 (Caputo) → y = E_α(−t^α), by an implicit step: every
//!   operator's evaluation at θ = 1 is affine in the candidate, D = a + b·y_{n+1}, so a and b come
//!   from two evaluations and the step is solved exactly. L1 and the bounded-memory fast L1 are
//!   Caputo and take y directly; over 10⁵ steps the fast one matches full-memory L1 to 1e-6. GL is
//!   Riemann–Liouville, so it is applied to z = y − 1 (z(0) = 0, where RL = Caputo):
//!   D^α z = −1 − z. (RL D^α y = −y with y(0) = 1 is a different problem, solved by
//!   t^(α−1)E_{α,α}(−t^α).) Seed 000's trapezoid needs ḟ(0) and f̈(t_j), which are infinite/unknown
//!   for y ~ 1 − t^α/Γ(1+α), so it cannot solve this equation; it is tested on the next one.
//! - The way seed 000 uses its operator: a second-order equation ÿ + D^α y + y = F(t) stepped by RK4
//!   with D^α evaluated at t_n, t_n + h/2 (twice) and t_n + h, F chosen so that y = sin t
//!   (F = D^α sin t, since ÿ + y = 0).

use crate::common::{d_sin, exp_erfc, mittag_leffler, orders, sci};
use fracsim_dynamics::fractional::soe::SoeConfig;
use fracsim_dynamics::fractional::{
    build_operator, FractionalOperator, OperatorKind, OperatorParams, Sample,
};
use fracsim_dynamics::special::gamma;

const ALPHAS: [f64; 3] = [0.3, 0.5, 0.7];
const T_END_S: f64 = 5.0;

/// The exact relaxation y(t) = E_α(−t^α).
fn relaxation(alpha: f64, t: f64) -> f64 {
    mittag_leffler(alpha, 1.0, -t.powf(alpha))
}

/// The reference itself: for α = ½, E_{1/2}(−√t) = e^t erfc(√t), computed by a different
/// (all-positive) series. Both lose ≈ log₁₀(e⁵) ≈ 2 digits to cancellation at t = 5, so 1e-11
/// is a safe bound on their difference.
#[test]
fn mittag_leffler_series_matches_erfc_closed_form() {
    for i in 0..=50 {
        let t = 0.1 * i as f64;
        let series = relaxation(0.5, t);
        let closed = exp_erfc(t.sqrt());
        assert!((series - closed).abs() < 1e-11, "t={t}: {series} vs {closed}");
    }
}

/// Max errors of the implicit relaxation solve over [0, T_END_S] and over [1 s, T_END_S].
fn relaxation_errors(kind: OperatorKind, alpha: f64, steps_per_s: usize) -> (f64, f64) {
    let h = 1.0 / steps_per_s as f64;
    let mut op =
        build_operator(kind, OperatorParams::new("test", alpha, h).unwrap(), &SoeConfig::default()).unwrap();
    // The operator acts on w = y − shift with w(0) = 1 − shift.
    let shift = match op.definition() {
        fracsim_dynamics::fractional::Definition::Caputo => 0.0,
        fracsim_dynamics::fractional::Definition::RiemannLiouville => 1.0,
    };
    op.push(Sample::value(1.0 - shift));
    let (mut max_all, mut max_late) = (0.0_f64, 0.0_f64);
    for i in 1..=(T_END_S * steps_per_s as f64).round() as usize {
        let a = op.evaluate(1.0, Sample::value(0.0));
        let b = op.evaluate(1.0, Sample::value(1.0)) - a;
        // D^α w = −(w + shift)  ⇔  a + b w = −w − shift.
        let w = -(a + shift) / (1.0 + b);
        op.push(Sample::value(w));
        let t = i as f64 * h;
        let err = (w + shift - relaxation(alpha, t)).abs();
        max_all = max_all.max(err);
        if t >= 1.0 {
            max_late = max_late.max(err);
        }
    }
    (max_all, max_late)
}

/// y = E_α(−t^α) ~ 1 − t^α/Γ(1+α) is not smooth at 0, so on a uniform grid the uniform error is
/// O(h^α) and sits at the first step, where it is ≈ c₁h^α: the first step gives
/// y₁ = 1/(1 + Γ(2−α)h^α) for L1 and 1 − h^α/(1 + h^α) for GL, so c₁ = |Γ(2−α) − 1/Γ(1+α)| and
/// |1 − 1/Γ(1+α)| respectively (bound 1.2·c₁h^α: the higher-order terms only reduced it, by up
/// to 25 %). Away from 0 (t ≥ 1 s) the error is first order for all three; its measured constant
/// is 0.04–0.12, bounded here by 0.2·h. The fast L1 (Caputo, the real-time default) is held to
/// L1's bounds: it differs from L1 by the kernel tolerance ε = 1e-8, far below these errors.
#[test]
fn relaxation_matches_mittag_leffler() {
    const STEPS_PER_S: [usize; 3] = [200, 400, 800];
    for kind in [OperatorKind::L1, OperatorKind::Fast, OperatorKind::GrunwaldLetnikov] {
        for alpha in ALPHAS {
            // The fast L1's first steps are L1's exactly (the local part is L1's weights; the
            // kernel's ε = 1e-8 only enters the far history), so it has L1's c₁.
            let c1 = match kind {
                OperatorKind::L1 | OperatorKind::Fast => {
                    (gamma(2.0 - alpha) - 1.0 / gamma(1.0 + alpha)).abs()
                }
                _ => (1.0 - 1.0 / gamma(1.0 + alpha)).abs(),
            };
            let (all, late): (Vec<f64>, Vec<f64>) =
                STEPS_PER_S.iter().map(|&s| relaxation_errors(kind, alpha, s)).unzip();
            println!(
                "{kind:?} α={alpha}: max error on [0,5] {} orders {:.3?}; on [1,5] {} orders {:.3?}",
                sci(&all),
                orders(&all),
                sci(&late),
                orders(&late)
            );
            for (&steps, (&e_all, &e_late)) in STEPS_PER_S.iter().zip(all.iter().zip(&late)) {
                let h = 1.0 / steps as f64;
                assert!(e_all <= 1.2 * c1 * h.powf(alpha), "{kind:?} α={alpha} h={h}: {e_all:e}");
                assert!(e_late <= 0.2 * h, "{kind:?} α={alpha} h={h}: late {e_late:e}");
            }
            for order in orders(&all) {
                assert!((order - alpha).abs() <= 0.1, "{kind:?} α={alpha}: uniform order {order}");
            }
            for order in orders(&late) {
                assert!((order - 1.0).abs() <= 0.1, "{kind:?} α={alpha}: order on [1,5] {order}");
            }
        }
    }
}

/// Steps of the fast-vs-full relaxation comparison (100 s at h = 1 ms).
const LONG_STEPS: usize = 100_000;
/// Step of the fast-vs-full relaxation comparison (s).
const LONG_STEP_S: f64 = 1e-3;

/// y_n of D^α y = −y, y(0) = 1, n = 0..=LONG_STEPS, solved implicitly as in
/// `relaxation_errors` with one O(n) evaluation per step: D(θ = 1, y) = a + b·y where
/// a = D(1, 0) is the history and b the candidate's weight, which for both L1 operators is
/// L1's constant h^(−α)/Γ(2−α) (taken from the first step and checked again at the end).
fn long_relaxation(kind: OperatorKind, alpha: f64) -> Vec<f64> {
    let params = OperatorParams::new("test", alpha, LONG_STEP_S).unwrap();
    let mut op = build_operator(kind, params, &SoeConfig::default()).unwrap();
    assert_eq!(op.definition(), fracsim_dynamics::fractional::Definition::Caputo);
    let candidate_weight = |op: &dyn FractionalOperator| {
        op.evaluate(1.0, Sample::value(1.0)) - op.evaluate(1.0, Sample::value(0.0))
    };
    op.push(Sample::value(1.0));
    let b = candidate_weight(op.as_ref());
    let mut y = Vec::with_capacity(LONG_STEPS + 1);
    y.push(1.0);
    for _ in 0..LONG_STEPS {
        let a = op.evaluate(1.0, Sample::value(0.0));
        let next = -a / (1.0 + b);
        op.push(Sample::value(next));
        y.push(next);
    }
    let b_end = candidate_weight(op.as_ref());
    assert!((b_end - b).abs() <= 1e-12 * b, "{kind:?}: candidate weight {b} became {b_end}");
    y
}

/// The bounded-memory fast L1 against the full-memory L1 it accelerates on D^α y = −y over 10⁵
/// steps (100 s), at α = 0.3 and 0.8. y = E_α(−t^α) is positive and decreasing, so every history
/// increment has the same sign and the kernel's relative error ε = 1e-8 moves the history by at
/// most ε·|history|; with |history| ≈ |D^α y| = y, each step's value moves by ~ε relative, and
/// those errors are damped (1/(1 + b) < 1), not amplified. The bound is DESIGN §5's 1e-6 on the
/// largest pointwise relative difference |y_fast − y_full|/y_full (y has decayed to ≈ 0.13 at
/// α = 0.3 and ≈ 0.007 at α = 0.8 by t = 100 s, so this is stricter than relative to max |y| = 1).
#[test]
fn fast_matches_full_l1_on_relaxation_over_1e5_steps() {
    const ALPHAS_LONG: [f64; 2] = [0.3, 0.8];
    // Full memory costs 10¹⁰/2 multiply-adds per α: run the four solves side by side.
    let runs: Vec<(Vec<f64>, Vec<f64>)> = std::thread::scope(|s| {
        let handles: Vec<_> = ALPHAS_LONG
            .iter()
            .map(|&alpha| {
                (
                    s.spawn(move || long_relaxation(OperatorKind::Fast, alpha)),
                    s.spawn(move || long_relaxation(OperatorKind::L1, alpha)),
                )
            })
            .collect();
        handles.into_iter().map(|(fast, full)| (fast.join().unwrap(), full.join().unwrap())).collect()
    });
    for (alpha, (fast, full)) in ALPHAS_LONG.into_iter().zip(runs) {
        let worst = fast.iter().zip(&full).map(|(a, b)| (a - b).abs() / b.abs()).fold(0.0_f64, f64::max);
        let worst_abs = fast.iter().zip(&full).map(|(a, b)| (a - b).abs()).fold(0.0_f64, f64::max);
        let last = full[LONG_STEPS];
        // The run went far into the power-law tail, not just the first decay: y(100 s) against
        // the two-term asymptote E_α(−x) ≈ x⁻¹/Γ(1−α) − x⁻²/Γ(1−2α), x = t^α. The remainder
        // starts with x⁻³/Γ(1−3α), 1.0 % of y at α = 0.3 and 0.1 % at α = 0.8 (measured gaps:
        // 1.3 % and 0.11 %, the remainder — L1's own error there is smaller still): 2 %.
        let x = (LONG_STEPS as f64 * LONG_STEP_S).powf(alpha);
        let tail = 1.0 / (x * gamma(1.0 - alpha)) - 1.0 / (x * x * gamma(1.0 - 2.0 * alpha));
        println!(
            "relaxation α = {alpha}, h = 1e-3, 1e5 steps: y(100 s) = {last:.6e} (asymptote {tail:.6e}, \
             {:+.2} %), max |Δy| = {worst_abs:.3e}, max relative difference {worst:.3e}",
            100.0 * (last / tail - 1.0)
        );
        assert!(full.iter().chain(&fast).all(|v| v.is_finite() && *v > 0.0), "α = {alpha}");
        assert!((last / tail - 1.0).abs() < 0.02, "α = {alpha}: y(100 s) = {last} vs asymptote {tail}");
        assert!(worst <= 1e-6, "α = {alpha}: {worst:e}");
    }
}

/// Max |y − sin t| over [0, T_END_S] for ÿ + D^α y + y = D^α sin t, y(0) = 0, ẏ(0) = 1, stepped by
/// RK4 with the operator evaluated at the stage candidates (θ = 0, ½, ½, 1), as in seed 000.
fn oscillator_error(kind: OperatorKind, alpha: f64, steps_per_s: usize) -> f64 {
    let h = 1.0 / steps_per_s as f64;
    let mut op =
        build_operator(kind, OperatorParams::new("test", alpha, h).unwrap(), &SoeConfig::default()).unwrap();
    // ÿ at (t_n + θh, y, ẏ) with D^α y from the operator.
    let accel = |op: &dyn FractionalOperator, t: f64, theta: f64, y: f64, v: f64| {
        d_sin(alpha, t + theta * h) - op.evaluate(theta, Sample { value: y, rate: v, accel: 0.0 }) - y
    };
    let (mut y, mut v) = (0.0, 1.0);
    op.push(Sample { value: y, rate: v, accel: 0.0 });
    let mut max_err = 0.0_f64;
    for i in 0..(T_END_S * steps_per_s as f64).round() as usize {
        let t = i as f64 * h;
        let (k1y, k1v) = (v, accel(op.as_ref(), t, 0.0, y, v));
        let (y2, v2) = (y + 0.5 * h * k1y, v + 0.5 * h * k1v);
        let (k2y, k2v) = (v2, accel(op.as_ref(), t, 0.5, y2, v2));
        let (y3, v3) = (y + 0.5 * h * k2y, v + 0.5 * h * k2v);
        let (k3y, k3v) = (v3, accel(op.as_ref(), t, 0.5, y3, v3));
        let (y4, v4) = (y + h * k3y, v + h * k3v);
        let (k4y, k4v) = (v4, accel(op.as_ref(), t, 1.0, y4, v4));
        y += h / 6.0 * (k1y + 2.0 * k2y + 2.0 * k3y + k4y);
        v += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
        // The trapezoid reads f̈ of every committed sample: take it from the equation.
        let a = accel(op.as_ref(), t, 1.0, y, v);
        op.push(Sample { value: y, rate: v, accel: a });
        max_err = max_err.max((y - (t + h).sin()).abs());
    }
    max_err
}

/// RK4's own error is O(h⁴), so the operator's error dominates and the solution converges at the
/// operator's order (2 − α for L1, the fast L1 and the corrected trapezoid, 1 for GL, ±0.1).
/// Absolute bound:
/// the operator error C·h^p (C ≤ 0.65 for p = 2 − α, ≤ 1 for GL, see fractional_exact.rs) acts
/// as a forcing error, and the oscillator's response to it over t ≤ 5 is at most
/// ∫₀⁵ |sin(t − s)| ds ≤ 5 times it (undamped bound; the fractional damping only reduces it).
#[test]
fn seed000_rk4_use_converges_at_the_operator_order() {
    const STEPS_PER_S: [usize; 3] = [100, 200, 400];
    for kind in
        [OperatorKind::Trapezoid, OperatorKind::L1, OperatorKind::Fast, OperatorKind::GrunwaldLetnikov]
    {
        for alpha in ALPHAS {
            let (constant, p) = match kind {
                OperatorKind::GrunwaldLetnikov => (1.0, 1.0),
                _ => (0.65, 2.0 - alpha),
            };
            let errs: Vec<f64> = STEPS_PER_S.iter().map(|&s| oscillator_error(kind, alpha, s)).collect();
            println!("{kind:?} α={alpha}: max |y − sin t| {} orders {:.3?}", sci(&errs), orders(&errs));
            for (&steps, &err) in STEPS_PER_S.iter().zip(&errs) {
                let h = 1.0 / steps as f64;
                assert!(err <= 5.0 * constant * h.powf(p), "{kind:?} α={alpha} h={h}: {err:e}");
            }
            for order in orders(&errs) {
                assert!((order - p).abs() <= 0.1, "{kind:?} α={alpha}: order {order} vs {p}");
            }
        }
    }
}
