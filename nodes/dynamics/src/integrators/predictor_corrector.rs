//! The fractional Adams–Bashforth–Moulton predictor–corrector of Diethelm, Ford and Freed
//! (Nonlinear Dyn. 29, 2002) for the Caputo problem D^γ x = f(t, x), x(0) = x₀, full memory —
//! the accurate reference for seed 002's schemes.
//!
//! Predictor (product rectangle rule):
//! x^P_{n+1} = x₀ + h^γ/Γ(γ+1) Σ_{j=0}^{n} [(n+1−j)^γ − (n−j)^γ] f_j.
//! Corrector (product trapezoid rule), applied `corrector_passes` times:
//! x_{n+1} = x₀ + h^γ/Γ(γ+2) [f(t_{n+1}, x^P_{n+1}) + Σ_{j=0}^{n} a_{j,n+1} f_j],
//! a_{0,n+1} = n^{γ+1} − (n−γ)(n+1)^γ,
//! a_{j,n+1} = (n−j+2)^{γ+1} + (n−j)^{γ+1} − 2(n−j+1)^{γ+1}, 1 ≤ j ≤ n.
//!
//! Order: error O(h^{1+γ}) for 0 < γ < 1 when f(t, x(t)) is smooth (Diethelm, Ford & Freed,
//! Numer. Algorithms 36, 2004); a generic Caputo solution behaves like x₀ + c·t^γ near t = 0,
//! which lowers the observed order at fixed t (measured in `tests/vdp_solver_convergence.rs`).
//! O(n) per step, O(n) memory (the f history and two weight tables).

use super::CommensurateSolver;
use crate::fractional::OperatorParams;
use crate::special::gamma;

/// The product trapezoid's weight of f_{n−k} (n − k ≥ 1) for order γ:
/// (k+2)^{γ+1} + k^{γ+1} − 2(k+1)^{γ+1} (shared with [`super::ImplicitProductTrapezoid`]).
pub(crate) fn product_trapezoid_weight(k: f64, gamma: f64) -> f64 {
    let p = gamma + 1.0;
    (k + 2.0).powf(p) + k.powf(p) - 2.0 * (k + 1.0).powf(p)
}

/// Diethelm–Ford–Freed predictor–corrector with full memory.
#[derive(Debug, Clone)]
pub struct PredictorCorrector<const N: usize> {
    params: OperatorParams,
    corrector_passes: usize,
    x0: [f64; N],
    x: [f64; N],
    /// h^γ/Γ(γ+1).
    predictor_scale: f64,
    /// h^γ/Γ(γ+2).
    corrector_scale: f64,
    /// f_j = f(t_j, x_j), j = 0..=n (empty until the first step evaluates f₀).
    f_history: Vec<[f64; N]>,
    /// (k+1)^γ − k^γ, k = 0.. (predictor weight of f_{n−k}).
    predictor_weights: Vec<f64>,
    /// (k+2)^{γ+1} + k^{γ+1} − 2(k+1)^{γ+1}, k = 0.. (corrector weight of f_{n−k}, n−k ≥ 1).
    corrector_weights: Vec<f64>,
}

impl<const N: usize> PredictorCorrector<N> {
    /// A solver of order γ = `params.alpha` and step `params.h` from `x0` at t = 0, with one
    /// corrector pass (the classic PECE form).
    pub fn new(params: OperatorParams, x0: [f64; N]) -> Self {
        Self::with_corrector_passes(params, x0, 1)
    }

    /// As [`PredictorCorrector::new`] with `passes` corrector passes (at least one is made).
    pub fn with_corrector_passes(params: OperatorParams, x0: [f64; N], passes: usize) -> Self {
        let g = params.alpha;
        let h_gamma = params.h.powf(g);
        Self {
            params,
            corrector_passes: passes.max(1),
            x0,
            x: x0,
            predictor_scale: h_gamma / gamma(g + 1.0),
            corrector_scale: h_gamma / gamma(g + 2.0),
            f_history: Vec::new(),
            predictor_weights: Vec::new(),
            corrector_weights: Vec::new(),
        }
    }

    fn steps_taken(&self) -> usize {
        self.f_history.len().saturating_sub(1)
    }

    fn grow_weights(&mut self, n: usize) {
        let g = self.params.alpha;
        while self.predictor_weights.len() <= n {
            let k = self.predictor_weights.len() as f64;
            self.predictor_weights.push((k + 1.0).powf(g) - k.powf(g));
            self.corrector_weights.push(product_trapezoid_weight(k, g));
        }
    }
}

impl<const N: usize> CommensurateSolver<N> for PredictorCorrector<N> {
    fn order(&self) -> f64 {
        self.params.alpha
    }

    fn step_size(&self) -> f64 {
        self.params.h
    }

    fn time(&self) -> f64 {
        self.steps_taken() as f64 * self.params.h
    }

    fn state(&self) -> [f64; N] {
        self.x
    }

    fn step(&mut self, rhs: &mut dyn FnMut(f64, &[f64; N]) -> [f64; N]) {
        if self.f_history.is_empty() {
            self.f_history.push(rhs(0.0, &self.x0));
        }
        let n = self.steps_taken();
        self.grow_weights(n);
        let g = self.params.alpha;
        let nf = n as f64;
        let a0 = nf.powf(g + 1.0) - (nf - g) * (nf + 1.0).powf(g);
        let mut predictor_sum = [0.0; N];
        let mut corrector_sum = [0.0; N];
        for (j, f) in self.f_history.iter().enumerate() {
            let k = n - j;
            let bp = self.predictor_weights[k];
            let ac = if j == 0 { a0 } else { self.corrector_weights[k] };
            for c in 0..N {
                predictor_sum[c] += bp * f[c];
                corrector_sum[c] += ac * f[c];
            }
        }
        let mut x_next = self.x0;
        for c in 0..N {
            x_next[c] += self.predictor_scale * predictor_sum[c];
        }
        let t_next = (n + 1) as f64 * self.params.h;
        for _ in 0..self.corrector_passes {
            let f_next = rhs(t_next, &x_next);
            for c in 0..N {
                x_next[c] = self.x0[c] + self.corrector_scale * (f_next[c] + corrector_sum[c]);
            }
        }
        self.x = x_next;
        self.f_history.push(rhs(t_next, &x_next));
    }

    fn memory_bytes(&self) -> usize {
        core::mem::size_of::<Self>()
            + self.f_history.capacity() * core::mem::size_of::<[f64; N]>()
            + (self.predictor_weights.capacity() + self.corrector_weights.capacity())
                * core::mem::size_of::<f64>()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The product trapezoid integrates piecewise-linear f exactly: D^γ x = 1 (x₀ = 0) has
    /// x = t^γ/Γ(1+γ), reproduced to round-off.
    #[test]
    fn exact_for_constant_forcing() {
        let g = 0.7;
        let params = OperatorParams::new("test", g, 0.01).unwrap();
        let mut solver = PredictorCorrector::<1>::new(params, [0.0]);
        for _ in 0..300 {
            solver.step(&mut |_, _| [1.0]);
        }
        let t = solver.time();
        let want = t.powf(g) / gamma(1.0 + g);
        assert!((solver.state()[0] - want).abs() < 1e-12, "{} vs {want}", solver.state()[0]);
    }
}
