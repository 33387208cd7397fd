//! Seed 002's fractional Van der Pol oscillator (DESIGN §4.4):
//! x^(γ) = y, y^(γ) = μ(1 − x²)y − x (Caputo, 0 < γ < 1), stepped one tick at a time by a
//! [`CommensurateSolver`] chosen in [`VdpParams::solver`] (default: the bounded-memory fast L1
//! solver; the paper's GL and CFE schemes and the references are selectable).
//!
//! Defaults: μ = 1, γ = 0.98 — the paper's μ = 1 case (Figs. 2b, 4b, 6b: GL simulation, CFE
//! simulation and the oscilloscope), chosen as the headline because it settles within a few
//! periods and stays clear of the stability bound (γ_min(1) = 2/3); the paper's other cases are
//! μ = 0.5, 2, 3 at γ = 0.95 (0.85 for μ = 2, 3 in the GL figure) and μ = 1 at γ = 0.85.
//! The paper does not give initial values; we start at (0.1, 0.1), a small kick off the unstable
//! equilibrium. Step: the GL scheme's h = 0.005 s (the paper's CFE runs use T = 0.01 s, see
//! [`VdpSolverKind::paper_step_s`]).

use super::model::{BuildContext, FractionalMemory, Model, TickInputs};
use crate::error::require_positive;
use crate::fractional::soe::SoeConfig;
use crate::fractional::{CfeCoefficientSet, OperatorParams};
use crate::integrators::{
    CfeSolver, CommensurateSolver, FastL1Solver, FullL1Solver, GlInitialCondition, GlSweep,
    GrunwaldLetnikovSolver, PredictorCorrector, VdpCubicStage,
};
use crate::ranges;
use crate::ParamError;

/// Owner name of the VdP parameters in errors and configuration.
pub const VDP_OWNER: &str = "vdp";
/// The paper's Grünwald–Letnikov step h (s).
pub const PAPER_GL_STEP_S: f64 = 0.005;
/// The paper's CFE + Al-Alaoui sampling time T (s).
pub const PAPER_CFE_STEP_S: f64 = 0.01;

/// Which solver integrates the oscillator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum VdpSolverKind {
    /// Implicit L1 scheme with its far history in a sum of exponentials: bounded cost and memory
    /// per step (the default for real-time and lockstep runs), within the kernel tolerance of
    /// the same scheme with full memory ([`VdpSolverKind::L1`]).
    #[default]
    FastL1,
    /// The implicit L1 scheme with full memory (O(n) per step; the reference for `fast_l1`).
    L1,
    /// Seed 002's Grünwald–Letnikov scheme (eqs. 4–5), Gauss–Seidel sweep, Caputo initial values.
    GrunwaldLetnikov,
    /// Diethelm–Ford–Freed predictor–corrector (accurate reference, order ≈ 1 + γ).
    PredictorCorrector,
    /// Seed 002's CFE + Al-Alaoui difference equations (eqs. 7–9) with the given coefficient set,
    /// solved exactly each step by [`VdpCubicStage`].
    Cfe(CfeCoefficientSet),
}

impl VdpSolverKind {
    /// The step the paper uses with this kind (GL: 0.005 s; CFE: 0.01 s; the reference solver
    /// uses the GL step).
    pub fn paper_step_s(&self) -> f64 {
        match self {
            Self::FastL1 | Self::L1 | Self::GrunwaldLetnikov | Self::PredictorCorrector => PAPER_GL_STEP_S,
            Self::Cfe(_) => PAPER_CFE_STEP_S,
        }
    }
}

/// Parameters of the fractional VdP oscillator.
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct VdpParams {
    /// Damping μ in [0, 1e6] ([`ranges::NON_NEGATIVE_COEFFICIENT`]; paper: μ > 0; μ = 0 is
    /// the linear fractional oscillator).
    pub mu: f64,
    /// Commensurate order γ in [`ranges::FRACTIONAL_ORDER`] ⊂ (0, 1).
    pub gamma: f64,
    /// Initial x(0), |x0| ≤ 1e6 ([`ranges::OSCILLATOR_STATE`]).
    pub x0: f64,
    /// Initial y(0), |y0| ≤ 1e6.
    pub y0: f64,
    /// The solver.
    pub solver: VdpSolverKind,
    /// Step h = one tick (s).
    pub h: f64,
}

impl Default for VdpParams {
    fn default() -> Self {
        Self { mu: 1.0, gamma: 0.98, x0: 0.1, y0: 0.1, solver: VdpSolverKind::default(), h: PAPER_GL_STEP_S }
    }
}

impl VdpParams {
    /// The defaults with another solver and that solver's paper step.
    pub fn with_solver(solver: VdpSolverKind) -> Self {
        Self { solver, h: solver.paper_step_s(), ..Self::default() }
    }

    /// Checks every field against its range ([`crate::ranges`]): μ in [0, 1e6], γ in
    /// [1e-6, 0.999999], |x0|, |y0| ≤ 1e6; h finite > 0 (a scenario's must equal the tick).
    pub fn validate(&self) -> Result<(), ParamError> {
        ranges::NON_NEGATIVE_COEFFICIENT.check(VDP_OWNER, "mu", self.mu)?;
        ranges::FRACTIONAL_ORDER.check(VDP_OWNER, "gamma", self.gamma)?;
        ranges::OSCILLATOR_STATE.check(VDP_OWNER, "x0", self.x0)?;
        ranges::OSCILLATOR_STATE.check(VDP_OWNER, "y0", self.y0)?;
        require_positive(VDP_OWNER, "h", self.h)?;
        Ok(())
    }
}

/// The VdP right-hand side f(x, y) = (y, μ(1 − x²)y − x).
pub fn vdp_rhs(mu: f64, state: &[f64; 2]) -> [f64; 2] {
    let [x, y] = *state;
    [y, mu * (1.0 - x * x) * y - x]
}

/// The fractional VdP oscillator with its solver.
#[derive(Debug)]
pub struct Vdp {
    params: VdpParams,
    solver: Box<dyn CommensurateSolver<2>>,
}

impl Vdp {
    /// Validates `params` and builds the oscillator at t = 0 (default kernel settings for the
    /// fast solver).
    pub fn new(params: VdpParams) -> Result<Self, ParamError> {
        Self::with_soe(params, &SoeConfig::default())
    }

    /// As [`Vdp::new`], with the kernel tolerance and horizon of the fast solver.
    pub fn with_soe(params: VdpParams, soe: &SoeConfig) -> Result<Self, ParamError> {
        params.validate()?;
        let op = OperatorParams::new(VDP_OWNER, params.gamma, params.h)?;
        let x0 = [params.x0, params.y0];
        let solver: Box<dyn CommensurateSolver<2>> = match params.solver {
            VdpSolverKind::FastL1 => Box::new(FastL1Solver::fast(params.gamma, params.h, x0, *soe)?),
            VdpSolverKind::L1 => Box::new(FullL1Solver::full_memory(params.gamma, params.h, x0)?),
            VdpSolverKind::GrunwaldLetnikov => Box::new(GrunwaldLetnikovSolver::new(
                op,
                x0,
                GlSweep::GaussSeidel,
                GlInitialCondition::Caputo,
            )),
            VdpSolverKind::PredictorCorrector => Box::new(PredictorCorrector::new(op, x0)),
            VdpSolverKind::Cfe(set) => {
                Box::new(CfeSolver::new(op, x0, set, Box::new(VdpCubicStage { mu: params.mu })))
            }
        };
        Ok(Self { params, solver })
    }

    /// Advances one tick h.
    pub fn step(&mut self) {
        let mu = self.params.mu;
        self.solver.step(&mut |_, s| vdp_rhs(mu, s));
    }

    /// Current (x, y).
    pub fn state(&self) -> [f64; 2] {
        self.solver.state()
    }

    /// Current time t_n = n·h (s).
    pub fn time(&self) -> f64 {
        self.solver.time()
    }

    /// The parameters.
    pub fn params(&self) -> &VdpParams {
        &self.params
    }

    /// Bytes the solver holds (grows linearly with time for the full-memory solvers).
    pub fn memory_bytes(&self) -> usize {
        self.solver.memory_bytes()
    }
}

impl Model for Vdp {
    type Params = VdpParams;
    const NAME: &'static str = VDP_OWNER;
    const OUTPUTS: &'static [&'static str] = &["x", "y"];
    const STATE_LEN: usize = 2;

    /// As [`VdpParams::validate`], and `h` must be the tick (it defaults to it in a scenario).
    fn validate(params: &VdpParams, step_s: f64) -> Result<(), ParamError> {
        params.validate()?;
        if (params.h - step_s).abs() > 1e-12 * step_s {
            let reason = format!(
                "must equal the tick 1/sim.rate_hz ({step_s} s at {} Hz), or be left out",
                1.0 / step_s
            );
            return Err(ParamError::new(VDP_OWNER, "h", params.h, reason));
        }
        Ok(())
    }

    fn build(params: &VdpParams, ctx: &BuildContext) -> Result<Self, ParamError> {
        Self::with_soe(VdpParams { h: ctx.step_s, ..*params }, &ctx.soe)
    }

    fn step(&mut self, _inputs: &TickInputs) -> Result<(), ParamError> {
        Vdp::step(self);
        Ok(())
    }

    fn outputs(&self, out: &mut [f64]) {
        out[..2].copy_from_slice(&self.state());
    }

    fn memory(params: &VdpParams, _ctx: &BuildContext) -> FractionalMemory {
        FractionalMemory::Fractional {
            order: params.gamma,
            method: format!("vdp solver {:?}", params.solver),
            bounded: params.solver == VdpSolverKind::FastL1,
            integral: true,
        }
    }
}
