//! Errors of the control-design routines: each variant names what failed and carries the data.

/// Why a control design (controllability test, pole placement, reference scaling, LQR) failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ControlError {
    /// A matrix has the wrong shape for the operation.
    #[error("{what} is {rows}x{cols}, expected {expected_rows}x{expected_cols}")]
    DimensionMismatch {
        /// Which matrix, e.g. `B`.
        what: &'static str,
        /// Its actual number of rows.
        rows: usize,
        /// Its actual number of columns.
        cols: usize,
        /// The rows the operation needs.
        expected_rows: usize,
        /// The columns the operation needs.
        expected_cols: usize,
    },
    /// A matrix holds NaN or ±∞.
    #[error("{what} holds a non-finite entry")]
    NonFinite {
        /// Which matrix or value, e.g. `A` or `desired poles`.
        what: &'static str,
    },
    /// The system has no states (n = 0) or no inputs.
    #[error("{what} is empty")]
    Empty {
        /// Which matrix.
        what: &'static str,
    },
    /// Ackermann's formula needs exactly one input.
    #[error("Ackermann pole placement needs a single input, B has {inputs} columns")]
    NotSingleInput {
        /// Columns of B.
        inputs: usize,
    },
    /// The number of desired poles differs from the number of states.
    #[error("{got} desired poles given for {states} states")]
    WrongPoleCount {
        /// Number of states n.
        states: usize,
        /// Number of poles given.
        got: usize,
    },
    /// A complex desired pole has no conjugate partner, so no real gain can place the set.
    #[error("desired pole {} has no complex-conjugate partner in the set", complex_text(*.re, *.im))]
    PolesNotConjugateClosed {
        /// Real part of the unmatched pole.
        re: f64,
        /// Imaginary part of the unmatched pole.
        im: f64,
    },
    /// (A, B) is not controllable: the controllability matrix has rank < n.
    #[error("(A, B) is not controllable: controllability matrix rank {rank} < {states}")]
    Uncontrollable {
        /// Numerical rank found.
        rank: usize,
        /// Number of states n.
        states: usize,
    },
    /// A mode with Re λ ≥ 0 cannot be moved by the input: no stabilising feedback exists.
    #[error("(A, B) is not stabilisable: mode λ = {} is unstable and uncontrollable", complex_text(*.re, *.im))]
    NotStabilisable {
        /// Real part of the uncontrollable unstable eigenvalue.
        re: f64,
        /// Imaginary part of the uncontrollable unstable eigenvalue.
        im: f64,
    },
    /// The system matrix [A B; C D] is singular (the plant has a transmission zero at s = 0),
    /// so no constant reference gain gives zero steady-state error.
    #[error("[A B; C D] is singular: the plant has a zero at s = 0, no reference scaling exists")]
    SingularReferenceSystem,
    /// The LQR input weight R is not symmetric positive definite.
    #[error("R is not symmetric positive definite")]
    RNotPositiveDefinite,
    /// The LQR state weight Q is not symmetric positive semi-definite.
    #[error("Q is not symmetric positive semi-definite")]
    QNotPositiveSemiDefinite,
    /// The Riccati solver did not reach its tolerance.
    #[error("Riccati solver ({stage}) did not converge: relative residual {residual:e} after {iterations} iterations")]
    RiccatiNotConverged {
        /// Which stage failed: `sign function` or `Newton-Kleinman`.
        stage: &'static str,
        /// Iterations done.
        iterations: usize,
        /// Relative residual (or step) reached.
        residual: f64,
    },
    /// The Riccati solution does not stabilise the closed loop (typically (Q, A) not detectable
    /// with a mode on the imaginary axis).
    #[error("no stabilising Riccati solution: closed-loop eigenvalue {} has Re >= 0", complex_text(*.re, *.im))]
    NoStabilisingSolution {
        /// Real part of the offending closed-loop eigenvalue.
        re: f64,
        /// Imaginary part of the offending closed-loop eigenvalue.
        im: f64,
    },
    /// A linear system inside the design was singular.
    #[error("{what} is singular")]
    Singular {
        /// Which matrix, e.g. `controllability matrix` or `Lyapunov operator`.
        what: &'static str,
    },
    /// The eigenvalue (Schur) iteration did not converge.
    #[error("eigenvalues of {what} did not converge")]
    EigenvaluesFailed {
        /// Which matrix.
        what: &'static str,
    },
    /// A time step that is not finite and > 0.
    #[error("time step {dt_s} s must be finite and > 0")]
    InvalidTimeStep {
        /// The rejected step (s).
        dt_s: f64,
    },
}

/// `re+imi` with each part as [`crate::error::number_text`] writes it (exponent form when tiny
/// or huge), e.g. `-2+1i`, `2.808e286+0i`.
fn complex_text(re: f64, im: f64) -> String {
    let sign = if im.is_sign_negative() { "-" } else { "+" };
    format!("{}{sign}{}i", crate::error::number_text(&re), crate::error::number_text(&im.abs()))
}
