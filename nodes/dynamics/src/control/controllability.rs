//! Controllability and stabilisability tests.
//!
//! The rank of the controllability matrix [B, AB, …, Aⁿ⁻¹B] is computed from its singular values
//! after scaling every column to unit length. The Krylov columns of stiff plants (the half-car has
//! ‖A‖ ≈ 10⁴, so A⁷B is ≈ 10²⁸ times B) would otherwise make any relative tolerance meaningless;
//! column scaling does not change the exact rank. Stabilisability uses the
//! Popov–Belevitch–Hautus test rank [A − λI, B] = n on every eigenvalue with Re λ ≥ 0.

use nalgebra::{Complex, DMatrix};

use super::error::ControlError;
use super::state_space::{check_finite, check_system, eigenvalues};

/// Default relative rank tolerance: singular values below `DEFAULT_RANK_RTOL · σ_max` of the
/// column-scaled matrix count as zero (about 10⁶ ulps, far above rounding for n ≤ 10).
pub const DEFAULT_RANK_RTOL: f64 = 1e-9;

/// SVD sweeps allowed before a rank computation gives up.
const SVD_MAX_ITERATIONS: usize = 10_000;

/// The controllability matrix 𝒞 = [B, AB, A²B, …, Aⁿ⁻¹B] (n × n·m).
///
/// Errors with [`ControlError::NonFinite`] when a power of A overflows (finite but huge A and
/// B, e.g. 1/m for m = 1e-300), so no decomposition is ever handed ±∞ or NaN.
pub fn controllability_matrix(a: &DMatrix<f64>, b: &DMatrix<f64>) -> Result<DMatrix<f64>, ControlError> {
    let n = check_system(a, b)?;
    let m = b.ncols();
    let mut ctrb = DMatrix::zeros(n, n * m);
    let mut block = b.clone();
    for i in 0..n {
        ctrb.view_mut((0, i * m), (n, m)).copy_from(&block);
        block = a * &block;
    }
    check_finite("controllability matrix", &ctrb)?;
    Ok(ctrb)
}

/// Numerical rank of 𝒞 with relative tolerance `rel_tol` (see the module notes on scaling).
pub fn controllability_rank(a: &DMatrix<f64>, b: &DMatrix<f64>, rel_tol: f64) -> Result<usize, ControlError> {
    let ctrb = controllability_matrix(a, b)?;
    scaled_rank(ctrb, rel_tol)
}

/// Whether (A, B) is controllable: rank 𝒞 = n at relative tolerance `rel_tol`.
pub fn is_controllable(a: &DMatrix<f64>, b: &DMatrix<f64>, rel_tol: f64) -> Result<bool, ControlError> {
    Ok(controllability_rank(a, b, rel_tol)? == a.nrows())
}

/// PBH stabilisability test: `Ok(())` if every eigenvalue λ of A with Re λ ≥ 0 has
/// rank [A − λI, B] = n, else [`ControlError::NotStabilisable`] naming the first failing mode.
pub fn check_stabilisable(a: &DMatrix<f64>, b: &DMatrix<f64>, rel_tol: f64) -> Result<(), ControlError> {
    let n = check_system(a, b)?;
    let m = b.ncols();
    for lambda in eigenvalues("A", a)? {
        if lambda.re < 0.0 {
            continue;
        }
        let mut pbh = DMatrix::<Complex<f64>>::zeros(n, n + m);
        for i in 0..n {
            for j in 0..n {
                pbh[(i, j)] =
                    Complex::new(a[(i, j)], 0.0) - if i == j { lambda } else { Complex::new(0.0, 0.0) };
            }
            for j in 0..m {
                pbh[(i, n + j)] = Complex::new(b[(i, j)], 0.0);
            }
        }
        // A − λI can overflow for finite A and λ; nalgebra's SVD panics on NaN.
        if pbh.iter().any(|z| !(z.re.is_finite() && z.im.is_finite())) {
            return Err(ControlError::NonFinite { what: "PBH matrix [A - λI, B]" });
        }
        let sv = pbh
            .try_svd(false, false, f64::EPSILON, SVD_MAX_ITERATIONS)
            .ok_or(ControlError::Singular { what: "PBH matrix (SVD did not converge)" })?
            .singular_values;
        let max = sv.iter().fold(0.0_f64, |acc, &s| acc.max(s));
        let rank = sv.iter().filter(|&&s| s > rel_tol * max).count();
        if rank < n {
            return Err(ControlError::NotStabilisable { re: lambda.re, im: lambda.im });
        }
    }
    Ok(())
}

/// Rank of `m` after scaling each non-zero column to unit Euclidean length. Errors, rather
/// than handing nalgebra's SVD a NaN (it panics sorting the singular values), if an entry is
/// not finite.
fn scaled_rank(mut m: DMatrix<f64>, rel_tol: f64) -> Result<usize, ControlError> {
    check_finite("controllability matrix", &m)?;
    for mut col in m.column_iter_mut() {
        // Scaled by its largest entry first, so the norm of a column of huge entries does not
        // overflow to ∞ (which would zero the column).
        let amax = col.amax();
        if amax > 0.0 {
            col /= amax;
            let norm = col.norm();
            col /= norm;
        }
    }
    let sv = m
        .try_svd(false, false, f64::EPSILON, SVD_MAX_ITERATIONS)
        .ok_or(ControlError::Singular { what: "controllability matrix (SVD did not converge)" })?
        .singular_values;
    let max = sv.iter().fold(0.0_f64, |acc, &s| acc.max(s));
    if max == 0.0 {
        return Ok(0);
    }
    Ok(sv.iter().filter(|&&s| s > rel_tol * max).count())
}
