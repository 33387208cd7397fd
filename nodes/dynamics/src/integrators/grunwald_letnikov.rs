//! Seed 002's Grünwald–Letnikov scheme (eqs. 4–5) for D^γ x = f(t, x), full memory.
//!
//! x_n = f(·) h^γ − Σ_{j=1}^{n} b_j x_{n−j},  b₀ = 1, b_j = (1 − (1+γ)/j)·b_{j−1}
//! (b_j = (−1)^j·C(γ, j); eq. 5's "C(j−1−γ, j)" as extracted is this recursion).
//!
//! What the paper does, read exactly:
//! - f is taken explicitly at the previous step but **sweeping the components in order**: in
//!   eq. 4, x_i uses y_{i−1}, and y_i uses the new x_i with y_{i−1} (a Gauss–Seidel sweep).
//!   [`GlSweep::GaussSeidel`] does this for any N (component k sees components < k at t_n and the
//!   rest at t_{n−1}; one rhs call per component); [`GlSweep::Explicit`] uses x_{n−1} for all.
//!   rhs is called with t = t_{n−1}.
//! - The memory sum runs over the raw x_{n−j}, including x₀ — the Grünwald–Letnikov (i.e.
//!   Riemann–Liouville) derivative of x, which carries x₀·t^(−γ)/Γ(1−γ) when x₀ ≠ 0. The paper
//!   does not say what x(0) it used. [`GlInitialCondition::Caputo`] (default) applies the same
//!   scheme to x − x₀, which solves the Caputo problem the solver trait states;
//!   [`GlInitialCondition::AsPrinted`] runs eq. 4 on x itself. Both reach the same limit cycle.
//!
//! Order 1 in h; O(n) per step and O(n) memory (the history and the weight table).

use super::CommensurateSolver;
use crate::fractional::{grunwald_weight_ratio, OperatorParams};

/// How f is evaluated inside one step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum GlSweep {
    /// Component k uses the already-updated components 0..k (seed 002, eq. 4).
    #[default]
    GaussSeidel,
    /// Every component uses x_{n−1}.
    Explicit,
}

/// How the initial value enters the memory sum.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum GlInitialCondition {
    /// Scheme applied to x − x₀: the Caputo problem.
    #[default]
    Caputo,
    /// Scheme applied to x as printed (Grünwald–Letnikov / Riemann–Liouville reading of x₀).
    AsPrinted,
}

/// Grünwald–Letnikov weights b_j = (−1)^j C(γ, j), j = 0..len, by eq. 5's recursion.
pub fn grunwald_weights(gamma: f64, len: usize) -> Vec<f64> {
    let mut weights = Vec::with_capacity(len);
    let mut b = 1.0;
    for j in 0..len {
        if j > 0 {
            b *= grunwald_weight_ratio(gamma, j);
        }
        weights.push(b);
    }
    weights
}

/// Seed 002's Grünwald–Letnikov solver (see the module docs).
#[derive(Debug, Clone)]
pub struct GrunwaldLetnikovSolver<const N: usize> {
    params: OperatorParams,
    sweep: GlSweep,
    /// Subtracted from x before it enters the memory sum (x₀ or 0).
    offset: [f64; N],
    /// h^γ.
    h_gamma: f64,
    /// x_j − offset, j = 0..=n.
    history: Vec<[f64; N]>,
    /// b_j, j = 0..=n.
    weights: Vec<f64>,
}

impl<const N: usize> GrunwaldLetnikovSolver<N> {
    /// A solver of order γ = `params.alpha` and step `params.h`, starting from `x0` at t = 0.
    pub fn new(params: OperatorParams, x0: [f64; N], sweep: GlSweep, initial: GlInitialCondition) -> Self {
        let offset = match initial {
            GlInitialCondition::Caputo => x0,
            GlInitialCondition::AsPrinted => [0.0; N],
        };
        let mut start = x0;
        for (s, o) in start.iter_mut().zip(offset) {
            *s -= o;
        }
        Self {
            params,
            sweep,
            offset,
            h_gamma: params.h.powf(params.alpha),
            history: vec![start],
            weights: vec![1.0],
        }
    }

    fn current(&self) -> [f64; N] {
        let mut x = self.history[self.history.len() - 1];
        for (v, o) in x.iter_mut().zip(self.offset) {
            *v += o;
        }
        x
    }
}

impl<const N: usize> CommensurateSolver<N> for GrunwaldLetnikovSolver<N> {
    fn order(&self) -> f64 {
        self.params.alpha
    }

    fn step_size(&self) -> f64 {
        self.params.h
    }

    fn time(&self) -> f64 {
        (self.history.len() - 1) as f64 * self.params.h
    }

    fn state(&self) -> [f64; N] {
        self.current()
    }

    fn step(&mut self, rhs: &mut dyn FnMut(f64, &[f64; N]) -> [f64; N]) {
        let n = self.history.len();
        let j = self.weights.len();
        let next_weight = self.weights[j - 1] * grunwald_weight_ratio(self.params.alpha, j);
        self.weights.push(next_weight);
        // memory[k] = Σ_{j=1}^{n} b_j (x_{n−j} − offset)_k
        let mut memory = [0.0; N];
        for (b, past) in self.weights[1..].iter().zip(self.history.iter().rev()) {
            for k in 0..N {
                memory[k] += b * past[k];
            }
        }
        let t_prev = (n - 1) as f64 * self.params.h;
        let previous = self.current();
        let mut next = previous;
        match self.sweep {
            GlSweep::Explicit => {
                let f = rhs(t_prev, &previous);
                for k in 0..N {
                    next[k] = self.offset[k] + f[k] * self.h_gamma - memory[k];
                }
            }
            GlSweep::GaussSeidel => {
                for k in 0..N {
                    let f = rhs(t_prev, &next);
                    next[k] = self.offset[k] + f[k] * self.h_gamma - memory[k];
                }
            }
        }
        let mut stored = next;
        for (s, o) in stored.iter_mut().zip(self.offset) {
            *s -= o;
        }
        self.history.push(stored);
    }

    fn memory_bytes(&self) -> usize {
        core::mem::size_of::<Self>()
            + self.history.capacity() * core::mem::size_of::<[f64; N]>()
            + self.weights.capacity() * core::mem::size_of::<f64>()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The recursion gives (−1)^j C(γ, j): for γ = 0.5, C(0.5, 2) = −1/8, C(0.5, 3) = 1/16.
    #[test]
    fn weights_are_signed_binomials() {
        let b = grunwald_weights(0.5, 4);
        let want = [1.0, -0.5, -0.125, -0.0625];
        for (got, want) in b.iter().zip(want) {
            assert!((got - want).abs() < 1e-15, "{got} vs {want}");
        }
    }
}
