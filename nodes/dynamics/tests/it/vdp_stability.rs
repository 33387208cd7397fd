//! Seed 002's oscillation bound γ_min (Matignon) and what it predicts for the simulated VdP.

use crate::vdp_support::{amplitude, run};
use fracsim_dynamics::analysis::stability::{
    eigenvalues_2x2, eigenvalues_nxn, instability_order, is_matignon_stable, vdp_gamma_min, vdp_jacobian,
};
use fracsim_dynamics::analysis::vdp_threshold::{vdp_gamma_min_by_bisection, vdp_oscillates};
use fracsim_dynamics::models::vdp::{VdpParams, VdpSolverKind};

/// Closed form for μ < 2: λ = μ/2 ± i√(4 − μ²)/2, so γ_min = 2·atan2(√(4 − μ²), μ)/π.
fn gamma_min_closed_form(mu: f64) -> f64 {
    2.0 * (4.0 - mu * mu).sqrt().atan2(mu) / std::f64::consts::PI
}

#[test]
fn gamma_min_matches_the_paper_and_the_closed_form() {
    // The paper prints 0.8391 (4 decimals): the rounding error is < 5e-5.
    let g = vdp_gamma_min(0.5).unwrap();
    assert!((g - 0.8391).abs() < 5e-5, "{g}");
    // Eigenvalues 0.25 ± 0.9682i as printed.
    let l = eigenvalues_2x2(vdp_jacobian(0.5)).unwrap();
    assert!((l[0].re - 0.25).abs() < 1e-12 && (l[0].im.abs() - 0.9682).abs() < 5e-5, "{l:?}");
    for mu in [0.0, 0.1, 0.5, 1.0, 1.5, 1.99] {
        let g = vdp_gamma_min(mu).unwrap();
        assert!((g - gamma_min_closed_form(mu)).abs() < 1e-12, "mu {mu}: {g}");
    }
    // μ = 1: arg λ = π/3 exactly, γ_min = 2/3.
    assert!((vdp_gamma_min(1.0).unwrap() - 2.0 / 3.0).abs() < 1e-12);
}

#[test]
fn mu_at_least_two_gives_zero() {
    for mu in [2.0, 2.5, 3.0, 10.0] {
        assert_eq!(vdp_gamma_min(mu).unwrap(), 0.0, "mu {mu}");
    }
    assert!(vdp_gamma_min(f64::NAN).is_err());
}

#[test]
fn general_matrices_use_the_eigenvalue_nearest_the_positive_axis() {
    // Schur eigenvalues of the VdP Jacobian agree with the quadratic formula.
    let nxn = eigenvalues_nxn(2, &[0.0, 1.0, -1.0, 0.5]).unwrap();
    assert!((instability_order(&nxn) - vdp_gamma_min(0.5).unwrap()).abs() < 1e-12);
    // Block-diagonal 3×3: a stable real eigenvalue −1 (arg π → 2) and the μ = 0.5 pair: the pair decides.
    let m = [0.0, 1.0, 0.0, -1.0, 0.5, 0.0, 0.0, 0.0, -1.0];
    let l = eigenvalues_nxn(3, &m).unwrap();
    let g = instability_order(&l);
    assert!((g - vdp_gamma_min(0.5).unwrap()).abs() < 1e-12, "{g}");
    assert!(is_matignon_stable(&l, g - 1e-3) && !is_matignon_stable(&l, g + 1e-3));
    assert!(eigenvalues_nxn(2, &[1.0, 2.0, 3.0]).is_err());
    assert!(eigenvalues_nxn(1, &[f64::INFINITY]).is_err());
}

/// μ = 0.5, γ_min = 0.8391: from the same small kick (0.1, 0.1), γ = 0.80 decays and γ = 0.95
/// grows to a limit cycle. Windows of 10 s ≈ 1.6 periods (period ≈ 6.2 s).
#[test]
fn below_gamma_min_decays_above_it_reaches_a_limit_cycle() {
    for solver in [VdpSolverKind::PredictorCorrector, VdpSolverKind::GrunwaldLetnikov] {
        let below = run(VdpParams { mu: 0.5, gamma: 0.80, x0: 0.1, y0: 0.1, solver, h: 0.005 }, 60.0);
        let first = amplitude(&below.x, below.h, 0.0, 10.0);
        let last = amplitude(&below.x, below.h, 50.0, 60.0);
        println!("{solver:?} gamma 0.80: first window {first:.4}, last {last:.5}");
        // Measured factor ≈ 45; 10 leaves room while still being a clear decay.
        assert!(last < first / 10.0, "{solver:?}: {first} -> {last}");

        let above = run(VdpParams { mu: 0.5, gamma: 0.95, x0: 0.1, y0: 0.1, solver, h: 0.005 }, 100.0);
        let first = amplitude(&above.x, above.h, 0.0, 10.0);
        let a1 = amplitude(&above.x, above.h, 60.0, 80.0);
        let a2 = amplitude(&above.x, above.h, 80.0, 100.0);
        println!("{solver:?} gamma 0.95: first window {first:.4}, windows {a1:.4} {a2:.4}");
        assert!(a2 > 2.0 * first, "{solver:?}: grows {first} -> {a2}");
        assert!((a2 / a1 - 1.0).abs() < 0.01, "{solver:?}: settled {a1} vs {a2}");
    }
}

/// γ_min found in simulation ([`vdp_gamma_min_by_bisection`]: the default solver from a kick of
/// 1e-6, bisection on γ over [0.3, 0.999] to a bracket of 0.0025) is within 0.005 of Matignon's
/// bound for μ = 0.5 (0.8391), 1 (2/3) and 1.5 (0.4601). A threshold anywhere else in the
/// search range fails it.
#[test]
fn gamma_min_found_by_bisection_in_simulation() {
    for mu in [0.5, 1.0, 1.5] {
        let (lo, hi) = vdp_gamma_min_by_bisection(mu, (0.3, 0.999), 0.0025)
            .unwrap()
            .unwrap_or_else(|| panic!("mu {mu}: the bracket does not hold the threshold"));
        let found = 0.5 * (lo + hi);
        let bound = vdp_gamma_min(mu).unwrap();
        println!("mu {mu}: bisection gives γ_min in [{lo:.4}, {hi:.4}] → {found:.4}; Matignon {bound:.4}");
        assert!((found - bound).abs() <= 0.005, "mu {mu}: {found} vs {bound}");
    }
    // μ = 2: every γ oscillates, so there is no change to find.
    assert!(vdp_oscillates(2.0, 0.3).unwrap());
    assert_eq!(vdp_gamma_min_by_bisection(2.0, (0.3, 0.999), 0.0025).unwrap(), None);
}
