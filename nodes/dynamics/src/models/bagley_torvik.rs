//! The Bagley–Torvik oscillator: m ÿ + c D^β y + k y = f(t), 1 < β < 2 (β = 3/2 for the
//! viscoelastic plate of Bagley & Torvik, J. Rheol. 27 (1983)), driven by f = F₀ sin(ω t).
//!
//! D^β is the Caputo derivative, taken as D^(β−1) of the velocity: D^β y = D^(β−1) ẏ. The state
//! x = [y, ẏ] is stepped one tick at a time with RK4, D^(β−1) ẏ by the scenario's fractional
//! operator evaluated at every stage (as the half-car's tyres). Its steady state is the
//! frequency response H(iω) = 1/(k − mω² + c (iω)^β) ([`BagleyTorvikParams::response`]).

use nalgebra::Complex;

use super::model::{operator_memory, BuildContext, FractionalMemory, Model, TickInputs};
use super::staged_operator::StagedOperator;
use crate::error::ParamError;
use crate::fractional::{OperatorParams, Sample};
use crate::integrators::rk4_step;
use crate::ranges;

/// Configuration section / error owner name.
const OWNER: &str = "bagley_torvik";
/// Largest ω·h accepted in a scenario: 20 ticks per forcing period.
pub const MAX_OMEGA_TIMES_STEP: f64 = core::f64::consts::PI / 10.0;

/// Parameters (SI units); `Default` is the benchmark m = 1, c = 0.5, k = 0.5, β = 3/2, driven
/// by 1 N at 1 rad/s from rest.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BagleyTorvikParams {
    /// Mass m (kg), in [1e-9, 1e9] ([`ranges::MASS_KG`]).
    pub m: f64,
    /// Fractional damping c (N·s^β/m), in [0, 1e12] ([`ranges::FRACTIONAL_DAMPING`]).
    pub c: f64,
    /// Stiffness k (N/m), in [0, 1e12] ([`ranges::STIFFNESS_N_PER_M`]).
    pub k: f64,
    /// Order β of the damping derivative, in [1.000001, 1.999999]
    /// ([`ranges::BAGLEY_TORVIK_ORDER`] ⊂ (1, 2)).
    pub order: f64,
    /// Forcing amplitude F₀ (N), |F₀| ≤ 1e12 ([`ranges::FORCE_N`]).
    pub force_n: f64,
    /// Forcing angular frequency ω (rad/s), in [0, 1e6] ([`ranges::FORCING_FREQUENCY_RAD_S`];
    /// a scenario's also at most [`MAX_OMEGA_TIMES_STEP`]/h).
    pub omega_rad_s: f64,
    /// Initial position y(0) (m), |y0| ≤ 1e6 ([`ranges::POSITION_M`]).
    pub y0: f64,
    /// Initial velocity ẏ(0) (m/s), |dy0| ≤ 1e6 ([`ranges::VELOCITY_M_PER_S`]).
    pub dy0: f64,
}

impl Default for BagleyTorvikParams {
    fn default() -> Self {
        Self { m: 1.0, c: 0.5, k: 0.5, order: 1.5, force_n: 1.0, omega_rad_s: 1.0, y0: 0.0, dy0: 0.0 }
    }
}

impl BagleyTorvikParams {
    /// Every field in its range ([`crate::ranges`]; NaN and ±∞ never), naming the first
    /// offending one.
    pub fn validate(&self) -> Result<(), ParamError> {
        ranges::MASS_KG.check(OWNER, "m", self.m)?;
        ranges::FRACTIONAL_DAMPING.check(OWNER, "c", self.c)?;
        ranges::STIFFNESS_N_PER_M.check(OWNER, "k", self.k)?;
        ranges::FORCING_FREQUENCY_RAD_S.check(OWNER, "omega_rad_s", self.omega_rad_s)?;
        ranges::FORCE_N.check(OWNER, "force_n", self.force_n)?;
        ranges::POSITION_M.check(OWNER, "y0", self.y0)?;
        ranges::VELOCITY_M_PER_S.check(OWNER, "dy0", self.dy0)?;
        ranges::BAGLEY_TORVIK_ORDER.check(OWNER, "order", self.order)?;
        Ok(())
    }

    /// The frequency response H(iω) = 1/(k − mω² + c (iω)^β) at ω (rad/s): the steady-state
    /// y per newton of forcing, as a complex number (|H| the amplitude, arg H the phase).
    pub fn response(&self, omega_rad_s: f64) -> Complex<f64> {
        let i_omega_pow =
            Complex::from_polar(omega_rad_s.powf(self.order), self.order * core::f64::consts::FRAC_PI_2);
        let denominator =
            Complex::new(self.k - self.m * omega_rad_s * omega_rad_s, 0.0) + i_omega_pow * self.c;
        Complex::new(1.0, 0.0) / denominator
    }

    /// The forcing f(t) = F₀ sin(ω t) (N).
    pub fn force(&self, t_s: f64) -> f64 {
        self.force_n * (self.omega_rad_s * t_s).sin()
    }

    /// Acceleration ÿ = (f − c·d − k y)/m for the fractional term d = D^(β−1) ẏ.
    pub fn acceleration(&self, y: f64, d: f64, f: f64) -> f64 {
        (f - self.c * d - self.k * y) / self.m
    }
}

/// A running Bagley–Torvik oscillator.
#[derive(Debug)]
pub struct BagleyTorvik {
    params: BagleyTorvikParams,
    step_s: f64,
    steps: u64,
    /// [y, ẏ].
    state: [f64; 2],
    /// ÿ at the committed point.
    accel: f64,
    /// D^(β−1) of the velocity.
    damping: StagedOperator,
}

impl BagleyTorvik {
    /// The oscillator at (y0, dy0), t = 0, with tick `ctx.step_s` and the scenario's operator
    /// for D^(β−1).
    pub fn new(params: BagleyTorvikParams, ctx: &BuildContext) -> Result<Self, ParamError> {
        params.validate()?;
        let h = ctx.step_s;
        let op = ctx.operator(OperatorParams::new(OWNER, params.order - 1.0, h)?)?;
        let mut damping = StagedOperator::new(op, h, OWNER, "operator")?;
        let state = [params.y0, params.dy0];
        let accel = params.acceleration(state[0], 0.0, params.force(0.0));
        damping.start(Sample { value: state[1], rate: accel, accel: 0.0 });
        Ok(Self { params, step_s: h, steps: 0, state, accel, damping })
    }

    /// Advances one tick. The fractional operator's `rate` at a stage is ÿ with the damping of
    /// the last committed point (only seed 000's trapezoid reads it).
    pub fn step(&mut self) {
        let (h, t0, p) = (self.step_s, self.time_s(), self.params);
        let damping = &self.damping;
        let rate_guess = |x: &[f64; 2], t: f64| p.acceleration(x[0], damping.current(), p.force(t));
        let x1 = rk4_step(h, &self.state, |theta, x| {
            let t = t0 + theta * h;
            let d = damping.stage(theta, x[1], rate_guess(x, t));
            [x[1], p.acceleration(x[0], d, p.force(t))]
        });
        let t1 = t0 + h;
        let d = self.damping.at_end(x1[1], rate_guess(&x1, t1));
        let accel = p.acceleration(x1[0], d, p.force(t1));
        let jerk = (accel - self.accel) / h;
        self.damping.commit(Sample { value: x1[1], rate: accel, accel: jerk }, d);
        self.state = x1;
        self.accel = accel;
        self.steps += 1;
    }

    /// State [y, ẏ] (m, m/s).
    pub fn state(&self) -> [f64; 2] {
        self.state
    }

    /// Simulation time of the state, steps·h (s).
    pub fn time_s(&self) -> f64 {
        self.steps as f64 * self.step_s
    }

    /// The parameters.
    pub fn params(&self) -> &BagleyTorvikParams {
        &self.params
    }
}

impl Model for BagleyTorvik {
    type Params = BagleyTorvikParams;
    const NAME: &'static str = OWNER;
    const OUTPUTS: &'static [&'static str] = &["y", "dy", "ddy", "f"];
    const STATE_LEN: usize = 2;

    /// As [`BagleyTorvikParams::validate`], and ω at most [`MAX_OMEGA_TIMES_STEP`]/h (at least
    /// 20 ticks per forcing period).
    fn validate(params: &BagleyTorvikParams, step_s: f64) -> Result<(), ParamError> {
        params.validate()?;
        if params.omega_rad_s * step_s > MAX_OMEGA_TIMES_STEP {
            let reason = "must be at most π/(10 h): at least 20 ticks per forcing period";
            return Err(ParamError::new(OWNER, "omega_rad_s", params.omega_rad_s, reason));
        }
        Ok(())
    }

    fn build(params: &BagleyTorvikParams, ctx: &BuildContext) -> Result<Self, ParamError> {
        Self::new(*params, ctx)
    }

    fn step(&mut self, _inputs: &TickInputs) -> Result<(), ParamError> {
        BagleyTorvik::step(self);
        Ok(())
    }

    fn outputs(&self, out: &mut [f64]) {
        let f = self.params.force(self.time_s());
        out[..4].copy_from_slice(&[self.state[0], self.state[1], self.accel, f]);
    }

    fn memory(params: &BagleyTorvikParams, ctx: &BuildContext) -> FractionalMemory {
        operator_memory(params.order - 1.0, ctx)
    }
}
