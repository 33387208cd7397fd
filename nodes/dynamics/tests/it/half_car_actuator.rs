//! Half-car active-suspension forces: a constant actuator force pair settles to the static
//! equilibrium of the viscous state space, with the documented sign convention, and the
//! full-memory operators' memory grows with the run.

use fracsim_dynamics::models::{HalfCar, HalfCarParams, RoadPoint};
use nalgebra::{SMatrix, Vector2};

const STEP_S: f64 = 1e-3;
/// The slowest mode (bounce) decays at ≈ 1 1/s: e^(−14) after 14 s.
const DURATION_S: f64 = 14.0;

#[test]
fn constant_forces_reach_the_static_equilibrium() {
    let params = HalfCarParams::default();
    let forces = [800.0, -300.0];
    let mut car = HalfCar::with_l1(params, STEP_S).unwrap();
    let flat = [RoadPoint::default(); 2];
    let n = (DURATION_S / STEP_S).round() as usize;
    for _ in 0..n {
        car.step(flat, flat, forces);
    }
    // Static equilibrium: 0 = A q + B_f f  →  q = −A⁻¹ B_f f (A is invertible: K is).
    let ss = params.viscous_state_space();
    let rhs: SMatrix<f64, 8, 1> = -(ss.b_force * Vector2::new(forces[0], forces[1]));
    let q_static = ss.a.lu().solve(&rhs).unwrap();
    let q = car.state();
    println!("static y_C {:.6e} phi {:.6e}; simulated {:.6e} {:.6e}", q_static[0], q_static[1], q[0], q[1]);
    // f₁ > 0 lifts the front of the body (y_C + a₁φ > 0); internal forces do not load the
    // tyres, so the wheels end where they started (y₁ = y₂ = 0).
    assert!(q_static[0] + params.a1 * q_static[1] > 0.0);
    assert!(q_static[2].abs() < 1e-15 && q_static[3].abs() < 1e-15);
    // The fractional tyre force of a settled deflection w decays like c₂·w·t^(−α)/Γ(1−α):
    // 10·0.18·w/s^½ against k₂·w = 2.8e5·w, i.e. ~6e-6 relative; transients e^(−14): 1e-4
    // of the body displacement (the wheels' static value is 0, so they use the body's scale).
    for i in 0..4 {
        let scale = q_static[i].abs().max(q_static[0].abs());
        assert!((q[i] - q_static[i]).abs() < 1e-4 * scale, "q[{i}] = {} vs static {}", q[i], q_static[i]);
    }
    // ÿ_C is reported at the committed point and is ~0 at rest.
    assert!(car.body_accel().abs() < 1e-4);
    assert_eq!(car.forces(), forces);
    assert!((car.time_s() - DURATION_S).abs() < 1e-9);
    // L1 keeps 3 vectors of n f64 per tyre.
    assert!(car.memory_bytes() >= 2 * 3 * 8 * n, "{} bytes", car.memory_bytes());
}
