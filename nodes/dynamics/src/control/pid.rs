//! Discrete PID controller with a filtered derivative, output limits and anti-windup — the
//! seed-001 baseline (Kp = 10, Ki = 5, Kd = 2).
//!
//! Continuous form (parallel, as Simulink's PID block):
//! u = Kp e + Ki ∫e dt + Kd · N s/(s + N) · e, with derivative filter coefficient N (1/s,
//! Simulink's default 100). Discretised per tick of length h:
//! - integral term I (held as Ki∫e, so retuning Ki does not jump the output): forward Euler,
//!   I ← I + h·Ki·e after the output is formed (Simulink's default integrator method);
//! - derivative: backward Euler of the filter, D_k = (D_{k−1} + Kd N (s_k − s_{k−1}))/(1 + N h),
//!   unconditionally stable for any N h and with the exact impulse area: a unit step in s gives
//!   Σ D_k h = Kd, the continuous filter's area. s is the error or −y (derivative on
//!   measurement, no kick on reference steps). After `reset` the previous s is 0, so the first
//!   tick sees the step from 0, like the continuous filter starting at rest.
//! - u = clamp(v, u_min, u_max) with v = Kp e + I + D.
//!
//! Anti-windup: **clamping** (conditional integration — skip the integral update when the output
//! is saturated and the error would push it further out) or **back-calculation**
//! (I ← I + h (Ki e + K_b (u − v))).

use serde::{Deserialize, Serialize};

use crate::error::ParamError;
use crate::ranges;

use super::error::ControlError;

/// What the derivative acts on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum DerivativeOn {
    /// The error e = r − y (Simulink's PID block; kicks on reference steps).
    #[default]
    Error,
    /// The negated measurement −y (no derivative kick when r steps).
    Measurement,
}

/// How the integral is kept from winding up while the output is saturated.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum AntiWindup {
    /// No protection: the integral keeps accumulating in saturation.
    None,
    /// Conditional integration: stop integrating while saturated in the error's direction.
    #[default]
    Clamping,
    /// Back-calculation with tracking gain `kb` (1/s): I' = Ki e + kb (u − v).
    BackCalculation {
        /// Tracking gain K_b (1/s), > 0; a common choice is Ki/Kp or 1/√(Ti Td).
        kb: f64,
    },
}

/// PID parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PidParams {
    /// Proportional gain Kp, |Kp| ≤ 1e12 ([`ranges::PID_KP`]).
    pub kp: f64,
    /// Integral gain Ki (1/s), |Ki| ≤ 1e12 ([`ranges::PID_KI`]).
    pub ki: f64,
    /// Derivative gain Kd (s), |Kd| ≤ 1e12 ([`ranges::PID_KD`]).
    pub kd: f64,
    /// Derivative filter coefficient N (1/s), in [1e-6, 1e6] ([`ranges::RATE_PER_S`]); the
    /// filter pole is at s = −N.
    pub filter_n: f64,
    /// Lower output limit, |u_min| ≤ 1e12 ([`ranges::FORCE_N`]), or `None` for no limit.
    pub u_min: Option<f64>,
    /// Upper output limit, |u_max| ≤ 1e12, or `None` for no limit.
    pub u_max: Option<f64>,
    /// What the derivative acts on.
    pub derivative_on: DerivativeOn,
    /// Anti-windup scheme (only acts when a limit is set).
    pub anti_windup: AntiWindup,
}

/// Simulink's default derivative filter coefficient N (1/s).
pub const SIMULINK_DEFAULT_FILTER_N: f64 = 100.0;

impl Default for PidParams {
    /// Seed 001's baseline: Kp = 10, Ki = 5, Kd = 2, N = 100, no limits, derivative on error.
    fn default() -> Self {
        Self {
            kp: 10.0,
            ki: 5.0,
            kd: 2.0,
            filter_n: SIMULINK_DEFAULT_FILTER_N,
            u_min: None,
            u_max: None,
            derivative_on: DerivativeOn::Error,
            anti_windup: AntiWindup::Clamping,
        }
    }
}

impl PidParams {
    /// Checks every field against its range (owner `pid`, [`crate::ranges`]): gains
    /// |K| ≤ 1e12, N in [1e-6, 1e6] 1/s, limits |u| ≤ 1e12 with u_min < u_max, back-calculation
    /// gain in [1e-6, 1e6] 1/s.
    pub fn validate(&self) -> Result<(), ParamError> {
        ranges::PID_KP.check("pid", "kp", self.kp)?;
        ranges::PID_KI.check("pid", "ki", self.ki)?;
        ranges::PID_KD.check("pid", "kd", self.kd)?;
        ranges::RATE_PER_S.check("pid", "filter_n", self.filter_n)?;
        if let Some(lo) = self.u_min {
            ranges::FORCE_N.check("pid", "u_min", lo)?;
        }
        if let Some(hi) = self.u_max {
            ranges::FORCE_N.check("pid", "u_max", hi)?;
        }
        if let (Some(lo), Some(hi)) = (self.u_min, self.u_max) {
            if lo >= hi {
                return Err(ParamError::new("pid", "u_max", hi, "must be > u_min"));
            }
        }
        if let AntiWindup::BackCalculation { kb } = self.anti_windup {
            ranges::RATE_PER_S.check("pid", "anti_windup.kb", kb)?;
        }
        Ok(())
    }
}

/// A running PID controller.
#[derive(Debug, Clone, PartialEq)]
pub struct Pid {
    params: PidParams,
    integral: f64,
    derivative: f64,
    prev_signal: f64,
    last_output: f64,
    saturated: bool,
}

impl Pid {
    /// A controller at rest (integral 0, derivative filter 0) after validating `params`.
    pub fn new(params: PidParams) -> Result<Self, ParamError> {
        params.validate()?;
        Ok(Self {
            params,
            integral: 0.0,
            derivative: 0.0,
            prev_signal: 0.0,
            last_output: 0.0,
            saturated: false,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &PidParams {
        &self.params
    }

    /// New gains and limits from the next update on, keeping the integral term I (held as
    /// Ki ∫e dt, so a new Ki takes effect without a jump of the output), the derivative filter
    /// and the previous sample: a bumpless change while running.
    pub fn retune(&mut self, params: PidParams) -> Result<(), ParamError> {
        params.validate()?;
        self.params = params;
        Ok(())
    }

    /// Returns to rest: integral, derivative filter and previous sample cleared.
    pub fn reset(&mut self) {
        self.integral = 0.0;
        self.derivative = 0.0;
        self.prev_signal = 0.0;
        self.last_output = 0.0;
        self.saturated = false;
    }

    /// The integral term I = Ki ∫e dt as held now.
    pub fn integral(&self) -> f64 {
        self.integral
    }

    /// The filtered derivative term D as of the last update.
    pub fn derivative(&self) -> f64 {
        self.derivative
    }

    /// The last output u.
    pub fn last_output(&self) -> f64 {
        self.last_output
    }

    /// Whether the last output was limited.
    pub fn saturated(&self) -> bool {
        self.saturated
    }

    /// One tick for reference `r` and measurement `y` over `dt_s` seconds; returns u to hold
    /// over the coming tick. Errors (state unchanged) if `dt_s` is not finite and > 0 or r, y are
    /// not finite.
    pub fn update(&mut self, r: f64, y: f64, dt_s: f64) -> Result<f64, ControlError> {
        if !(r.is_finite() && y.is_finite()) {
            return Err(ControlError::NonFinite { what: "PID reference or measurement" });
        }
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return Err(ControlError::InvalidTimeStep { dt_s });
        }
        let p = self.params;
        let e = r - y;
        let signal = match p.derivative_on {
            DerivativeOn::Error => e,
            DerivativeOn::Measurement => -y,
        };
        let n_h = p.filter_n * dt_s;
        self.derivative = (self.derivative + p.kd * p.filter_n * (signal - self.prev_signal)) / (1.0 + n_h);
        self.prev_signal = signal;
        let v = p.kp * e + self.integral + self.derivative;
        let u = clamp(v, p.u_min, p.u_max);
        self.saturated = u != v;
        match p.anti_windup {
            AntiWindup::Clamping if self.saturated && (v - u) * (p.ki * e) > 0.0 => {}
            AntiWindup::BackCalculation { kb } => self.integral += dt_s * (p.ki * e + kb * (u - v)),
            _ => self.integral += dt_s * p.ki * e,
        }
        self.last_output = u;
        Ok(u)
    }

    /// As [`Pid::update`] with the error e given directly (r = e, y = 0). With derivative on
    /// measurement this differentiates 0, i.e. gives a PI controller.
    pub fn update_error(&mut self, e: f64, dt_s: f64) -> Result<f64, ControlError> {
        self.update(e, 0.0, dt_s)
    }
}

/// `v` limited to the optional bounds.
fn clamp(v: f64, lo: Option<f64>, hi: Option<f64>) -> f64 {
    let v = lo.map_or(v, |lo| v.max(lo));
    hi.map_or(v, |hi| v.min(hi))
}
