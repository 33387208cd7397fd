//! The Grünwald–Letnikov approximation (seed 002, eqs. 4–5): D^α f(t_n) ≈ h^(−α) Σ_{j=0}^{n} b_j
//! f(t_{n−j}) with b₀ = 1, b_j = (1 − (1+α)/j) b_{j−1}. It converges to the Riemann–Liouville
//! derivative (the sum "sees" f(0) like the f(0) t^(−α)/Γ(1−α) term); order 1 for smooth f.
//!
//! Off-grid evaluation at t_n + θh: the grid formula only exists at grid points, so the result is
//! the linear interpolation in θ between the grid value D_n at t_n and D_{n+1} at t_{n+1}, where
//! D_{n+1} uses the candidate linearly extrapolated to t_{n+1}:
//! f̂_{n+1} = f_n + (f(t_n + θh) − f_n)/θ. Written out (b₀ = 1),
//!
//! D(θ) = (1−θ) D_n + θ h^(−α) Σ_{j=1}^{n+1} b_j f_{n+1−j} + h^(−α) (f(t_n+θh) − f_n + θ f_n),
//!
//! which has no division by θ, gives D_n at θ = 0 and the exact grid formula at θ = 1, and is
//! linear in the candidate. Interpolation and extrapolation add O(h^(2−α)) errors, so the
//! off-grid value is first order like the grid one.

use super::dot::dot_reversed;
use super::{Definition, FractionalOperator, OperatorParams, Sample};

/// The ratio b_j / b_{j−1} = 1 − (1+α)/j of the Grünwald–Letnikov weights (seed 002, eq. 5),
/// j ≥ 1; shared by this operator and the commensurate GL solver.
pub fn grunwald_weight_ratio(order: f64, j: usize) -> f64 {
    1.0 - (1.0 + order) / j as f64
}

/// Grünwald–Letnikov approximation of the Riemann–Liouville derivative with full memory.
#[derive(Debug, Clone)]
pub struct GrunwaldLetnikov {
    params: OperatorParams,
    /// h^(−α).
    scale: f64,
    /// Committed values f_0..f_n.
    values: Vec<f64>,
    /// Binomial weights b_0..b_{n+1} (one ahead, for the evaluation at t_{n+1}).
    weights: Vec<f64>,
}

impl GrunwaldLetnikov {
    /// A new operator of order α on step h.
    pub fn new(params: OperatorParams) -> Self {
        Self { params, scale: params.h.powf(-params.alpha), values: Vec::new(), weights: vec![1.0] }
    }

    /// The cached binomial weights b_0..=b_len, b_j = (−1)^j C(α, j).
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// Σ_{j=0}^{n} b_j f_{n−j}, the grid sum at t_n (without h^(−α)).
    fn sum_at_last(&self) -> f64 {
        let m = self.values.len().min(self.weights.len());
        dot_reversed(&self.weights[..m], &self.values[self.values.len() - m..])
    }

    /// Σ_{j=1}^{n+1} b_j f_{n+1−j}, the history part of the grid sum at t_{n+1}.
    fn history_at_next(&self) -> f64 {
        let weights = &self.weights[1..];
        let m = self.values.len().min(weights.len());
        dot_reversed(&weights[..m], &self.values[self.values.len() - m..])
    }
}

impl FractionalOperator for GrunwaldLetnikov {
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
        self.values.len()
    }

    fn evaluate(&self, theta: f64, at: Sample) -> f64 {
        let Some(&last) = self.values.last() else {
            return 0.0;
        };
        let theta = theta.clamp(0.0, 1.0);
        if theta == 0.0 {
            return self.scale * self.sum_at_last();
        }
        let candidate = at.value - last + theta * last;
        if theta == 1.0 {
            return self.scale * (candidate + self.history_at_next());
        }
        // One pass over the history for both grid sums.
        let n = self.values.len() - 1;
        let mut interpolated = 0.0;
        for (j, f) in self.values.iter().enumerate() {
            let k = n - j;
            interpolated += f * ((1.0 - theta) * self.weights[k] + theta * self.weights[k + 1]);
        }
        self.scale * (interpolated + candidate)
    }

    fn push(&mut self, sample: Sample) {
        self.values.push(sample.value);
        let j = self.weights.len();
        let previous = self.weights[self.weights.len() - 1];
        self.weights.push(grunwald_weight_ratio(self.params.alpha, j) * previous);
    }

    fn reset(&mut self) {
        self.values.clear();
        self.weights.truncate(1);
    }

    fn memory_bytes(&self) -> usize {
        core::mem::size_of::<Self>() + 8 * (self.values.capacity() + self.weights.capacity())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The weights are (−1)^j C(α, j): for α = ½, b = 1, −½, −⅛, −1/16, −5/128 (exact binary
    /// fractions, so the comparison is exact up to one rounding).
    #[test]
    fn binomial_weights_match_closed_form() {
        let mut op = GrunwaldLetnikov::new(OperatorParams::new("test", 0.5, 0.1).unwrap());
        for _ in 0..4 {
            op.push(Sample::value(0.0));
        }
        let want = [1.0, -0.5, -0.125, -0.0625, -5.0 / 128.0];
        for (b, w) in op.weights().iter().zip(want) {
            assert!((b - w).abs() < 1e-15, "{b} vs {w}");
        }
    }

    /// At θ = 1 the evaluation equals the grid formula after committing the candidate, and at
    /// θ = 0 it equals the grid formula at t_n: identical sums, so agreement to rounding.
    #[test]
    fn theta_ends_match_grid_formula() {
        let (alpha, h) = (0.35, 0.05);
        let params = OperatorParams::new("test", alpha, h).unwrap();
        let mut op = GrunwaldLetnikov::new(params);
        let f = |t: f64| (1.3 * t).sin() + 0.2;
        for i in 0..50 {
            op.push(Sample::value(f(i as f64 * h)));
        }
        let at_one = op.evaluate(1.0, Sample::value(f(50.0 * h)));
        let mut next = op.clone();
        next.push(Sample::value(f(50.0 * h)));
        let grid = next.evaluate(0.0, Sample::value(f(50.0 * h)));
        assert!((at_one - grid).abs() < 1e-12, "{at_one} vs {grid}");
        let near_one = op.evaluate(1.0 - 1e-12, Sample::value(f(50.0 * h)));
        assert!((near_one - at_one).abs() < 1e-9, "general-θ path continuous at 1");
        let near_zero = op.evaluate(1e-12, Sample::value(f(49.0 * h)));
        let at_zero = op.evaluate(0.0, Sample::value(f(49.0 * h)));
        assert!((near_zero - at_zero).abs() < 1e-9, "general-θ path continuous at 0");
    }
}
