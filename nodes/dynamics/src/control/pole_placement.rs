//! Single-input pole placement by Ackermann's formula (seed 001):
//! K = eₙᵀ 𝒞⁻¹ φ(A), with 𝒞 the controllability matrix and φ(s) = Π (s − pᵢ) the desired
//! characteristic polynomial, so that eig(A − B K) = {pᵢ}.
//!
//! φ(A) is formed in real arithmetic: a real pole contributes (A − pI), a conjugate pair
//! (A² − 2 Re p · A + |p|² I). eₙᵀ 𝒞⁻¹ is obtained by solving 𝒞ᵀ w = eₙ (LU), not by inverting 𝒞.
//! Ackermann's formula is exact but its conditioning grows with n; for n ≳ 6 prefer LQR.

use nalgebra::{Complex, DMatrix};

use super::controllability::{controllability_matrix, controllability_rank, DEFAULT_RANK_RTOL};
use super::error::ControlError;
use super::state_space::{check_finite, check_system};

/// Relative tolerance for treating a pole as real (|Im p| ≤ tol·max(1, |p|)) and for matching a
/// complex pole with its conjugate.
pub const CONJUGATE_RTOL: f64 = 1e-9;

/// One real factor of the desired characteristic polynomial.
#[derive(Debug, Clone, Copy)]
enum Factor {
    /// s − p.
    Real(f64),
    /// s² − 2 re s + (re² + im²).
    Pair { re: f64, modulus_sq: f64 },
}

/// State-feedback gain K (1×n) placing the eigenvalues of A − B K at `poles` for a single-input
/// pair (A n×n, B n×1). `poles` must hold n values, complex ones in conjugate pairs.
///
/// Errors: shape or finiteness ([`ControlError::DimensionMismatch`], [`ControlError::NonFinite`]:
/// of A, B and the poles, and of 𝒞, φ(A) and K where finite inputs overflow), more than one
/// input, wrong pole count, a complex pole without its conjugate, or (A, B) uncontrollable at
/// [`DEFAULT_RANK_RTOL`].
pub fn ackermann(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    poles: &[Complex<f64>],
) -> Result<DMatrix<f64>, ControlError> {
    let n = check_system(a, b)?;
    if b.ncols() != 1 {
        return Err(ControlError::NotSingleInput { inputs: b.ncols() });
    }
    if poles.len() != n {
        return Err(ControlError::WrongPoleCount { states: n, got: poles.len() });
    }
    if poles.iter().any(|p| !(p.re.is_finite() && p.im.is_finite())) {
        return Err(ControlError::NonFinite { what: "desired poles" });
    }
    let factors = real_factors(poles)?;
    let rank = controllability_rank(a, b, DEFAULT_RANK_RTOL)?;
    if rank < n {
        return Err(ControlError::Uncontrollable { rank, states: n });
    }
    let eye = DMatrix::<f64>::identity(n, n);
    let a_sq = a * a;
    let mut phi = eye.clone();
    for f in factors {
        phi = match f {
            Factor::Real(p) => phi * (a - &eye * p),
            Factor::Pair { re, modulus_sq } => phi * (&a_sq - a * (2.0 * re) + &eye * modulus_sq),
        };
    }
    check_finite("desired characteristic polynomial of A", &phi)?;
    let ctrb = controllability_matrix(a, b)?;
    let mut e_n = DMatrix::<f64>::zeros(n, 1);
    e_n[(n - 1, 0)] = 1.0;
    let w =
        ctrb.transpose().lu().solve(&e_n).ok_or(ControlError::Singular { what: "controllability matrix" })?;
    let k = w.transpose() * phi;
    check_finite("K", &k)?;
    Ok(k)
}

/// Splits `poles` into real factors; errors if a complex pole has no conjugate partner.
fn real_factors(poles: &[Complex<f64>]) -> Result<Vec<Factor>, ControlError> {
    let is_real = |p: &Complex<f64>| p.im.abs() <= CONJUGATE_RTOL * p.norm().max(1.0);
    let mut factors = Vec::with_capacity(poles.len());
    let mut upper: Vec<Complex<f64>> = Vec::new();
    let mut lower: Vec<Complex<f64>> = Vec::new();
    for p in poles {
        if is_real(p) {
            factors.push(Factor::Real(p.re));
        } else if p.im > 0.0 {
            upper.push(*p);
        } else {
            lower.push(*p);
        }
    }
    for p in upper {
        let partner = lower
            .iter()
            .position(|q| (p - q.conj()).norm() <= CONJUGATE_RTOL * p.norm().max(1.0))
            .ok_or(ControlError::PolesNotConjugateClosed { re: p.re, im: p.im })?;
        let q = lower.swap_remove(partner);
        let re = 0.5 * (p.re + q.re);
        let im = 0.5 * (p.im - q.im);
        factors.push(Factor::Pair { re, modulus_sq: re * re + im * im });
    }
    if let Some(q) = lower.first() {
        return Err(ControlError::PolesNotConjugateClosed { re: q.re, im: q.im });
    }
    Ok(factors)
}
