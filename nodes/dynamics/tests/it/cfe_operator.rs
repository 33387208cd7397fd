//! The CFE + Al-Alaoui D^α operator (seed 002's eq. 7 inverted, eqs. 8–9 discretisation): its
//! frequency response measured from the recurrence, its band, and the θ-evaluation contract.

use std::f64::consts::{FRAC_PI_2, PI};

use fracsim_dynamics::fractional::{
    CfeAlAlaoui, CfeCoefficientSet, Definition, FractionalOperator, OperatorParams, Sample,
};
use nalgebra::Complex;

/// Seed 002's sampling time T (s).
const T_S: f64 = 0.01;

/// Continuous eq. 7 inverted: s^α ≈ ((1+α)s + (1−α))/((1−α)s + (1+α)) at s = jω.
fn cfe_continuous(alpha: f64, omega: f64) -> Complex<f64> {
    let s = Complex::new(0.0, omega);
    (s * (1.0 + alpha) + (1.0 - alpha)) / (s * (1.0 - alpha) + (1.0 + alpha))
}

/// Drives the operator with sin(ωt) for `periods` periods and returns the steady-state
/// (gain, phase) of the output relative to the input, by projecting the last period onto
/// sin and cos (error O(1/samples per period) from the non-integer period length).
fn measured_response(alpha: f64, omega: f64, set: CfeCoefficientSet) -> (f64, f64) {
    let mut op = CfeAlAlaoui::new(OperatorParams::new("test", alpha, T_S).unwrap(), set);
    let per_period = (2.0 * PI / omega / T_S).round() as usize;
    let periods = 4;
    let (mut a, mut b) = (0.0, 0.0);
    for n in 0..periods * per_period {
        let t = n as f64 * T_S;
        op.push(Sample::value((omega * t).sin()));
        if n >= (periods - 1) * per_period {
            let out = op.evaluate(0.0, Sample::value((omega * t).sin()));
            a += out * (omega * t).sin();
            b += out * (omega * t).cos();
        }
    }
    let scale = 2.0 / per_period as f64;
    ((a * a + b * b).sqrt() * scale, b.atan2(a))
}

/// The recurrence reproduces the continuous CFE response up to the Al-Alaoui discretisation
/// error. Al-Alaoui's integrator T(7z+1)/(8(z−1)) is ¾ rectangle + ¼ trapezoid: its phase error
/// is first order, ≈ ⅜·ωT rad, its magnitude error O((ωT)²). Bounds: phase 0.5·ωT rad, gain
/// 2(ωT)² + 1e-3 (the 1e-3 covers the projection over a non-integer number of samples).
#[test]
fn recurrence_follows_the_continuous_cfe() {
    let alpha = 0.85;
    for omega in [0.05, 0.45, 1.0, 2.0, 10.0] {
        let (gain, phase) = measured_response(alpha, omega, CfeCoefficientSet::Consistent);
        let want = cfe_continuous(alpha, omega);
        let (gain_err, phase_err) = (gain / want.norm() - 1.0, (phase - want.arg()).to_degrees());
        println!(
            "omega {omega}: gain {gain:.5} (cfe {:.5}, err {gain_err:.2e}), phase err {phase_err:.3} deg",
            want.norm()
        );
        let wt = omega * T_S;
        assert!(gain_err.abs() < 2.0 * wt * wt + 1e-3, "omega {omega}: gain {gain_err}");
        assert!(phase_err.abs() < (0.5 * wt).to_degrees(), "omega {omega}: phase {phase_err}");
    }
}

/// Band-limited: against the true D^α sin = ω^α sin(ωt + απ/2), α = 0.85, the magnitude is
/// within 10 % and the phase within 5° on 0.45–2.06 rad/s (module docs), exact in magnitude at
/// ω = 1 (phase off by 4.2°), and the phase is off by > 20° a decade below or above.
#[test]
fn valid_only_in_a_band_around_one_radian_per_second() {
    let alpha = 0.85;
    let error = |omega: f64| {
        let (gain, phase) = measured_response(alpha, omega, CfeCoefficientSet::Consistent);
        (gain / omega.powf(alpha) - 1.0, (phase - alpha * FRAC_PI_2).to_degrees())
    };
    let (g1, p1) = error(1.0);
    println!("omega 1: gain err {g1:.4}, phase err {p1:.3}");
    // Discretisation adds < 0.5 % (previous test) to the exact magnitude of eq. 7 at ω = 1.
    assert!(g1.abs() < 5e-3 && (p1 - 4.23).abs() < 0.5);
    for omega in [0.46, 0.7, 1.5, 2.0] {
        let (g, p) = error(omega);
        println!("omega {omega}: gain err {g:.4}, phase err {p:.3}");
        assert!(g.abs() < 0.10 && p.abs() < 5.0, "omega {omega}: {g} {p}");
    }
    for omega in [0.05, 10.0] {
        let (g, p) = error(omega);
        println!("omega {omega}: gain err {g:.4}, phase err {p:.3}");
        assert!(p.abs() > 20.0, "omega {omega}: {g} {p}");
    }
}

#[test]
fn evaluation_contract_and_constant_memory() {
    let params = OperatorParams::new("test", 0.6, T_S).unwrap();
    let mut op = CfeAlAlaoui::new(params, CfeCoefficientSet::Consistent);
    assert_eq!(op.definition(), Definition::Caputo);
    assert_eq!(op.evaluate(1.0, Sample::value(3.0)), 0.0);
    // Caputo: a constant has zero derivative (the filter runs on f − f(0)).
    for _ in 0..100 {
        op.push(Sample::value(2.5));
    }
    assert_eq!(op.evaluate(0.0, Sample::value(2.5)), 0.0);
    let bytes = op.memory_bytes();
    let f = |n: usize| 2.5 + 0.3 * n as f64 * T_S;
    for n in 100..1000 {
        op.push(Sample::value(f(n)));
    }
    assert_eq!(op.memory_bytes(), bytes, "O(1) memory");
    // θ = 1 is the next filter output; θ = 0 the last one; θ = ½ on linear f is their mean.
    let last = op.evaluate(0.0, Sample::value(f(999)));
    let next = op.evaluate(1.0, Sample::value(f(1000)));
    let half = op.evaluate(0.5, Sample::value(0.5 * (f(999) + f(1000))));
    assert!((half - 0.5 * (last + next)).abs() < 1e-12, "{half} {last} {next}");
    let mut committed = op.clone();
    committed.push(Sample::value(f(1000)));
    assert_eq!(committed.evaluate(0.0, Sample::value(f(1000))), next);
    op.reset();
    assert!(op.is_empty());
}
