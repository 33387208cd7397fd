//! Quarter-car (DESIGN §4.2): steady state on a harmonic road against its frequency response,
//! parameter validation, and the viscous state space.

use fracsim_dynamics::analysis::frequency_response::quarter_car_response;
use fracsim_dynamics::analysis::steady_state_amplitude;
use fracsim_dynamics::models::{HarmonicRoad, QuarterCar, QuarterCarParams};

const STEP_S: f64 = 1e-3;
/// Body mode ≈ 7.8 rad/s with ζ ≈ 0.18: decays as e^(−1.4 t); e^(−12) when the window opens.
const DURATION_S: f64 = 12.0;

/// (z_s, z_u) amplitudes on the front road of `road` (half peak-to-peak over whole periods).
fn simulate(params: QuarterCarParams, road: &HarmonicRoad) -> (f64, f64) {
    let mut car = QuarterCar::with_l1(params, STEP_S).unwrap();
    let n = (DURATION_S / STEP_S).round() as usize;
    let (mut zs, mut zu) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for i in 0..n {
        let t = i as f64 * STEP_S;
        car.step(road.front(t), road.front(t + STEP_S), 0.0);
        zs.push(car.state()[0]);
        zu.push(car.state()[1]);
    }
    let window = (3.0 / road.period_s()).floor() * road.period_s();
    (
        steady_state_amplitude(&zs, STEP_S, window).unwrap(),
        steady_state_amplitude(&zu, STEP_S, window).unwrap(),
    )
}

#[test]
fn steady_state_matches_frequency_response() {
    let default = QuarterCarParams::default();
    assert!((default.m_s - 620.0).abs() < 0.5, "m_s = {}", default.m_s);
    // Case 1: the default corner on the 15 m road at 60 km/h (body mode region).
    // Case 2: a strongly damped fractional tyre (c_t = 2000 N·s^½/m) on a 1.5 m road at
    // 36 km/h (6.7 Hz, between body and wheel-hop modes), where c_t(iω)^α is 3 % of k_t.
    let road1 = HarmonicRoad::new(60.0, 0.0).unwrap();
    let road2 = HarmonicRoad { wavelength_m: 1.5, ..HarmonicRoad::new(36.0, 0.0).unwrap() };
    let damped = QuarterCarParams { c_t: 2000.0, ..default };
    let cases = [(default, road1), (damped, road2)];
    let sims: Vec<(f64, f64)> = std::thread::scope(|s| {
        let hs: Vec<_> = cases.iter().map(|(p, r)| s.spawn(move || simulate(*p, r))).collect();
        hs.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for ((p, road), (zs, zu)) in cases.iter().zip(sims) {
        let fr = quarter_car_response(p, road.omega_rad_s(), road.amplitude_m).unwrap();
        println!(
            "ω = {:.2} rad/s, c_t = {}: z_s sim {zs:.6} FR {:.6} (rel {:+.1e}); z_u sim {zu:.6} FR {:.6} (rel {:+.1e})",
            road.omega_rad_s(),
            p.c_t,
            fr.z_s,
            zs / fr.z_s - 1.0,
            fr.z_u,
            zu / fr.z_u - 1.0
        );
        // L1 (order 1.5) on c_t(iω)^α: (ωh)^1.5 ≈ 6e-3 of a term that is ≤ 3 % of k_t, i.e.
        // ≤ 2e-4; peak sampling (ωh)²/8 ≤ 2e-4; transient e^(−12): 0.5 % holds easily.
        assert!((zs / fr.z_s - 1.0).abs() < 5e-3, "z_s {zs} vs FR {}", fr.z_s);
        assert!((zu / fr.z_u - 1.0).abs() < 5e-3, "z_u {zu} vs FR {}", fr.z_u);
    }
}

#[test]
fn validate_rejects_bad_values_naming_the_field() {
    let base = QuarterCarParams::default();
    assert!(base.validate().is_ok());
    let cases: [(&str, QuarterCarParams); 16] = [
        ("m_s", QuarterCarParams { m_s: 0.0, ..base }),
        // Outside the ranges of fracsim_dynamics::ranges: an LQR on these plants failed naming
        // the weights ("not stabilisable", "did not converge").
        ("m_s", QuarterCarParams { m_s: 1e300, ..base }),
        ("m_u", QuarterCarParams { m_u: 1e-300, ..base }),
        ("k_s", QuarterCarParams { k_s: 1e300, ..base }),
        ("c_s", QuarterCarParams { c_s: 1e300, ..base }),
        ("k_t", QuarterCarParams { k_t: 1e-300, ..base }),
        ("c_t", QuarterCarParams { c_t: 1e300, ..base }),
        ("alpha", QuarterCarParams { alpha: 1e-300, ..base }),
        ("m_u", QuarterCarParams { m_u: -80.0, ..base }),
        ("m_s", QuarterCarParams { m_s: f64::NAN, ..base }),
        ("k_s", QuarterCarParams { k_s: -1.0, ..base }),
        ("c_s", QuarterCarParams { c_s: f64::INFINITY, ..base }),
        ("k_t", QuarterCarParams { k_t: f64::NAN, ..base }),
        ("c_t", QuarterCarParams { c_t: -10.0, ..base }),
        ("alpha", QuarterCarParams { alpha: 1.0, ..base }),
        ("alpha", QuarterCarParams { alpha: f64::NAN, ..base }),
    ];
    for (field, p) in cases {
        let err = p.validate().unwrap_err();
        assert_eq!((err.owner, err.field), ("quarter_car", field));
        assert_eq!(QuarterCar::with_l1(p, 1e-3).unwrap_err().field, field);
    }
}

/// The viscous A has the body/wheel modes of the 2-DOF system: with dampers removed,
/// ω² solves m_s m_u ω⁴ − (k_s(m_s+m_u) + k_t m_s)ω² + k_s k_t = 0 (to 1e-9 relative).
#[test]
fn viscous_state_space_modes() {
    let p = QuarterCarParams { c_s: 0.0, c_t: 0.0, ..QuarterCarParams::default() };
    let ss = p.viscous_state_space();
    let (a, b, c) = (p.m_s * p.m_u, -(p.k_s * (p.m_s + p.m_u) + p.k_t * p.m_s), p.k_s * p.k_t);
    let disc = (b * b - 4.0 * a * c).sqrt();
    let want = [((-b - disc) / (2.0 * a)).sqrt(), ((-b + disc) / (2.0 * a)).sqrt()];
    let mut got: Vec<f64> = ss.a.complex_eigenvalues().iter().filter(|l| l.im > 0.0).map(|l| l.im).collect();
    got.sort_by(f64::total_cmp);
    assert_eq!(got.len(), 2);
    for (g, w) in got.iter().zip(want) {
        assert!((g / w - 1.0).abs() < 1e-9, "{g} vs {w}");
    }
    assert!((ss.b_force[2] - 1.0 / p.m_s).abs() < 1e-15 && (ss.b_road[(3, 0)] - p.k_t / p.m_u).abs() < 1e-9);
}
