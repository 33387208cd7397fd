//! Seed 002's digital realisation (eqs. 7–9): every fractional integrator 1/s^γ of the system
//! x = (1/s^γ) f(x) replaced by the CFE + Al-Alaoui first-order filter
//! ([`crate::fractional::CfeCoefficients::integrator`]), giving for each component k
//!
//! z_k[n] = b0·f_k(x[n]) + b1·f_k(x[n−1]) − a1·z_k[n−1],  z = x − x₀,
//!
//! with b0 = m3/m6, b1 = m2/m6, a1 = m5/m6 (eq. 8). O(1) cost and memory per step.
//!
//! Initial state: the paper's eq. 6 assumes zero initial conditions; we filter x − x₀ (so
//! x = x₀ + (1/s^γ) f, the Caputo reading) starting from z[0] = 0 and f[0] = f(x₀).
//!
//! The recurrence is implicit in x[n] (f is evaluated at x[n]): x[n] = p + b0·f(x[n]) with p known.
//! It is solved each step by an [`ImplicitStage`]: [`NewtonStage`] (any f, Newton with a
//! finite-difference Jacobian iterated to round-off) or [`VdpCubicStage`] (the VdP system,
//! eliminated exactly to one cubic and solved on a sign-change bracket).
//!
//! Time is read as t = nT. With [`crate::fractional::CfeCoefficientSet::Printed`] the filter is a
//! Tustin transform at T/4, so the dynamics run 4× slow in that reading.

use super::CommensurateSolver;
use crate::fractional::{CfeCoefficientSet, CfeCoefficients, FirstOrderFilter, OperatorParams};

/// Solves the implicit stage x = p + b·f(t, x) of one CFE step.
pub trait ImplicitStage<const N: usize>: Send + core::fmt::Debug {
    /// Returns x with x = p + b·f(t, x), starting from `guess` (the previous state).
    fn solve(
        &self,
        t: f64,
        p: &[f64; N],
        b: f64,
        guess: &[f64; N],
        rhs: &mut dyn FnMut(f64, &[f64; N]) -> [f64; N],
    ) -> [f64; N];
}

/// Newton's method on g(x) = x − p − b·f(t, x) with a forward-difference Jacobian, iterated until
/// the update is below 4 ulp-scale (|Δ| ≤ 1e-14·(1 + |x|)) or `MAX_ITERATIONS`. If the Jacobian is
/// singular the step falls back to a fixed-point update (which contracts when b·‖∂f/∂x‖ < 1, the
/// case for small T).
#[derive(Debug, Clone, Copy, Default)]
pub struct NewtonStage;

/// Iteration cap of [`NewtonStage`].
pub const NEWTON_MAX_ITERATIONS: usize = 50;

fn solve_linear<const N: usize>(mut a: [[f64; N]; N], mut v: [f64; N]) -> Option<[f64; N]> {
    for col in 0..N {
        let pivot = (col..N).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[pivot][col].abs() < 1e-300 {
            return None;
        }
        a.swap(col, pivot);
        v.swap(col, pivot);
        let pivot_row = a[col];
        for row in col + 1..N {
            let factor = a[row][col] / pivot_row[col];
            for (dst, src) in a[row].iter_mut().zip(pivot_row.iter()).skip(col) {
                *dst -= factor * src;
            }
            v[row] -= factor * v[col];
        }
    }
    for col in (0..N).rev() {
        let mut s = v[col];
        for k in col + 1..N {
            s -= a[col][k] * v[k];
        }
        v[col] = s / a[col][col];
    }
    Some(v)
}

impl<const N: usize> ImplicitStage<N> for NewtonStage {
    fn solve(
        &self,
        t: f64,
        p: &[f64; N],
        b: f64,
        guess: &[f64; N],
        rhs: &mut dyn FnMut(f64, &[f64; N]) -> [f64; N],
    ) -> [f64; N] {
        let mut x = *guess;
        for _ in 0..NEWTON_MAX_ITERATIONS {
            let f = rhs(t, &x);
            let mut residual = [0.0; N];
            for k in 0..N {
                residual[k] = x[k] - p[k] - b * f[k];
            }
            let mut jacobian = [[0.0; N]; N];
            for col in 0..N {
                let dx = 1e-7 * (1.0 + x[col].abs());
                let mut shifted = x;
                shifted[col] += dx;
                let fs = rhs(t, &shifted);
                for row in 0..N {
                    let identity = if row == col { 1.0 } else { 0.0 };
                    jacobian[row][col] = identity - b * (fs[row] - f[row]) / dx;
                }
            }
            let delta = solve_linear(jacobian, residual).unwrap_or(residual);
            let mut converged = true;
            for k in 0..N {
                x[k] -= delta[k];
                converged &= delta[k].abs() <= 1e-14 * (1.0 + x[k].abs());
            }
            if converged {
                break;
            }
        }
        x
    }
}

/// Exact stage for the VdP system f = (y, μ(1 − x²)y − x) with this μ (ignores `rhs`).
///
/// x = p_x + b·y is linear in y; substituting it leaves the cubic
/// F(y) = (1 + b²)y − p_y + b·p_x − bμ(1 − u²)y = 0, u = p_x + b·y, leading coefficient b³μ.
/// F′(y) ≥ 1 + b² − bμ(1 + p_x²/3), so for the small b of practical T (b ≈ 0.034 at γ = 0.95,
/// T = 0.01) F is strictly increasing and the real root is unique. The root is bracketed by
/// doubling an interval around the previous y until F changes sign (F → ±∞ guarantees this),
/// then found by Newton steps safeguarded by bisection, to round-off. If F is not monotone (large
/// b·μ·p_x², i.e. a huge T or state) the same search returns a root inside the smallest such
/// bracket around the previous y, which is the trajectory's continuation whenever that bracket
/// holds a single root.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VdpCubicStage {
    /// The VdP damping parameter μ.
    pub mu: f64,
}

/// Bracket-doubling cap of [`VdpCubicStage`].
const BRACKET_MAX_DOUBLINGS: usize = 200;
/// Newton/bisection iteration cap of [`VdpCubicStage`].
const ROOT_MAX_ITERATIONS: usize = 200;

impl VdpCubicStage {
    fn residual(&self, y: f64, px: f64, py: f64, b: f64) -> (f64, f64) {
        let u = px + b * y;
        let value = (1.0 + b * b) * y - py + b * px - b * self.mu * (1.0 - u * u) * y;
        let slope = 1.0 + b * b - b * self.mu * (1.0 - u * u) + 2.0 * b * b * self.mu * u * y;
        (value, slope)
    }

    /// The y root of the cubic for known p = (p_x, p_y), starting near `y_guess`.
    pub fn solve_y(&self, px: f64, py: f64, b: f64, y_guess: f64) -> f64 {
        let f = |y: f64| self.residual(y, px, py, b);
        let (f_guess, _) = f(y_guess);
        if f_guess == 0.0 || !f_guess.is_finite() {
            return y_guess;
        }
        let mut width = 1e-3 * (1.0 + y_guess.abs());
        let (mut lo, mut hi) = (y_guess, y_guess);
        for _ in 0..BRACKET_MAX_DOUBLINGS {
            lo = y_guess - width;
            hi = y_guess + width;
            if f(lo).0 <= 0.0 && f(hi).0 >= 0.0 {
                break;
            }
            width *= 2.0;
        }
        let mut y = y_guess.clamp(lo, hi);
        for _ in 0..ROOT_MAX_ITERATIONS {
            let (value, slope) = f(y);
            if value == 0.0 {
                return y;
            }
            if value < 0.0 {
                lo = y;
            } else {
                hi = y;
            }
            let newton = y - value / slope;
            let next = if slope.is_finite() && slope != 0.0 && newton > lo && newton < hi {
                newton
            } else {
                0.5 * (lo + hi)
            };
            if (next - y).abs() <= 1e-15 * (1.0 + y.abs()) || hi - lo <= 1e-15 * (1.0 + y.abs()) {
                return next;
            }
            y = next;
        }
        y
    }
}

impl ImplicitStage<2> for VdpCubicStage {
    fn solve(
        &self,
        _t: f64,
        p: &[f64; 2],
        b: f64,
        guess: &[f64; 2],
        _rhs: &mut dyn FnMut(f64, &[f64; 2]) -> [f64; 2],
    ) -> [f64; 2] {
        let y = self.solve_y(p[0], p[1], b, guess[1]);
        [p[0] + b * y, y]
    }
}

/// Seed 002's CFE + Al-Alaoui difference equations as a commensurate solver (module docs).
#[derive(Debug)]
pub struct CfeSolver<const N: usize> {
    params: OperatorParams,
    set: CfeCoefficientSet,
    filter: FirstOrderFilter,
    stage: Box<dyn ImplicitStage<N>>,
    x0: [f64; N],
    x: [f64; N],
    /// f(x[n]) (None before the first step).
    f_last: Option<[f64; N]>,
    steps: usize,
}

impl<const N: usize> CfeSolver<N> {
    /// A solver of order γ = `params.alpha`, sampling time T = `params.h`, from `x0`, with the
    /// given coefficient set and implicit-stage solver.
    pub fn new(
        params: OperatorParams,
        x0: [f64; N],
        set: CfeCoefficientSet,
        stage: Box<dyn ImplicitStage<N>>,
    ) -> Self {
        let filter = CfeCoefficients::new(params.alpha, params.h, set).integrator();
        Self { params, set, filter, stage, x0, x: x0, f_last: None, steps: 0 }
    }

    /// The coefficient set in use.
    pub fn coefficient_set(&self) -> CfeCoefficientSet {
        self.set
    }
}

impl<const N: usize> CommensurateSolver<N> for CfeSolver<N> {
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
        self.x
    }

    fn step(&mut self, rhs: &mut dyn FnMut(f64, &[f64; N]) -> [f64; N]) {
        let t_prev = self.time();
        let f_prev = match self.f_last {
            Some(f) => f,
            None => rhs(t_prev, &self.x),
        };
        // x[n] = x₀ + b0·f(x[n]) + b1·f(x[n−1]) − a1·(x[n−1] − x₀)  ⇒  x[n] = p + b0·f(x[n]).
        let mut p = [0.0; N];
        for k in 0..N {
            p[k] = self.x0[k] + self.filter.output(0.0, f_prev[k], self.x[k] - self.x0[k]);
        }
        let t_next = t_prev + self.params.h;
        let x_next = self.stage.solve(t_next, &p, self.filter.b0, &self.x, rhs);
        self.f_last = Some(rhs(t_next, &x_next));
        self.x = x_next;
        self.steps += 1;
    }

    fn memory_bytes(&self) -> usize {
        core::mem::size_of::<Self>() + core::mem::size_of_val(&*self.stage)
    }
}
