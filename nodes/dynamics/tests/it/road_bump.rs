//! Single (1 − cos) bump: peak, support, continuity of du, exactness of du, area, rear delay.

use std::f64::consts::PI;

use fracsim_dynamics::road::{BumpParams, BumpRoad, RoadProfile};

fn bump() -> (BumpParams, BumpRoad) {
    let p = BumpParams { height_m: 0.08, length_m: 0.6, start_m: 3.0, speed_m_s: 10.0, wheelbase_m: 2.35 };
    (p, BumpRoad::new(p).unwrap())
}

#[test]
fn peak_at_the_centre_and_zero_outside() {
    let (p, road) = bump();
    let (t0, d) = (road.front_start_s(), road.duration_s());
    assert!((t0 - 0.3).abs() < 1e-15 && (d - 0.06).abs() < 1e-15);
    // Centre: 1 − cos π = 2 → u = H exactly up to rounding of cos(π) and of t·v.
    let (u, du) = road.front(t0 + 0.5 * d);
    assert!((u - p.height_m).abs() < 1e-15, "peak {u}");
    assert!(du.abs() < 1e-12, "rate at the peak {du}");
    // Quarter points: u = H/2, |du| = πHv/L_b (the largest rate).
    let peak_rate = PI * p.height_m * p.speed_m_s / p.length_m;
    let (uq, duq) = road.front(t0 + 0.25 * d);
    assert!((uq - 0.5 * p.height_m).abs() < 1e-15 && (duq - peak_rate).abs() < 1e-12 * peak_rate);
    // Outside the support the road is exactly flat.
    for t in [-1.0, 0.0, 0.29, t0 - 1e-12, t0 + d + 1e-12, 0.5, 10.0] {
        assert_eq!(road.front(t), (0.0, 0.0), "t = {t}");
    }
    // Inside, 0 < u ≤ H.
    for k in 1..100 {
        let u = road.front(t0 + d * k as f64 / 100.0).0;
        assert!(u > 0.0 && u <= p.height_m, "{u}");
    }
}

#[test]
fn rate_is_continuous_and_exact() {
    let (p, road) = bump();
    let (t0, d) = (road.front_start_s(), road.duration_s());
    let omega = 2.0 * PI / d; // rad/s of the cosine in time
                              // Continuity at both ends: du → 0 from inside like (πH v/L_b)·ω ε.
    let eps = 1e-7;
    let slope_bound = PI * p.height_m / d * omega * eps * 1.000_001;
    for t_end in [t0, t0 + d] {
        let (left, right) = (road.front(t_end - eps).1, road.front(t_end + eps).1);
        assert!(left.abs() <= slope_bound && right.abs() <= slope_bound, "{left} {right}");
    }
    // du against the central difference inside the bump (at least h from its ends, where u‴
    // jumps): error ≤ h²/6·max|u‴| = h²/6·(H/2)ω³, plus rounding 2ε H/(2h).
    let h = 1e-5;
    let tol = h * h / 6.0 * 0.5 * p.height_m * omega.powi(3) + f64::EPSILON * p.height_m / h;
    for k in 1..200 {
        let t = t0 + h + (d - 2.0 * h) * k as f64 / 200.0;
        let fd = (road.front(t + h).0 - road.front(t - h).0) / (2.0 * h);
        assert!((fd - road.front(t).1).abs() <= tol, "t = {t}: {} > {tol}", (fd - road.front(t).1).abs());
    }
    // ∫ u dt over the bump = (H/2)·d (the cosine averages to 0) and ∫ du dt = 0, by composite
    // Simpson over one period of the cosine (exact for trigonometric polynomials of degree
    // < M, here degree 1 with M = 64 intervals: rounding only).
    let m = 64;
    let dt = d / m as f64;
    let simpson = |f: &dyn Fn(f64) -> f64| {
        (0..=m)
            .map(|i| {
                let w = if i == 0 || i == m {
                    1.0
                } else if i % 2 == 1 {
                    4.0
                } else {
                    2.0
                };
                w * f(t0 + i as f64 * dt)
            })
            .sum::<f64>()
            * dt
            / 3.0
    };
    let area = simpson(&|t| road.front(t).0);
    assert!((area - 0.5 * p.height_m * d).abs() < 1e-15, "area {area}");
    assert!(simpson(&|t| road.front(t).1).abs() < 1e-13);
}

#[test]
fn rear_wheel_meets_the_bump_wheelbase_over_v_later() {
    let (p, road) = bump();
    let tau = p.wheelbase_m / p.speed_m_s;
    assert_eq!(road.rear_delay_s(), tau);
    let centre = road.front_start_s() + 0.5 * road.duration_s();
    let s = road.sample(centre + tau);
    assert!((s.u2 - p.height_m).abs() < 1e-15 && s.u1 == 0.0, "{s:?}");
    assert_eq!(road.sample(centre).u2, 0.0);
    for k in 0..50 {
        let t = tau + 0.3 + 0.0013 * k as f64;
        let s = road.sample(t);
        assert_eq!((s.u2, s.du2), road.front(t - tau));
    }
    // Timing form: a 0.06 s crossing starting at 0.3 s at 10 m/s is the same bump.
    let timed = BumpParams::from_timing(p.height_m, 0.06, 0.3, p.speed_m_s, p.wheelbase_m).unwrap();
    assert!((timed.length_m - p.length_m).abs() < 1e-15 && (timed.start_m - p.start_m).abs() < 1e-15);
}
