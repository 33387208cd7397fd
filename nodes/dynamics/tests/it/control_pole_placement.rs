//! Ackermann pole placement, reference scaling and controllability (seed 001 and beyond).

use fracsim_dynamics::control::{
    ackermann, controllability_matrix, controllability_rank, eigenvalues, is_controllable, reference_scaling,
    ControlError, StateSpace, DEFAULT_RANK_RTOL,
};
use fracsim_dynamics::models::MsdParams;
use nalgebra::{Complex, DMatrix};

fn c(re: f64, im: f64) -> Complex<f64> {
    Complex::new(re, im)
}

/// Sorted (by re, then im) eigenvalues of A − B K.
fn closed_loop_poles(a: &DMatrix<f64>, b: &DMatrix<f64>, k: &DMatrix<f64>) -> Vec<Complex<f64>> {
    let mut eig = eigenvalues("A - B K", &(a - b * k)).unwrap();
    eig.sort_by(|x, y| x.re.total_cmp(&y.re).then(x.im.total_cmp(&y.im)));
    eig
}

/// Quarter-car-like plant, states [z_s, z_u, ż_s, ż_u], one actuator force between the masses
/// (DESIGN §4.2 values: m_s = 620 kg, m_u = 80 kg, k1 = 43436, c1 = 1730, k2 = 284000).
fn quarter_car() -> (DMatrix<f64>, DMatrix<f64>) {
    let (ms, mu, ks, cs, kt) = (620.0, 80.0, 43436.0, 1730.0, 284000.0);
    #[rustfmt::skip]
    let a = DMatrix::from_row_slice(4, 4, &[
        0.0, 0.0, 1.0, 0.0,
        0.0, 0.0, 0.0, 1.0,
        -ks / ms, ks / ms, -cs / ms, cs / ms,
        ks / mu, -(ks + kt) / mu, cs / mu, -cs / mu,
    ]);
    let b = DMatrix::from_row_slice(4, 1, &[0.0, 0.0, 1.0 / ms, -1.0 / mu]);
    (a, b)
}

#[test]
fn msd_double_pole_at_minus_ten() {
    let sys = MsdParams::default().state_space().unwrap();
    let k = ackermann(&sys.a, &sys.b, &[c(-10.0, 0.0), c(-10.0, 0.0)]).unwrap();
    // s² + (2 + K₂) s + (1 + K₁) = (s + 10)² ⇒ K = [99, 18]; every intermediate is an integer of
    // size ≤ 100, so rounding stays at ~1e-14.
    assert!((k[(0, 0)] - 99.0).abs() < 1e-9, "{k}");
    assert!((k[(0, 1)] - 18.0).abs() < 1e-9, "{k}");
    let scaling = reference_scaling(&sys, &k).unwrap();
    // N_x = [1, 0]ᵀ (y = r at rest), N_u = k·1 = 1 (spring force), N̄ = 1 + 99 = 100.
    assert!((scaling.n_bar[(0, 0)] - 100.0).abs() < 1e-9);
    assert!((scaling.n_x[(0, 0)] - 1.0).abs() < 1e-12 && scaling.n_x[(1, 0)].abs() < 1e-12);
    assert!((scaling.n_u[(0, 0)] - 1.0).abs() < 1e-12);
}

#[test]
fn msd_complex_pair() {
    let sys = MsdParams { m: 2.0, k: 3.0, d: 0.5, ..Default::default() }.state_space().unwrap();
    let poles = [c(-3.0, 4.0), c(-3.0, -4.0)];
    let k = ackermann(&sys.a, &sys.b, &poles).unwrap();
    // m s² + (d + K₂) s + (k + K₁) = m (s² + 6 s + 25) ⇒ K = [2·25 − 3, 2·6 − 0.5] = [47, 11.5].
    assert!((k[(0, 0)] - 47.0).abs() < 1e-9 && (k[(0, 1)] - 11.5).abs() < 1e-9, "{k}");
    let eig = closed_loop_poles(&sys.a, &sys.b, &k);
    // A 2×2 eigenproblem with well-separated roots: accurate to ~1e-14·|λ|.
    assert!((eig[0] - c(-3.0, -4.0)).norm() < 1e-9 && (eig[1] - c(-3.0, 4.0)).norm() < 1e-9, "{eig:?}");
    // N̄ makes the DC gain of C (sI − A + BK)⁻¹ B N̄ one: N̄ = k + K₁ = 50.
    let n_bar = reference_scaling(&sys, &k).unwrap().n_bar[(0, 0)];
    assert!((n_bar - 50.0).abs() < 1e-9);
}

#[test]
fn quarter_car_four_poles() {
    let (a, b) = quarter_car();
    assert!(is_controllable(&a, &b, DEFAULT_RANK_RTOL).unwrap());
    let poles = [c(-5.0, 5.0), c(-30.0, 0.0), c(-5.0, -5.0), c(-20.0, 0.0)];
    let k = ackermann(&a, &b, &poles).unwrap();
    let eig = closed_loop_poles(&a, &b, &k);
    let expected = [c(-30.0, 0.0), c(-20.0, 0.0), c(-5.0, -5.0), c(-5.0, 5.0)];
    let worst = eig.iter().zip(&expected).map(|(g, w)| (g - w).norm() / w.norm()).fold(0.0, f64::max);
    eprintln!("quarter car: K = {k:.6}, worst relative pole error {worst:e}");
    // Ackermann amplifies rounding by cond(𝒞) (‖A‖ ≈ 3.5e3 makes the Krylov columns span ~7
    // decades); measured ≈ 1e-13, relative 1e-9 leaves 4 decades and catches any wrong gain.
    assert!(worst < 1e-9, "{eig:?}");
}

#[test]
fn controllability_matrix_and_rank() {
    let sys = MsdParams::default().state_space().unwrap();
    let ctrb = controllability_matrix(&sys.a, &sys.b).unwrap();
    // [B, AB] = [[0, 1], [1, −2]] for m = 1, d = 2.
    assert_eq!(ctrb, DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 1.0, -2.0]));
    assert_eq!(controllability_rank(&sys.a, &sys.b, DEFAULT_RANK_RTOL).unwrap(), 2);
    // Two decoupled modes, input on the first only: rank 1.
    let a = DMatrix::from_row_slice(2, 2, &[-1.0, 0.0, 0.0, -2.0]);
    let b = DMatrix::from_row_slice(2, 1, &[1.0, 0.0]);
    assert_eq!(controllability_rank(&a, &b, DEFAULT_RANK_RTOL).unwrap(), 1);
    assert!(!is_controllable(&a, &b, DEFAULT_RANK_RTOL).unwrap());
}

#[test]
fn design_errors_name_what_failed() {
    let sys = MsdParams::default().state_space().unwrap();
    let two = [c(-1.0, 0.0), c(-2.0, 0.0)];
    assert_eq!(
        ackermann(&sys.a, &sys.b, &[c(-1.0, 1.0), c(-2.0, 0.0)]),
        Err(ControlError::PolesNotConjugateClosed { re: -1.0, im: 1.0 })
    );
    assert_eq!(
        ackermann(&sys.a, &sys.b, &[c(-1.0, 1.0), c(-1.0, -1.5)]),
        Err(ControlError::PolesNotConjugateClosed { re: -1.0, im: 1.0 })
    );
    assert_eq!(
        ackermann(&sys.a, &sys.b, &[c(-1.0, 0.0)]),
        Err(ControlError::WrongPoleCount { states: 2, got: 1 })
    );
    assert!(matches!(
        ackermann(&sys.a, &sys.b, &[c(f64::NAN, 0.0), c(-1.0, 0.0)]),
        Err(ControlError::NonFinite { .. })
    ));
    let a = DMatrix::from_row_slice(2, 2, &[-1.0, 0.0, 0.0, -2.0]);
    let b = DMatrix::from_row_slice(2, 1, &[1.0, 0.0]);
    assert_eq!(ackermann(&a, &b, &two), Err(ControlError::Uncontrollable { rank: 1, states: 2 }));
    let b2 = DMatrix::<f64>::identity(2, 2);
    assert_eq!(ackermann(&sys.a, &b2, &two), Err(ControlError::NotSingleInput { inputs: 2 }));
    let b3 = DMatrix::<f64>::zeros(3, 1);
    assert!(matches!(ackermann(&sys.a, &b3, &two), Err(ControlError::DimensionMismatch { what: "B", .. })));
    // A plant with a zero at s = 0 (output = velocity) cannot track a constant reference.
    let mut vel = sys.clone();
    vel.c = DMatrix::from_row_slice(1, 2, &[0.0, 1.0]);
    let k = ackermann(&vel.a, &vel.b, &two).unwrap();
    assert_eq!(reference_scaling(&vel, &k), Err(ControlError::SingularReferenceSystem));
    let bad = StateSpace::new(sys.a.clone(), sys.b.clone(), DMatrix::zeros(1, 3), sys.d.clone());
    assert!(matches!(bad, Err(ControlError::DimensionMismatch { what: "C", .. })));
}

/// A finite plant whose Krylov columns or φ(A) overflow (the MSD's matrices at m = 1e-300, built
/// by hand past validation) is refused as non-finite: nalgebra's SVD, handed ±∞ or NaN, panics.
#[test]
fn overflowing_finite_plants_are_refused_not_panicked_on() {
    let m = 1e-300;
    // A = [[0, 1], [−k/m, −d/m]], B = [0, 1/m] with k = 1, d = 2: every entry finite, AB is not.
    let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1.0 / m, -2.0 / m]);
    let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0 / m]);
    let two = [c(-10.0, 0.0), c(-10.0, 0.0)];
    let non_finite = |what| ControlError::NonFinite { what };
    assert_eq!(controllability_matrix(&a, &b).unwrap_err(), non_finite("controllability matrix"));
    assert_eq!(
        controllability_rank(&a, &b, DEFAULT_RANK_RTOL).unwrap_err(),
        non_finite("controllability matrix")
    );
    assert_eq!(ackermann(&a, &b, &two).unwrap_err(), non_finite("controllability matrix"));
    // 𝒞 finite, φ(A) = A² + 20 A + 100 I not (A² holds 1e308²).
    let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1e308, 0.0]);
    let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
    assert_eq!(ackermann(&a, &b, &two).unwrap_err(), non_finite("desired characteristic polynomial of A"));
    // Columns of entries ~1e200 (their norm overflows a plain sum of squares) keep their rank.
    let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
    let b = DMatrix::from_row_slice(2, 1, &[1e200, 1e200]);
    assert_eq!(controllability_rank(&a, &b, DEFAULT_RANK_RTOL), Ok(2));
}
