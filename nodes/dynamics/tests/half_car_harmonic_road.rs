//! Half-car (seed 000) on the reconstructed harmonic road: simulated steady-state amplitudes of
//! bounce y_C and pitch φ against the frequency response and the paper's numbers.

use fracsim_dynamics::analysis::frequency_response::half_car_response;
use fracsim_dynamics::analysis::steady_state_amplitude;
use fracsim_dynamics::models::{HalfCar, HalfCarParams, HarmonicRoad};

/// 1 kHz, the sim node's default rate.
const STEP_S: f64 = 1e-3;
/// Run length: the slowest mode (bounce, decay rate ≈ 1 1/s, measured in half_car_actuator)
/// has decayed by e^(−10) ≈ 5e-5 when the measuring window opens at ≥ 10 s. (Full-memory L1
/// makes the cost grow as n².)
const DURATION_S: f64 = 16.0;
/// The window is the largest whole number of road periods within the last 6 s.
const WINDOW_MAX_S: f64 = 6.0;

/// Simulated (y_C, φ) amplitudes at `speed_km_h` (half peak-to-peak over whole road periods).
fn simulate(params: HalfCarParams, speed_km_h: f64) -> (f64, f64) {
    let road = HarmonicRoad::new(speed_km_h, params.wheelbase_m()).unwrap();
    let mut car = HalfCar::with_l1(params, STEP_S).unwrap();
    let n = (DURATION_S / STEP_S).round() as usize;
    let (mut y_c, mut phi) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for i in 0..n {
        let t = i as f64 * STEP_S;
        car.step(road.sample(t), road.sample(t + STEP_S), [0.0, 0.0]);
        let q = car.state();
        y_c.push(q[0]);
        phi.push(q[1]);
    }
    let window = (WINDOW_MAX_S / road.period_s()).floor() * road.period_s();
    (
        steady_state_amplitude(&y_c, STEP_S, window).unwrap(),
        steady_state_amplitude(&phi, STEP_S, window).unwrap(),
    )
}

#[test]
fn steady_state_amplitudes_match_frequency_response_and_paper() {
    let params = HalfCarParams::default();
    // (speed km/h, paper y_C m, paper φ rad) — seed 000, section 4.2.
    let cases = [(25.0, 0.052, 0.021), (35.0, 0.065, 0.022), (50.0, 0.091, 0.023), (60.0, 0.15, 0.024)];
    // The four speeds are independent: run them in parallel (full-memory L1 is O(n) per step).
    let measured: Vec<(f64, f64)> = std::thread::scope(|s| {
        let handles: Vec<_> = cases.iter().map(|&(v, _, _)| s.spawn(move || simulate(params, v))).collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for (&(v, paper_y, paper_phi), &(y_c, phi)) in cases.iter().zip(&measured) {
        let road = HarmonicRoad::new(v, params.wheelbase_m()).unwrap();
        let fr =
            half_car_response(&params, road.omega_rad_s(), road.amplitude_m, road.rear_delay_s()).unwrap();
        println!(
            "v = {v} km/h: y_C sim {y_c:.6} FR {:.6} (rel {:+.1e}) paper {paper_y} ({:+.1} %); \
             phi sim {phi:.6} FR {:.6} (rel {:+.1e}) paper {paper_phi} ({:+.1} %)",
            fr.y_c,
            y_c / fr.y_c - 1.0,
            100.0 * (y_c / paper_y - 1.0),
            fr.phi,
            phi / fr.phi - 1.0,
            100.0 * (phi / paper_phi - 1.0)
        );
        // Simulation vs FR: RK4 is O(h⁴), L1 O(h^1.5) on a tyre term c₂(iω)^α that is 1e-4 of
        // k₂, peak sampling costs (ωh)²/8 < 1e-5 and the transient is ≤ 5e-5, so the expected
        // gap is a few 1e-5 (measured ≤ 2e-5); 1e-3 (tighter than the 0.5 % asked) keeps margin.
        assert!((y_c / fr.y_c - 1.0).abs() < 1e-3, "y_C at {v} km/h: {y_c} vs FR {}", fr.y_c);
        assert!((phi / fr.phi - 1.0).abs() < 1e-3, "phi at {v} km/h: {phi} vs FR {}", fr.phi);
        // Paper: the road profile is reconstructed (the figure is missing) and the paper's
        // numbers have 2 digits. φ agrees within 7 %; y_C within 7 % except at 35 km/h, where
        // the linear model gives 0.0600 m against the paper's 0.065 m (−7.7 %), so y_C is held
        // to 8 %.
        assert!((y_c / paper_y - 1.0).abs() < 0.08, "y_C at {v} km/h: {y_c} vs paper {paper_y}");
        assert!((phi / paper_phi - 1.0).abs() < 0.07, "phi at {v} km/h: {phi} vs paper {paper_phi}");
    }
}
