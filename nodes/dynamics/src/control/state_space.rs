//! Continuous-time linear state-space models ẋ = A x + B u, y = C x + D u and the shape and
//! eigenvalue helpers the design routines share.

use nalgebra::{Complex, DMatrix, Schur};

use super::error::ControlError;

/// Schur iterations allowed per eigenvalue problem before giving up (nalgebra's QR sweeps).
const SCHUR_MAX_ITERATIONS: usize = 10_000;

/// A linear time-invariant model: n states, m inputs, p outputs.
#[derive(Debug, Clone, PartialEq)]
pub struct StateSpace {
    /// State matrix A (n×n).
    pub a: DMatrix<f64>,
    /// Input matrix B (n×m).
    pub b: DMatrix<f64>,
    /// Output matrix C (p×n).
    pub c: DMatrix<f64>,
    /// Feed-through matrix D (p×m).
    pub d: DMatrix<f64>,
}

impl StateSpace {
    /// Builds a model after checking that the shapes agree and every entry is finite.
    pub fn new(
        a: DMatrix<f64>,
        b: DMatrix<f64>,
        c: DMatrix<f64>,
        d: DMatrix<f64>,
    ) -> Result<Self, ControlError> {
        let sys = Self { a, b, c, d };
        sys.validate()?;
        Ok(sys)
    }

    /// Checks shapes (A square, B n×m, C p×n, D p×m, n ≥ 1, m ≥ 1) and finiteness.
    pub fn validate(&self) -> Result<(), ControlError> {
        let n = check_system(&self.a, &self.b)?;
        let (m, p) = (self.b.ncols(), self.c.nrows());
        check_shape("C", &self.c, p, n)?;
        check_shape("D", &self.d, p, m)?;
        check_finite("C", &self.c)?;
        check_finite("D", &self.d)
    }

    /// Number of states n.
    pub fn states(&self) -> usize {
        self.a.nrows()
    }

    /// Number of inputs m.
    pub fn inputs(&self) -> usize {
        self.b.ncols()
    }

    /// Number of outputs p.
    pub fn outputs(&self) -> usize {
        self.c.nrows()
    }

    /// Closed-loop state matrix A − B K for the state feedback u = −K x (+ reference terms).
    pub fn closed_loop(&self, k: &DMatrix<f64>) -> Result<DMatrix<f64>, ControlError> {
        check_shape("K", k, self.inputs(), self.states())?;
        check_finite("K", k)?;
        Ok(&self.a - &self.b * k)
    }
}

/// Errors unless `m` is `rows`×`cols`.
pub(crate) fn check_shape(
    what: &'static str,
    m: &DMatrix<f64>,
    rows: usize,
    cols: usize,
) -> Result<(), ControlError> {
    if m.nrows() == rows && m.ncols() == cols {
        Ok(())
    } else {
        Err(ControlError::DimensionMismatch {
            what,
            rows: m.nrows(),
            cols: m.ncols(),
            expected_rows: rows,
            expected_cols: cols,
        })
    }
}

/// Errors if `m` holds NaN or ±∞.
pub(crate) fn check_finite(what: &'static str, m: &DMatrix<f64>) -> Result<(), ControlError> {
    if m.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(ControlError::NonFinite { what })
    }
}

/// Checks the pair (A, B): A square n×n with n ≥ 1, B with n rows and ≥ 1 column, all finite.
/// Returns n.
pub(crate) fn check_system(a: &DMatrix<f64>, b: &DMatrix<f64>) -> Result<usize, ControlError> {
    let n = a.nrows();
    if n == 0 {
        return Err(ControlError::Empty { what: "A" });
    }
    check_shape("A", a, n, n)?;
    if b.ncols() == 0 {
        return Err(ControlError::Empty { what: "B" });
    }
    check_shape("B", b, n, b.ncols())?;
    check_finite("A", a)?;
    check_finite("B", b)?;
    Ok(n)
}

/// Eigenvalues of a square real matrix (real Schur form, bounded iterations).
pub fn eigenvalues(what: &'static str, m: &DMatrix<f64>) -> Result<Vec<Complex<f64>>, ControlError> {
    check_shape(what, m, m.nrows(), m.nrows())?;
    check_finite(what, m)?;
    let schur = Schur::try_new(m.clone(), f64::EPSILON, SCHUR_MAX_ITERATIONS)
        .ok_or(ControlError::EigenvaluesFailed { what })?;
    let eig: Vec<Complex<f64>> = schur.complex_eigenvalues().iter().copied().collect();
    if eig.iter().all(|z| z.re.is_finite() && z.im.is_finite()) {
        Ok(eig)
    } else {
        Err(ControlError::EigenvaluesFailed { what })
    }
}
