//! The fast L1 scheme (Jiang, Zhang, Zhang & Zhang 2017): the same piecewise-linear L1
//! discretisation as [`super::L1Caputo`], with bounded cost and memory.
//!
//! At t = t_n + θh the Caputo integral (1/Γ(1−α)) ∫₀ᵗ ḟ(τ)(t − τ)^(−α) dτ of the
//! piecewise-linear interpolant splits into
//! - the local part — the last committed interval [t_{n−1}, t_n] and the candidate interval
//!   [t_n, t_n + θh] — integrated exactly with L1's weights, and
//! - the history [0, t_{n−1}], where t − τ ≥ (1 + θ)h ≥ h, integrated exactly against the
//!   sum-of-exponentials kernel Σᵢ wᵢ e^(−sᵢ(t−τ)) ≈ t^(−α)/Γ(1−α) ([`SoeKernel`]).
//!
//! Each exponential mode keeps Vᵢ = wᵢ ∫₀^{t_{n−1}} ḟ(τ) e^(−sᵢ(t_n − τ)) dτ, updated per push by
//! Vᵢ ← e^(−sᵢh) (Vᵢ + wᵢ φᵢ d), with d the increment of the interval leaving the local part and
//! φᵢ = (1 − e^(−sᵢh))/(sᵢh) the exact integral of a linear piece against the exponential. An
//! evaluation at θ reads Σᵢ Vᵢ e^(−sᵢθh). Per-step cost O(N_exp), no allocation after
//! construction. The difference from full-memory L1 is bounded by ε times the history's
//! magnitude (the SOE's relative kernel error ε on [h, T_max]).

use super::dot::dot;
use super::soe::{SoeConfig, SoeKernel};
use super::{Definition, FractionalOperator, OperatorParams, Sample};
use crate::error::ParamError;
use crate::special::gamma;

/// Config section name used in this operator's validation errors.
const OWNER: &str = "fast_l1";

/// Bounded-memory L1 operator for the Caputo derivative, or its Riemann–Liouville variant
/// (Caputo + f(0) t^(−α)/Γ(1−α), which seed 000's formula computes).
#[derive(Debug, Clone)]
pub struct FastL1 {
    params: OperatorParams,
    definition: Definition,
    n_exp: usize,
    /// h^(−α)/Γ(2−α): L1's scale.
    scale: f64,
    /// 1/Γ(1−α): the Riemann–Liouville term's coefficient.
    rl_coefficient: f64,
    /// Local weights (1+θ)^(1−α) − θ^(1−α) at θ = 0, ½, 1, and ½^(−α).
    local_weight_0: f64,
    local_weight_half: f64,
    local_weight_1: f64,
    candidate_weight_half: f64,
    /// Number of committed samples.
    len: usize,
    /// f(0) (for the Riemann–Liouville term).
    first: f64,
    /// f_n, the last committed value.
    last: f64,
    /// d = f_n − f_{n−1}, the local interval's increment (0 while len < 2).
    last_increment: f64,
    /// Mode rates sᵢ (1/s), for evaluations at general θ.
    rates: Vec<f64>,
    /// e^(−sᵢh).
    decay: Vec<f64>,
    /// e^(−sᵢh/2).
    decay_half: Vec<f64>,
    /// wᵢ φᵢ e^(−sᵢh): how an increment enters mode i.
    inject: Vec<f64>,
    /// Vᵢ: the history of mode i, propagated to t_n.
    history: Vec<f64>,
}

impl FastL1 {
    /// Fast L1 for the Caputo derivative of order α on step h, kernel accuracy `soe`.
    pub fn caputo(params: OperatorParams, soe: SoeConfig) -> Result<Self, ParamError> {
        Self::new(params, Definition::Caputo, soe)
    }

    /// Fast L1 for the Riemann–Liouville derivative (Caputo + f(0) t^(−α)/Γ(1−α)); at t = 0
    /// that singular term is left out (the result is the Caputo value, 0).
    pub fn riemann_liouville(params: OperatorParams, soe: SoeConfig) -> Result<Self, ParamError> {
        Self::new(params, Definition::RiemannLiouville, soe)
    }

    /// Fast L1 computing `definition`; validates the SOE settings against h.
    pub fn new(params: OperatorParams, definition: Definition, soe: SoeConfig) -> Result<Self, ParamError> {
        let OperatorParams { alpha, h } = params;
        let kernel = SoeKernel::derivative_kernel(OWNER, alpha, h, soe)?;
        let p = 1.0 - alpha;
        let rates = kernel.rates().to_vec();
        let decay: Vec<f64> = rates.iter().map(|s| (-s * h).exp()).collect();
        let decay_half = rates.iter().map(|s| (-0.5 * s * h).exp()).collect();
        let inject = kernel
            .weights()
            .iter()
            .zip(&rates)
            .zip(&decay)
            .map(|((w, s), e)| {
                let sh = s * h;
                // φ = (1 − e^(−sh))/(sh), via expm1 so that tiny sh keeps full precision.
                let phi = if sh > 0.0 { -(-sh).exp_m1() / sh } else { 1.0 };
                w * phi * e
            })
            .collect();
        Ok(Self {
            params,
            definition,
            n_exp: kernel.n_exp(),
            scale: h.powf(-alpha) / gamma(2.0 - alpha),
            rl_coefficient: 1.0 / gamma(1.0 - alpha),
            local_weight_0: 1.0,
            local_weight_half: 1.5_f64.powf(p) - 0.5_f64.powf(p),
            local_weight_1: 2.0_f64.powf(p) - 1.0,
            candidate_weight_half: 0.5_f64.powf(-alpha),
            len: 0,
            first: 0.0,
            last: 0.0,
            last_increment: 0.0,
            history: vec![0.0; rates.len()],
            rates,
            decay,
            decay_half,
            inject,
        })
    }

    /// Number of exponential modes N_exp (chosen from ε, h and T_max).
    pub fn n_exp(&self) -> usize {
        self.n_exp
    }

    /// The history part Σᵢ Vᵢ e^(−sᵢθh), in units of D^α f (not multiplied by L1's scale).
    fn history_at(&self, theta: f64) -> f64 {
        if theta == 0.0 {
            self.history.iter().sum()
        } else if theta == 1.0 {
            dot(&self.history, &self.decay)
        } else if theta == 0.5 {
            dot(&self.history, &self.decay_half)
        } else {
            let th = theta * self.params.h;
            self.history.iter().zip(&self.rates).map(|(v, s)| v * (-s * th).exp()).sum()
        }
    }

    /// L1's local weights at θ: ((1+θ)^(1−α) − θ^(1−α), θ^(−α)).
    fn local_weights(&self, theta: f64) -> (f64, f64) {
        if theta == 0.0 {
            (self.local_weight_0, 0.0)
        } else if theta == 1.0 {
            (self.local_weight_1, 1.0)
        } else if theta == 0.5 {
            (self.local_weight_half, self.candidate_weight_half)
        } else {
            let p = 1.0 - self.params.alpha;
            ((1.0 + theta).powf(p) - theta.powf(p), theta.powf(-self.params.alpha))
        }
    }
}

impl FractionalOperator for FastL1 {
    fn order(&self) -> f64 {
        self.params.alpha
    }

    fn step_size(&self) -> f64 {
        self.params.h
    }

    fn definition(&self) -> Definition {
        self.definition
    }

    fn len(&self) -> usize {
        self.len
    }

    fn evaluate(&self, theta: f64, at: Sample) -> f64 {
        if self.len == 0 {
            return 0.0;
        }
        let theta = theta.clamp(0.0, 1.0);
        let (w_last, w_candidate) = self.local_weights(theta);
        let mut local = self.last_increment * w_last;
        if theta > 0.0 {
            local += (at.value - self.last) * w_candidate;
        }
        let mut value = self.scale * local + self.history_at(theta);
        if self.definition == Definition::RiemannLiouville {
            let t = ((self.len - 1) as f64 + theta) * self.params.h;
            if t > 0.0 {
                value += self.first * self.rl_coefficient * t.powf(-self.params.alpha);
            }
        }
        value
    }

    fn push(&mut self, sample: Sample) {
        if self.len == 0 {
            self.first = sample.value;
        } else {
            // The current local interval moves into the history; the new one becomes local.
            let d = self.last_increment;
            for ((v, e), b) in self.history.iter_mut().zip(&self.decay).zip(&self.inject) {
                *v = e * *v + b * d;
            }
            self.last_increment = sample.value - self.last;
        }
        self.last = sample.value;
        self.len += 1;
    }

    fn reset(&mut self) {
        self.len = 0;
        self.first = 0.0;
        self.last = 0.0;
        self.last_increment = 0.0;
        self.history.iter_mut().for_each(|v| *v = 0.0);
    }

    fn memory_bytes(&self) -> usize {
        core::mem::size_of::<Self>()
            + 8 * (self.rates.capacity()
                + self.decay.capacity()
                + self.decay_half.capacity()
                + self.inject.capacity()
                + self.history.capacity())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// L1 is exact on linear functions (ḟ constant); the fast one only adds the kernel error,
    /// ≤ ε = 1e-8 relative to the history's magnitude (here ~ the value itself).
    #[test]
    fn exact_on_linear_functions_up_to_kernel_error() {
        let (alpha, h) = (0.4, 0.01);
        let params = OperatorParams::new("test", alpha, h).unwrap();
        let mut op = FastL1::caputo(params, SoeConfig::default()).unwrap();
        for i in 0..2000 {
            op.push(Sample::value(f64::from(i) * h));
        }
        let t_n = 1999.0 * h;
        for theta in [0.0, 0.3, 0.5, 1.0] {
            let t = t_n + theta * h;
            let got = op.evaluate(theta, Sample::value(t));
            let want = t.powf(1.0 - alpha) / gamma(2.0 - alpha);
            assert!(((got - want) / want).abs() < 1e-8, "theta {theta}: {got} vs {want}");
        }
    }
}
