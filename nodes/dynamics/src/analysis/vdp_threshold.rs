//! Seed 002's oscillation threshold found in simulation: the fractional VdP, started from a tiny
//! kick, oscillates or not at order γ; bisection on γ finds the order where that changes, to be
//! held against Matignon's γ_min ([`super::stability::vdp_gamma_min`]).
//!
//! From a kick of 1e-6 the oscillating mode grows or decays like exp(Re s·t), s^γ = λ, while the
//! non-oscillating Mittag-Leffler tail (~t^{−γ}) only falls. The amplitude (half peak-to-peak of
//! x) is compared over the windows [100, 150) s and [250, 300) s: at |γ − γ_min| = 0.0025 the
//! mode changes by e^{±1.7} between them. Far above γ_min the kick saturates on the limit cycle
//! (≈ 2) before the first window; a decaying response never exceeds a few times the kick, so
//! anything above 1e3 times the kick counts as growth.

use crate::error::{require_positive, ParamError};
use crate::models::vdp::{Vdp, VdpParams, VdpSolverKind, PAPER_GL_STEP_S};

/// The kick x(0) = y(0) off the equilibrium.
const KICK: f64 = 1e-6;
/// Run length (s).
const RUN_S: f64 = 300.0;
/// The two windows compared (s).
const EARLY_WINDOW_S: (f64, f64) = (100.0, 150.0);
const LATE_WINDOW_S: (f64, f64) = (250.0, 300.0);

/// Whether the VdP with damping `mu` at order `gamma` oscillates in simulation (the default
/// solver at the paper's h = 5 ms; module docs for the criterion).
pub fn vdp_oscillates(mu: f64, gamma: f64) -> Result<bool, ParamError> {
    let h = PAPER_GL_STEP_S;
    let mut vdp = Vdp::new(VdpParams { mu, gamma, x0: KICK, y0: KICK, solver: VdpSolverKind::FastL1, h })?;
    let steps = (RUN_S / h).round() as usize;
    let window = |(lo, hi): (f64, f64)| ((lo / h).round() as usize, (hi / h).round() as usize);
    let (early, late) = (window(EARLY_WINDOW_S), window(LATE_WINDOW_S));
    let mut extremes = [(f64::INFINITY, f64::NEG_INFINITY); 2];
    for n in 0..steps {
        let x = vdp.state()[0];
        for (i, (lo, hi)) in [early, late].into_iter().enumerate() {
            if (lo..hi).contains(&n) {
                extremes[i] = (extremes[i].0.min(x), extremes[i].1.max(x));
            }
        }
        vdp.step();
    }
    let amplitude = |(lo, hi): (f64, f64)| 0.5 * (hi - lo);
    let late_amplitude = amplitude(extremes[1]);
    Ok(late_amplitude > amplitude(extremes[0]) || late_amplitude > 1e3 * KICK)
}

/// The bracket [lo, hi] of γ where [`vdp_oscillates`] changes, bisected from `bracket` until it
/// is narrower than `resolution`. `None` when the ends do not straddle the change (the VdP
/// oscillates, or does not, at both).
pub fn vdp_gamma_min_by_bisection(
    mu: f64,
    bracket: (f64, f64),
    resolution: f64,
) -> Result<Option<(f64, f64)>, ParamError> {
    require_positive("vdp_threshold", "resolution", resolution)?;
    let (mut lo, mut hi) = bracket;
    if vdp_oscillates(mu, lo)? || !vdp_oscillates(mu, hi)? {
        return Ok(None);
    }
    while hi - lo > resolution {
        let mid = 0.5 * (lo + hi);
        if vdp_oscillates(mu, mid)? {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Ok(Some((lo, hi)))
}
