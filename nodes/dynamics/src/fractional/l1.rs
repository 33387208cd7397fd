//! The L1 scheme for the Caputo derivative: f piecewise linear between grid points, integrated
//! exactly against (t − τ)^(−α). Order 2 − α for smooth f; O(n) per evaluation — the full-memory
//! reference that the fast operators are tested against.

use super::dot::dot_reversed;
use super::{Definition, FractionalOperator, OperatorParams, Sample};
use crate::special::gamma;

/// L1 approximation of the Caputo derivative with full memory.
#[derive(Debug, Clone)]
pub struct L1Caputo {
    params: OperatorParams,
    /// h^(−α)/Γ(2−α).
    scale: f64,
    /// Last committed value f_n.
    last: f64,
    /// Increments d_j = f_{j+1} − f_j, j = 0..n−1.
    increments: Vec<f64>,
    /// w₁(k) = (k+1)^(1−α) − k^(1−α), k = 0.. (θ = 1; θ = 0 uses it shifted by one).
    weights_full: Vec<f64>,
    /// w_½(k) = (k+½)^(1−α) − (k−½)^(1−α), k = 1.. (index k − 1).
    weights_half: Vec<f64>,
}

impl L1Caputo {
    /// A new operator of order α on step h.
    pub fn new(params: OperatorParams) -> Self {
        let scale = params.h.powf(-params.alpha) / gamma(2.0 - params.alpha);
        Self {
            params,
            scale,
            last: 0.0,
            increments: Vec::new(),
            weights_full: Vec::new(),
            weights_half: Vec::new(),
        }
    }

    fn one_minus_alpha(&self) -> f64 {
        1.0 - self.params.alpha
    }

    /// Weight of the increment that ends `k` steps before t_n, for the evaluation at t_n + θh:
    /// (k + θ)^(1−α) − (k − 1 + θ)^(1−α), k ≥ 1.
    fn weight(&self, theta: f64, k: usize) -> f64 {
        if theta == 1.0 {
            self.weights_full[k]
        } else if theta == 0.0 {
            self.weights_full[k - 1]
        } else if theta == 0.5 {
            self.weights_half[k - 1]
        } else {
            let p = self.one_minus_alpha();
            (k as f64 + theta).powf(p) - (k as f64 - 1.0 + theta).powf(p)
        }
    }
}

impl FractionalOperator for L1Caputo {
    fn order(&self) -> f64 {
        self.params.alpha
    }

    fn step_size(&self) -> f64 {
        self.params.h
    }

    fn definition(&self) -> Definition {
        Definition::Caputo
    }

    fn len(&self) -> usize {
        if self.weights_full.is_empty() {
            0
        } else {
            self.increments.len() + 1
        }
    }

    fn evaluate(&self, theta: f64, at: Sample) -> f64 {
        if self.is_empty() {
            return 0.0;
        }
        let theta = theta.clamp(0.0, 1.0);
        let n = self.increments.len();
        // Increment j ends n − j steps before t_n; the cached tables hold the weights in k order,
        // so the sum is a plain dot product with the table reversed.
        let table = if theta == 1.0 {
            Some(&self.weights_full[1..=n])
        } else if theta == 0.0 {
            Some(&self.weights_full[..n])
        } else if theta == 0.5 {
            Some(&self.weights_half[..n])
        } else {
            None
        };
        let mut sum: f64 = match table {
            Some(w) => dot_reversed(&self.increments, w),
            None => self.increments.iter().enumerate().map(|(j, d)| d * self.weight(theta, n - j)).sum(),
        };
        if theta > 0.0 {
            sum += (at.value - self.last) * theta.powf(-self.params.alpha);
        }
        self.scale * sum
    }

    fn push(&mut self, sample: Sample) {
        let p = self.one_minus_alpha();
        if self.weights_full.is_empty() {
            self.weights_full.push(1.0);
        } else {
            self.increments.push(sample.value - self.last);
            let k = self.weights_full.len() as f64;
            self.weights_full.push((k + 1.0).powf(p) - k.powf(p));
            let k = self.weights_half.len() as f64 + 1.0;
            self.weights_half.push((k + 0.5).powf(p) - (k - 0.5).powf(p));
        }
        self.last = sample.value;
    }

    fn reset(&mut self) {
        self.last = 0.0;
        self.increments.clear();
        self.weights_full.clear();
        self.weights_half.clear();
    }

    fn memory_bytes(&self) -> usize {
        core::mem::size_of::<Self>()
            + 8 * (self.increments.capacity() + self.weights_full.capacity() + self.weights_half.capacity())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// D^α of a linear function t is t^(1−α)/Γ(2−α), which L1 reproduces exactly.
    #[test]
    fn exact_on_linear_functions_at_grid_and_half_steps() {
        let (alpha, h) = (0.4, 0.01);
        let mut op = L1Caputo::new(OperatorParams::new("test", alpha, h).unwrap());
        for i in 0..200 {
            op.push(Sample::value(i as f64 * h));
        }
        let t_n = 199.0 * h;
        for theta in [0.0, 0.25, 0.5, 1.0] {
            let t = t_n + theta * h;
            let got = op.evaluate(theta, Sample::value(t));
            let want = t.powf(1.0 - alpha) / gamma(2.0 - alpha);
            assert!((got - want).abs() < 1e-12, "theta {theta}: {got} vs {want}");
        }
    }
}
