//! Continuous-time linear–quadratic regulator: the stabilising solution P of the algebraic
//! Riccati equation AᵀP + PA − P B R⁻¹ Bᵀ P + Q = 0 and the gain K = R⁻¹ Bᵀ P, which minimises
//! ∫ (xᵀQx + uᵀRu) dt under u = −K x.
//!
//! Method (nalgebra has no ordered Schur form, so the Hamiltonian-Schur method is not available):
//! 1. **Matrix sign function** of the Hamiltonian H = [A, −G; −Q, −Aᵀ], G = B R⁻¹ Bᵀ, by the
//!    Newton iteration Z ← (cZ + (cZ)⁻¹)/2 with determinant scaling c = |det Z|^(−1/2n)
//!    (Byers 1987), switched off once the iterate changes by less than 1 % so the final steps
//!    converge quadratically. It stops when ‖Z_{k+1} − Z_k‖₁ ≤ [`SIGN_RTOL`]·‖Z_{k+1}‖₁.
//!    The stable invariant subspace of H is ker(sign H + I) = range [I; P], so P solves the
//!    overdetermined [W₁₂; W₂₂ + I] P = −[W₁₁ + I; W₂₁] (least squares via SVD).
//! 2. **Newton–Kleinman refinement** from that (already stabilising) P: with K_k = R⁻¹BᵀP_k and
//!    A_k = A − B K_k, solve the Lyapunov equation A_kᵀ P + P A_k + Q + K_kᵀ R K_k = 0, repeated
//!    while the relative residual (below) decreases, at most [`NEWTON_MAX_ITERATIONS`] times.
//!
//! The result is accepted when the relative residual
//! ‖AᵀP + PA − PGP + Q‖_F / (‖AᵀP‖_F + ‖PA‖_F + ‖PGP‖_F + ‖Q‖_F) ≤ [`RESIDUAL_RTOL`] and every
//! eigenvalue of A − BK has Re < 0. Lyapunov equations are solved through their Kronecker form
//! (n² unknowns, O(n⁶) work): fine for the project's plants (n ≤ 8), not for n ≳ 40.

use nalgebra::{Cholesky, Complex, DMatrix, DVector};

use super::controllability::{check_stabilisable, DEFAULT_RANK_RTOL};
use super::error::ControlError;
use super::state_space::{check_finite, check_shape, check_system, eigenvalues};

/// Relative step at which the sign-function iteration has converged.
pub const SIGN_RTOL: f64 = 1e-13;
/// Maximum sign-function iterations (scaled Newton needs ~10–20 on any sane problem).
pub const SIGN_MAX_ITERATIONS: usize = 100;
/// Maximum Newton–Kleinman refinement steps.
pub const NEWTON_MAX_ITERATIONS: usize = 20;
/// Largest accepted relative Riccati residual.
pub const RESIDUAL_RTOL: f64 = 1e-10;
/// Sweeps allowed in the inner symmetric-eigenvalue and SVD iterations.
const ITERATION_LIMIT: usize = 10_000;
/// Relative tolerance on the symmetry of Q and R and on negative eigenvalues of Q.
pub const WEIGHT_SYMMETRY_RTOL: f64 = 1e-12;

/// The LQR design and how well it solved the Riccati equation.
#[derive(Debug, Clone, PartialEq)]
pub struct LqrSolution {
    /// Optimal gain K = R⁻¹BᵀP (m×n) for u = −K x.
    pub k: DMatrix<f64>,
    /// Stabilising Riccati solution P (n×n, symmetric positive semi-definite).
    pub p: DMatrix<f64>,
    /// Eigenvalues of A − B K (all with Re < 0).
    pub closed_loop_poles: Vec<Complex<f64>>,
    /// Final relative Riccati residual (see the module notes).
    pub relative_residual: f64,
    /// Sign-function iterations used.
    pub sign_iterations: usize,
    /// Newton–Kleinman refinement steps used.
    pub newton_iterations: usize,
}

/// Solves the continuous-time LQR problem for (A n×n, B n×m, Q n×n, R m×m).
///
/// Errors: shapes/non-finite entries, Q not symmetric PSD, R not symmetric PD, (A, B) not
/// stabilisable (PBH), a singular Hamiltonian iterate (eigenvalue on the imaginary axis, e.g.
/// (Q, A) not detectable), no convergence, or a non-stabilising result.
pub fn lqr(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<LqrSolution, ControlError> {
    let n = check_system(a, b)?;
    let m = b.ncols();
    check_shape("Q", q, n, n)?;
    check_shape("R", r, m, m)?;
    check_finite("Q", q)?;
    check_finite("R", r)?;
    if !is_symmetric(r) {
        return Err(ControlError::RNotPositiveDefinite);
    }
    let r_chol = Cholesky::new(r.clone()).ok_or(ControlError::RNotPositiveDefinite)?;
    if !is_symmetric(q) {
        return Err(ControlError::QNotPositiveSemiDefinite);
    }
    let q = symmetrise(q);
    let q_min = q
        .clone()
        .try_symmetric_eigen(f64::EPSILON, ITERATION_LIMIT)
        .ok_or(ControlError::EigenvaluesFailed { what: "Q" })?
        .eigenvalues
        .min();
    if q_min < -WEIGHT_SYMMETRY_RTOL * q.norm().max(f64::MIN_POSITIVE) {
        return Err(ControlError::QNotPositiveSemiDefinite);
    }
    check_stabilisable(a, b, DEFAULT_RANK_RTOL)?;
    // R⁻¹Bᵀ and G = B R⁻¹ Bᵀ.
    let r_inv_bt = r_chol.solve(&b.transpose());
    let g = b * &r_inv_bt;

    let (p0, sign_iterations) = sign_function_solution(a, &g, &q)?;
    let mut p = p0;
    let mut res = relative_residual(a, &g, &q, &p);
    let mut newton_iterations = 0;
    while res > f64::EPSILON && newton_iterations < NEWTON_MAX_ITERATIONS {
        let k = &r_inv_bt * &p;
        let a_k = a - b * &k;
        let rhs = &q + k.transpose() * r * &k;
        let Ok(p_next) = solve_lyapunov(&a_k, &rhs) else { break };
        let res_next = relative_residual(a, &g, &q, &p_next);
        // NaN or no progress both stop the refinement.
        if res_next.partial_cmp(&res) != Some(std::cmp::Ordering::Less) {
            break;
        }
        p = p_next;
        res = res_next;
        newton_iterations += 1;
    }
    if res.is_nan() || res > RESIDUAL_RTOL {
        return Err(ControlError::RiccatiNotConverged {
            stage: "Newton-Kleinman",
            iterations: newton_iterations,
            residual: res,
        });
    }
    let k = &r_inv_bt * &p;
    let closed_loop_poles = eigenvalues("A - B K", &(a - b * &k))?;
    if let Some(z) = closed_loop_poles.iter().find(|z| z.re >= 0.0) {
        return Err(ControlError::NoStabilisingSolution { re: z.re, im: z.im });
    }
    Ok(LqrSolution { k, p, closed_loop_poles, relative_residual: res, sign_iterations, newton_iterations })
}

/// The Riccati residual AᵀP + PA − P B R⁻¹ Bᵀ P + Q (n×n); zero at a solution.
pub fn riccati_residual(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    p: &DMatrix<f64>,
) -> Result<DMatrix<f64>, ControlError> {
    let n = check_system(a, b)?;
    check_shape("Q", q, n, n)?;
    check_shape("R", r, b.ncols(), b.ncols())?;
    check_shape("P", p, n, n)?;
    let r_inv_bt = r.clone().lu().solve(&b.transpose()).ok_or(ControlError::RNotPositiveDefinite)?;
    let g = b * r_inv_bt;
    Ok(a.transpose() * p + p * a - p * g * p + q)
}

/// Solves the Lyapunov equation Aᵀ X + X A + M = 0 for X (Kronecker form, n² unknowns).
/// Unique when no two eigenvalues of A sum to zero (always true for Hurwitz A).
pub fn solve_lyapunov(a: &DMatrix<f64>, m: &DMatrix<f64>) -> Result<DMatrix<f64>, ControlError> {
    let n = a.nrows();
    check_shape("A", a, n, n)?;
    check_shape("M", m, n, n)?;
    let eye = DMatrix::<f64>::identity(n, n);
    let at = a.transpose();
    // Column-major vec: vec(AᵀX) = (I ⊗ Aᵀ) vec X, vec(XA) = (Aᵀ ⊗ I) vec X.
    let op = eye.kronecker(&at) + at.kronecker(&eye);
    let rhs = -DVector::from_column_slice(m.as_slice());
    let x = op.lu().solve(&rhs).ok_or(ControlError::Singular { what: "Lyapunov operator" })?;
    if x.iter().any(|v| !v.is_finite()) {
        return Err(ControlError::Singular { what: "Lyapunov operator" });
    }
    Ok(symmetrise(&DMatrix::from_column_slice(n, n, x.as_slice())))
}

/// Step 1 of the module notes: P from the sign of the Hamiltonian, and the iterations used.
fn sign_function_solution(
    a: &DMatrix<f64>,
    g: &DMatrix<f64>,
    q: &DMatrix<f64>,
) -> Result<(DMatrix<f64>, usize), ControlError> {
    let n = a.nrows();
    let mut z = DMatrix::<f64>::zeros(2 * n, 2 * n);
    z.view_mut((0, 0), (n, n)).copy_from(a);
    z.view_mut((0, n), (n, n)).copy_from(&(-g));
    z.view_mut((n, 0), (n, n)).copy_from(&(-q));
    z.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));
    let singular = ControlError::Singular { what: "Hamiltonian iterate (eigenvalue on the imaginary axis)" };
    let mut scaling = true;
    let mut converged_after = None;
    let mut last_step = f64::INFINITY;
    for it in 1..=SIGN_MAX_ITERATIONS {
        let lu = z.clone().lu();
        let log_det: f64 = lu.u().diagonal().iter().map(|u| u.abs().ln()).sum();
        let z_inv = lu.try_inverse().ok_or_else(|| singular.clone())?;
        let c = if scaling { (-log_det / (2 * n) as f64).exp() } else { 1.0 };
        if !c.is_finite() || c == 0.0 {
            return Err(singular);
        }
        let z_next = (&z * c + z_inv / c) * 0.5;
        if z_next.iter().any(|v| !v.is_finite()) {
            return Err(singular);
        }
        let step = norm_1(&(&z_next - &z)) / norm_1(&z_next);
        z = z_next;
        last_step = step;
        if step < 1e-2 {
            scaling = false;
        }
        if step <= SIGN_RTOL {
            converged_after = Some(it);
            break;
        }
    }
    // Rounding can stall the step just above SIGN_RTOL; the Newton–Kleinman stage and the final
    // residual test decide, so only a clearly unconverged iterate is rejected here.
    let iterations = match converged_after {
        Some(it) => it,
        None if last_step <= 1e-8 => SIGN_MAX_ITERATIONS,
        None => {
            return Err(ControlError::RiccatiNotConverged {
                stage: "sign function",
                iterations: SIGN_MAX_ITERATIONS,
                residual: last_step,
            })
        }
    };
    let eye = DMatrix::<f64>::identity(n, n);
    let mut lhs = DMatrix::<f64>::zeros(2 * n, n);
    lhs.view_mut((0, 0), (n, n)).copy_from(&z.view((0, n), (n, n)));
    lhs.view_mut((n, 0), (n, n)).copy_from(&(z.view((n, n), (n, n)) + &eye));
    let mut rhs = DMatrix::<f64>::zeros(2 * n, n);
    rhs.view_mut((0, 0), (n, n)).copy_from(&(-(z.view((0, 0), (n, n)) + &eye)));
    rhs.view_mut((n, 0), (n, n)).copy_from(&(-z.view((n, 0), (n, n))));
    let svd = lhs
        .try_svd(true, true, f64::EPSILON, ITERATION_LIMIT)
        .ok_or(ControlError::Singular { what: "sign-function subspace (SVD did not converge)" })?;
    let eps = f64::EPSILON * 2.0 * n as f64 * svd.singular_values.max();
    let p = svd.solve(&rhs, eps).map_err(|_| ControlError::Singular { what: "sign-function subspace" })?;
    if p.iter().any(|v| !v.is_finite()) {
        return Err(ControlError::Singular { what: "sign-function subspace" });
    }
    Ok((symmetrise(&p), iterations))
}

/// Relative Riccati residual of the module notes.
fn relative_residual(a: &DMatrix<f64>, g: &DMatrix<f64>, q: &DMatrix<f64>, p: &DMatrix<f64>) -> f64 {
    let at_p = a.transpose() * p;
    let p_a = p * a;
    let pgp = p * g * p;
    let res = &at_p + &p_a - &pgp + q;
    let scale = at_p.norm() + p_a.norm() + pgp.norm() + q.norm();
    if scale == 0.0 {
        return 0.0;
    }
    res.norm() / scale
}

/// Whether ‖M − Mᵀ‖_F ≤ [`WEIGHT_SYMMETRY_RTOL`]·‖M‖_F.
fn is_symmetric(m: &DMatrix<f64>) -> bool {
    (m - m.transpose()).norm() <= WEIGHT_SYMMETRY_RTOL * m.norm()
}

/// (M + Mᵀ)/2.
fn symmetrise(m: &DMatrix<f64>) -> DMatrix<f64> {
    (m + m.transpose()) * 0.5
}

/// Induced 1-norm (largest absolute column sum).
fn norm_1(m: &DMatrix<f64>) -> f64 {
    m.column_iter().map(|c| c.iter().map(|v| v.abs()).sum::<f64>()).fold(0.0, f64::max)
}
