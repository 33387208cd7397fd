//! Reference scaling for state feedback u = −K x + N̄ r, as MATLAB's `rscale` (seed 001):
//! solve [A B; C D] [N_x; N_u] = [0; I], then N̄ = N_u + K N_x. At steady state x = N_x r and
//! u = N_u r give y = r, so the closed loop tracks a constant reference with zero error.

use nalgebra::DMatrix;

use super::error::ControlError;
use super::state_space::{check_shape, StateSpace};

/// The steady-state maps and the reference gain of a square (m inputs = p outputs) system.
#[derive(Debug, Clone, PartialEq)]
pub struct ReferenceScaling {
    /// Steady-state state per unit reference, N_x (n×p).
    pub n_x: DMatrix<f64>,
    /// Steady-state input per unit reference, N_u (m×p).
    pub n_u: DMatrix<f64>,
    /// Reference gain N̄ = N_u + K N_x (m×p).
    pub n_bar: DMatrix<f64>,
}

/// Computes N_x, N_u and N̄ for the gain K (m×n). Needs as many outputs as inputs.
///
/// Errors: shapes ([`ControlError::DimensionMismatch`]), non-finite entries, or a singular
/// [A B; C D] ([`ControlError::SingularReferenceSystem`], a plant zero at s = 0).
pub fn reference_scaling(sys: &StateSpace, k: &DMatrix<f64>) -> Result<ReferenceScaling, ControlError> {
    sys.validate()?;
    let (n, m) = (sys.states(), sys.inputs());
    check_shape("C (outputs must equal inputs)", &sys.c, m, n)?;
    // Checks the shape and finiteness of K.
    sys.closed_loop(k)?;
    let mut big = DMatrix::<f64>::zeros(n + m, n + m);
    big.view_mut((0, 0), (n, n)).copy_from(&sys.a);
    big.view_mut((0, n), (n, m)).copy_from(&sys.b);
    big.view_mut((n, 0), (m, n)).copy_from(&sys.c);
    big.view_mut((n, n), (m, m)).copy_from(&sys.d);
    let mut rhs = DMatrix::<f64>::zeros(n + m, m);
    rhs.view_mut((n, 0), (m, m)).fill_with_identity();
    let sol = big.lu().solve(&rhs).ok_or(ControlError::SingularReferenceSystem)?;
    if sol.iter().any(|v| !v.is_finite()) {
        return Err(ControlError::SingularReferenceSystem);
    }
    let n_x = sol.rows(0, n).into_owned();
    let n_u = sol.rows(n, m).into_owned();
    let n_bar = &n_u + k * &n_x;
    Ok(ReferenceScaling { n_x, n_u, n_bar })
}
