//! The implicit product-integration trapezoid rule for the Caputo problem D^γ x = f(t, x),
//! x(0) = x₀, solved to round-off by Newton's method at every step, full memory — an accurate
//! reference for seed 002's schemes that shares no code with them.
//!
//! Writing the problem as the Volterra equation x(t) = x₀ + 1/Γ(γ) ∫₀ᵗ (t − s)^{γ−1} f(s) ds and
//! replacing f by its piecewise-linear interpolant on the grid t_j = j·h gives
//! x_{n+1} = x₀ + h^γ/Γ(γ+2) [f(t_{n+1}, x_{n+1}) + Σ_{j=0}^{n} a_{j,n+1} f_j],
//! a_{0,n+1} = n^{γ+1} − (n−γ)(n+1)^γ,
//! a_{j,n+1} = (n−j+2)^{γ+1} + (n−j)^{γ+1} − 2(n−j+1)^{γ+1}, 1 ≤ j ≤ n
//! (the corrector of Diethelm, Ford & Freed, Nonlinear Dyn. 29, 2002). The predictor–corrector
//! evaluates it once from an explicit guess; here the implicit equation itself is solved:
//! g(x) = x − x₀ − c·f(t_{n+1}, x) − c·S = 0, c = h^γ/Γ(γ+2), by Newton with a forward-difference
//! Jacobian until the update is below 1e-14 relative. Error O(h²) where f(t, x(t)) is smooth;
//! the t^γ start of a generic Caputo solution lowers it (measured in
//! `tests/it/vdp_reference_solver.rs`). O(n) per step, O(n) memory.

use super::predictor_corrector::product_trapezoid_weight;
use super::CommensurateSolver;
use crate::fractional::OperatorParams;
use crate::special::gamma;

/// Newton stops when every component's update is below this, relative to 1 + |x|.
const NEWTON_TOLERANCE: f64 = 1e-14;
/// Newton iterations allowed per step before the last iterate is taken.
const NEWTON_MAX_ITERATIONS: usize = 50;

/// Implicit product trapezoid with full memory and a Newton solve per step.
#[derive(Debug, Clone)]
pub struct ImplicitProductTrapezoid<const N: usize> {
    params: OperatorParams,
    x0: [f64; N],
    x: [f64; N],
    /// h^γ/Γ(γ+2).
    scale: f64,
    /// f_j = f(t_j, x_j), j = 0..=n (empty until the first step evaluates f₀).
    f_history: Vec<[f64; N]>,
    /// (k+2)^{γ+1} + k^{γ+1} − 2(k+1)^{γ+1}, k = 0.. (weight of f_{n−k}, n−k ≥ 1).
    weights: Vec<f64>,
    /// Newton iterations of the last step.
    last_iterations: usize,
}

impl<const N: usize> ImplicitProductTrapezoid<N> {
    /// A solver of order γ = `params.alpha` and step `params.h` from `x0` at t = 0.
    pub fn new(params: OperatorParams, x0: [f64; N]) -> Self {
        Self {
            params,
            x0,
            x: x0,
            scale: params.h.powf(params.alpha) / gamma(params.alpha + 2.0),
            f_history: Vec::new(),
            weights: Vec::new(),
            last_iterations: 0,
        }
    }

    /// Newton iterations the last step took (for convergence checks).
    pub fn last_newton_iterations(&self) -> usize {
        self.last_iterations
    }

    fn steps_taken(&self) -> usize {
        self.f_history.len().saturating_sub(1)
    }

    fn grow_weights(&mut self, n: usize) {
        while self.weights.len() <= n {
            let k = self.weights.len() as f64;
            self.weights.push(product_trapezoid_weight(k, self.params.alpha));
        }
    }

    /// x₀ + c·S: everything of the implicit equation that does not depend on x_{n+1}.
    fn history_term(&self, n: usize) -> [f64; N] {
        let g = self.params.alpha;
        let nf = n as f64;
        let a0 = nf.powf(g + 1.0) - (nf - g) * (nf + 1.0).powf(g);
        let mut sum = [0.0; N];
        for (j, f) in self.f_history.iter().enumerate() {
            let a = if j == 0 { a0 } else { self.weights[n - j] };
            for c in 0..N {
                sum[c] += a * f[c];
            }
        }
        let mut base = self.x0;
        for c in 0..N {
            base[c] += self.scale * sum[c];
        }
        base
    }
}

impl<const N: usize> CommensurateSolver<N> for ImplicitProductTrapezoid<N> {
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
        let base = self.history_term(n);
        let t_next = (n + 1) as f64 * self.params.h;
        let c = self.scale;
        let residual =
            |x: &[f64; N], f: &[f64; N]| -> [f64; N] { core::array::from_fn(|i| x[i] - base[i] - c * f[i]) };
        let mut x = self.x;
        self.last_iterations = 0;
        for iteration in 1..=NEWTON_MAX_ITERATIONS {
            self.last_iterations = iteration;
            let f = rhs(t_next, &x);
            let g = residual(&x, &f);
            // Jacobian of g, I − c·∂f/∂x, by forward differences.
            let mut jacobian = [[0.0; N]; N];
            for col in 0..N {
                let delta = 1e-7 * (1.0 + x[col].abs());
                let mut shifted = x;
                shifted[col] += delta;
                let g_shifted = residual(&shifted, &rhs(t_next, &shifted));
                for row in 0..N {
                    jacobian[row][col] = (g_shifted[row] - g[row]) / delta;
                }
            }
            let Some(update) = solve_linear(jacobian, g) else { break };
            let mut converged = true;
            for i in 0..N {
                x[i] -= update[i];
                converged &= update[i].abs() <= NEWTON_TOLERANCE * (1.0 + x[i].abs());
            }
            if converged {
                break;
            }
        }
        self.x = x;
        self.f_history.push(rhs(t_next, &x));
    }

    fn memory_bytes(&self) -> usize {
        core::mem::size_of::<Self>()
            + self.f_history.capacity() * core::mem::size_of::<[f64; N]>()
            + self.weights.capacity() * core::mem::size_of::<f64>()
    }
}

/// Solves A·u = b by Gaussian elimination with partial pivoting (None when A is singular).
fn solve_linear<const N: usize>(mut a: [[f64; N]; N], mut b: [f64; N]) -> Option<[f64; N]> {
    for col in 0..N {
        let pivot = (col..N).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[pivot][col] == 0.0 || !a[pivot][col].is_finite() {
            return None;
        }
        a.swap(col, pivot);
        b.swap(col, pivot);
        let pivot_row = a[col];
        for row in col + 1..N {
            let factor = a[row][col] / pivot_row[col];
            for (entry, p) in a[row][col..].iter_mut().zip(&pivot_row[col..]) {
                *entry -= factor * p;
            }
            b[row] -= factor * b[col];
        }
    }
    let mut u = [0.0; N];
    for row in (0..N).rev() {
        let tail: f64 = (row + 1..N).map(|k| a[row][k] * u[k]).sum();
        u[row] = (b[row] - tail) / a[row][row];
    }
    Some(u)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The linear solve pivots past a zero first pivot and refuses a singular matrix.
    #[test]
    fn linear_solve_pivots() {
        let u = solve_linear([[0.0, 2.0], [3.0, 1.0]], [4.0, 5.0]).unwrap();
        assert!((u[0] - 1.0).abs() < 1e-15 && (u[1] - 2.0).abs() < 1e-15, "{u:?}");
        assert!(solve_linear([[1.0, 2.0], [2.0, 4.0]], [1.0, 1.0]).is_none());
    }

    /// The product trapezoid integrates piecewise-linear f exactly: D^γ x = 1 (x₀ = 0) has
    /// x = t^γ/Γ(1+γ), reproduced to round-off.
    #[test]
    fn exact_for_constant_forcing() {
        let g = 0.7;
        let params = OperatorParams::new("test", g, 0.01).unwrap();
        let mut solver = ImplicitProductTrapezoid::<1>::new(params, [0.0]);
        for _ in 0..300 {
            solver.step(&mut |_, _| [1.0]);
        }
        let want = solver.time().powf(g) / gamma(1.0 + g);
        assert!((solver.state()[0] - want).abs() < 1e-12, "{} vs {want}", solver.state()[0]);
    }

    /// A linear right-hand side converges in one Newton step plus the confirming one.
    #[test]
    fn newton_converges_on_a_linear_problem() {
        let params = OperatorParams::new("test", 0.9, 0.01).unwrap();
        let mut solver = ImplicitProductTrapezoid::<2>::new(params, [1.0, 0.0]);
        for _ in 0..10 {
            solver.step(&mut |_, x| [x[1], -x[0]]);
        }
        assert!(solver.last_newton_iterations() <= 3, "{}", solver.last_newton_iterations());
    }
}
