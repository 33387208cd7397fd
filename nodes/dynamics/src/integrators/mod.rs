//! Time integrators: RK4 with fractional terms (seed 000) and solvers for commensurate-order
//! systems D^γ x = f(t, x) (seed 002).

pub mod cfe_solver;
pub mod fast_l1_solver;
pub mod grunwald_letnikov;
pub mod predictor_corrector;
pub mod product_trapezoid;
pub mod rk4;

pub use cfe_solver::{CfeSolver, ImplicitStage, NewtonStage, VdpCubicStage};
pub use fast_l1_solver::{FastL1Solver, FullL1Solver, L1Solver};
pub use grunwald_letnikov::{GlInitialCondition, GlSweep, GrunwaldLetnikovSolver};
pub use predictor_corrector::PredictorCorrector;
pub use product_trapezoid::ImplicitProductTrapezoid;
pub use rk4::{rk4_step, Rk4State, RK4_STAGE_THETAS};

/// A solver for the commensurate-order system D^γ x = f(t, x), x ∈ ℝᴺ (Caputo, 0 < γ < 1) with
/// a given x(0), advanced one fixed step h at a time. Implementations differ in scheme
/// (Grünwald–Letnikov, predictor–corrector, CFE filter) and in how they hold the history
/// (full memory or a bounded-memory kernel); models hold a `Box<dyn CommensurateSolver<N>>`.
pub trait CommensurateSolver<const N: usize>: Send + core::fmt::Debug {
    /// The commensurate order γ.
    fn order(&self) -> f64;
    /// The step h (s).
    fn step_size(&self) -> f64;
    /// Current time t_n = n·h (s).
    fn time(&self) -> f64;
    /// Current state x_n.
    fn state(&self) -> [f64; N];
    /// Advances from t_n to t_{n+1}; `rhs(t, x)` evaluates f.
    fn step(&mut self, rhs: &mut dyn FnMut(f64, &[f64; N]) -> [f64; N]);
    /// Bytes of history and tables this solver holds (heap included).
    fn memory_bytes(&self) -> usize;
}
