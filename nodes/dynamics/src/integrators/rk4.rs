//! Classical fixed-step fourth-order Runge–Kutta for systems whose right-hand side contains
//! fractional derivatives (seed 000, eqs. 28–33).
//!
//! The right-hand side receives the stage fraction θ ∈ {0, ½, ½, 1} and the stage state, so a
//! model can evaluate its fractional operators at t_i + θh with the stage value (without
//! committing it) and its inputs at the same instant.

use nalgebra::SVector;

/// Stage fractions θ of the four RK4 stages: the stages are evaluated at t_i + θh.
pub const RK4_STAGE_THETAS: [f64; 4] = [0.0, 0.5, 0.5, 1.0];

/// A state vector RK4 can combine: `self + a·k`.
pub trait Rk4State: Clone {
    /// Returns `self + a·k`.
    fn add_scaled(&self, a: f64, k: &Self) -> Self;
}

impl<const N: usize> Rk4State for [f64; N] {
    fn add_scaled(&self, a: f64, k: &Self) -> Self {
        let mut out = *self;
        for (o, ki) in out.iter_mut().zip(k) {
            *o += a * ki;
        }
        out
    }
}

impl<const N: usize> Rk4State for SVector<f64, N> {
    fn add_scaled(&self, a: f64, k: &Self) -> Self {
        self + k * a
    }
}

/// One RK4 step of size `h` from `state`: q_{i+1} = q_i + h/6·(k₁ + 2k₂ + 2k₃ + k₄) with
/// k₁ = f(0, q_i), k₂ = f(½, q_i + h/2·k₁), k₃ = f(½, q_i + h/2·k₂), k₄ = f(1, q_i + h·k₃).
/// `rhs(θ, q)` is the derivative at t_i + θh for the stage state q.
pub fn rk4_step<S: Rk4State>(h: f64, state: &S, mut rhs: impl FnMut(f64, &S) -> S) -> S {
    let [t1, t2, t3, t4] = RK4_STAGE_THETAS;
    let k1 = rhs(t1, state);
    let k2 = rhs(t2, &state.add_scaled(0.5 * h, &k1));
    let k3 = rhs(t3, &state.add_scaled(0.5 * h, &k2));
    let k4 = rhs(t4, &state.add_scaled(h, &k3));
    state.add_scaled(h / 6.0, &k1).add_scaled(h / 3.0, &k2).add_scaled(h / 3.0, &k3).add_scaled(h / 6.0, &k4)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Error of integrating the harmonic oscillator x'' = −x over [0, 2π] with n steps.
    fn oscillator_error(n: usize) -> f64 {
        let h = 2.0 * std::f64::consts::PI / n as f64;
        let mut x = [1.0, 0.0];
        for _ in 0..n {
            x = rk4_step(h, &x, |_, q| [q[1], -q[0]]);
        }
        ((x[0] - 1.0).powi(2) + x[1].powi(2)).sqrt()
    }

    /// Halving h must divide the global error by 2⁴ = 16 (fourth order); 14–18 allows for the
    /// next term of the error expansion at these step counts.
    #[test]
    fn fourth_order_convergence_on_the_harmonic_oscillator() {
        let ratio = oscillator_error(50) / oscillator_error(100);
        assert!((14.0..18.0).contains(&ratio), "error ratio {ratio}");
    }

    /// The stage fractions reach the rhs in order, and nalgebra vectors step like arrays.
    #[test]
    fn stage_thetas_and_nalgebra_states() {
        let mut seen = Vec::new();
        let x = SVector::<f64, 2>::new(1.0, 0.0);
        let y = rk4_step(0.1, &x, |theta, q| {
            seen.push(theta);
            SVector::<f64, 2>::new(q[1], -q[0])
        });
        assert_eq!(seen, RK4_STAGE_THETAS.to_vec());
        let z = rk4_step(0.1, &[1.0, 0.0], |_, q| [q[1], -q[0]]);
        assert!((y[0] - z[0]).abs() < 1e-15 && (y[1] - z[1]).abs() < 1e-15);
        // RK4 reproduces cos(0.1) to O(h⁵) ≈ 1e-7 (local truncation, constant 1/120).
        assert!((y[0] - 0.1f64.cos()).abs() < 1e-7);
    }
}
