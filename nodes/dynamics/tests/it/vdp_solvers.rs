//! The three VdP solvers against each other: GL (seed 002, h = 0.005) vs the Diethelm–Ford–Freed
//! reference; the CFE + Al-Alaoui realisation (T = 0.01) vs the reference on the paper's cases;
//! the printed coefficient set's 4× slow-down; the exact implicit solve.

use crate::vdp_support::{amplitude, period, run, Run};
use fracsim_dynamics::fractional::{CfeCoefficientSet, CfeCoefficients, OperatorParams};
use fracsim_dynamics::integrators::{
    CfeSolver, CommensurateSolver, GlInitialCondition, GlSweep, GrunwaldLetnikovSolver, NewtonStage,
    VdpCubicStage,
};
use fracsim_dynamics::models::vdp::{vdp_rhs, VdpParams, VdpSolverKind};

/// Run length (s): ≥ 15 periods, the limit cycle from x0 = 2 settles within ~30 s.
const RUN_S: f64 = 100.0;
/// Measurement window (s): the last 20 s (≥ 3 periods).
const WINDOW_S: f64 = 20.0;

struct Measured {
    amp_x: f64,
    amp_y: f64,
    period: f64,
}

/// Amplitudes over the last `window` seconds, period from the second half of the run.
fn measure(r: &Run, t_end: f64, window: f64) -> Measured {
    Measured {
        amp_x: amplitude(&r.x, r.h, t_end - window, t_end),
        amp_y: amplitude(&r.y, r.h, t_end - window, t_end),
        period: period(&r.x, r.h, t_end / 2.0).expect("oscillates"),
    }
}

/// Runs a case from (2, 0) for `RUN_S·time_scale` seconds (`time_scale` = 4 for a 4× slow solver).
fn case(mu: f64, gamma: f64, solver: VdpSolverKind, time_scale: f64) -> Measured {
    let p = VdpParams { mu, gamma, x0: 2.0, y0: 0.0, solver, h: solver.paper_step_s() };
    let t_end = RUN_S * time_scale;
    measure(&run(p, t_end), t_end, WINDOW_S * time_scale)
}

/// μ = 1, γ = 0.98: GL is first order, so at h = 0.005 its error is O(h) ≈ a few 1e-3 relative;
/// the measured amplitude difference is ≈ 0.15 %, the bound 0.5 %. 2·10⁴ steps per run.
#[test]
fn gl_matches_the_reference_amplitude() {
    let start = std::time::Instant::now();
    let gl = case(1.0, 0.98, VdpSolverKind::GrunwaldLetnikov, 1.0);
    let pc = case(1.0, 0.98, VdpSolverKind::PredictorCorrector, 1.0);
    let elapsed = start.elapsed().as_secs_f64();
    let (ex, ey) = (gl.amp_x / pc.amp_x - 1.0, gl.amp_y / pc.amp_y - 1.0);
    println!(
        "GL: A_x {:.4} A_y {:.4} T {:.4}; PC: A_x {:.4} A_y {:.4} T {:.4}; errors {ex:.2e} {ey:.2e}; {elapsed:.2} s",
        gl.amp_x, gl.amp_y, gl.period, pc.amp_x, pc.amp_y, pc.period
    );
    assert!(ex.abs() < 5e-3 && ey.abs() < 5e-3, "{ex} {ey}");
    assert!((gl.period / pc.period - 1.0).abs() < 5e-3);
    // The wall time of both full-memory runs is printed above (≈ 2 s here), not asserted: a
    // timed assertion depends on the machine's load, not on the maths.
}

/// The paper's cases (μ = 0.5, 2, 3 at γ = 0.95; μ = 1 at γ = 0.85 and 0.98): the CFE
/// realisation's amplitudes and period against the reference. The first-order CFE is exact in
/// magnitude at ω = 1 only (phase off by 1.6° at γ = 0.95, 4.2° at 0.85), so the error grows with
/// μ (richer harmonics) and as γ leaves 1: measured worst is |ΔA_y| ≈ 17 % at μ = 1, γ = 0.85,
/// the ~17 % the issue quotes; the bound is 18 %.
#[test]
fn cfe_consistent_set_against_the_reference_on_the_paper_cases() {
    let consistent = VdpSolverKind::Cfe(CfeCoefficientSet::Consistent);
    let mut worst: f64 = 0.0;
    let mut error_at = |mu: f64, gamma: f64| {
        let cfe = case(mu, gamma, consistent, 1.0);
        let pc = case(mu, gamma, VdpSolverKind::PredictorCorrector, 1.0);
        let e = [cfe.amp_x / pc.amp_x - 1.0, cfe.amp_y / pc.amp_y - 1.0, cfe.period / pc.period - 1.0];
        println!(
            "mu {mu} gamma {gamma}: PC A_x {:.4} A_y {:.4} T {:.4} | CFE A_x {:.4} A_y {:.4} T {:.4} | err {:+.1}% {:+.1}% {:+.1}%",
            pc.amp_x, pc.amp_y, pc.period, cfe.amp_x, cfe.amp_y, cfe.period,
            100.0 * e[0], 100.0 * e[1], 100.0 * e[2]
        );
        let w = e.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        worst = worst.max(w);
        w
    };
    let at_098 = error_at(1.0, 0.98);
    let at_085 = error_at(1.0, 0.85);
    for mu in [0.5, 2.0, 3.0] {
        error_at(mu, 0.95);
    }
    assert!(worst < 0.18, "worst {worst}");
    // Closer to γ = 1 the CFE is more accurate (its band widens): 0.98 beats 0.85 clearly.
    assert!(at_098 < 0.25 * at_085, "{at_098} vs {at_085}");
}

/// The printed m3, m6 are Tustin at T/4: read with t = nT the oscillator runs 4× slow. The two
/// discretisations of the same eq. 7 differ by O(T) in their warping, so the period ratio is 4 to
/// within ~1 % (measured); the bound is 10 %. Amplitudes agree to a few percent.
#[test]
fn printed_set_runs_four_times_slow() {
    for (mu, gamma) in [(1.0, 0.98), (0.5, 0.95), (3.0, 0.95)] {
        let consistent = case(mu, gamma, VdpSolverKind::Cfe(CfeCoefficientSet::Consistent), 1.0);
        let printed = case(mu, gamma, VdpSolverKind::Cfe(CfeCoefficientSet::Printed), 4.0);
        let ratio = printed.period / consistent.period;
        println!(
            "mu {mu} gamma {gamma}: period consistent {:.4} printed {:.4} ratio {ratio:.4}; A_x {:.4} vs {:.4}",
            consistent.period, printed.period, consistent.amp_x, printed.amp_x
        );
        assert!((ratio / 4.0 - 1.0).abs() < 0.10, "{ratio}");
        assert!((printed.amp_x / consistent.amp_x - 1.0).abs() < 0.05);
    }
}

/// The implicit difference equations are solved exactly: the cubic elimination and the generic
/// Newton solve agree to round-off, and each step satisfies eq. 8 to round-off.
#[test]
fn cfe_steps_satisfy_the_difference_equations() {
    let (mu, gamma, t) = (3.0, 0.95, 0.01);
    let op = OperatorParams::new("test", gamma, t).unwrap();
    let x0 = [2.0, 0.0];
    let set = CfeCoefficientSet::Consistent;
    let mut cubic = CfeSolver::new(op, x0, set, Box::new(VdpCubicStage { mu }));
    let mut newton = CfeSolver::new(op, x0, set, Box::new(NewtonStage));
    let filter = CfeCoefficients::new(gamma, t, set).integrator();
    let mut rhs = |_: f64, s: &[f64; 2]| vdp_rhs(mu, s);
    let mut max_diff: f64 = 0.0;
    let mut max_residual: f64 = 0.0;
    for _ in 0..3000 {
        let prev = cubic.state();
        cubic.step(&mut rhs);
        newton.step(&mut rhs);
        let (a, b) = (cubic.state(), newton.state());
        let (f_prev, f_now) = (vdp_rhs(mu, &prev), vdp_rhs(mu, &a));
        for k in 0..2 {
            max_diff = max_diff.max((a[k] - b[k]).abs());
            let z = filter.output(f_now[k], f_prev[k], prev[k] - x0[k]);
            max_residual = max_residual.max((a[k] - x0[k] - z).abs());
        }
    }
    println!("cubic vs Newton {max_diff:.2e}, eq. 8 residual {max_residual:.2e}");
    // |y| ≤ 5 here: 1e-12 is a few hundred ulp accumulated over 3000 steps.
    assert!(max_diff < 1e-10 && max_residual < 1e-12, "{max_diff} {max_residual}");
}

/// The GL variants reach the same limit cycle as the default (Caputo, Gauss–Seidel): eq. 4 on
/// raw x as printed differs only by the decaying x₀·t^(−γ) memory term (bound 0.1 %, measured
/// < 0.01 %); the fully explicit sweep differs by O(h) (measured +0.65 %, bound 1 %: at h = 0.005
/// the first-order error constants of the two sweeps differ, GS lands −0.15 % from the
/// reference, explicit +0.5 %).
#[test]
fn gl_variants_reach_the_same_limit_cycle() {
    let (mu, gamma, h) = (1.0, 0.98, 0.005);
    let op = OperatorParams::new("test", gamma, h).unwrap();
    let steps = (RUN_S / h).round() as usize;
    let amp = |mut s: GrunwaldLetnikovSolver<2>| {
        let mut x = Vec::with_capacity(steps);
        for _ in 0..steps {
            s.step(&mut |_, v| vdp_rhs(mu, v));
            x.push(s.state()[0]);
        }
        amplitude(&x, h, RUN_S - WINDOW_S, RUN_S)
    };
    let x0 = [2.0, 0.0];
    let base = amp(GrunwaldLetnikovSolver::new(op, x0, GlSweep::GaussSeidel, GlInitialCondition::Caputo));
    let printed =
        amp(GrunwaldLetnikovSolver::new(op, x0, GlSweep::GaussSeidel, GlInitialCondition::AsPrinted));
    let explicit = amp(GrunwaldLetnikovSolver::new(op, x0, GlSweep::Explicit, GlInitialCondition::Caputo));
    println!("GL amplitude: Caputo {base:.4}, as printed {printed:.4}, explicit sweep {explicit:.4}");
    assert!((printed / base - 1.0).abs() < 1e-3 && (explicit / base - 1.0).abs() < 1e-2);
}

/// Memory: the CFE realisation is O(1); the full-memory solvers grow by their per-step history
/// (GL: one [f64; 2] state + one f64 weight = 24 B; PC: one [f64; 2] f value + two f64 weights
/// = 32 B), up to Vec over-allocation (≤ 2×).
#[test]
fn memory_cfe_constant_full_memory_linear() {
    use fracsim_dynamics::models::vdp::Vdp;
    let steps = 4000;
    let grow = |solver: VdpSolverKind| {
        let mut v = Vdp::new(VdpParams::with_solver(solver)).unwrap();
        v.step();
        let before = v.memory_bytes();
        for _ in 0..steps {
            v.step();
        }
        assert!((v.time() - (steps + 1) as f64 * solver.paper_step_s()).abs() < 1e-9);
        (v.memory_bytes() - before) as f64 / steps as f64
    };
    assert_eq!(grow(VdpSolverKind::Cfe(CfeCoefficientSet::Consistent)), 0.0);
    let gl = grow(VdpSolverKind::GrunwaldLetnikov);
    let pc = grow(VdpSolverKind::PredictorCorrector);
    println!("bytes per step: GL {gl:.1}, PC {pc:.1}");
    assert!((24.0..=48.0).contains(&gl) && (32.0..=64.0).contains(&pc), "{gl} {pc}");
}
