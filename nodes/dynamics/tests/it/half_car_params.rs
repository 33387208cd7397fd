//! Half-car parameters: validation names the offending field; the viscous state space has the
//! paper's structure and DESIGN §4.1's undamped modes.

use fracsim_dynamics::fractional::FractionalOperator;
use fracsim_dynamics::models::{HalfCar, HalfCarParams};

fn with(field: &str, v: f64) -> HalfCarParams {
    let mut p = HalfCarParams::default();
    let slot = match field {
        "m" => &mut p.m,
        "j" => &mut p.j,
        "m1" => &mut p.m1,
        "m2" => &mut p.m2,
        "c1" => &mut p.c1,
        "c2" => &mut p.c2,
        "c3" => &mut p.c3,
        "c4" => &mut p.c4,
        "k1" => &mut p.k1,
        "k2" => &mut p.k2,
        "k3" => &mut p.k3,
        "k4" => &mut p.k4,
        "a1" => &mut p.a1,
        "a2" => &mut p.a2,
        "alpha" => &mut p.alpha,
        other => panic!("unknown field {other}"),
    };
    *slot = v;
    p
}

#[test]
fn validate_rejects_bad_values_naming_the_field() {
    assert!(HalfCarParams::default().validate().is_ok());
    // Masses, inertia, axle distances and the tyres (k2, k4: the car stands on them) have a
    // positive lower bound; the suspension and the dampers may be left out (0).
    let positive = ["m", "j", "m1", "m2", "a1", "a2", "k2", "k4"];
    let non_negative = ["c1", "c2", "c3", "c4", "k1", "k3"];
    for field in positive.iter().chain(&non_negative).chain(&["alpha"]) {
        // ±1e300 are outside every range ([`fracsim_dynamics::ranges`]).
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -1.0, 1e300, -1e300] {
            let err = with(field, bad).validate().unwrap_err();
            assert_eq!((err.owner, err.field), ("half_car", *field), "{field} = {bad}");
        }
    }
    for field in positive {
        for bad in [0.0, 1e-300] {
            assert_eq!(with(field, bad).validate().unwrap_err().field, field, "{field} = {bad}");
        }
    }
    for field in non_negative {
        assert!(with(field, 0.0).validate().is_ok(), "{field} = 0 is allowed");
    }
    assert_eq!(
        with("k2", 1e-300).validate().unwrap_err().to_string(),
        "half_car.k2 = 1e-300: must be finite and in [1e3, 1e12] N/m"
    );
    for bad in [0.0, 1.0, 1.5] {
        assert_eq!(with("alpha", bad).validate().unwrap_err().field, "alpha");
    }
    // The constructor validates too, and checks the step.
    assert_eq!(HalfCar::with_l1(with("m1", 0.0), 1e-3).unwrap_err().field, "m1");
    assert_eq!(HalfCar::with_l1(HalfCarParams::default(), 0.0).unwrap_err().field, "h");
    let mut q0 = [0.0; 8];
    q0[5] = f64::NAN;
    let err = HalfCar::with_state(HalfCarParams::default(), 1e-3, q0, |p| {
        Ok(Box::new(fracsim_dynamics::fractional::L1Caputo::new(p)) as Box<dyn FractionalOperator>)
    })
    .unwrap_err();
    assert_eq!(err.field, "dphi");
}

/// With the dampers removed, the eigenvalues of A are ±iω of the four undamped modes; DESIGN
/// §4.1 quotes them rounded to 2–3 digits (≈1.25, 2.15, 10, 13.5 Hz), so 3 % is their rounding.
#[test]
fn viscous_state_space_structure_and_undamped_modes() {
    let p = HalfCarParams::default();
    let ss = p.viscous_state_space();
    // Seed 000 eq. 23 entries: A₁[0][0] = −(k₁+k₃)/m, A₁[1][3] = −k₃a₂/J, A₁[2][2] = −(k₁+k₂)/m₁.
    assert!((ss.a[(4, 0)] + (p.k1 + p.k3) / p.m).abs() < 1e-12);
    assert!((ss.a[(5, 3)] + p.k3 * p.a2 / p.j).abs() < 1e-12);
    assert!((ss.a[(6, 2)] + (p.k1 + p.k2) / p.m1).abs() < 1e-9);
    assert!((ss.a[(0, 4)] - 1.0).abs() < 1e-15);
    // The actuator pushes the body up and the front wheel down.
    assert!(
        (ss.b_force[(4, 0)] - 1.0 / p.m).abs() < 1e-15 && (ss.b_force[(6, 0)] + 1.0 / p.m1).abs() < 1e-15
    );
    assert!(
        (ss.b_road[(6, 0)] - p.k2 / p.m1).abs() < 1e-9 && (ss.b_road[(7, 3)] - p.c4 / p.m2).abs() < 1e-12
    );

    let undamped = HalfCarParams { c1: 0.0, c2: 0.0, c3: 0.0, c4: 0.0, ..p };
    let mut hz: Vec<f64> = undamped
        .viscous_state_space()
        .a
        .complex_eigenvalues()
        .iter()
        .filter(|l| l.im > 0.0)
        .map(|l| l.im / (2.0 * std::f64::consts::PI))
        .collect();
    hz.sort_by(f64::total_cmp);
    println!("undamped modes (Hz): {hz:?}");
    assert_eq!(hz.len(), 4);
    for (got, want) in hz.iter().zip([1.25, 2.15, 10.0, 13.5]) {
        assert!((got / want - 1.0).abs() < 0.03, "{got} Hz vs {want} Hz");
    }
}
