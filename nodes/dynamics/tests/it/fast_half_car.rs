//! The half-car with the bounded-memory fast L1 tyres against the same model with full-memory
//! L1 tyres over 10⁵ steps (100 s at 1 kHz, 60 km/h harmonic road): the states agree to 1e-6
//! relative. The fast kernel's relative kernel error is ε = 1e-8 and the tyre damping term is
//! ~1e-4 of the tyre force, so the expected difference is far below the bound; 1e-6 is the
//! issue's requirement.

use fracsim_dynamics::fractional::soe::SoeConfig;
use fracsim_dynamics::fractional::{build_operator, OperatorKind};
use fracsim_dynamics::models::{HalfCar, HalfCarParams, HarmonicRoad};

const STEP_S: f64 = 1e-3;
const STEPS: usize = 100_000;

fn run(kind: OperatorKind) -> Vec<[f64; 8]> {
    let params = HalfCarParams::default();
    let road = HarmonicRoad::new(60.0, params.wheelbase_m()).unwrap();
    let soe = SoeConfig::default();
    let mut car = HalfCar::new(params, STEP_S, |p| build_operator(kind, p, &soe)).unwrap();
    let mut states = Vec::with_capacity(STEPS);
    for i in 0..STEPS {
        let t = i as f64 * STEP_S;
        car.step(road.sample(t), road.sample(t + STEP_S), [0.0, 0.0]);
        states.push(car.state());
    }
    states
}

#[test]
fn fast_kernel_matches_full_memory_over_1e5_steps() {
    // Full memory is O(n) per step (≈3·10¹⁰ multiply-adds over the run); run both in parallel.
    let (fast, full) = std::thread::scope(|s| {
        let fast = s.spawn(|| run(OperatorKind::Fast));
        let full = s.spawn(|| run(OperatorKind::L1));
        (fast.join().unwrap(), full.join().unwrap())
    });
    let mut worst = 0.0f64;
    for k in 0..8 {
        let scale = full.iter().map(|q| q[k].abs()).fold(0.0, f64::max);
        let diff = fast.iter().zip(&full).map(|(a, b)| (a[k] - b[k]).abs()).fold(0.0, f64::max);
        worst = worst.max(diff / scale);
    }
    println!("half-car, 1e5 steps: max relative state difference fast vs full L1 = {worst:.2e}");
    assert!(worst <= 1e-6, "fast vs full L1: {worst:e}");
}
