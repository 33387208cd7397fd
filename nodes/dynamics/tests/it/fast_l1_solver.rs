//! The bounded-memory L1 commensurate solver against the same scheme with full memory on the
//! fractional Van der Pol system (seed 002), its accuracy on fractional relaxation, bounded memory
//! and parameter validation.

use fracsim_dynamics::fractional::soe::SoeConfig;
use fracsim_dynamics::integrators::fast_l1_solver::{FastL1Solver, FullL1Solver};
use fracsim_dynamics::integrators::CommensurateSolver;
use fracsim_dynamics::special::gamma;
use std::time::Instant;

/// x^(γ) = y, y^(γ) = μ(1 − x²)y − x (DESIGN §4.4).
fn van_der_pol(mu: f64) -> impl FnMut(f64, &[f64; 2]) -> [f64; 2] {
    move |_t, s| [s[1], mu * (1.0 - s[0] * s[0]) * s[1] - s[0]]
}

/// μ = 1, γ = 0.98, x₀ = (0.5, 0), h = 0.01, 10⁵ steps (t = 1000 s, ~150 limit cycles). The
/// kernel error ε = 1e-8 perturbs each step's history by ≤ ε relative; the limit cycle is
/// orbitally stable, so only the phase error can accumulate (~linearly): assert the brief's
/// 1e-6 relative to the state's magnitude (max |x|, |y| over the run, ≈ 2.0 / 2.7).
#[test]
fn fast_matches_full_memory_on_van_der_pol_over_1e5_steps() {
    let (gamma_order, h, x0, steps) = (0.98, 0.01, [0.5, 0.0], 100_000);
    let mut fast = FastL1Solver::fast(gamma_order, h, x0, SoeConfig::default()).unwrap();
    let mut full = FullL1Solver::full_memory(gamma_order, h, x0).unwrap();
    let (mut rhs_fast, mut rhs_full) = (van_der_pol(1.0), van_der_pol(1.0));
    let mut magnitude = [0.0_f64; 2];
    let mut worst_abs = [0.0_f64; 2];
    let started = Instant::now();
    for _ in 0..steps {
        fast.step(&mut rhs_fast);
        full.step(&mut rhs_full);
        let (a, b) = (fast.state(), full.state());
        for k in 0..2 {
            magnitude[k] = magnitude[k].max(b[k].abs());
            worst_abs[k] = worst_abs[k].max((a[k] - b[k]).abs());
        }
    }
    let worst = (0..2).map(|k| worst_abs[k] / magnitude[k]).fold(0.0, f64::max);
    println!(
        "VdP μ=1 γ=0.98 h=0.01, 1e5 steps ({:.1} s): max |x|,|y| = {magnitude:.3?}, \
         max |Δ| = {:.3e}, {:.3e}, max relative difference {worst:.3e}",
        started.elapsed().as_secs_f64(),
        worst_abs[0],
        worst_abs[1]
    );
    assert!(fast.state().iter().chain(&full.state()).all(|x| x.is_finite()));
    assert!((fast.time() - 1000.0).abs() < 1e-9 && (full.time() - fast.time()).abs() < 1e-12);
    // It did reach the limit cycle (amplitude ~2 for μ = 1), so the comparison is not trivial.
    assert!(magnitude[0] > 1.8, "{magnitude:?}");
    assert!(worst <= 1e-6, "{worst:e}");
}

/// E_γ(−t^γ) = Σₖ (−t^γ)ᵏ/Γ(γk + 1), the solution of D^γ y = −y, y(0) = 1.
fn mittag_leffler_relaxation(gamma_order: f64, t: f64) -> f64 {
    let z = -t.powf(gamma_order);
    (0..120).map(|k| z.powi(k) / gamma(gamma_order * f64::from(k) + 1.0)).sum()
}

/// D^γ y = −y against E_γ(−t^γ) at t = 1, γ = 0.5: the solution behaves like 1 − c·t^γ near 0,
/// so L1 converges at first order there (not 2 − γ); halving h must roughly halve the error
/// (measured ratio within [1.7, 2.5]), and the error at h = 1e-3 must be below 1e-3.
#[test]
fn relaxation_converges_to_mittag_leffler() {
    let gamma_order = 0.5;
    let exact = mittag_leffler_relaxation(gamma_order, 1.0);
    let error = |steps: u32| {
        let h = 1.0 / f64::from(steps);
        let mut s = FastL1Solver::fast(gamma_order, h, [1.0], SoeConfig::default()).unwrap();
        for _ in 0..steps {
            s.step(&mut |_, y| [-y[0]]);
        }
        (s.state()[0] - exact).abs()
    };
    let (coarse, fine) = (error(500), error(1000));
    println!("relaxation γ=0.5 at t=1: E = {exact:.9}, error h=2e-3 {coarse:.3e}, h=1e-3 {fine:.3e}");
    assert!(fine < 1e-3, "{fine:e}");
    let ratio = coarse / fine;
    assert!((1.7..=2.5).contains(&ratio), "order ratio {ratio}");
}

/// The fast solver's memory is fixed at construction (same bytes at n = 10³ and 10⁵); the full
/// one grows (its histories hold 24 bytes per step per component).
#[test]
fn fast_solver_memory_is_bounded() {
    let mut fast = FastL1Solver::fast(0.9, 1e-3, [0.5, 0.0], SoeConfig::default()).unwrap();
    let mut full = FullL1Solver::full_memory(0.9, 1e-3, [0.5, 0.0]).unwrap();
    let mut rhs = van_der_pol(1.0);
    let (mut fast_1e3, mut full_1e3) = (0, 0);
    for n in 1..=100_000 {
        fast.step(&mut rhs);
        if n <= 1_000 {
            full.step(&mut rhs);
        }
        if n == 1_000 {
            (fast_1e3, full_1e3) = (fast.memory_bytes(), full.memory_bytes());
        }
    }
    println!(
        "fast solver: {fast_1e3} B at n=1e3, {} B at n=1e5; full: {full_1e3} B at n=1e3",
        fast.memory_bytes()
    );
    assert_eq!(fast.memory_bytes(), fast_1e3);
    assert!(full_1e3 > 2 * 24 * 1_000, "{full_1e3}");
    assert!(fast.n_exp() > 0 && fast.state().iter().all(|x| x.is_finite()));
}

/// γ, h, x₀ and the SOE settings out of range → an error naming the field.
#[test]
fn invalid_parameters_name_the_field() {
    let cfg = SoeConfig::default();
    let cases = [
        (FastL1Solver::fast(1.0, 0.01, [0.0, 0.0], cfg).unwrap_err(), "alpha"),
        (FastL1Solver::fast(0.5, 0.0, [0.0, 0.0], cfg).unwrap_err(), "h"),
        (FastL1Solver::fast(0.5, 0.01, [f64::NAN, 0.0], cfg).unwrap_err(), "x0"),
        (FastL1Solver::fast(0.5, 0.01, [0.0; 2], SoeConfig { epsilon: 0.5, ..cfg }).unwrap_err(), "epsilon"),
        (
            FastL1Solver::fast(0.5, 0.01, [0.0; 2], SoeConfig { t_max_s: 0.001, ..cfg }).unwrap_err(),
            "t_max_s",
        ),
        (FullL1Solver::full_memory(-0.1, 0.01, [0.0, 0.0]).unwrap_err(), "alpha"),
    ];
    for (err, field) in cases {
        assert_eq!(err.field, field, "{err}");
    }
}
