//! Stability of commensurate fractional systems D^γ x = A x (Matignon's criterion) and seed 002's
//! oscillation bound γ_min for the Van der Pol oscillator.
//!
//! Matignon (1996): the origin is asymptotically stable iff every eigenvalue λ of A satisfies
//! |arg λ| > γπ/2. The order at which it loses stability is therefore
//! γ* = 2·min_λ |arg λ| / π: stable for γ < γ*, unstable for γ > γ*. Seed 002 writes the VdP
//! bound as 2·max|arg λ|/π; its eigenvalues are a conjugate pair (μ < 2) or both real
//! (μ ≥ 2), so min and max coincide there. For a general matrix the eigenvalue closest to the
//! positive real axis decides, which is what [`instability_order`] returns.
//!
//! For μ ≥ 2 the VdP eigenvalues are real and positive (arg λ = 0): the origin is unstable for
//! every γ > 0 and the returned bound is 0. An eigenvalue exactly 0 has arg 0 too (not
//! asymptotically stable for any γ) and also gives 0.

use nalgebra::{Complex, DMatrix, Schur};

use crate::error::{require_finite, ParamError};

/// Owner name in errors from this module.
const OWNER: &str = "stability";
/// Schur iteration cap (the QR iteration converges in a few dozen sweeps for small matrices).
const SCHUR_MAX_ITERATIONS: usize = 10_000;

/// γ* = 2·min|arg λ|/π over the given eigenvalues: D^γ x = A x is asymptotically stable for
/// γ < γ* and unstable for γ > γ* (values in [0, 2]; only γ* < 1 matters for 0 < γ < 1).
/// Returns 2 (stable for every order) for an empty set.
pub fn instability_order(eigenvalues: &[Complex<f64>]) -> f64 {
    eigenvalues.iter().map(|l| 2.0 * l.im.atan2(l.re).abs() / core::f64::consts::PI).fold(2.0, f64::min)
}

/// True when D^γ x = A x is asymptotically stable at order γ (Matignon: |arg λ| > γπ/2 for all λ).
pub fn is_matignon_stable(eigenvalues: &[Complex<f64>], gamma: f64) -> bool {
    eigenvalues.iter().all(|l| l.im.atan2(l.re).abs() > gamma * core::f64::consts::FRAC_PI_2)
}

/// Eigenvalues of a real 2×2 matrix [[a, b], [c, d]] by the quadratic formula.
/// Rejects non-finite entries.
pub fn eigenvalues_2x2(m: [[f64; 2]; 2]) -> Result<[Complex<f64>; 2], ParamError> {
    for row in m {
        for v in row {
            require_finite(OWNER, "matrix", v)?;
        }
    }
    let half_trace = 0.5 * (m[0][0] + m[1][1]);
    let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    let disc = half_trace * half_trace - det;
    let root = Complex::new(disc, 0.0).sqrt();
    Ok([Complex::new(half_trace, 0.0) + root, Complex::new(half_trace, 0.0) - root])
}

/// Eigenvalues of a real n×n matrix (row-major `entries`, `n * n` long) by a real Schur
/// decomposition. Rejects a wrong length, non-finite entries or a non-converging decomposition.
pub fn eigenvalues_nxn(n: usize, entries: &[f64]) -> Result<Vec<Complex<f64>>, ParamError> {
    if entries.len() != n * n || n == 0 {
        return Err(ParamError::new(OWNER, "matrix", entries.len() as f64, "must hold n·n > 0 entries"));
    }
    for &v in entries {
        require_finite(OWNER, "matrix", v)?;
    }
    let m = DMatrix::from_row_slice(n, n, entries);
    let schur = Schur::try_new(m, f64::EPSILON, SCHUR_MAX_ITERATIONS).ok_or(ParamError::new(
        OWNER,
        "matrix",
        n as f64,
        "Schur decomposition did not converge",
    ))?;
    Ok(schur.complex_eigenvalues().iter().copied().collect())
}

/// The VdP Jacobian at the origin, [[0, 1], [−1, μ]] (seed 002, eq. 2).
pub fn vdp_jacobian(mu: f64) -> [[f64; 2]; 2] {
    [[0.0, 1.0], [-1.0, mu]]
}

/// Seed 002's γ_min for the VdP oscillator with damping μ: it oscillates (the origin is
/// unstable) only for γ > γ_min. 0.8391 at μ = 0.5; 0 for μ ≥ 2 (module docs); 1 at μ = 0.
pub fn vdp_gamma_min(mu: f64) -> Result<f64, ParamError> {
    let mu = require_finite("vdp", "mu", mu)?;
    Ok(instability_order(&eigenvalues_2x2(vdp_jacobian(mu))?))
}
