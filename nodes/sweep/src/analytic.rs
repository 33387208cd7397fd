//! Seed 003's first-approximation amplitude–frequency curve (eq. 39) for plotting and for the
//! CSV's analytic columns.
//!
//! The roots at a given η come from
//! [`fracsim_dynamics::analysis::amplitude_frequency::stationary_amplitudes`]. For the curve
//! itself eq. 39 is solved the other way round: at fixed a it is a quadratic in σ,
//! (α²+ω²)σ² + 2(αA + ω²B)σ + A² + ω²B² − c²/4 = 0 with A = ¾ka² + δ_pω^p cos(pπ/2) and
//! B = ¾ω²ha² + δ_pω^(p−1) sin(pπ/2) + 8ωh₂a/(3π), so every amplitude gives (up to) two
//! frequencies η = √(1 − εσ/ω²). Sweeping a traces the whole curve — both sides of the
//! resonance and the fold at the top — without following branches in η.

use std::f64::consts::PI;

use fracsim_dynamics::analysis::amplitude_frequency::{
    residual_slope, stationary_amplitudes, trace_condition, AMPLITUDE_SCAN_MAX, AMPLITUDE_SCAN_POINTS,
};
use fracsim_dynamics::error::{require_positive, ParamError};
use fracsim_dynamics::models::ThirdOrderParams;

/// Configuration section name used in errors.
const OWNER: &str = "analytic_curve";

/// The roots of eq. 39 at one η, split by stability (eqs. 49–50), each list ascending.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct AnalyticRoots {
    /// Stable stationary amplitudes.
    pub stable: Vec<f64>,
    /// Unstable stationary amplitudes.
    pub unstable: Vec<f64>,
}

/// Every root a ∈ (0, 10] of eq. 39 at `eta` (scan spacing 5e-4, bisected to machine
/// precision; fold points where two roots merge are missed by design).
pub fn roots_at(params: &ThirdOrderParams, eta: f64) -> Result<AnalyticRoots, ParamError> {
    let roots = stationary_amplitudes(params, eta, AMPLITUDE_SCAN_MAX, AMPLITUDE_SCAN_POINTS)?;
    let (stable, unstable): (Vec<_>, Vec<_>) = roots.into_iter().partition(|r| r.stable);
    Ok(AnalyticRoots {
        stable: stable.into_iter().map(|r| r.a).collect(),
        unstable: unstable.into_iter().map(|r| r.a).collect(),
    })
}

/// A piece of the curve drawn in one style.
#[derive(Debug, Clone, PartialEq)]
pub struct CurvePiece {
    /// Stable per eqs. 49–50 (drawn solid) or not (dashed).
    pub stable: bool,
    /// (η, a) points along the piece.
    pub points: Vec<(f64, f64)>,
}

/// The frequencies η where eq. 39 holds at amplitude `a` ≥ 0: zero, one (at a fold) or two,
/// ascending. Only real η > 0 are returned.
pub fn etas_at_amplitude(params: &ThirdOrderParams, a: f64) -> Vec<f64> {
    let (w, al) = (params.omega, params.alpha);
    let (c, s) = ((params.p * PI / 2.0).cos(), (params.p * PI / 2.0).sin());
    let big_a = 0.75 * params.k * a * a + params.delta_p * w.powf(params.p) * c;
    let big_b = 0.75 * w * w * params.h * a * a
        + params.delta_p * w.powf(params.p - 1.0) * s
        + 8.0 * w * params.h2 * a / (3.0 * PI);
    let qa = al * al + w * w;
    let qb = 2.0 * (al * big_a + w * w * big_b);
    let qc = big_a * big_a + w * w * big_b * big_b - params.c * params.c / 4.0;
    let disc = qb * qb - 4.0 * qa * qc;
    if disc < 0.0 {
        return Vec::new();
    }
    let root = disc.sqrt();
    // Larger σ is smaller η, so the "+" root comes first.
    let mut out = Vec::with_capacity(2);
    for sigma in [(-qb + root) / (2.0 * qa), (-qb - root) / (2.0 * qa)] {
        let eta_sq = 1.0 - params.epsilon * sigma / (w * w);
        if eta_sq > 0.0 {
            out.push(eta_sq.sqrt());
        }
    }
    out.dedup();
    out
}

/// Stability per eqs. 49 and 50 of the stationary amplitude `a` at `eta`.
pub fn is_stable(params: &ThirdOrderParams, eta: f64, a: f64) -> bool {
    trace_condition(params, a) < 0.0 && residual_slope(params, eta, a) > 0.0
}

/// The curve of eq. 39 for a ∈ [0, `a_max`] sampled at `samples` + 1 amplitudes, as pieces of
/// one style each (the style of a segment is that of its midpoint, so a piece changes style
/// where eq. 49 or 50 changes sign, within one sample). The left side (smaller η) of each arc
/// is traced upwards in a and its right side back down, so an arc is one continuous path
/// through its fold.
pub fn amplitude_frequency_curve(
    params: &ThirdOrderParams,
    a_max: f64,
    samples: usize,
) -> Result<Vec<CurvePiece>, ParamError> {
    params.validate()?;
    require_positive(OWNER, "a_max", a_max)?;
    if samples < 2 {
        return Err(ParamError::new(OWNER, "samples", samples as f64, "must be at least 2"));
    }
    let da = a_max / samples as f64;
    // Arcs: runs of consecutive amplitudes with two solutions; (a, η_left, η_right) each.
    let mut arcs: Vec<Vec<(f64, f64, f64)>> = Vec::new();
    let mut current = Vec::new();
    for i in 0..=samples {
        let a = da * i as f64;
        match etas_at_amplitude(params, a).as_slice() {
            [left, right] => current.push((a, *left, *right)),
            [both] => current.push((a, *both, *both)),
            _ => {
                if !current.is_empty() {
                    arcs.push(std::mem::take(&mut current));
                }
            }
        }
    }
    if !current.is_empty() {
        arcs.push(current);
    }
    let mut pieces = Vec::new();
    for arc in arcs {
        let path: Vec<(f64, f64)> = arc
            .iter()
            .map(|&(a, left, _)| (left, a))
            .chain(arc.iter().rev().map(|&(a, _, right)| (right, a)))
            .collect();
        pieces.extend(split_by_stability(params, &path));
    }
    Ok(pieces)
}

/// Cuts a path into runs of equal stability, judged at each segment's midpoint.
fn split_by_stability(params: &ThirdOrderParams, path: &[(f64, f64)]) -> Vec<CurvePiece> {
    let mut pieces: Vec<CurvePiece> = Vec::new();
    for pair in path.windows(2) {
        let [(e0, a0), (e1, a1)] = [pair[0], pair[1]];
        let stable = is_stable(params, 0.5 * (e0 + e1), 0.5 * (a0 + a1));
        match pieces.last_mut() {
            Some(piece) if piece.stable == stable => piece.points.push((e1, a1)),
            _ => pieces.push(CurvePiece { stable, points: vec![(e0, a0), (e1, a1)] }),
        }
    }
    pieces
}

#[cfg(test)]
mod tests {
    use super::*;
    use fracsim_dynamics::analysis::amplitude_frequency::{residual, trivial_instability_band};

    /// Every traced point satisfies eq. 39: W is a polynomial of size ~c²/4 = 6e-4 and the
    /// points are exact quadratic roots, so |W| stays at rounding level (1e-15).
    #[test]
    fn curve_points_solve_eq39() {
        let p = ThirdOrderParams::default();
        let pieces = amplitude_frequency_curve(&p, 1.0, 400).unwrap();
        let n: usize = pieces.iter().map(|c| c.points.len()).sum();
        assert!(n > 400, "{n}");
        for piece in &pieces {
            for &(eta, a) in &piece.points {
                assert!(residual(&p, eta, a).abs() < 1e-15, "W({eta}, {a}) = {}", residual(&p, eta, a));
            }
        }
    }

    /// At a = 0 the curve meets the axis at the edges of the band where the trivial solution
    /// is unstable (the same quadratic W(0) = 0, solved independently: 1e-12).
    #[test]
    fn curve_ends_on_the_instability_band() {
        let p = ThirdOrderParams::default();
        let (lo, hi) = trivial_instability_band(&p).unwrap().unwrap();
        let ends = etas_at_amplitude(&p, 0.0);
        assert_eq!(ends.len(), 2);
        assert!((ends[0] - lo).abs() < 1e-12 && (ends[1] - hi).abs() < 1e-12, "{ends:?} vs {lo} {hi}");
    }

    /// The curve and the root finder agree: solving eq. 39 for η at the amplitude that
    /// bisection found at η = 1 gives back η = 1. Both are exact to rounding (|W| ~ 1e-17 at the
    /// root, ∂W/∂η ~ 0.1), so 1e-9 is generous.
    #[test]
    fn roots_lie_on_the_curve() {
        let p = ThirdOrderParams::default();
        let roots = roots_at(&p, 1.0).unwrap();
        assert_eq!(roots.stable.len(), 1);
        assert!(roots.unstable.is_empty());
        let etas = etas_at_amplitude(&p, roots.stable[0]);
        assert!(etas.iter().any(|e| (e - 1.0).abs() < 1e-9), "{etas:?}");
    }

    /// Section 4's curve: stable at the top, and an unstable piece on the left side (where the
    /// curve leans back below the band — eq. 50 fails there).
    #[test]
    fn stability_pieces() {
        let p = ThirdOrderParams::default();
        let pieces = amplitude_frequency_curve(&p, 1.0, 2000).unwrap();
        assert!(pieces.iter().any(|c| c.stable));
        assert!(pieces.iter().any(|c| !c.stable));
        let top = pieces
            .iter()
            .flat_map(|c| c.points.iter().map(move |&(_, a)| (a, c.stable)))
            .fold((0.0, false), |best, x| if x.0 > best.0 { x } else { best });
        assert!(top.1, "the fold's neighbourhood is stable");
        assert!(is_stable(&p, 0.994, 0.4887) && !is_stable(&p, 0.994, 0.344));
    }

    #[test]
    fn rejects_bad_arguments() {
        let p = ThirdOrderParams::default();
        assert!(amplitude_frequency_curve(&p, 0.0, 10).is_err());
        assert!(amplitude_frequency_curve(&p, 1.0, 1).is_err());
        let bad = ThirdOrderParams { p: 1.5, ..p };
        assert!(amplitude_frequency_curve(&bad, 1.0, 10).is_err());
    }
}
