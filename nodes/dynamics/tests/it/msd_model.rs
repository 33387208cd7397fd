//! MSD model: parameter validation, state-space accessor, RK4 accuracy against closed forms.

use fracsim_dynamics::models::msd::{MAX_MASS_KG, MIN_MASS_KG};
use fracsim_dynamics::models::{Msd, MsdParams};

#[test]
fn validate_rejects_bad_fields_by_name() {
    let ok = MsdParams::default();
    assert_eq!((ok.m, ok.k, ok.d), (1.0, 1.0, 2.0));
    assert!(ok.validate().is_ok());
    assert!(MsdParams { k: 0.0, d: 0.0, ..ok }.validate().is_ok(), "a free mass is a valid plant");
    for m in [MIN_MASS_KG, MAX_MASS_KG] {
        assert!(MsdParams { m, ..ok }.validate().is_ok(), "m = {m} is in range");
    }
    assert_eq!(
        MsdParams { m: 1e-300, ..ok }.validate().unwrap_err().to_string(),
        "msd.m = 1e-300: must be finite and in [1e-9, 1e9] kg"
    );
    for (p, field) in [
        (MsdParams { m: 0.0, ..ok }, "m"),
        (MsdParams { m: -1.0, ..ok }, "m"),
        (MsdParams { m: f64::NAN, ..ok }, "m"),
        (MsdParams { m: f64::INFINITY, ..ok }, "m"),
        // Outside [1e-9, 1e9] kg: 1e-300 overflowed the controllability matrix of the design.
        (MsdParams { m: 1e-300, ..ok }, "m"),
        (MsdParams { m: 0.99e-9, ..ok }, "m"),
        (MsdParams { m: 1.01e9, ..ok }, "m"),
        (MsdParams { m: 1e300, ..ok }, "m"),
        (MsdParams { y0: f64::NAN, ..ok }, "y0"),
        (MsdParams { dy0: f64::INFINITY, ..ok }, "dy0"),
        (MsdParams { k: -1e-9, ..ok }, "k"),
        (MsdParams { k: f64::NAN, ..ok }, "k"),
        (MsdParams { k: f64::INFINITY, ..ok }, "k"),
        (MsdParams { d: -0.1, ..ok }, "d"),
        (MsdParams { d: f64::NAN, ..ok }, "d"),
        (MsdParams { d: f64::NEG_INFINITY, ..ok }, "d"),
    ] {
        let err = p.validate().unwrap_err();
        assert_eq!((err.owner, err.field), ("msd", field), "{err}");
        assert!(p.state_space().is_err());
        assert!(Msd::new(p, 1e-3).is_err());
    }
    for h in [0.0, -1e-3, f64::NAN, f64::INFINITY] {
        assert_eq!(Msd::new(ok, h).unwrap_err().field, "step_s");
    }
    let mut msd = Msd::new(ok, 1e-3).unwrap();
    assert_eq!(msd.step(f64::NAN).unwrap_err().field, "u");
    assert_eq!(msd.set_state(f64::INFINITY, 0.0).unwrap_err().field, "y");
    assert_eq!((msd.ticks(), msd.y(), msd.dy()), (0, 0.0, 0.0), "rejected input leaves the state");
}

#[test]
fn state_space_matrices() {
    let sys = MsdParams { m: 2.0, k: 8.0, d: 1.0, ..Default::default() }.state_space().unwrap();
    assert_eq!(sys.a.as_slice(), &[0.0, -4.0, 1.0, -0.5]); // column-major [[0, 1], [−4, −0.5]]
    assert_eq!(sys.b.as_slice(), &[0.0, 0.5]);
    assert_eq!(sys.c.as_slice(), &[1.0, 0.0]);
    assert_eq!(sys.d.as_slice(), &[0.0]);
    assert!(sys.validate().is_ok());
}

/// Free underdamped response from y(0) = 1, ẏ(0) = 0 with m = 1, k = 4, d = 0.4
/// (ζ = 0.1, ω_d = √(4 − 0.04)): y = e^{−σt}(cos ω_d t + σ/ω_d sin ω_d t), σ = 0.2.
fn free_response_error(h: f64) -> f64 {
    // The initial state comes from the parameters (seed 001's Fig. 5 sets y0 = 1 this way).
    let p = MsdParams { m: 1.0, k: 4.0, d: 0.4, y0: 1.0, dy0: 0.0 };
    let mut msd = Msd::new(p, h).unwrap();
    let (sigma, wd) = (0.2, (4.0f64 - 0.04).sqrt());
    let exact = |t: f64| (-sigma * t).exp() * ((wd * t).cos() + sigma / wd * (wd * t).sin());
    let mut worst: f64 = 0.0;
    for _ in 0..(10.0 / h).round() as usize {
        msd.step(0.0).unwrap();
        worst = worst.max((msd.y() - exact(msd.time())).abs());
    }
    worst
}

#[test]
fn rk4_is_fourth_order_on_the_free_response() {
    let (e1, e2) = (free_response_error(1e-2), free_response_error(5e-3));
    eprintln!("max |y − exact| over 10 s: h = 1e-2: {e1:e}, h = 5e-3: {e2:e}, ratio {}", e1 / e2);
    // Global error C·(ω h)⁴ with ω = 2: ≈ 1e-8 at h = 1e-2; halving h divides it by 2⁴ = 16
    // (±15 % for higher-order terms).
    assert!(e1 < 1e-7, "{e1}");
    assert!((13.6..18.4).contains(&(e1 / e2)), "{}", e1 / e2);
}

#[test]
fn acceleration_matches_equation_of_motion() {
    let p = MsdParams::default();
    let mut msd = Msd::new(p, 1e-3).unwrap();
    msd.set_state(0.3, -0.2).unwrap();
    msd.step(5.0).unwrap();
    // ÿ = (u − d ẏ − k y)/m with the held u, evaluated at the new state.
    let expected = (5.0 - 2.0 * msd.dy() - msd.y()) / 1.0;
    assert_eq!(msd.acceleration(), expected);
    assert_eq!(msd.input(), 5.0);
    assert!((msd.time() - 1e-3).abs() < 1e-18);
}
