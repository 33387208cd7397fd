//! Implicit L1 solver for the commensurate Caputo system D^γ x = f(t, x), x(0) = x₀, with the
//! history held either by the bounded-memory [`FastL1`] (the real-time default) or by the
//! full-memory [`L1Caputo`] (the reference) — the same scheme, so the two are compared like with
//! like.
//!
//! Scheme: L1 for each component at t_{n+1},
//! (h^(−γ)/Γ(2−γ))·(x_{n+1} − x_n) + Bₙ = f(t_{n+1}, x_{n+1}),
//! where Bₙ is the L1 value of D^γ x at t_{n+1} from the committed samples alone (the operator's
//! `evaluate(1, x_n)`). The implicit equation is solved by an explicit predictor (f at t_n)
//! followed by simplified Newton iterations with a forward-difference Jacobian formed once per
//! step (N extra f evaluations), stopping at a relative update of 1e-13 or after
//! [`MAX_NEWTON_ITERATIONS`]. Local error O(h^(2−γ)) for smooth solutions; like every L1 scheme
//! it is first order near t = 0, where x(t) − x₀ ~ t^γ.

use super::CommensurateSolver;
use crate::error::{require_finite, ParamError};
use crate::fractional::soe::SoeConfig;
use crate::fractional::{FastL1, FractionalOperator, L1Caputo, OperatorParams, Sample};
use crate::special::gamma;

/// Most simplified-Newton corrector iterations per step (bounds the per-step cost).
pub const MAX_NEWTON_ITERATIONS: usize = 8;
/// Relative size of a corrector update below which the iteration stops.
const NEWTON_TOLERANCE: f64 = 1e-13;
/// Relative forward-difference step of the Jacobian.
const JACOBIAN_STEP: f64 = 1e-7;
/// Config section name used in validation errors.
const OWNER: &str = "l1_solver";

/// The implicit L1 scheme for D^γ x = f(t, x), generic over how the history is held; build it
/// with [`FastL1Solver::fast`] or [`FullL1Solver::full_memory`].
#[derive(Debug, Clone)]
pub struct L1Solver<const N: usize, H> {
    params: OperatorParams,
    /// h^(−γ)/Γ(2−γ): the coefficient of x_{n+1} in the L1 sum.
    scale: f64,
    /// One history per component (x₀ already committed).
    histories: [H; N],
    state: [f64; N],
    steps: usize,
}

/// The L1 solver with bounded per-step cost and memory (sum-of-exponentials history).
pub type FastL1Solver<const N: usize> = L1Solver<N, FastL1>;
/// The same L1 solver with full memory, O(n) per step: the reference.
pub type FullL1Solver<const N: usize> = L1Solver<N, L1Caputo>;

impl<const N: usize> FastL1Solver<N> {
    /// Bounded-memory solver of order γ ∈ (0, 1), step h > 0, initial state x₀ (finite), kernel
    /// accuracy `soe` (ε, T_max).
    pub fn fast(gamma_order: f64, h: f64, x0: [f64; N], soe: SoeConfig) -> Result<Self, ParamError> {
        let params = OperatorParams::new(OWNER, gamma_order, h)?;
        let op = FastL1::caputo(params, soe)?;
        Self::with_history(params, x0, op)
    }

    /// Number of exponential modes per component.
    pub fn n_exp(&self) -> usize {
        self.histories.first().map_or(0, FastL1::n_exp)
    }
}

impl<const N: usize> FullL1Solver<N> {
    /// Full-memory solver of order γ ∈ (0, 1), step h > 0, initial state x₀ (finite).
    pub fn full_memory(gamma_order: f64, h: f64, x0: [f64; N]) -> Result<Self, ParamError> {
        let params = OperatorParams::new(OWNER, gamma_order, h)?;
        Self::with_history(params, x0, L1Caputo::new(params))
    }
}

impl<const N: usize, H: FractionalOperator + Clone> L1Solver<N, H> {
    /// Commits x₀ into one copy of `empty` per component. `empty` must be an L1-type operator
    /// (its response to the candidate at θ = 1 is h^(−γ)/Γ(2−γ)·(x − x_n)).
    fn with_history(params: OperatorParams, x0: [f64; N], empty: H) -> Result<Self, ParamError> {
        for x in x0 {
            require_finite(OWNER, "x0", x)?;
        }
        let histories = core::array::from_fn(|k| {
            let mut op = empty.clone();
            op.push(Sample::value(x0[k]));
            op
        });
        let scale = params.h.powf(-params.alpha) / gamma(2.0 - params.alpha);
        Ok(Self { params, scale, histories, state: x0, steps: 0 })
    }

    /// The residual's fixed part: x_n − Bₙ/scale, so that x_{n+1} = base + f(t_{n+1}, x_{n+1})/scale.
    fn base(&self) -> [f64; N] {
        core::array::from_fn(|k| {
            let x = self.state[k];
            x - self.histories[k].evaluate(1.0, Sample::value(x)) / self.scale
        })
    }
}

impl<const N: usize, H: FractionalOperator + Clone> CommensurateSolver<N> for L1Solver<N, H> {
    fn order(&self) -> f64 {
        self.params.alpha
    }

    fn step_size(&self) -> f64 {
        self.params.h
    }

    fn time(&self) -> f64 {
        self.steps as f64 * self.params.h
    }

    fn state(&self) -> [f64; N] {
        self.state
    }

    fn step(&mut self, rhs: &mut dyn FnMut(f64, &[f64; N]) -> [f64; N]) {
        let t_next = (self.steps + 1) as f64 * self.params.h;
        let base = self.base();
        let inv_scale = 1.0 / self.scale;
        // Predictor: f frozen at t_n.
        let f_now = rhs(self.time(), &self.state);
        let mut z: [f64; N] = core::array::from_fn(|k| base[k] + f_now[k] * inv_scale);
        // Simplified Newton on g(z) = z − base − f(t_{n+1}, z)/scale, Jacobian J = I − ∂f/∂z/scale.
        let mut f_z = rhs(t_next, &z);
        let mut jacobian = [[0.0; N]; N];
        for j in 0..N {
            let dz = JACOBIAN_STEP * (1.0 + z[j].abs());
            let mut zp = z;
            zp[j] += dz;
            let fp = rhs(t_next, &zp);
            for i in 0..N {
                let identity = if i == j { 1.0 } else { 0.0 };
                jacobian[i][j] = identity - (fp[i] - f_z[i]) / dz * inv_scale;
            }
        }
        let lu = Lu::new(jacobian);
        for _ in 0..MAX_NEWTON_ITERATIONS {
            let residual: [f64; N] = core::array::from_fn(|k| z[k] - base[k] - f_z[k] * inv_scale);
            let Some(delta) = lu.as_ref().map(|lu| lu.solve(residual)) else {
                // Singular Jacobian: fall back to plain fixed-point updates.
                z = core::array::from_fn(|k| base[k] + f_z[k] * inv_scale);
                f_z = rhs(t_next, &z);
                continue;
            };
            let mut size = 0.0_f64;
            let mut norm = 0.0_f64;
            for k in 0..N {
                z[k] -= delta[k];
                size = size.max(delta[k].abs());
                norm = norm.max(z[k].abs());
            }
            if size.is_nan() || size <= NEWTON_TOLERANCE * (1.0 + norm) {
                break;
            }
            f_z = rhs(t_next, &z);
        }
        for (op, x) in self.histories.iter_mut().zip(z) {
            op.push(Sample::value(x));
        }
        self.state = z;
        self.steps += 1;
    }

    fn memory_bytes(&self) -> usize {
        core::mem::size_of::<Self>()
            + self.histories.iter().map(|op| op.memory_bytes() - core::mem::size_of::<H>()).sum::<usize>()
    }
}

/// LU factorisation with partial pivoting of a small dense N×N matrix.
#[derive(Debug, Clone, Copy)]
struct Lu<const N: usize> {
    lu: [[f64; N]; N],
    pivot: [usize; N],
}

impl<const N: usize> Lu<N> {
    /// Factorises `a`; `None` if it is singular (or not finite).
    fn new(mut a: [[f64; N]; N]) -> Option<Self> {
        let mut pivot = [0; N];
        for col in 0..N {
            let mut best = col;
            for row in col + 1..N {
                if a[row][col].abs() > a[best][col].abs() {
                    best = row;
                }
            }
            let p = a[best][col];
            if !(p.abs() > 0.0 && p.is_finite()) {
                return None;
            }
            a.swap(col, best);
            pivot[col] = best;
            let pivot_row = a[col];
            for row in a.iter_mut().skip(col + 1) {
                let factor = row[col] / p;
                row[col] = factor;
                for (x, p) in row.iter_mut().zip(&pivot_row).skip(col + 1) {
                    *x -= factor * p;
                }
            }
        }
        Some(Self { lu: a, pivot })
    }

    /// Solves A x = b.
    fn solve(&self, mut b: [f64; N]) -> [f64; N] {
        for (col, &p) in self.pivot.iter().enumerate() {
            b.swap(col, p);
        }
        for col in 0..N {
            for row in col + 1..N {
                b[row] -= self.lu[row][col] * b[col];
            }
        }
        for col in (0..N).rev() {
            for k in col + 1..N {
                b[col] -= self.lu[col][k] * b[k];
            }
            b[col] /= self.lu[col][col];
        }
        b
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lu_solves_a_pivoting_system() {
        let lu = Lu::new([[0.0, 2.0], [3.0, 1.0]]).unwrap();
        let x = lu.solve([4.0, 5.0]);
        assert!((x[0] - 1.0).abs() < 1e-15 && (x[1] - 2.0).abs() < 1e-15, "{x:?}");
    }
}
