//! Seed 003's third-order parametric oscillator with dynamic friction and fractional damping
//! (DESIGN §4.5):
//! x''' + αx'' + ω²x' + αω²x + ε[k x³ + h x'³ + h₂ x'² sign(x') + δ_p D^p x − c x cos Ωt] = 0,
//! Ω = 2ηω. Stepped with RK4; D^p x by a caller-chosen operator evaluated at every stage.
//!
//! The paper uses the Riemann–Liouville D^p; with the default [`L1Caputo`] operator this model
//! computes the Caputo one. They differ by x(0)·t^(−p)/Γ(1−p), which decays and does not change
//! the steady state.

use std::f64::consts::PI;

use super::model::{operator_memory, BuildContext, FractionalMemory, Model, TickInputs};
use super::staged_operator::StagedOperator;
use crate::error::ParamError;
use crate::fractional::{FractionalOperator, L1Caputo, OperatorParams, Sample};
use crate::integrators::rk4_step;
use crate::ranges;

/// Configuration section name used in parameter errors.
const OWNER: &str = "third_order";

/// Parameters of seed 003's oscillator; `Default` is the paper's Section 4 set with η = 1
/// (and h₂ = 0.01 as stated, not eq. 51's 0.001 — DESIGN erratum 3).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ThirdOrderParams {
    /// Natural frequency ω (rad/s), in [1e-6, 1e6] ([`ranges::FREQUENCY_RAD_S`]).
    pub omega: f64,
    /// Coefficient α of x'' (and of αω²x) (1/s), |α| ≤ 1e6. Not the fractional order, which
    /// is `p`.
    pub alpha: f64,
    /// Small parameter ε, in [1e-9, 1e6] ([`ranges::POSITIVE_COEFFICIENT`]).
    pub epsilon: f64,
    /// Fractional damping coefficient δ_p, |δ_p| ≤ 1e6.
    pub delta_p: f64,
    /// Fractional order p, in [`ranges::FRACTIONAL_ORDER`] ⊂ (0, 1).
    pub p: f64,
    /// Cubic stiffness k, |k| ≤ 1e6.
    pub k: f64,
    /// Cubic velocity damping h, |h| ≤ 1e6.
    pub h: f64,
    /// Dynamic friction h₂ in [0, 1e6] (the h₂ x'² sign x' term).
    pub h2: f64,
    /// Parametric excitation amplitude c, |c| ≤ 1e6.
    pub c: f64,
    /// Frequency ratio η = Ω/(2ω), in [1e-9, 1e6].
    pub eta: f64,
    /// Initial state [x, x', x''] of a scenario run, each |·| ≤ 1e6
    /// ([`ranges::OSCILLATOR_STATE`]; the trivial solution x = 0 never leaves rest, so the
    /// default starts on a small oscillation x' = 0.1 = a·ω with a = 0.1).
    pub x0: [f64; 3],
}

impl Default for ThirdOrderParams {
    fn default() -> Self {
        Self {
            omega: 1.0,
            alpha: 1.0,
            epsilon: 1.0,
            delta_p: 0.01,
            p: 0.5,
            k: -0.1,
            h: 0.01,
            h2: 0.01,
            c: 0.05,
            eta: 1.0,
            x0: [0.0, 0.1, 0.0],
        }
    }
}

impl ThirdOrderParams {
    /// Every coefficient in its range ([`crate::ranges`]): ω in [1e-6, 1e6] rad/s; ε, η in
    /// [1e-9, 1e6]; p in [1e-6, 0.999999]; h₂ in [0, 1e6]; |α|, |δ_p|, |k|, |h|, |c| ≤ 1e6.
    /// (The initial state is checked where it is given: [`ThirdOrder::new`], the scenario's
    /// [`Model::validate`].)
    pub fn validate(&self) -> Result<(), ParamError> {
        ranges::FREQUENCY_RAD_S.check(OWNER, "omega", self.omega)?;
        ranges::OSCILLATOR_RATE_PER_S.check(OWNER, "alpha", self.alpha)?;
        ranges::POSITIVE_COEFFICIENT.check(OWNER, "epsilon", self.epsilon)?;
        ranges::OSCILLATOR_COEFFICIENT.check(OWNER, "delta_p", self.delta_p)?;
        ranges::FRACTIONAL_ORDER.check(OWNER, "p", self.p)?;
        ranges::OSCILLATOR_COEFFICIENT.check(OWNER, "k", self.k)?;
        ranges::OSCILLATOR_COEFFICIENT.check(OWNER, "h", self.h)?;
        ranges::NON_NEGATIVE_COEFFICIENT.check(OWNER, "h2", self.h2)?;
        ranges::OSCILLATOR_COEFFICIENT.check(OWNER, "c", self.c)?;
        ranges::POSITIVE_COEFFICIENT.check(OWNER, "eta", self.eta)?;
        Ok(())
    }

    /// Excitation frequency Ω = 2ηω (rad/s).
    pub fn big_omega_rad_s(&self) -> f64 {
        2.0 * self.eta * self.omega
    }

    /// x''' for state [x, x', x''] at time `t_s` with `d_p` = D^p x there.
    pub fn jerk(&self, x: &[f64; 3], d_p: f64, t_s: f64) -> f64 {
        let [x0, x1, x2] = *x;
        let w2 = self.omega * self.omega;
        let excitation = self.c * x0 * (self.big_omega_rad_s() * t_s).cos();
        let nonlinear = self.k * x0.powi(3) + self.h * x1.powi(3) + self.h2 * x1 * x1.abs();
        -self.alpha * x2
            - w2 * x1
            - self.alpha * w2 * x0
            - self.epsilon * (nonlinear + self.delta_p * d_p - excitation)
    }

    /// Period 2π/(Ω/2) of the locked response (s).
    pub fn response_period_s(&self) -> f64 {
        4.0 * PI / self.big_omega_rad_s()
    }
}

/// Seed 003's oscillator, one RK4 tick at a time.
#[derive(Debug)]
pub struct ThirdOrder {
    params: ThirdOrderParams,
    step_s: f64,
    steps: u64,
    /// [x, x', x''].
    state: [f64; 3],
    frac: StagedOperator,
}

impl ThirdOrder {
    /// An oscillator starting from `x0` = [x, x', x''] at t = 0 with step `h` (s);
    /// `make_operator` builds D^p from the validated (p, h).
    pub fn new(
        params: ThirdOrderParams,
        h: f64,
        x0: [f64; 3],
        make_operator: impl FnOnce(OperatorParams) -> Result<Box<dyn FractionalOperator>, ParamError>,
    ) -> Result<Self, ParamError> {
        params.validate()?;
        for (field, v) in [("x0", x0[0]), ("dx0", x0[1]), ("ddx0", x0[2])] {
            ranges::OSCILLATOR_STATE.check(OWNER, field, v)?;
        }
        let op_params = OperatorParams::new(OWNER, params.p, h)?;
        let mut frac = StagedOperator::new(make_operator(op_params)?, h, OWNER, "operator")?;
        frac.start(Sample { value: x0[0], rate: x0[1], accel: x0[2] });
        Ok(Self { params, step_s: h, steps: 0, state: x0, frac })
    }

    /// As [`ThirdOrder::new`] with the full-memory [`L1Caputo`] operator.
    pub fn with_l1(params: ThirdOrderParams, h: f64, x0: [f64; 3]) -> Result<Self, ParamError> {
        Self::new(params, h, x0, |p| Ok(Box::new(L1Caputo::new(p)) as Box<dyn FractionalOperator>))
    }

    /// Advances one tick from t_i to t_i + h.
    pub fn step(&mut self) {
        let (h, t0, p) = (self.step_s, self.time_s(), self.params);
        let frac = &self.frac;
        let x1 = rk4_step(h, &self.state, |theta, x| {
            let d = frac.stage_sample(theta, Sample { value: x[0], rate: x[1], accel: x[2] });
            [x[1], x[2], p.jerk(x, d, t0 + theta * h)]
        });
        let sample = Sample { value: x1[0], rate: x1[1], accel: x1[2] };
        let d = frac.stage_sample(1.0, sample);
        self.frac.commit(sample, d);
        self.state = x1;
        self.steps += 1;
    }

    /// State [x, x', x''] at [`ThirdOrder::time_s`].
    pub fn state(&self) -> [f64; 3] {
        self.state
    }

    /// D^p x at the committed point.
    pub fn fractional_term(&self) -> f64 {
        self.frac.current()
    }

    /// Simulation time steps·h (s).
    pub fn time_s(&self) -> f64 {
        self.steps as f64 * self.step_s
    }

    /// The parameters.
    pub fn params(&self) -> &ThirdOrderParams {
        &self.params
    }

    /// Bytes held by the model and its operator (heap included).
    pub fn memory_bytes(&self) -> usize {
        core::mem::size_of::<Self>() + self.frac.memory_bytes()
    }
}

impl Model for ThirdOrder {
    type Params = ThirdOrderParams;
    const NAME: &'static str = OWNER;
    const OUTPUTS: &'static [&'static str] = &["x", "dx", "ddx"];
    const STATE_LEN: usize = 3;

    fn validate(params: &ThirdOrderParams, _step_s: f64) -> Result<(), ParamError> {
        params.validate()?;
        for (field, v) in [("x0", params.x0[0]), ("dx0", params.x0[1]), ("ddx0", params.x0[2])] {
            ranges::OSCILLATOR_STATE.check(OWNER, field, v)?;
        }
        Ok(())
    }

    fn build(params: &ThirdOrderParams, ctx: &BuildContext) -> Result<Self, ParamError> {
        Self::new(*params, ctx.step_s, params.x0, |p| ctx.operator(p))
    }

    fn step(&mut self, _inputs: &TickInputs) -> Result<(), ParamError> {
        ThirdOrder::step(self);
        Ok(())
    }

    fn outputs(&self, out: &mut [f64]) {
        out[..3].copy_from_slice(&self.state);
    }

    fn memory(params: &ThirdOrderParams, ctx: &BuildContext) -> FractionalMemory {
        operator_memory(params.p, ctx)
    }
}
