//! Continuous-time LQR (sign function + Newton–Kleinman) against closed forms, optimality, and
//! its error cases.

use fracsim_dynamics::control::{lqr, riccati_residual, solve_lyapunov, ControlError, LqrSolution};
use nalgebra::{Cholesky, DMatrix};

fn m(rows: usize, cols: usize, v: &[f64]) -> DMatrix<f64> {
    DMatrix::from_row_slice(rows, cols, v)
}

fn abs_residual(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    s: &LqrSolution,
) -> f64 {
    riccati_residual(a, b, q, r, &s.p).unwrap().amax()
}

#[test]
fn scalar_closed_form() {
    // ẋ = a x + b u: 2aP − b²P²/r + q = 0 ⇒ P = (a + √(a² + b²q/r)) r / b², K = bP/r.
    let (b, q, r) = (2.0, 3.0, 0.5);
    for a in [1.0, -2.0, 0.0] {
        let (am, bm, qm, rm) = (m(1, 1, &[a]), m(1, 1, &[b]), m(1, 1, &[q]), m(1, 1, &[r]));
        let s = lqr(&am, &bm, &qm, &rm).unwrap();
        let p = (a + (a * a + b * b * q / r).sqrt()) * r / (b * b);
        // O(1) data, quadratic convergence: rounding level ~1e-15.
        assert!((s.p[(0, 0)] - p).abs() < 1e-12, "a = {a}: P = {} vs {p}", s.p[(0, 0)]);
        assert!((s.k[(0, 0)] - b * p / r).abs() < 1e-12);
        assert!(abs_residual(&am, &bm, &qm, &rm, &s) < 1e-9);
        // Closed loop a − bK = −√(a² + b²q/r).
        assert!((s.closed_loop_poles[0].re + (a * a + b * b * q / r).sqrt()).abs() < 1e-12);
        eprintln!(
            "a = {a}: P = {}, K = {}, sign its {}, NK its {}",
            s.p[(0, 0)],
            s.k[(0, 0)],
            s.sign_iterations,
            s.newton_iterations
        );
    }
}

#[test]
fn double_integrator_closed_form() {
    // ẍ = u, Q = I, R = 1: P = [[√3, 1], [1, √3]], K = [1, √3], closed-loop poles
    // (−√3 ± i)/2.
    let (a, b) = (m(2, 2, &[0.0, 1.0, 0.0, 0.0]), m(2, 1, &[0.0, 1.0]));
    let (q, r) = (DMatrix::identity(2, 2), m(1, 1, &[1.0]));
    let s = lqr(&a, &b, &q, &r).unwrap();
    let s3 = 3f64.sqrt();
    assert!((s.k[(0, 0)] - 1.0).abs() < 1e-12 && (s.k[(0, 1)] - s3).abs() < 1e-12, "{}", s.k);
    assert!((&s.p - m(2, 2, &[s3, 1.0, 1.0, s3])).amax() < 1e-12);
    assert!(abs_residual(&a, &b, &q, &r, &s) < 1e-9);
    for z in &s.closed_loop_poles {
        assert!((z.re + s3 / 2.0).abs() < 1e-12 && (z.im.abs() - 0.5).abs() < 1e-12, "{z}");
    }
}

/// Quarter-car-like plant (DESIGN §4.2 values), two force inputs: the active suspension force
/// between the masses and a force on the wheel.
fn quarter_car() -> (DMatrix<f64>, DMatrix<f64>) {
    let (ms, mu, ks, cs, kt) = (620.0, 80.0, 43436.0, 1730.0, 284000.0);
    #[rustfmt::skip]
    let a = m(4, 4, &[
        0.0, 0.0, 1.0, 0.0,
        0.0, 0.0, 0.0, 1.0,
        -ks / ms, ks / ms, -cs / ms, cs / ms,
        ks / mu, -(ks + kt) / mu, cs / mu, -cs / mu,
    ]);
    let b = m(4, 2, &[0.0, 0.0, 0.0, 0.0, 1.0 / ms, 0.0, -1.0 / mu, 1.0 / mu]);
    (a, b)
}

/// Cost matrix of a stabilising gain K: Lyapunov (A − BK)ᵀX + X(A − BK) + Q + KᵀRK = 0.
fn cost_matrix(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    k: &DMatrix<f64>,
) -> DMatrix<f64> {
    solve_lyapunov(&(a - b * k), &(q + k.transpose() * r * k)).unwrap()
}

#[test]
fn quarter_car_two_inputs_is_stable_and_optimal() {
    let (a, b) = quarter_car();
    let q = DMatrix::from_diagonal(&nalgebra::DVector::from_row_slice(&[1e6, 1e6, 1e3, 1e3]));
    let r = DMatrix::from_diagonal(&nalgebra::DVector::from_row_slice(&[1e-4, 1e-3]));
    let s = lqr(&a, &b, &q, &r).unwrap();
    eprintln!(
        "quarter car: K = {:.4}, poles {:?}, rel residual {:e}, sign its {}, NK its {}",
        s.k, s.closed_loop_poles, s.relative_residual, s.sign_iterations, s.newton_iterations
    );
    // Relative residual: P entries reach ~1e5, products ~1e10, so an absolute bound means
    // nothing; relative 1e-12 is ~1e4 ulps.
    assert!(s.relative_residual < 1e-12, "{:e}", s.relative_residual);
    assert!(s.closed_loop_poles.iter().all(|z| z.re < -1e-3), "{:?}", s.closed_loop_poles);
    assert!((&s.p - s.p.transpose()).amax() == 0.0);
    assert!(Cholesky::new(s.p.clone()).is_some(), "P must be positive definite (Q > 0)");
    // Optimality: the cost matrix of the LQR gain is P itself, and any stabilising perturbed gain
    // costs more (xᵀP'x ≥ xᵀPx for all x: P' − P is PSD, its smallest eigenvalue ≥ −rounding).
    let p_lqr = cost_matrix(&a, &b, &q, &r, &s.k);
    assert!((&p_lqr - &s.p).amax() < 1e-8 * s.p.amax());
    for (i, j, f) in [(0, 0, 1.05), (1, 2, 0.9), (0, 3, 1.2)] {
        let mut k = s.k.clone();
        k[(i, j)] *= f;
        let extra = cost_matrix(&a, &b, &q, &r, &k) - &s.p;
        let min_eig = extra.clone().symmetric_eigen().eigenvalues.min();
        assert!(min_eig > -1e-9 * s.p.amax(), "perturbed K({i},{j}) cheaper: {min_eig:e}");
        assert!(extra.trace() > 0.0);
    }
}

#[test]
fn unstable_cart_pole() {
    // Linearised cart–pole (M = 1 kg, m = 0.1 kg, l = 0.5 m): open-loop pole at +√((M+m)g/(Ml)).
    let (mc, mp, l, g) = (1.0, 0.1, 0.5, 9.81);
    #[rustfmt::skip]
    let a = m(4, 4, &[
        0.0, 1.0, 0.0, 0.0,
        0.0, 0.0, -mp * g / mc, 0.0,
        0.0, 0.0, 0.0, 1.0,
        0.0, 0.0, (mc + mp) * g / (mc * l), 0.0,
    ]);
    let b = m(4, 1, &[0.0, 1.0 / mc, 0.0, -1.0 / (mc * l)]);
    let (q, r) = (DMatrix::identity(4, 4), m(1, 1, &[0.1]));
    let s = lqr(&a, &b, &q, &r).unwrap();
    assert!(s.relative_residual < 1e-12);
    assert!(s.closed_loop_poles.iter().all(|z| z.re < 0.0));
    assert!(abs_residual(&a, &b, &q, &r, &s) < 1e-9 * s.p.amax().max(1.0));
}

#[test]
fn lqr_errors() {
    let (a, b) = (m(2, 2, &[0.0, 1.0, 0.0, 0.0]), m(2, 1, &[0.0, 1.0]));
    let q = DMatrix::identity(2, 2);
    assert_eq!(lqr(&a, &b, &q, &m(1, 1, &[-1.0])), Err(ControlError::RNotPositiveDefinite));
    assert_eq!(lqr(&a, &b, &q, &m(1, 1, &[0.0])), Err(ControlError::RNotPositiveDefinite));
    let b2 = DMatrix::identity(2, 2);
    assert_eq!(lqr(&a, &b2, &q, &m(2, 2, &[1.0, 0.5, 0.0, 1.0])), Err(ControlError::RNotPositiveDefinite));
    assert_eq!(
        lqr(&a, &b, &m(2, 2, &[1.0, 0.0, 0.0, -1.0]), &m(1, 1, &[1.0])),
        Err(ControlError::QNotPositiveSemiDefinite)
    );
    assert!(matches!(
        lqr(&a, &b, &DMatrix::identity(3, 3), &m(1, 1, &[1.0])),
        Err(ControlError::DimensionMismatch { what: "Q", .. })
    ));
    assert!(matches!(
        lqr(&a, &b, &q, &DMatrix::identity(2, 2)),
        Err(ControlError::DimensionMismatch { what: "R", .. })
    ));
    // Unstable mode +1 that the input cannot reach.
    let a_bad = m(2, 2, &[1.0, 0.0, 0.0, -1.0]);
    assert_eq!(
        lqr(&a_bad, &b, &q, &m(1, 1, &[1.0])),
        Err(ControlError::NotStabilisable { re: 1.0, im: 0.0 })
    );
    // Stable but uncontrollable mode: stabilisable, so a solution exists.
    let a_ok = m(2, 2, &[-1.0, 0.0, 0.0, 1.0]);
    let s = lqr(&a_ok, &b, &q, &m(1, 1, &[1.0])).unwrap();
    assert!(s.closed_loop_poles.iter().all(|z| z.re < 0.0) && s.relative_residual < 1e-12);
    // Undamped oscillator with Q = 0: Hamiltonian eigenvalues ±i, no stabilising solution.
    let osc = m(2, 2, &[0.0, 1.0, -1.0, 0.0]);
    let err = lqr(&osc, &b, &DMatrix::zeros(2, 2), &m(1, 1, &[1.0])).unwrap_err();
    eprintln!("undetectable oscillator: {err}");
    assert!(matches!(
        err,
        ControlError::Singular { .. }
            | ControlError::RiccatiNotConverged { .. }
            | ControlError::NoStabilisingSolution { .. }
    ));
}

/// Half-car of DESIGN §4.1 (Table 1) with the fractional tyre damper replaced by a viscous one
/// (c2, c4 as N·s/m) and two suspension actuators f1 (front), f2 (rear) in parallel with R11, R31.
/// States [y_C, φ, y1, y2, ẏ_C, φ̇, ẏ1, ẏ2]; A and B built column by column from the equations.
fn half_car() -> (DMatrix<f64>, DMatrix<f64>) {
    let (mb, j, m1, m2) = (1395.0, 642.0, 80.0, 80.0);
    let (c1, c3, c2, c4) = (1730.0, 1730.0, 10.0, 10.0);
    let (k1, k3, k2, k4) = (43436.0, 54294.0, 284000.0, 520000.0);
    let (a1, a2) = (1.30556, 1.04444);
    let rhs = |q: &[f64; 8], f: [f64; 2]| -> [f64; 8] {
        let [yc, phi, y1, y2, dyc, dphi, dy1, dy2] = *q;
        let front = k1 * (yc + a1 * phi - y1) + c1 * (dyc + a1 * dphi - dy1) + f[0];
        let rear = k3 * (yc - a2 * phi - y2) + c3 * (dyc - a2 * dphi - dy2) + f[1];
        let tyre1 = k2 * y1 + c2 * dy1;
        let tyre2 = k4 * y2 + c4 * dy2;
        [
            dyc,
            dphi,
            dy1,
            dy2,
            (-front - rear) / mb,
            (-a1 * front + a2 * rear) / j,
            (front - tyre1) / m1,
            (rear - tyre2) / m2,
        ]
    };
    let mut a = DMatrix::zeros(8, 8);
    for col in 0..8 {
        let mut e = [0.0; 8];
        e[col] = 1.0;
        a.set_column(col, &nalgebra::DVector::from_row_slice(&rhs(&e, [0.0, 0.0])));
    }
    let mut b = DMatrix::zeros(8, 2);
    for col in 0..2 {
        let mut f = [0.0; 2];
        f[col] = 1.0;
        b.set_column(col, &nalgebra::DVector::from_row_slice(&rhs(&[0.0; 8], f)));
    }
    (a, b)
}

#[test]
fn half_car_eight_states() {
    let (a, b) = half_car();
    let mut w = vec![1e6, 1e6, 1e4, 1e4];
    w.extend([1e2; 4]);
    let q = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(w));
    let r = DMatrix::identity(2, 2) * 1e-4;
    let s = lqr(&a, &b, &q, &r).unwrap();
    eprintln!(
        "half car: rel residual {:e}, sign its {}, NK its {}, slowest pole re {:.3}",
        s.relative_residual,
        s.sign_iterations,
        s.newton_iterations,
        s.closed_loop_poles.iter().map(|z| z.re).fold(f64::NEG_INFINITY, f64::max)
    );
    assert!(s.relative_residual < 1e-12, "{:e}", s.relative_residual);
    assert!(s.closed_loop_poles.iter().all(|z| z.re < 0.0));
    assert!(Cholesky::new(s.p.clone()).is_some());
}
