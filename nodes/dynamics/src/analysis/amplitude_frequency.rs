//! Seed 003's first-approximation resonance analysis (DESIGN §4.5): the amplitude–frequency
//! equation (eq. 39), its real roots a > 0 at a given η, their stability (eqs. 49–50) and the
//! stability of the trivial solution a = 0.
//!
//! Reading of the paper, re-derived: the averaged equations (35) are
//! ȧ = κ[F(a) − a·P(ψ)], ψ̇ = (κ/a)[G(a) + a·Q(ψ)], κ = ε/(α²+ω²), with
//! F = ⅜(k − αω²h)a³ + R₁, G = (α²+ω²)σa/Ω + 3/(4Ω)(αk + ω⁴h)a³ + R₂ (R₁, R₂ of eqs. 33–34),
//! P = (c/4)cos2ψ + (cα/2Ω)sin2ψ, Q = (c/4)sin2ψ − (cα/2Ω)cos2ψ. Solving eq. 21 for B₁ gives
//! the denominator ω·a(α²+ω²) — eq. 25 prints Ω·a(α²+ω²), a factor 2 slip that does not touch
//! the stationary points (eqs. 37–39) and with which the paper's own Z and S (eqs. 45–46)
//! are consistent. The Jacobian at a stationary point then has trace
//! Z = κ[3/2(k − αω²h)a² + (aR₁)′/a] and determinant S ∝ a·∂W/∂a, so Routh–Hurwitz gives
//! eq. 49 (Z < 0) and eq. 50 (∂W/∂a > 0), W the left side of eq. 39 minus c²/4 — eq. 50 is
//! literally ∂W/∂a. With Ω ≈ 2ω (first approximation) one has the identity
//! W + c²/4 = 4ω²/(α²+ω²)·((F/a)² + (G/a)²), checked in the tests.

use std::f64::consts::PI;

use crate::error::{require_positive, ParamError};
use crate::models::ThirdOrderParams;

/// Configuration section name used in errors.
const OWNER: &str = "amplitude_frequency";

/// Default upper end of the amplitude scan.
pub const AMPLITUDE_SCAN_MAX: f64 = 10.0;
/// Default number of grid intervals of the amplitude scan (spacing 5e-4 on (0, 10]).
pub const AMPLITUDE_SCAN_POINTS: usize = 20_000;

/// The fractional-damping constants δ_p ω^p cos(pπ/2) and δ_p ω^(p−1) sin(pπ/2) of eq. 39.
fn fractional_terms(p: &ThirdOrderParams) -> (f64, f64) {
    let (c, s) = ((p.p * PI / 2.0).cos(), (p.p * PI / 2.0).sin());
    (p.delta_p * p.omega.powf(p.p) * c, p.delta_p * p.omega.powf(p.p - 1.0) * s)
}

/// Detuning σ from εσ = ω²(1 − η²).
pub fn sigma(p: &ThirdOrderParams, eta: f64) -> f64 {
    p.omega * p.omega * (1.0 - eta * eta) / p.epsilon
}

/// The two brackets of eq. 39: (ασ + ¾ka² + δ_pω^p cos(pπ/2), σ + ¾ω²ha² + δ_pω^(p−1)
/// sin(pπ/2) + 8ωh₂a/(3π)).
fn brackets(p: &ThirdOrderParams, eta: f64, a: f64) -> (f64, f64) {
    let s = sigma(p, eta);
    let (dc, ds) = fractional_terms(p);
    let w = p.omega;
    let b1 = p.alpha * s + 0.75 * p.k * a * a + dc;
    let b2 = s + 0.75 * w * w * p.h * a * a + ds + 8.0 * w * p.h2 * a / (3.0 * PI);
    (b1, b2)
}

/// W(a) = left side of eq. 39 minus c²/4; stationary amplitudes are its roots.
pub fn residual(p: &ThirdOrderParams, eta: f64, a: f64) -> f64 {
    let (b1, b2) = brackets(p, eta, a);
    b1 * b1 + p.omega * p.omega * b2 * b2 - p.c * p.c / 4.0
}

/// ∂W/∂a — the left side of eq. 50: 3ka·b₁ + 2ω²·b₂·(3/2ω²ha + 8ωh₂/(3π)).
pub fn residual_slope(p: &ThirdOrderParams, eta: f64, a: f64) -> f64 {
    let (b1, b2) = brackets(p, eta, a);
    let w = p.omega;
    3.0 * p.k * a * b1 + 2.0 * w * w * b2 * (1.5 * w * w * p.h * a + 8.0 * w * p.h2 / (3.0 * PI))
}

/// Left side of eq. 49 (must be < 0 for stability):
/// 3(k − αω²h)a³ + 2aδ_pω^(p−1)(ω cos(pπ/2) − α sin(pπ/2)) − (8α/π)h₂ωa².
pub fn trace_condition(p: &ThirdOrderParams, a: f64) -> f64 {
    let w = p.omega;
    let (c, s) = ((p.p * PI / 2.0).cos(), (p.p * PI / 2.0).sin());
    3.0 * (p.k - p.alpha * w * w * p.h) * a.powi(3)
        + 2.0 * a * p.delta_p * w.powf(p.p - 1.0) * (w * c - p.alpha * s)
        - 8.0 * p.alpha / PI * p.h2 * w * a * a
}

/// One stationary amplitude of the resonance at a given η.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StationaryAmplitude {
    /// The amplitude a₀ > 0.
    pub a: f64,
    /// W(a₀) (eq. 39 residual; ~1e-17 after bisection).
    pub residual: f64,
    /// Left side of eq. 49 (stable needs < 0).
    pub trace_eq49: f64,
    /// Left side of eq. 50, ∂W/∂a (stable needs > 0).
    pub slope_eq50: f64,
    /// Both eq. 49 and eq. 50 hold.
    pub stable: bool,
}

/// Every root a ∈ (0, `a_max`] of eq. 39 at `eta`, ascending: W is sampled on `intervals`
/// equal intervals, each sign change is bisected to machine precision. Double roots that only
/// touch zero (the fold points, where two branches meet) are missed by design.
pub fn stationary_amplitudes(
    p: &ThirdOrderParams,
    eta: f64,
    a_max: f64,
    intervals: usize,
) -> Result<Vec<StationaryAmplitude>, ParamError> {
    p.validate()?;
    require_positive(OWNER, "eta", eta)?;
    require_positive(OWNER, "a_max", a_max)?;
    if intervals < 2 {
        return Err(ParamError::new(OWNER, "intervals", intervals as f64, "must be at least 2"));
    }
    let f = |a: f64| residual(p, eta, a);
    let da = a_max / intervals as f64;
    let mut roots = Vec::new();
    let mut lo = da * 1e-6;
    let mut f_lo = f(lo);
    for i in 1..=intervals {
        let hi = da * i as f64;
        let f_hi = f(hi);
        if f_hi == 0.0 {
            roots.push(hi);
        } else if f_lo != 0.0 && (f_lo < 0.0) != (f_hi < 0.0) {
            roots.push(bisect(&f, lo, hi, f_lo));
        }
        lo = hi;
        f_lo = f_hi;
    }
    Ok(roots
        .into_iter()
        .map(|a| {
            let trace_eq49 = trace_condition(p, a);
            let slope_eq50 = residual_slope(p, eta, a);
            StationaryAmplitude {
                a,
                residual: f(a),
                trace_eq49,
                slope_eq50,
                stable: trace_eq49 < 0.0 && slope_eq50 > 0.0,
            }
        })
        .collect())
}

/// Bisection of a bracketed sign change of `f` on [lo, hi] until the midpoint stops moving.
fn bisect(f: &impl Fn(f64) -> f64, mut lo: f64, mut hi: f64, mut f_lo: f64) -> f64 {
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        let f_mid = f(mid);
        if f_mid == 0.0 {
            return mid;
        }
        if (f_mid < 0.0) == (f_lo < 0.0) {
            lo = mid;
            f_lo = f_mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Stability of the trivial solution x = 0 in the first approximation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrivialStability {
    /// Largest real part of the linearised averaged system's eigenvalues,
    /// κ(f₀ + Re√(q² − g₀²)) (1/s): f₀ = R₁/a, g₀ = G/a at a → 0, q = c√(α²+ω²)/(4ω).
    pub growth_rate_per_s: f64,
    /// The growth rate is positive: parametric resonance grows from x = 0.
    pub unstable: bool,
}

/// The linearised averaged equations at a = 0. In Cartesian form their eigenvalues are
/// κ(f₀ ± √(q² − g₀²)); when f₀ ≤ 0 the trivial solution is unstable exactly when W(0) < 0.
/// Outside that band the real part is κf₀ — for Section 4's parameters (α = ω = 1, p = ½)
/// f₀ = ½δ_p(cos π/4 − sin π/4) = 0, so x = 0 is only marginally stable to first order and
/// the nonlinear damping (k − αω²h < 0, h₂ > 0) decides; |f₀| below 1e-12 of its scale is
/// treated as 0 so rounding does not flag it unstable.
pub fn trivial_stability(p: &ThirdOrderParams, eta: f64) -> Result<TrivialStability, ParamError> {
    p.validate()?;
    require_positive(OWNER, "eta", eta)?;
    let w = p.omega;
    let kappa = p.epsilon / (p.alpha * p.alpha + w * w);
    let (c, s) = ((p.p * PI / 2.0).cos(), (p.p * PI / 2.0).sin());
    let frac = 0.5 * p.delta_p * w.powf(p.p - 1.0);
    let mut f0 = frac * (w * c - p.alpha * s);
    if f0.abs() <= 1e-12 * frac.abs() * (w.abs() + p.alpha.abs()) {
        f0 = 0.0;
    }
    let g0 = (p.alpha * p.alpha + w * w) * sigma(p, eta) / (2.0 * w) + frac * (p.alpha * c + w * s);
    let q2 = p.c * p.c * (p.alpha * p.alpha + w * w) / (16.0 * w * w);
    let growth = kappa * (f0 + (q2 - g0 * g0).max(0.0).sqrt());
    Ok(TrivialStability { growth_rate_per_s: growth, unstable: growth > 0.0 })
}

/// The band (η_low, η_high) where W(0) < 0, i.e. where parametric resonance can start from
/// x = 0 (when f₀ ≤ 0): W(0) is a quadratic in σ,
/// (α²+ω²)σ² + 2(αd_c + ω²d_s)σ + d_c² + ω²d_s² − c²/4, mapped back by η² = 1 − εσ/ω².
/// `None` when W(0) ≥ 0 for every σ or the band maps to no real η.
pub fn trivial_instability_band(p: &ThirdOrderParams) -> Result<Option<(f64, f64)>, ParamError> {
    p.validate()?;
    let (dc, ds) = fractional_terms(p);
    let w2 = p.omega * p.omega;
    let qa = p.alpha * p.alpha + w2;
    let qb = 2.0 * (p.alpha * dc + w2 * ds);
    let qc = dc * dc + w2 * ds * ds - p.c * p.c / 4.0;
    let disc = qb * qb - 4.0 * qa * qc;
    if disc <= 0.0 {
        return Ok(None);
    }
    let sigma_hi = (-qb + disc.sqrt()) / (2.0 * qa);
    let sigma_lo = (-qb - disc.sqrt()) / (2.0 * qa);
    let eta_of = |s: f64| (1.0 - p.epsilon * s / w2).max(0.0).sqrt();
    let (eta_lo, eta_hi) = (eta_of(sigma_hi), eta_of(sigma_lo));
    Ok(if eta_hi > eta_lo { Some((eta_lo, eta_hi)) } else { None })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The identity W + c²/4 = 4ω²/(α²+ω²)((F/a)² + (G/a)²) (Ω = 2ω) that links eq. 39 to the
    /// averaged equations, at non-default parameters so every term is exercised; both sides
    /// are the same polynomial, so they agree to rounding (1e-15 relative).
    #[test]
    fn eq39_matches_the_averaged_equations() {
        let p = ThirdOrderParams {
            omega: 1.3,
            alpha: 0.7,
            delta_p: 0.05,
            p: 0.3,
            h: 0.02,
            h2: 0.03,
            ..ThirdOrderParams::default()
        };
        let (w, al) = (p.omega, p.alpha);
        let (c, s) = ((p.p * PI / 2.0).cos(), (p.p * PI / 2.0).sin());
        let big_w = 2.0 * w;
        for (eta, a) in [(1.01, 0.1), (0.98, 0.5), (1.0, 1.0)] {
            let sg = sigma(&p, eta);
            let f = 0.375 * (p.k - al * w * w * p.h) * a * a
                + 0.5 * p.delta_p * w.powf(p.p - 1.0) * (w * c - al * s)
                - 4.0 * al / (3.0 * PI) * p.h2 * w * a;
            let g = (al * al + w * w) * sg / big_w
                + 3.0 / (4.0 * big_w) * (al * p.k + w.powi(4) * p.h) * a * a
                + 0.5 * p.delta_p * w.powf(p.p - 1.0) * (al * c + w * s)
                + 4.0 / (3.0 * PI) * p.h2 * w * w * a;
            let lhs = residual(&p, eta, a) + p.c * p.c / 4.0;
            let rhs = 4.0 * w * w / (al * al + w * w) * (f * f + g * g);
            assert!((lhs - rhs).abs() < 1e-15 * rhs, "{lhs} vs {rhs}");
        }
    }

    /// ∂W/∂a against a central difference (step 1e-5: truncation ~1e-10·W‴, far below 1e-8).
    #[test]
    fn slope_is_the_derivative_of_the_residual() {
        let p = ThirdOrderParams::default();
        for a in [0.1, 0.6, 2.0] {
            let fd = (residual(&p, 1.003, a + 1e-5) - residual(&p, 1.003, a - 1e-5)) / 2e-5;
            assert!((fd - residual_slope(&p, 1.003, a)).abs() < 1e-8);
        }
    }
}
