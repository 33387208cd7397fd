//! α → 1: the half-car with fractional tyre damping c·D^α approaches the viscous model c·ẇ.

use fracsim_dynamics::analysis::frequency_response::half_car_response_with_order;
use fracsim_dynamics::analysis::steady_state_amplitude;
use fracsim_dynamics::fractional::{Definition, FractionalOperator, Sample};
use fracsim_dynamics::models::{HalfCar, HalfCarParams, HarmonicRoad};

const STEP_S: f64 = 1e-3;
/// Bounce decays at ≈ 1 1/s: e^(−9) ≈ 1e-4 of the start-up motion when the window opens.
const DURATION_S: f64 = 12.0;

/// The order-1 "operator": D¹f = ḟ, read from the sample's rate — the viscous reference.
#[derive(Debug)]
struct FirstDerivative {
    h: f64,
    len: usize,
}

impl FractionalOperator for FirstDerivative {
    fn order(&self) -> f64 {
        1.0
    }
    fn step_size(&self) -> f64 {
        self.h
    }
    fn definition(&self) -> Definition {
        Definition::Caputo
    }
    fn len(&self) -> usize {
        self.len
    }
    fn evaluate(&self, _theta: f64, at: Sample) -> f64 {
        at.rate
    }
    fn push(&mut self, _sample: Sample) {
        self.len += 1;
    }
    fn reset(&mut self) {
        self.len = 0;
    }
    fn memory_bytes(&self) -> usize {
        core::mem::size_of::<Self>()
    }
}

/// (y_C, y₁) amplitudes of a run on `road` with the given tyre operators.
fn run(car: &mut HalfCar, road: &HarmonicRoad) -> (f64, f64) {
    let n = (DURATION_S / STEP_S).round() as usize;
    let (mut y_c, mut y1) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for i in 0..n {
        let t = i as f64 * STEP_S;
        car.step(road.sample(t), road.sample(t + STEP_S), [0.0; 2]);
        y_c.push(car.state()[0]);
        y1.push(car.state()[2]);
    }
    let window = (3.0 / road.period_s()).floor() * road.period_s();
    (
        steady_state_amplitude(&y_c, STEP_S, window).unwrap(),
        steady_state_amplitude(&y1, STEP_S, window).unwrap(),
    )
}

#[test]
fn alpha_near_one_approaches_the_viscous_tyre() {
    // Tyre damping raised to 3000 N·s^α/m so that it matters: at 60 km/h (ω ≈ 7 rad/s)
    // c·ω ≈ 2.1e4 N/m against k₂ = 2.84e5 N/m.
    let params = HalfCarParams { c2: 3000.0, c4: 3000.0, alpha: 0.999, ..HalfCarParams::default() };
    let road = HarmonicRoad::new(60.0, params.wheelbase_m()).unwrap();
    let (w, amp, tau) = (road.omega_rad_s(), road.amplitude_m, road.rear_delay_s());
    let fr_frac = half_car_response_with_order(&params, 0.999, w, amp, tau).unwrap();
    let fr_visc = half_car_response_with_order(&params, 1.0, w, amp, tau).unwrap();
    let fr_half = half_car_response_with_order(&params, 0.5, w, amp, tau).unwrap();

    let (sims_frac, sims_visc) = std::thread::scope(|s| {
        let frac = s.spawn(|| run(&mut HalfCar::with_l1(params, STEP_S).unwrap(), &road));
        let visc = s.spawn(|| {
            let mut car = HalfCar::new(params, STEP_S, |p| {
                Ok(Box::new(FirstDerivative { h: p.h, len: 0 }) as Box<dyn FractionalOperator>)
            })
            .unwrap();
            run(&mut car, &road)
        });
        (frac.join().unwrap(), visc.join().unwrap())
    });
    let expected_y1 = fr_frac.y1 / fr_visc.y1 - 1.0;
    let measured_y1 = sims_frac.1 / sims_visc.1 - 1.0;
    println!(
        "y_C: sim α=0.999 {:.6}, sim viscous {:.6}, FR α=0.999 {:.6}, FR α=1 {:.6}, FR α=0.5 {:.6}",
        sims_frac.0, sims_visc.0, fr_frac.y_c, fr_visc.y_c, fr_half.y_c
    );
    println!(
        "y1: sim α=0.999 {:.6}, sim viscous {:.6}, FR α=0.999 {:.6}, FR α=1 {:.6}, FR α=0.5 {:.6}",
        sims_frac.1, sims_visc.1, fr_frac.y1, fr_visc.y1, fr_half.y1
    );
    println!("y1 relative difference α=0.999 vs viscous: expected (FR) {expected_y1:+.2e}, measured {measured_y1:+.2e}");

    // The viscous run is exact RK4 of a linear ODE: it matches its FR to the ~1e-5 of the
    // default-parameter test (transient e^(−9) ≈ 1e-4 of the start-up motion).
    for (sim, fr) in [(sims_visc.0, fr_visc.y_c), (sims_visc.1, fr_visc.y1)] {
        assert!((sim / fr - 1.0).abs() < 1e-3, "viscous sim {sim} vs FR {fr}");
    }
    // Expected difference α = 0.999 vs 1: the tyre term changes by (iω)^(−0.001) − 1, about
    // 0.001·|ln ω + iπ/2| ≈ 2.6e-3 of c·ω, itself 7 % of k₂ — a few 1e-4 in amplitude (the FR
    // value printed). L1 at α → 1 is a backward difference, a phase lag ωh/2 ≈ 3.5e-3 rad on c·ω:
    // another ~2e-4. So the two runs must agree to 1e-3, and to the FR-predicted gap within 5e-4.
    assert!(expected_y1.abs() < 1e-3, "FR gap {expected_y1}");
    assert!((sims_frac.1 / sims_visc.1 - 1.0).abs() < 1e-3);
    assert!((sims_frac.0 / sims_visc.0 - 1.0).abs() < 1e-3);
    assert!((measured_y1 - expected_y1).abs() < 5e-4, "measured {measured_y1} vs expected {expected_y1}");
    // And the check can fail: α = 0.5 moves the wheel amplitude by far more than that.
    assert!((fr_half.y1 / fr_visc.y1 - 1.0).abs() > 1e-2, "α = 0.5 {} vs α = 1 {}", fr_half.y1, fr_visc.y1);
}
