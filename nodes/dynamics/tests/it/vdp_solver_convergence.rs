//! Convergence orders of the GL and predictor–corrector solvers on the relaxation equation
//! D^γ y = −y, y(0) = 1, whose solution is E_γ(−t^γ) (DESIGN §5).

use fracsim_dynamics::fractional::OperatorParams;
use fracsim_dynamics::integrators::{
    CommensurateSolver, GlInitialCondition, GlSweep, GrunwaldLetnikovSolver, PredictorCorrector,
};
use fracsim_dynamics::special::gamma;

/// E_γ(−t^γ) by its power series (converges for all t; at t ≤ 1 the terms stay ≤ 1, so no
/// cancellation); 80 terms take the tail below 1e-30.
fn mittag_leffler_relaxation(g: f64, t: f64) -> f64 {
    (0..80).map(|k| (-t.powf(g)).powi(k) / gamma(g * k as f64 + 1.0)).sum()
}

fn error_at_one(solver: &mut dyn CommensurateSolver<1>, g: f64) -> f64 {
    let steps = (1.0 / solver.step_size()).round() as usize;
    for _ in 0..steps {
        solver.step(&mut |_, y| [-y[0]]);
    }
    (solver.state()[0] - mittag_leffler_relaxation(g, 1.0)).abs()
}

fn observed_orders(make: &dyn Fn(OperatorParams) -> Box<dyn CommensurateSolver<1>>, g: f64) -> Vec<f64> {
    let errors: Vec<f64> = [0.01, 0.005, 0.0025, 0.00125]
        .iter()
        .map(|&h| error_at_one(make(OperatorParams::new("test", g, h).unwrap()).as_mut(), g))
        .collect();
    println!("gamma {g}: errors {errors:?}");
    errors.windows(2).map(|w| (w[0] / w[1]).log2()).collect()
}

/// GL (Caputo reading) is first order: halving h halves the error (measured orders ≈ 1.0).
#[test]
fn grunwald_letnikov_is_first_order() {
    for g in [0.5, 0.9] {
        let make = |p: OperatorParams| -> Box<dyn CommensurateSolver<1>> {
            Box::new(GrunwaldLetnikovSolver::new(p, [1.0], GlSweep::GaussSeidel, GlInitialCondition::Caputo))
        };
        let orders = observed_orders(&make, g);
        println!("GL gamma {g}: orders {orders:.3?}");
        for q in orders {
            // Asymptotic order 1; the next term is O(h^{1+γ}), so ±0.15 at these h.
            assert!((q - 1.0).abs() < 0.15, "{q}");
        }
    }
}

/// Predictor–corrector: order 1 + γ (Diethelm–Ford–Freed). E_γ(−t^γ) ~ 1 − t^γ/Γ(1+γ) is not
/// smooth at 0, yet the measured order at t = 1 is 1 + γ (1.53 at γ = 0.5, 1.90 at 0.9 for the
/// last halving): assert within 0.1 of it, and a much smaller error than GL at the same h.
#[test]
fn predictor_corrector_has_order_one_plus_gamma() {
    for g in [0.5, 0.9] {
        let make = |p: OperatorParams| -> Box<dyn CommensurateSolver<1>> {
            Box::new(PredictorCorrector::new(p, [1.0]))
        };
        let orders = observed_orders(&make, g);
        println!("PC gamma {g}: orders {orders:.3?}");
        let last = orders[orders.len() - 1];
        assert!((last - (1.0 + g)).abs() < 0.1, "{orders:?}");
        let p = OperatorParams::new("test", g, 0.005).unwrap();
        let pc = error_at_one(&mut PredictorCorrector::new(p, [1.0]), g);
        let gl = error_at_one(
            &mut GrunwaldLetnikovSolver::new(p, [1.0], GlSweep::GaussSeidel, GlInitialCondition::Caputo),
            g,
        );
        assert!(pc < 0.2 * gl, "pc {pc} gl {gl}");
    }
}
