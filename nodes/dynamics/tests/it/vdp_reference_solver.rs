//! Seed 002's limit cycles against an independent accurate solver: the implicit product
//! trapezoid with Newton ([`ImplicitProductTrapezoid`]), run at h/4 = 1.25 ms. Its own
//! convergence is measured first (h to h/8), then the default solver of the graph (the
//! bounded-memory L1 scheme) is held to 0.5 % in amplitude and period on each paper case, and it
//! and the paper's Grünwald–Letnikov scheme are shown to converge to the reference.

use crate::vdp_support::{amplitude, period, run, Run};
use fracsim_dynamics::fractional::OperatorParams;
use fracsim_dynamics::integrators::{CommensurateSolver, ImplicitProductTrapezoid};
use fracsim_dynamics::models::vdp::{VdpParams, VdpSolverKind, PAPER_GL_STEP_S};

/// Run length (s): from (2, 0) the limit cycle is reached within ~30 s (≥ 6 periods).
const RUN_S: f64 = 60.0;
/// Amplitudes over the last 20 s (≥ 2 periods); the period from the crossings after 30 s.
const WINDOW_S: f64 = 20.0;
/// The paper's cases (μ, γ): Figs. 2–7 of seed 002 (γ = 0.85 for μ = 2, 3 is its GL figure).
const PAPER_CASES: [(f64, f64); 7] =
    [(0.5, 0.95), (1.0, 0.85), (1.0, 0.98), (2.0, 0.95), (3.0, 0.95), (2.0, 0.85), (3.0, 0.85)];
/// The tolerance of the issue: 0.5 % in amplitude and period.
const LIMIT_CYCLE_TOLERANCE: f64 = 5e-3;

/// Amplitudes of x and y and the period of a limit cycle.
#[derive(Debug, Clone, Copy)]
struct LimitCycle {
    amp_x: f64,
    amp_y: f64,
    period: f64,
}

impl LimitCycle {
    fn of(r: &Run) -> Self {
        Self {
            amp_x: amplitude(&r.x, r.h, RUN_S - WINDOW_S, RUN_S),
            amp_y: amplitude(&r.y, r.h, RUN_S - WINDOW_S, RUN_S),
            period: period(&r.x, r.h, RUN_S - 30.0).expect("oscillates"),
        }
    }

    /// The largest relative difference of the three numbers.
    fn worst_relative_difference(&self, reference: &Self) -> f64 {
        [
            self.amp_x / reference.amp_x - 1.0,
            self.amp_y / reference.amp_y - 1.0,
            self.period / reference.period - 1.0,
        ]
        .into_iter()
        .fold(0.0, |worst, d| worst.max(d.abs()))
    }
}

/// Seed 002's right-hand side, written here again so that the reference shares nothing with the
/// model: x^(γ) = y, y^(γ) = μ(1 − x²)y − x.
fn seed_002_rhs(mu: f64, [x, y]: [f64; 2]) -> [f64; 2] {
    [y, mu * (1.0 - x * x) * y - x]
}

/// The reference solver's run of (μ, γ) from (2, 0) at step `h`.
fn reference(mu: f64, gamma: f64, h: f64) -> LimitCycle {
    let params = OperatorParams::new("test", gamma, h).unwrap();
    let mut solver = ImplicitProductTrapezoid::<2>::new(params, [2.0, 0.0]);
    let steps = (RUN_S / h).round() as usize;
    let (mut x, mut y) = (Vec::with_capacity(steps + 1), Vec::with_capacity(steps + 1));
    for _ in 0..=steps {
        let [a, b] = solver.state();
        x.push(a);
        y.push(b);
        solver.step(&mut |_, s| seed_002_rhs(mu, *s));
    }
    LimitCycle::of(&Run { h, x, y })
}

/// The model (as the sim node runs it) with `solver` at step `h` from (2, 0).
fn model(mu: f64, gamma: f64, solver: VdpSolverKind, h: f64) -> LimitCycle {
    LimitCycle::of(&run(VdpParams { mu, gamma, x0: 2.0, y0: 0.0, solver, h }, RUN_S))
}

/// The reference converges: from h to h/8 its limit cycle settles, and h/2, h/4 and h/8 agree to
/// 5e-5 (a hundredth of the tolerance the other solvers are held to; what is left is the
/// sampled peak, (πh/T)²/2 ≈ 1e-6, and the crossing interpolation). μ = 3, γ = 0.95: the
/// sharpest of the paper's cycles.
#[test]
fn reference_solver_converges() {
    let (mu, gamma) = (3.0, 0.95);
    let runs = [1.0, 2.0, 4.0, 8.0].map(|d| reference(mu, gamma, PAPER_GL_STEP_S / d));
    for (i, r) in runs.iter().enumerate() {
        println!("h/{}: A_x {:.7} A_y {:.7} T {:.7}", 1 << i, r.amp_x, r.amp_y, r.period);
    }
    let finest = &runs[3];
    let spread = runs[1].worst_relative_difference(finest).max(runs[2].worst_relative_difference(finest));
    let at_h = runs[0].worst_relative_difference(finest);
    println!("h/2…h/8 spread {spread:.1e}; h against h/8 {at_h:.1e}");
    assert!(spread < 0.01 * LIMIT_CYCLE_TOLERANCE, "the reference has not converged: {spread:e}");
    assert!(at_h > spread, "the step does not change the reference at all: {at_h:e} vs {spread:e}");
}

/// Every paper case against the reference at h/4:
/// - the default bounded-memory L1 solver (what the sim node runs) at 1 ms (1 kHz) is within
///   0.5 % in A_x, A_y and T;
/// - it and the paper's GL scheme converge to the reference at first order: halving the paper's
///   step from 5 ms to 2.5 ms halves the difference (ratio 2 for GL, 2^{2−γ} ≈ 2.1 for L1;
///   1.5–2.7 is allowed). A wrong term converges to something else and fails this.
///
/// At the paper's 5 ms the differences reach 0.7 % (L1) and 0.8 % (GL), both on μ = 3, γ = 0.95:
/// the scenario's 200 Hz reproduces the paper's step, 1 kHz the limit cycle to 0.5 %.
#[test]
fn paper_cases_match_the_reference_solver() {
    let mut worst_at_1khz = 0.0f64;
    for (mu, gamma) in PAPER_CASES {
        let r = reference(mu, gamma, PAPER_GL_STEP_S / 4.0);
        let fine = model(mu, gamma, VdpSolverKind::FastL1, 1e-3).worst_relative_difference(&r);
        println!(
            "μ {mu} γ {gamma}: reference A_x {:.5} A_y {:.5} T {:.5}; fast L1 at 1 ms {fine:.1e}",
            r.amp_x, r.amp_y, r.period
        );
        for solver in [VdpSolverKind::FastL1, VdpSolverKind::GrunwaldLetnikov] {
            let [coarse, half] = [1.0, 2.0]
                .map(|d| model(mu, gamma, solver, PAPER_GL_STEP_S / d).worst_relative_difference(&r));
            let ratio = coarse / half;
            println!("  {solver:?}: at 5 ms {coarse:.2e}, at 2.5 ms {half:.2e} (ratio {ratio:.2})");
            assert!((1.5..=2.7).contains(&ratio), "μ {mu} γ {gamma} {solver:?}: {coarse:e} → {half:e}");
        }
        worst_at_1khz = worst_at_1khz.max(fine);
    }
    println!("worst relative difference of fast L1 at 1 ms: {worst_at_1khz:.2e}");
    assert!(worst_at_1khz < LIMIT_CYCLE_TOLERANCE, "fast L1 at 1 ms: {worst_at_1khz}");
}
