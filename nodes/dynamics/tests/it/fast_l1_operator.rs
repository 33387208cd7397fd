//! The fast (sum-of-exponentials) L1 operator against the full-memory L1 it accelerates, on the
//! exact problems of DESIGN §5 (D^α t², D^α sin t, the forced linear fractional oscillator; the
//! relaxation D^α y = −y is in fractional_relaxation.rs), over 10⁵ steps; bounded memory;
//! parameter validation.

use fracsim_dynamics::analysis::frequency_response::fractional_factor;
use fracsim_dynamics::analysis::steady_state_amplitude;
use fracsim_dynamics::fractional::soe::{SoeConfig, SoeKernel};
use fracsim_dynamics::fractional::{
    Definition, FastL1, FractionalOperator, L1Caputo, OperatorParams, Sample,
};
use fracsim_dynamics::special::gamma;

/// The default relative kernel error the operators below are built with.
const EPSILON: f64 = fracsim_dynamics::fractional::soe::DEFAULT_EPSILON;
const STEPS: usize = 100_000;
const CHECK_EVERY: usize = 997;
/// θ values an RK4 stage uses (0, ½, 1) and one general offset.
const THETAS: [f64; 4] = [0.0, 0.37, 0.5, 1.0];

/// Feeds f on t_i = i·h to both operators for `STEPS` steps; at the first 6, every
/// `CHECK_EVERY`-th and the last compares them at each θ. Returns the largest |fast − full|
/// divided by the running magnitude of the Caputo derivative (max over checks so far of the full
/// L1's |D^α f|; the Riemann–Liouville term is exact in both and singular at 0, so not in it).
fn max_relative_difference(alpha: f64, h: f64, f: impl Fn(f64) -> f64, definition: Definition) -> f64 {
    let params = OperatorParams::new("test", alpha, h).unwrap();
    let mut fast = FastL1::new(params, definition, SoeConfig::default()).unwrap();
    let mut full = L1Caputo::new(params);
    let rl = 1.0 / gamma(1.0 - alpha);
    let (mut magnitude, mut worst) = (0.0_f64, 0.0_f64);
    for i in 0..=STEPS {
        let s = Sample::value(f(i as f64 * h));
        fast.push(s);
        full.push(s);
        // The first steps (no history yet / one mode update) and every CHECK_EVERY-th.
        if i > 5 && i % CHECK_EVERY != 0 && i != STEPS {
            continue;
        }
        for theta in THETAS {
            let t = (i as f64 + theta) * h;
            let at = Sample::value(f(t));
            let caputo = full.evaluate(theta, at);
            let mut reference = caputo;
            // Riemann–Liouville: + f(0)t^(−α)/Γ(1−α), left out at t = 0 where it is singular.
            if definition == Definition::RiemannLiouville && t > 0.0 {
                reference += f(0.0) * rl * t.powf(-alpha);
            }
            magnitude = magnitude.max(caputo.abs());
            let difference = (fast.evaluate(theta, at) - reference).abs();
            assert!(difference.is_finite(), "step {i} theta {theta}: {difference}");
            if magnitude > 0.0 {
                worst = worst.max(difference / magnitude);
            } else {
                assert_eq!(difference, 0.0, "step {i} theta {theta}");
            }
        }
    }
    worst
}

/// f = t², D^α t² = 2t^(2−α)/Γ(3−α) (monotone, so the running magnitude is the value itself).
/// The kernel's relative error is ε = 1e-8 and every history weight is positive, so the fast
/// history differs from the exact-kernel one by ≤ ε·|history| ≤ ε·|D^α f|: assert 1e-6 with
/// 100× margin for round-off, and 20·ε to show it is the kernel error and nothing else.
#[test]
fn fast_matches_full_l1_on_t_squared_over_1e5_steps() {
    let worst = max_relative_difference(0.5, 1e-3, |t| t * t, Definition::Caputo);
    println!("t², α = 0.5, h = 1e-3, 1e5 steps: max relative difference {worst:.3e}");
    // 20·ε = 2e-7, inside the 1e-6.
    assert!(worst <= 20.0 * EPSILON, "{worst:e}");
    // And L1 itself is right: D^α t² at t = 100 against the closed form, L1 error O(h^(2−α)).
    let (alpha, h) = (0.5, 1e-3);
    let params = OperatorParams::new("test", alpha, h).unwrap();
    let mut fast = FastL1::caputo(params, SoeConfig::default()).unwrap();
    for i in 0..=STEPS {
        fast.push(Sample::value((i as f64 * h).powi(2)));
    }
    let t = STEPS as f64 * h;
    let exact = 2.0 * t.powf(2.0 - alpha) / gamma(3.0 - alpha);
    let rel = (fast.evaluate(0.0, Sample::value(t * t)) - exact).abs() / exact;
    assert!(rel < 1e-6, "fast L1 vs closed form at t = 100: {rel:e}");
}

/// f = sin t (D^α sin t = t^(1−α) E_{2,2−α}(−t²), of size ~1, crossing zero), α = 0.3 and 0.8:
/// the difference is relative to the running magnitude since the value itself passes 0. The
/// history of an oscillating f cancels, so |history| can exceed |D^α f| by a factor ~1/α…
/// allow 100·ε (still ≪ 1e-6).
#[test]
fn fast_matches_full_l1_on_sine_over_1e5_steps() {
    for alpha in [0.3, 0.8] {
        let worst = max_relative_difference(alpha, 1e-3, f64::sin, Definition::Caputo);
        println!("sin t, α = {alpha}, h = 1e-3, 1e5 steps: max relative difference {worst:.3e}");
        // 100·ε = 1e-6, the bound.
        assert!(worst <= 100.0 * EPSILON, "alpha {alpha}: {worst:e}");
    }
}

/// The Riemann–Liouville flavour is Caputo + f(0)t^(−α)/Γ(1−α) (seed 000's definition); with
/// f(0) = 1 (cos t) it must still match the full L1 plus that term to the kernel error.
#[test]
fn riemann_liouville_flavour_adds_the_initial_value_term() {
    let worst = max_relative_difference(0.5, 1e-3, f64::cos, Definition::RiemannLiouville);
    println!("RL, cos t, α = 0.5: max relative difference {worst:.3e}");
    assert!(worst <= 1e-6, "{worst:e}");
    let params = OperatorParams::new("test", 0.5, 0.1).unwrap();
    let mut op = FastL1::riemann_liouville(params, SoeConfig::default()).unwrap();
    op.push(Sample::value(1.0));
    // Only f(0) = 1 committed, θ = 0 → t = 0: the singular term is left out.
    assert_eq!(op.evaluate(0.0, Sample::value(1.0)), 0.0);
    // A constant: Caputo part 0, RL = t^(−α)/Γ(1−α) exactly.
    op.push(Sample::value(1.0));
    let want = 0.1_f64.powf(-0.5) / gamma(0.5);
    assert!((op.evaluate(0.0, Sample::value(1.0)) - want).abs() < 1e-14 * want);
    assert_eq!(op.definition(), Definition::RiemannLiouville);
}

/// The linear fractional oscillator m ÿ + c D^α y + k y = F sin ωt of DESIGN §5 (from rest):
/// m = 1 kg, k = 1 N/m, c = 0.5 N·s^α/m, α = ½, F = 1 N, ω = 0.8 rad/s (below the ≈ 1 rad/s
/// resonance, where the fractional damper is 36 % of k·y).
const OSC_MASS_KG: f64 = 1.0;
const OSC_STIFFNESS_N_M: f64 = 1.0;
const OSC_DAMPING: f64 = 0.5;
const OSC_ALPHA: f64 = 0.5;
const OSC_FORCE_N: f64 = 1.0;
const OSC_OMEGA_RAD_S: f64 = 0.8;
/// h = 10 ms: 10⁵ steps cover 1000 s, so the transient's algebraic tail (~t^(−1−α)) is ~1e-5.
const OSC_STEP_S: f64 = 1e-2;

/// (y, ẏ) at t_n, n = 0..=STEPS, by Newmark's average-acceleration rule (trapezoidal, second
/// order, no numerical damping) with D^α y at the new grid point, solved exactly for y_{n+1}:
/// the operator is affine in its candidate, D = a + b·y_{n+1}, with a = D(1, 0) (one O(n)
/// evaluation per step) and b L1's constant h^(−α)/Γ(2−α) (taken at the first step, checked at
/// the end).
fn forced_oscillator(op: &mut dyn FractionalOperator) -> Vec<(f64, f64)> {
    let (m, k, c, h) = (OSC_MASS_KG, OSC_STIFFNESS_N_M, OSC_DAMPING, OSC_STEP_S);
    let candidate_weight = |op: &dyn FractionalOperator| {
        op.evaluate(1.0, Sample::value(1.0)) - op.evaluate(1.0, Sample::value(0.0))
    };
    let (mut y, mut v, mut acc) = (0.0, 0.0, 0.0);
    op.push(Sample::value(y));
    let b = candidate_weight(op);
    let mut path = Vec::with_capacity(STEPS + 1);
    path.push((y, v));
    for n in 0..STEPS {
        let force = OSC_FORCE_N * (OSC_OMEGA_RAD_S * (n + 1) as f64 * h).sin();
        let a = op.evaluate(1.0, Sample::value(0.0));
        let predicted = y + h * v + 0.25 * h * h * acc;
        let gain = 0.25 * h * h / m;
        let y_next = (predicted + gain * (force - c * a)) / (1.0 + gain * (k + c * b));
        let acc_next = (force - k * y_next - c * (a + b * y_next)) / m;
        v += 0.5 * h * (acc + acc_next);
        (y, acc) = (y_next, acc_next);
        op.push(Sample::value(y));
        path.push((y, v));
    }
    let b_end = candidate_weight(op);
    assert!((b_end - b).abs() <= 1e-12 * b, "candidate weight {b} became {b_end}");
    path
}

/// Fast vs full-memory L1 on the forced oscillator over 10⁵ steps: both states (y, ẏ) within
/// 1e-6 (DESIGN §5 / the issue) of the full run relative to their largest magnitude. The kernel
/// error ε = 1e-8 on a history that oscillates (cancelling, so up to ~1/α times |D^α y|) enters
/// as a force ≤ c·100ε·|y|, and the response to a force is bounded by 1/|k − mω² + c(iω)^α| ≈ 1.3
/// times it: a few 1e-7 at most. And both solve the problem: the steady-state amplitude (half
/// peak-to-peak over the last whole periods within 100 s) matches F/|k − mω² + c(iω)^α| to
/// 5e-4: L1's operator error ≤ 0.65·h^(2−α)·|y| (fractional_exact.rs) times c and the
/// amplification 1.3 is ≤ 4e-4; Newmark's phase error (ωh)²/12 = 5e-6, sampling the peaks
/// (ωh)²/8 = 8e-6 and the transient's tail ~1e-5 add little (measured: −8e-5).
#[test]
fn fast_matches_full_l1_on_the_forced_linear_oscillator_over_1e5_steps() {
    let params = OperatorParams::new("test", OSC_ALPHA, OSC_STEP_S).unwrap();
    let (fast, full) = std::thread::scope(|s| {
        let fast = s.spawn(|| forced_oscillator(&mut FastL1::caputo(params, SoeConfig::default()).unwrap()));
        let full = s.spawn(|| forced_oscillator(&mut L1Caputo::new(params)));
        (fast.join().unwrap(), full.join().unwrap())
    });
    // Largest |fast − full| of state component `k` (0: y, 1: ẏ) over its largest |full|.
    let relative_difference = |k: usize| {
        let pick = |s: &(f64, f64)| if k == 0 { s.0 } else { s.1 };
        let magnitude = full.iter().map(|s| pick(s).abs()).fold(0.0, f64::max);
        let difference = fast.iter().zip(&full).map(|(a, b)| (pick(a) - pick(b)).abs()).fold(0.0, f64::max);
        difference / magnitude
    };
    let (rel_y, rel_v) = (relative_difference(0), relative_difference(1));

    let denominator = OSC_STIFFNESS_N_M - OSC_MASS_KG * OSC_OMEGA_RAD_S.powi(2)
        + OSC_DAMPING * fractional_factor(OSC_OMEGA_RAD_S, OSC_ALPHA);
    let exact = OSC_FORCE_N / denominator.norm();
    let period = 2.0 * std::f64::consts::PI / OSC_OMEGA_RAD_S;
    let window = (100.0 / period).floor() * period;
    let amplitude = |path: &[(f64, f64)]| {
        let y: Vec<f64> = path.iter().map(|s| s.0).collect();
        steady_state_amplitude(&y, OSC_STEP_S, window).unwrap()
    };
    let (a_fast, a_full) = (amplitude(&fast), amplitude(&full));
    println!(
        "forced oscillator, α = 0.5, h = 1e-2, 1e5 steps: max relative difference y {rel_y:.3e}, ẏ {rel_v:.3e}; \
         amplitude fast {a_fast:.7} full {a_full:.7} exact {exact:.7} (rel {:+.2e})",
        a_full / exact - 1.0
    );
    assert!(rel_y <= 1e-6 && rel_v <= 1e-6, "y {rel_y:e}, ẏ {rel_v:e}");
    assert!((a_full / exact - 1.0).abs() < 5e-4, "full L1 amplitude {a_full} vs exact {exact}");
    assert!((a_fast / exact - 1.0).abs() < 5e-4, "fast L1 amplitude {a_fast} vs exact {exact}");
}

/// Memory is fixed at construction: the same bytes after 10³ and 10⁵ pushes, and after reset.
#[test]
fn memory_does_not_grow_with_history() {
    let params = OperatorParams::new("test", 0.5, 1e-3).unwrap();
    let mut op = FastL1::caputo(params, SoeConfig::default()).unwrap();
    let mut at_1e3 = 0;
    for i in 0..100_000 {
        op.push(Sample::value((i as f64 * 1e-3).sin()));
        if i + 1 == 1_000 {
            at_1e3 = op.memory_bytes();
        }
    }
    assert_eq!(op.len(), 100_000);
    assert_eq!(op.memory_bytes(), at_1e3);
    op.reset();
    assert_eq!((op.len(), op.memory_bytes()), (0, at_1e3));
    // ~6 vectors of N_exp f64 plus the struct: a few kB, against 24 bytes per step for full L1.
    assert!(at_1e3 < 64 * op.n_exp() + 512, "{at_1e3} bytes for N_exp = {}", op.n_exp());
}

/// ε, T_max and h out of range are rejected with an error naming the field.
#[test]
fn invalid_settings_name_the_field() {
    let params = OperatorParams::new("test", 0.5, 1e-3).unwrap();
    for (epsilon, t_max_s, field) in [
        (0.0, 10.0, "epsilon"),
        (0.1, 10.0, "epsilon"),
        (f64::NAN, 10.0, "epsilon"),
        (-1e-8, 10.0, "epsilon"),
        (1e-8, 1e-3, "t_max_s"),
        (1e-8, f64::INFINITY, "t_max_s"),
        (1e-8, -5.0, "t_max_s"),
    ] {
        let err = FastL1::caputo(params, SoeConfig { epsilon, t_max_s }).unwrap_err();
        assert_eq!((err.owner, err.field), ("fast_l1", field), "{err}");
    }
    for h in [0.0, -1e-3, f64::NAN] {
        let err = SoeKernel::derivative_kernel("soe", 0.5, h, SoeConfig::default()).unwrap_err();
        assert_eq!(err.field, "h", "{err}");
    }
    for power in [0.0, 1.0, f64::NAN] {
        let err = SoeKernel::new("soe", power, 1.0, 1e-3, SoeConfig::default()).unwrap_err();
        assert_eq!(err.field, "power", "{err}");
    }
}

/// N_exp for the defaults and ε = 1e-6 (h = 1e-3, T_max = 24 h), for the report; DESIGN §5
/// expects ~50–150.
#[test]
fn n_exp_for_the_documented_settings() {
    let h = 1e-3;
    for (epsilon, low, high) in [(1e-8, 50, 150), (1e-6, 40, 120)] {
        let cfg = SoeConfig { epsilon, ..SoeConfig::default() };
        let derivative = SoeKernel::derivative_kernel("soe", 0.5, h, cfg).unwrap();
        let integral = SoeKernel::integral_kernel("soe", 0.98, h, cfg).unwrap();
        println!(
            "eps {epsilon:e}: N_exp = {} (t^-0.5/Γ(0.5)), {} (t^-0.02/Γ(0.98))",
            derivative.n_exp(),
            integral.n_exp()
        );
        for k in [derivative, integral] {
            assert!((low..=high).contains(&k.n_exp()), "eps {epsilon}: {}", k.n_exp());
        }
    }
}
