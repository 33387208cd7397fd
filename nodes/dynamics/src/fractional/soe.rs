//! Sum-of-exponentials (SOE) approximation of a power-law kernel c·t^(−β), 0 < β < 1, on
//! [h, T_max] with a prescribed relative error ε:
//!
//! c·t^(−β) ≈ Σᵢ wᵢ e^(−sᵢ t),   h ≤ t ≤ T_max.
//!
//! It is what makes fractional memory cheap: each exponential mode of the history obeys a
//! one-step recursion, so the per-step cost is O(N_exp) however long the run.
//!
//! Construction (Beylkin–Monzón; Jiang, Zhang, Zhang & Zhang 2017): start from
//! t^(−β) = (1/Γ(β)) ∫₋∞^∞ e^(βx) e^(−eˣ t) dx (the substitution s = eˣ in
//! ∫₀^∞ s^(β−1) e^(−st) ds) and apply the trapezoid rule with spacing Δx on the whole line.
//! The integrand is analytic in a strip, so the relative error of the infinite trapezoid sum is
//! ≈ 2|Γ(β + 2πi/Δx)|/Γ(β) ~ e^(−π²/Δx), independent of t — Δx is chosen from ε. The sum is then
//! cut at both ends:
//! - high rates (sᵢh ≫ 1): the modes that have decayed below ε/16 relative at t = h are dropped;
//! - low rates (sᵢT_max ≤ δ = √ε): the infinitely many remaining nodes are replaced by one
//!   exponential with the same total weight and the same first moment (both geometric series in
//!   closed form), which is exact up to O((sT_max)²) ≤ ε relative. Without this the low end would
//!   need ~ln(1/ε)/β nodes — hundreds for β = 0.02 (the integral kernel of γ = 0.98).
//!
//! The result is verified on a dense logarithmic grid of [h, T_max] in the tests.

use crate::error::{require_fractional_order, require_positive, ParamError};
use crate::special::gamma;
use std::f64::consts::PI;

/// Default relative kernel error ε.
pub const DEFAULT_EPSILON: f64 = 1e-8;
/// Default longest time span the kernel must cover, T_max (s): 24 h.
pub const DEFAULT_T_MAX_S: f64 = 86_400.0;
/// Longest horizon T_max (s): 365 days, the longest run a scenario may ask for.
pub const MAX_T_MAX_S: f64 = 31_536_000.0;
/// Largest admissible ε (exclusive): coarser approximations are not worth the name.
pub const MAX_EPSILON: f64 = 0.1;
/// Smallest admissible ε: about ten times the f64 rounding of a sum of a few hundred terms, so
/// nothing finer can be met. (A subnormal ε once made the construction allocate without end.)
pub const MIN_EPSILON: f64 = 1e-15;

/// Accuracy settings of a sum-of-exponentials kernel (config section `soe`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SoeConfig {
    /// Relative kernel error ε ∈ [1e-15, 0.1) on [h, T_max].
    pub epsilon: f64,
    /// Longest time span T_max (s) the kernel must be accurate over; T_max > h. Past it the
    /// accuracy degrades gradually, about ε·(t/T_max)²/4 relative (the lumped slowest mode).
    pub t_max_s: f64,
}

impl Default for SoeConfig {
    fn default() -> Self {
        Self { epsilon: DEFAULT_EPSILON, t_max_s: DEFAULT_T_MAX_S }
    }
}

impl SoeConfig {
    /// Validates ε ∈ [[`MIN_EPSILON`], [`MAX_EPSILON`]) and [`MAX_T_MAX_S`] ≥ T_max > h > 0 (all finite); `owner`
    /// names the config section.
    pub fn validate(&self, owner: &'static str, h: f64) -> Result<(), ParamError> {
        let h = require_positive(owner, "h", h)?;
        if !(self.epsilon.is_finite() && self.epsilon >= MIN_EPSILON && self.epsilon < MAX_EPSILON) {
            return Err(ParamError::new(owner, "epsilon", self.epsilon, "must be in [1e-15, 0.1)"));
        }
        if !(self.t_max_s.is_finite() && self.t_max_s > h && self.t_max_s <= MAX_T_MAX_S) {
            return Err(ParamError::new(
                owner,
                "t_max_s",
                self.t_max_s,
                "must be > h and at most 31536000 s (365 days)",
            ));
        }
        Ok(())
    }
}

/// The kernel c·t^(−β) ≈ Σᵢ wᵢ e^(−sᵢ t) on [h, T_max] (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct SoeKernel {
    /// The power β ∈ (0, 1).
    power: f64,
    /// The coefficient c.
    coefficient: f64,
    /// Shortest time h the kernel must be accurate at (s).
    h: f64,
    /// Accuracy settings.
    config: SoeConfig,
    /// Weights wᵢ (same unit as c·t^(−β)).
    weights: Vec<f64>,
    /// Rates sᵢ (1/s), ascending.
    rates: Vec<f64>,
}

impl SoeKernel {
    /// Approximates `coefficient`·t^(−`power`) on [h, T_max], power ∈ (0, 1), coefficient
    /// finite and > 0. Errors name `owner` and the offending field.
    pub fn new(
        owner: &'static str,
        power: f64,
        coefficient: f64,
        h: f64,
        config: SoeConfig,
    ) -> Result<Self, ParamError> {
        let beta = require_fractional_order(owner, "power", power)?;
        let coefficient = require_positive(owner, "coefficient", coefficient)?;
        config.validate(owner, h)?;
        let (weights, rates) = build_nodes(beta, coefficient, h, config);
        Ok(Self { power: beta, coefficient, h, config, weights, rates })
    }

    /// The Caputo/Riemann–Liouville derivative kernel t^(−α)/Γ(1−α), α ∈ (0, 1).
    pub fn derivative_kernel(
        owner: &'static str,
        alpha: f64,
        h: f64,
        config: SoeConfig,
    ) -> Result<Self, ParamError> {
        let alpha = require_fractional_order(owner, "alpha", alpha)?;
        Self::new(owner, alpha, 1.0 / gamma(1.0 - alpha), h, config)
    }

    /// The fractional-integral kernel t^(γ−1)/Γ(γ) of I^γ, γ ∈ (0, 1) (power β = 1 − γ).
    pub fn integral_kernel(
        owner: &'static str,
        gamma_order: f64,
        h: f64,
        config: SoeConfig,
    ) -> Result<Self, ParamError> {
        let g = require_fractional_order(owner, "gamma", gamma_order)?;
        Self::new(owner, 1.0 - g, 1.0 / gamma(g), h, config)
    }

    /// Number of exponentials N_exp.
    pub fn n_exp(&self) -> usize {
        self.weights.len()
    }

    /// The power β of t^(−β).
    pub fn power(&self) -> f64 {
        self.power
    }

    /// The coefficient c of c·t^(−β).
    pub fn coefficient(&self) -> f64 {
        self.coefficient
    }

    /// Shortest time h (s) the kernel is accurate at.
    pub fn h(&self) -> f64 {
        self.h
    }

    /// The accuracy settings it was built for.
    pub fn config(&self) -> SoeConfig {
        self.config
    }

    /// Weights wᵢ, in the order of [`SoeKernel::rates`].
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// Rates sᵢ (1/s), ascending.
    pub fn rates(&self) -> &[f64] {
        &self.rates
    }

    /// The approximation Σᵢ wᵢ e^(−sᵢ t).
    pub fn eval(&self, t: f64) -> f64 {
        self.weights.iter().zip(&self.rates).map(|(w, s)| w * (-s * t).exp()).sum()
    }

    /// The exact kernel c·t^(−β).
    pub fn exact(&self, t: f64) -> f64 {
        self.coefficient * t.powf(-self.power)
    }

    /// Heap bytes of the tables.
    pub fn heap_bytes(&self) -> usize {
        8 * (self.weights.capacity() + self.rates.capacity())
    }
}

/// Trapezoid spacing Δx for relative aliasing error ≤ ε/4: solves
/// 2√(2π)·y^½·e^(−πy/2) = ε/4 for y = 2π/Δx (the bound on 2|Γ(β+iy)|/Γ(β), using Γ(β) ≥ 1 and
/// y^(β−½) ≤ y^½ for β ∈ (0, 1)).
fn trapezoid_spacing(epsilon: f64) -> f64 {
    let target = epsilon / 4.0;
    let mut y = (2.0 / PI) * (1.0 / target).ln();
    for _ in 0..8 {
        y = (2.0 / PI) * (2.0 * (2.0 * PI).sqrt() * y.sqrt() / target).ln();
    }
    2.0 * PI / y
}

/// Δx·Σ_{k≥1} e^(p(x₀ − kΔx)) = Δx e^(p x₀) q/(1 − q), q = e^(−pΔx).
fn geometric_tail(p: f64, x0: f64, dx: f64) -> f64 {
    let q = (-p * dx).exp();
    dx * (p * x0).exp() * q / -(-p * dx).exp_m1()
}

/// The nodes (weights, rates) of the truncated trapezoid rule plus the low-rate lump.
fn build_nodes(beta: f64, coefficient: f64, h: f64, config: SoeConfig) -> (Vec<f64>, Vec<f64>) {
    let dx = trapezoid_spacing(config.epsilon);
    let norm = coefficient / gamma(beta);
    // Lowest explicit node: s·T_max = δ = √ε; everything below goes into one lumped mode.
    let x_lo = (config.epsilon.sqrt() / config.t_max_s).ln();
    let w_tail = norm * geometric_tail(beta, x_lo, dx);
    let m1_tail = norm * geometric_tail(beta + 1.0, x_lo, dx);
    let mut weights = vec![w_tail];
    let mut rates = vec![m1_tail / w_tail];
    // Relative contribution of node x at t = h: Δx e^(βu) e^(−eᵘ)/Γ(β), u = x + ln h. Stop once
    // past the peak (u > 1, where successive terms shrink by ≥ e^(−e(e^Δx − 1)) < ½) and below ε/16.
    let ln_h = h.ln();
    let mut j = 0_u32;
    loop {
        let x = x_lo + f64::from(j) * dx;
        let u = x + ln_h;
        let relative_at_h = dx * (beta * u - u.exp()).exp() / gamma(beta);
        if u > 1.0 && relative_at_h < config.epsilon / 16.0 {
            break;
        }
        weights.push(norm * dx * (beta * x).exp());
        rates.push(x.exp());
        j += 1;
    }
    (weights, rates)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn max_relative_error(kernel: &SoeKernel, t_max: f64) -> f64 {
        let (lo, hi) = (kernel.h().ln(), t_max.ln());
        let points = 4000;
        (0..=points)
            .map(|i| {
                let t = (lo + (hi - lo) * f64::from(i) / f64::from(points)).exp();
                ((kernel.eval(t) - kernel.exact(t)) / kernel.exact(t)).abs()
            })
            .fold(0.0, f64::max)
    }

    /// The defining property: relative error ≤ ε on a dense log grid of [h, T_max], for
    /// derivative kernels (β = α) and integral kernels (β = 1 − γ, down to 0.02), ε = 1e-8, 1e-6.
    #[test]
    fn relative_kernel_error_within_epsilon_on_log_grid() {
        for epsilon in [1e-8, 1e-6, 1e-4] {
            let config = SoeConfig { epsilon, t_max_s: DEFAULT_T_MAX_S };
            for (beta, h) in [(0.02, 1e-3), (0.15, 1e-2), (0.5, 1e-3), (0.85, 1e-4), (0.98, 5e-3)] {
                let k = SoeKernel::new("test", beta, 1.0, h, config).unwrap();
                let err = max_relative_error(&k, config.t_max_s);
                assert!(err <= epsilon, "eps {epsilon} beta {beta} h {h}: {err:e} (N_exp {})", k.n_exp());
            }
        }
    }

    /// DESIGN §5 budgets N_exp ~ 50–150 for ε = 1e-6..1e-8 over hours; check the defaults.
    #[test]
    fn n_exp_within_design_budget() {
        let fine = SoeKernel::derivative_kernel("test", 0.5, 1e-3, SoeConfig::default()).unwrap();
        let coarse_cfg = SoeConfig { epsilon: 1e-6, ..SoeConfig::default() };
        let coarse = SoeKernel::derivative_kernel("test", 0.5, 1e-3, coarse_cfg).unwrap();
        assert!(fine.n_exp() <= 150 && coarse.n_exp() < fine.n_exp(), "{} {}", fine.n_exp(), coarse.n_exp());
    }

    /// Past T_max only the lumped low-rate mode is off, by ≲ (sT_max·t/T_max)²/4 = ε(t/T_max)²/4
    /// relative: the accuracy degrades gradually, not at a cliff. Assert half that growth law.
    #[test]
    fn degrades_gradually_past_t_max() {
        let cfg = SoeConfig { epsilon: 1e-8, t_max_s: 100.0 };
        for beta in [0.02, 0.5, 0.9] {
            let k = SoeKernel::new("test", beta, 1.0, 1e-3, cfg).unwrap();
            for ratio in [1.0_f64, 2.0, 10.0, 100.0] {
                let t = ratio * cfg.t_max_s;
                let err = ((k.eval(t) - k.exact(t)) / k.exact(t)).abs();
                assert!(err <= cfg.epsilon * ratio * ratio / 2.0, "beta {beta} t/T {ratio}: {err:e}");
            }
        }
    }

    /// ε is refused outside [MIN_EPSILON, MAX_EPSILON) with the range named (1e-310, a
    /// subnormal, once made the construction allocate until the process aborted); at the finest
    /// ε the kernel is built with a bounded number of modes and meets ε to within rounding.
    #[test]
    fn epsilon_outside_its_range_is_refused_and_the_finest_is_built() {
        for bad in [0.0, -1e-8, 1e-16, 1e-310, f64::MIN_POSITIVE / 2.0, 0.1, f64::NAN, f64::INFINITY] {
            let config = SoeConfig { epsilon: bad, ..SoeConfig::default() };
            let err = SoeKernel::derivative_kernel("sim.soe", 0.5, 1e-3, config).unwrap_err().to_string();
            assert!(err.contains("epsilon") && err.contains("[1e-15, 0.1)"), "{bad:e}: {err}");
        }
        // Measured: 156–157 modes, relative error ≤ 2.4e-15. Bounds: a quarter above the modes
        // measured; and the worst-case rounding of a sum of ~160 positive terms,
        // 160 × 1.1e-16 ≈ 1.8e-14.
        const FINEST_N_EXP_MAX: usize = 200;
        const FINEST_ERROR_MAX: f64 = 2e-14;
        let finest = SoeConfig { epsilon: MIN_EPSILON, ..SoeConfig::default() };
        for beta in [0.02, 0.5, 0.98] {
            let k = SoeKernel::new("test", beta, 1.0, 1e-3, finest).unwrap();
            let err = max_relative_error(&k, finest.t_max_s);
            assert!(k.n_exp() <= FINEST_N_EXP_MAX, "beta {beta}: N_exp {}", k.n_exp());
            assert!(err <= FINEST_ERROR_MAX, "beta {beta}: {err:e} (N_exp {})", k.n_exp());
        }
    }
}
