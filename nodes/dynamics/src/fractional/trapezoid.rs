//! Seed 000's trapezoid formula (eq. 7) for the Riemann–Liouville derivative, corrected per
//! DESIGN erratum 1, with its off-grid extension to t_n + θh.
//!
//! Derivation. Integrating seed 000's eq. 6 by parts (ḟ finite at 0) gives, for t > 0,
//!
//! D^α f(t) = f(0) t^(−α)/Γ(1−α) + [ḟ(0) t^(1−α) + ∫₀ᵗ f̈(τ)(t−τ)^(1−α) dτ] / Γ(2−α).
//!
//! The integrand g(τ) = f̈(τ)(t−τ)^(1−α) is integrated by the composite trapezoid rule on the
//! grid t₀ = 0, …, t_n, and, for t = t_n + θh, by one more trapezoid on the partial interval
//! [t_n, t] of width θh. Since g(t) = 0 the weights on g(t_j) are
//!
//! - n = 0: θh/2 on g(t₀);
//! - n ≥ 1: h/2 on g(t₀), h on g(t_j) for 0 < j < n, and (1 + θ)h/2 on g(t_n).
//!
//! At θ = 0 this is eq. 7 at t_n (with f̈ in the sum), at θ = 1 it is eq. 7 at t_{n+1}. The
//! candidate sample at t_n + θh never enters (its weight (t − τ)^(1−α) is zero), so the formula
//! is explicit: D^α f at any stage of a step depends only on the committed history.
//!
//! Accuracy: the integrand has a (t − τ)^(1−α) endpoint singularity, so by the generalised
//! Euler–Maclaurin expansion the rule is of order 2 − α for smooth f (measured in the tests).
//!
//! The formula as printed in seed 000 holds ḟ(t_j) instead of f̈(t_j) in the sum. It is
//! dimensionally inconsistent and disagrees with exact derivatives; it is offered only to reproduce
//! the paper verbatim ([`TrapezoidVariant::AsPrinted`]).

use super::{Definition, FractionalOperator, OperatorParams, Sample};
use crate::special::gamma;

/// Which version of seed 000's eq. 7 the sum uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TrapezoidVariant {
    /// The sum holds f̈(t_j) (DESIGN erratum 1): agrees with exact derivatives, order 2 − α.
    #[default]
    Corrected,
    /// The sum holds ḟ(t_j), as printed in the paper. WRONG: it does not converge to D^α f; use
    /// it only to reproduce the paper's numbers verbatim.
    AsPrinted,
}

/// Seed 000's trapezoid approximation of the Riemann–Liouville derivative (includes the
/// f(0) t^(−α)/Γ(1−α) term), full memory. Reads `Sample::value`, `rate` and `accel` of the first
/// sample, and `accel` (corrected) or `rate` (as printed) of every later one.
#[derive(Debug, Clone)]
pub struct Seed000Trapezoid {
    params: OperatorParams,
    variant: TrapezoidVariant,
    /// f(0).
    value0: f64,
    /// ḟ(0).
    rate0: f64,
    /// The factor of the sum at each committed t_j: f̈(t_0), then f̈(t_j) (corrected) or ḟ(t_j)
    /// (as printed) for j ≥ 1.
    terms: Vec<f64>,
    /// k^(1−α), k = 0..=len (θ = 0 uses index k, θ = 1 uses k + 1).
    powers_full: Vec<f64>,
    /// (k + ½)^(1−α), k = 0..len (θ = ½).
    powers_half: Vec<f64>,
    /// h^(1−α).
    h_pow: f64,
    /// 1/Γ(1−α).
    inv_gamma_1: f64,
    /// 1/Γ(2−α).
    inv_gamma_2: f64,
}

impl Seed000Trapezoid {
    /// A new operator of order α on step h using the given version of eq. 7.
    pub fn new(params: OperatorParams, variant: TrapezoidVariant) -> Self {
        let alpha = params.alpha;
        Self {
            params,
            variant,
            value0: 0.0,
            rate0: 0.0,
            terms: Vec::new(),
            powers_full: vec![0.0],
            powers_half: Vec::new(),
            h_pow: params.h.powf(1.0 - alpha),
            inv_gamma_1: 1.0 / gamma(1.0 - alpha),
            inv_gamma_2: 1.0 / gamma(2.0 - alpha),
        }
    }

    /// The version of eq. 7 this operator uses.
    pub fn variant(&self) -> TrapezoidVariant {
        self.variant
    }

    /// (k + θ)^(1−α) from the cached tables where possible.
    fn power(&self, theta: f64, k: usize) -> f64 {
        if theta == 0.0 {
            self.powers_full[k]
        } else if theta == 1.0 {
            self.powers_full[k + 1]
        } else if theta == 0.5 {
            self.powers_half[k]
        } else {
            (k as f64 + theta).powf(1.0 - self.params.alpha)
        }
    }
}

impl FractionalOperator for Seed000Trapezoid {
    fn order(&self) -> f64 {
        self.params.alpha
    }

    fn step_size(&self) -> f64 {
        self.params.h
    }

    fn definition(&self) -> Definition {
        Definition::RiemannLiouville
    }

    fn len(&self) -> usize {
        self.terms.len()
    }

    /// D^α f at t_n + θh. The candidate `at` is not used (see the module notes). At t = 0 the
    /// Riemann–Liouville term is singular: the result is 0 if f(0) = 0 and ±∞ otherwise.
    fn evaluate(&self, theta: f64, _at: Sample) -> f64 {
        if self.is_empty() {
            return 0.0;
        }
        let theta = theta.clamp(0.0, 1.0);
        let h = self.params.h;
        let n = self.terms.len() - 1;
        let t = (n as f64 + theta) * h;
        // Σ c_j f̈(t_j)(t − t_j)^(1−α) with (t − t_j)^(1−α) = h^(1−α)(n − j + θ)^(1−α); the
        // weights c_j are in units of h and h is applied once below.
        let mut sum = 0.0;
        if n == 0 {
            sum += 0.5 * theta * self.terms[0] * self.power(theta, 0);
        } else {
            sum += 0.5 * self.terms[0] * self.power(theta, n);
            for (j, term) in self.terms.iter().enumerate().take(n).skip(1) {
                sum += term * self.power(theta, n - j);
            }
            sum += 0.5 * (1.0 + theta) * self.terms[n] * self.power(theta, 0);
        }
        let caputo = (self.rate0 * t.powf(1.0 - self.params.alpha) + h * self.h_pow * sum) * self.inv_gamma_2;
        let initial = if self.value0 == 0.0 {
            0.0
        } else {
            self.value0 * t.powf(-self.params.alpha) * self.inv_gamma_1
        };
        initial + caputo
    }

    fn push(&mut self, sample: Sample) {
        let p = 1.0 - self.params.alpha;
        if self.terms.is_empty() {
            self.value0 = sample.value;
            self.rate0 = sample.rate;
            self.terms.push(sample.accel);
        } else {
            self.terms.push(match self.variant {
                TrapezoidVariant::Corrected => sample.accel,
                TrapezoidVariant::AsPrinted => sample.rate,
            });
        }
        // Keep powers_full[0..=len] and powers_half[0..len].
        let k = self.powers_full.len() as f64;
        self.powers_full.push(k.powf(p));
        let k = self.powers_half.len() as f64;
        self.powers_half.push((k + 0.5).powf(p));
    }

    fn reset(&mut self) {
        self.value0 = 0.0;
        self.rate0 = 0.0;
        self.terms.clear();
        self.powers_full.truncate(1);
        self.powers_half.clear();
    }

    fn memory_bytes(&self) -> usize {
        core::mem::size_of::<Self>()
            + 8 * (self.terms.capacity() + self.powers_full.capacity() + self.powers_half.capacity())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// f = a + b t (f̈ = 0) is reproduced exactly at any θ: only the closed-form terms
    /// f(0) t^(−α)/Γ(1−α) + ḟ(0) t^(1−α)/Γ(2−α) remain, so the tolerance is rounding only.
    #[test]
    fn exact_on_affine_functions_at_any_theta() {
        let (alpha, h) = (0.6, 0.02);
        let params = OperatorParams::new("test", alpha, h).unwrap();
        let mut op = Seed000Trapezoid::new(params, TrapezoidVariant::Corrected);
        for i in 0..100 {
            // f = 2 + 3t.
            op.push(Sample { value: 2.0 + 3.0 * i as f64 * h, rate: 3.0, accel: 0.0 });
        }
        for theta in [0.0, 0.3, 0.5, 1.0] {
            let t = (99.0 + theta) * h;
            let want =
                2.0 * t.powf(-alpha) / gamma(1.0 - alpha) + 3.0 * t.powf(1.0 - alpha) / gamma(2.0 - alpha);
            let got = op.evaluate(theta, Sample::default());
            assert!((got - want).abs() < 1e-12, "theta {theta}: {got} vs {want}");
        }
    }
}
