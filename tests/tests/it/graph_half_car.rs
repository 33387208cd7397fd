//! Seed 000's half-car at 60 km/h through road + sim + recorder processes (lockstep, pace max):
//! the steady-state amplitude of y_C in the recording against the frequency response.

use fracsim_plot::metrics::half_car_steady_state;
use fracsim_plot::metrics::RoadExcitation;
use fracsim_plot::recording::Recording;
use fracsim_plot::series::{by_tick, Signal};
use fracsim_scenario::Scenario;
use fracsim_tests::graph::{repo_root, GraphRun};

#[test]
fn steady_state_amplitude_matches_the_frequency_response() {
    // 12 s: the slowest free mode (bounce, decay rate ≈ (c1+c3)/(2m) ≈ 1.2 /s) has decayed by
    // e^{−1.2·6} ≈ 1e-3 before the measuring window (the last 6 road periods, 5.4 s) starts.
    let run = GraphRun::new("hc", "half-car").unwrap().duration(12.0);
    run.run().unwrap();
    let rec = Recording::open(&run.recording).unwrap();
    assert!(rec.finalised);
    let sc = Scenario::load(&repo_root().join("launch-scripts/scenarios/half-car.toml"), &[]).unwrap();
    let s = by_tick::<fracsim_msgs::HalfCarState>(&rec).unwrap();
    assert_eq!(s.len(), 12_001, "one state per tick 0..=N");
    let t: Vec<f64> = s.iter().map(|m| m.stamp.as_secs_f64()).collect();
    let y = Signal { name: "y_C".into(), t_s: t.clone(), values: s.iter().map(|m| m.y_c).collect() };
    let phi = Signal { name: "φ".into(), t_s: t, values: s.iter().map(|m| m.phi).collect() };
    let road = RoadExcitation {
        speed_kmh: sc.road.speed_kmh,
        amplitude_m: sc.road.harmonic.amplitude_m,
        wavelength_m: sc.road.harmonic.wavelength_m,
    };
    let ss = half_car_steady_state(&y, &phi, &road, &sc.sim.half_car).unwrap().unwrap();
    eprintln!(
        "half-car 60 km/h over {} periods: y_C {:.5} m (FR {:.5}), φ {:.5} rad (FR {:.5}); paper {:?}",
        ss.periods, ss.y_c, ss.fr_y_c, ss.phi, ss.fr_phi, ss.paper
    );
    // 2 %: the fast kernel is within 1e-6 of L1, whose error at h = 1 ms is O(h^{2−α}) ≈ 3e-5
    // relative; the sampled peak misses the true one by (πh/T)²/2 ≈ 6e-6; what is left of the
    // transient is ~1e-3. 2 % is what the issue asks and still catches a wrong α or c2.
    assert!((ss.y_c - ss.fr_y_c).abs() / ss.fr_y_c < 0.02, "y_C {} vs {}", ss.y_c, ss.fr_y_c);
    assert!((ss.phi - ss.fr_phi).abs() / ss.fr_phi < 0.02, "φ {} vs {}", ss.phi, ss.fr_phi);
}
