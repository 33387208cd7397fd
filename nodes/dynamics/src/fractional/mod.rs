//! Fractional derivative operators D^α, 0 < α < 1, fed one step at a time.
//!
//! Every operator implements [`FractionalOperator`]: samples of the function are committed with
//! [`FractionalOperator::push`] at t₀, t₁ = h, …, and [`FractionalOperator::evaluate`] gives
//! D^α f at t_n + θh (θ ∈ [0, 1], t_n the last committed time) for a candidate value there,
//! without committing it — which is what an RK4 stage (seed 000, eqs. 30–33) needs.
//!
//! Which definition each operator computes is stated on it and returned by
//! [`FractionalOperator::definition`]: Caputo and Riemann–Liouville agree when f(0) = 0.

pub mod cfe;
mod dot;
pub mod fast_l1;
mod grunwald;
mod kind;
mod l1;
pub mod soe;
mod trapezoid;

pub use cfe::{CfeAlAlaoui, CfeCoefficientSet, CfeCoefficients, FirstOrderFilter};
pub use fast_l1::FastL1;
pub use grunwald::{grunwald_weight_ratio, GrunwaldLetnikov};
pub use kind::{build_operator, OperatorKind};
pub use l1::L1Caputo;
pub use trapezoid::{Seed000Trapezoid, TrapezoidVariant};

use crate::error::{require_fractional_order, require_positive, ParamError};

/// One sample of the function being differentiated. Operators that need derivatives of f
/// (seed 000's trapezoid formula uses ḟ and f̈) read `rate` and `accel`; the others ignore them.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Sample {
    /// f(t).
    pub value: f64,
    /// ḟ(t).
    pub rate: f64,
    /// f̈(t).
    pub accel: f64,
}

impl Sample {
    /// A sample carrying only the value (for operators that need nothing else).
    pub fn value(value: f64) -> Self {
        Self { value, rate: 0.0, accel: 0.0 }
    }
}

/// Which fractional derivative an operator approximates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Definition {
    /// Caputo: (1/Γ(1−α)) ∫₀ᵗ ḟ(τ)(t−τ)^(−α) dτ.
    Caputo,
    /// Riemann–Liouville: Caputo + f(0) t^(−α)/Γ(1−α).
    RiemannLiouville,
}

/// A fractional derivative operator D^α on a uniform grid of step h, fed one sample per step.
pub trait FractionalOperator: Send + core::fmt::Debug {
    /// The order α, in (0, 1).
    fn order(&self) -> f64;
    /// The grid step h (s).
    fn step_size(&self) -> f64;
    /// Which definition this operator computes.
    fn definition(&self) -> Definition;
    /// Number of committed samples (the last one is at t = (len − 1)·h).
    fn len(&self) -> usize;
    /// True when nothing has been committed yet.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// D^α f at t_n + θh, θ ∈ [0, 1], where t_n is the last committed time and `at` is the
    /// (candidate) sample of f there. θ = 0 gives the derivative at t_n (`at` should then equal
    /// the last committed sample). With nothing committed the result is 0.
    fn evaluate(&self, theta: f64, at: Sample) -> f64;
    /// Commits the sample at t = len·h.
    fn push(&mut self, sample: Sample);
    /// Forgets all history.
    fn reset(&mut self);
    /// Bytes of history and tables this operator holds (heap included).
    fn memory_bytes(&self) -> usize;
}

/// Validated (α, h) pair common to every operator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OperatorParams {
    /// Order α ∈ (0, 1).
    pub alpha: f64,
    /// Step h > 0 (s).
    pub h: f64,
}

impl OperatorParams {
    /// Validates α ∈ (0, 1) and h > 0 (both finite); `owner` names the configuration section.
    pub fn new(owner: &'static str, alpha: f64, h: f64) -> Result<Self, ParamError> {
        Ok(Self {
            alpha: require_fractional_order(owner, "alpha", alpha)?,
            h: require_positive(owner, "h", h)?,
        })
    }
}
