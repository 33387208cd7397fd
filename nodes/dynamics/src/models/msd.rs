//! Mass–spring–damper of seed 001 (DESIGN §4.3): m ÿ + d ẏ + k y = u, state x = [y, ẏ].
//!
//! The model steps one tick of length h at a time with classical RK4 while the force u is held
//! constant over the tick (zero-order hold, as a sampled controller applies it). For this linear
//! plant RK4 is the degree-4 Taylor polynomial of the exact transition, so the per-tick error is
//! O((ω h)⁵) with ω = √(k/m) or d/m, whichever is larger.

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use super::model::{BuildContext, FractionalMemory, Model, TickInputs};
use crate::control::StateSpace;
use crate::error::{require_finite, require_positive, ParamError};
use crate::ranges;

/// Configuration section / error owner name.
const OWNER: &str = "msd";
pub use crate::ranges::{MAX_MASS_KG, MIN_MASS_KG};

/// Physical parameters (SI units).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MsdParams {
    /// Mass m (kg), in [[`MIN_MASS_KG`], [`MAX_MASS_KG`]] = [1e-9, 1e9].
    pub m: f64,
    /// Spring stiffness k (N/m), in [0, [`crate::ranges::MAX_STIFFNESS_N_PER_M`]] = [0, 1e12].
    pub k: f64,
    /// Viscous damping d (N·s/m), in [0, [`crate::ranges::MAX_DAMPING_N_S_PER_M`]] = [0, 1e12].
    pub d: f64,
    /// Initial position y(0) (m), |y0| ≤ [`crate::ranges::MAX_POSITION_M`] = 1e6 (seed 001's
    /// Fig. 5 starts at 1).
    pub y0: f64,
    /// Initial velocity ẏ(0) (m/s), |dy0| ≤ [`crate::ranges::MAX_VELOCITY_M_PER_S`] = 1e6.
    pub dy0: f64,
}

impl Default for MsdParams {
    /// Seed 001: m = 1 kg, k = 1 N/m, d = 2 N·s/m (critically damped, double pole at −1), at rest.
    fn default() -> Self {
        Self { m: 1.0, k: 1.0, d: 2.0, y0: 0.0, dy0: 0.0 }
    }
}

impl MsdParams {
    /// Rejects any field outside its range ([`crate::ranges`]; NaN and ±∞ included), naming
    /// the field (owner `msd`).
    pub fn validate(&self) -> Result<(), ParamError> {
        ranges::MASS_KG.check(OWNER, "m", self.m)?;
        ranges::STIFFNESS_N_PER_M.check(OWNER, "k", self.k)?;
        ranges::DAMPING_N_S_PER_M.check(OWNER, "d", self.d)?;
        ranges::POSITION_M.check(OWNER, "y0", self.y0)?;
        ranges::VELOCITY_M_PER_S.check(OWNER, "dy0", self.dy0)?;
        Ok(())
    }

    /// State-space model for control design: A = [[0, 1], [−k/m, −d/m]], B = [0, 1/m]ᵀ,
    /// C = [1, 0] (position output), D = 0. Validates first.
    pub fn state_space(&self) -> Result<StateSpace, ParamError> {
        self.validate()?;
        Ok(state_space_of(self))
    }

    /// Acceleration ÿ = (u − d ẏ − k y)/m.
    pub fn acceleration(&self, y: f64, dy: f64, u: f64) -> f64 {
        (u - self.d * dy - self.k * y) / self.m
    }
}

/// A running mass–spring–damper, advanced one tick at a time.
#[derive(Debug, Clone, PartialEq)]
pub struct Msd {
    params: MsdParams,
    step_s: f64,
    ticks: u64,
    y: f64,
    dy: f64,
    u: f64,
    /// The reference of the last tick stepped through [`Model::step`] (m), for its outputs.
    reference: f64,
}

impl Msd {
    /// A model at its initial state (y0, dy0; u = 0, t = 0) with tick length `step_s` (s, > 0).
    pub fn new(params: MsdParams, step_s: f64) -> Result<Self, ParamError> {
        params.validate()?;
        require_positive(OWNER, "step_s", step_s)?;
        Ok(Self { params, step_s, ticks: 0, y: params.y0, dy: params.dy0, u: 0.0, reference: 0.0 })
    }

    /// Sets the state (y in m, ẏ in m/s); both must be finite.
    pub fn set_state(&mut self, y: f64, dy: f64) -> Result<(), ParamError> {
        self.y = require_finite(OWNER, "y", y)?;
        self.dy = require_finite(OWNER, "dy", dy)?;
        Ok(())
    }

    /// The parameters.
    pub fn params(&self) -> &MsdParams {
        &self.params
    }

    /// The state-space model of these (validated) parameters.
    pub fn state_space(&self) -> StateSpace {
        state_space_of(&self.params)
    }

    /// Tick length h (s).
    pub fn step_size(&self) -> f64 {
        self.step_s
    }

    /// Ticks taken since construction.
    pub fn ticks(&self) -> u64 {
        self.ticks
    }

    /// Simulation time t = ticks·h (s).
    pub fn time(&self) -> f64 {
        self.ticks as f64 * self.step_s
    }

    /// Position y (m).
    pub fn y(&self) -> f64 {
        self.y
    }

    /// Velocity ẏ (m/s).
    pub fn dy(&self) -> f64 {
        self.dy
    }

    /// The force held over the last tick (N).
    pub fn input(&self) -> f64 {
        self.u
    }

    /// Acceleration ÿ (m/s²) at the current state under the last held force.
    pub fn acceleration(&self) -> f64 {
        self.params.acceleration(self.y, self.dy, self.u)
    }

    /// State vector [y, ẏ].
    pub fn state(&self) -> [f64; 2] {
        [self.y, self.dy]
    }

    /// Advances one tick with force `u` (N) held constant over it (RK4). Errors, leaving the
    /// state unchanged, if `u` is not finite.
    pub fn step(&mut self, u: f64) -> Result<(), ParamError> {
        let u = require_finite(OWNER, "u", u)?;
        let p = self.params;
        let h = self.step_s;
        let f = |y: f64, v: f64| (v, p.acceleration(y, v, u));
        let (y, v) = (self.y, self.dy);
        let (k1y, k1v) = f(y, v);
        let (k2y, k2v) = f(y + 0.5 * h * k1y, v + 0.5 * h * k1v);
        let (k3y, k3v) = f(y + 0.5 * h * k2y, v + 0.5 * h * k2v);
        let (k4y, k4v) = f(y + h * k3y, v + h * k3v);
        self.y = y + h / 6.0 * (k1y + 2.0 * k2y + 2.0 * k3y + k4y);
        self.dy = v + h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
        self.u = u;
        self.ticks += 1;
        Ok(())
    }
}

/// (A, B, C, D) of already validated parameters.
fn state_space_of(p: &MsdParams) -> StateSpace {
    let (m, k, d) = (p.m, p.k, p.d);
    StateSpace {
        a: DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -k / m, -d / m]),
        b: DMatrix::from_row_slice(2, 1, &[0.0, 1.0 / m]),
        c: DMatrix::from_row_slice(1, 2, &[1.0, 0.0]),
        d: DMatrix::zeros(1, 1),
    }
}

impl Model for Msd {
    type Params = MsdParams;
    const NAME: &'static str = OWNER;
    const INPUTS: usize = 1;
    const OUTPUTS: &'static [&'static str] = &["y", "dy", "u", "r"];
    const STATE_LEN: usize = 2;

    fn validate(params: &MsdParams, _step_s: f64) -> Result<(), ParamError> {
        params.validate()
    }

    fn build(params: &MsdParams, ctx: &BuildContext) -> Result<Self, ParamError> {
        Self::new(*params, ctx.step_s)
    }

    /// Steps with force u1; keeps the tick's reference for the outputs.
    fn step(&mut self, inputs: &TickInputs) -> Result<(), ParamError> {
        Msd::step(self, inputs.forces[0])?;
        self.reference = inputs.reference;
        Ok(())
    }

    fn outputs(&self, out: &mut [f64]) {
        out[..4].copy_from_slice(&[self.y, self.dy, self.u, self.reference]);
    }

    fn memory(_params: &MsdParams, _ctx: &BuildContext) -> FractionalMemory {
        FractionalMemory::IntegerOrder
    }
}
