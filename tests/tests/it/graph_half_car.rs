//! Seed 000's half-car at 60 km/h through road + sim + recorder processes (lockstep, pace max):
//! the steady-state amplitude of y_C in the recording against the frequency response.

use fracsim_dynamics::analysis::frequency_response::{half_car_response_with_order, HalfCarAmplitudes};
use fracsim_dynamics::models::HalfCarParams;
use fracsim_plot::metrics::{half_car_steady_state, tail_amplitude, whole_periods_window, RoadExcitation};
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
    // transient is ~1e-3. This checks the graph carries the paper's case; at the paper's
    // c2 = 10 N·s^α/m the tyre's D^α changes the amplitudes by ~2e-5, so it cannot see α: the
    // test below raises c2 until it can.
    assert!((ss.y_c - ss.fr_y_c).abs() / ss.fr_y_c < 0.02, "y_C {} vs {}", ss.y_c, ss.fr_y_c);
    assert!((ss.phi - ss.fr_phi).abs() / ss.fr_phi < 0.02, "φ {} vs {}", ss.phi, ss.fr_phi);
}

/// Tyre damping c2 = c4 (N·s^α/m) where D^α matters: at 60 km/h it lowers y_C by 5.3 % and y₁ by
/// 6.8 % against c2 = 0 (the frequency response), and α ± 0.1 moves them by 0.4–1.5 %.
const STRONG_TYRE_DAMPING: f64 = 3.0e4;
/// Agreement with the exact frequency response: L1's O(h^{2−α}) error on the damping force
/// (≈ 3e-5 of it) enters the amplitudes scaled by their 5–7 % sensitivity to that force; the
/// sampled peak misses the true one by (πh/T)²/2 ≈ 6e-6; over the second half of 30 s the
/// exponential transients are below e^{−1.2·15} ≈ 2e-8, and the slow Mittag-Leffler tail of
/// D^α leaves what is measured: 6.4e-6 in all, on y₂.
const FRACTIONAL_FR_TOLERANCE: f64 = 1e-4;

/// The four amplitudes of a half-car recording over whole road periods in its second half.
fn recorded_amplitudes(run: &GraphRun, road: &RoadExcitation) -> HalfCarAmplitudes {
    let rec = Recording::open(&run.recording).unwrap();
    assert!(rec.finalised);
    let s = by_tick::<fracsim_msgs::HalfCarState>(&rec).unwrap();
    let t: Vec<f64> = s.iter().map(|m| m.stamp.as_secs_f64()).collect();
    let (_, window) = whole_periods_window(t[t.len() - 1] - t[0], road.period_s()).unwrap();
    let amp = |name: &str, f: fn(&fracsim_msgs::HalfCarState) -> f64| {
        let signal = Signal { name: name.into(), t_s: t.clone(), values: s.iter().map(f).collect() };
        tail_amplitude(&signal, window).unwrap()
    };
    HalfCarAmplitudes {
        y_c: amp("y_C", |m| m.y_c),
        phi: amp("φ", |m| m.phi),
        y1: amp("y1", |m| m.y1),
        y2: amp("y2", |m| m.y2),
    }
}

/// The largest relative difference of the four amplitudes.
fn worst_relative(a: &HalfCarAmplitudes, b: &HalfCarAmplitudes) -> f64 {
    [a.y_c / b.y_c, a.phi / b.phi, a.y1 / b.y1, a.y2 / b.y2]
        .into_iter()
        .fold(0.0, |w, r| w.max((r - 1.0).abs()))
}

/// Seed 000's half-car with strong fractional tyre damping through road + sim + recorder: y_C,
/// φ, y₁, y₂ equal the exact frequency response with |k − mω² + c(iω)^α| to 1e-4, where D^α
/// moves them by ≥ 5 %. The same graph run with α = 0.6 fails that check against α = 0.5, and
/// the recording at α = 0.5 fails it against α = 0.4 and 0.6: the tolerance sees a wrong order.
#[test]
fn strong_fractional_tyre_damping_matches_the_exact_response() {
    let sc = Scenario::load(&repo_root().join("launch-scripts/scenarios/half-car.toml"), &[]).unwrap();
    let road = RoadExcitation {
        speed_kmh: sc.road.speed_kmh,
        amplitude_m: sc.road.harmonic.amplitude_m,
        wavelength_m: sc.road.harmonic.wavelength_m,
    };
    let params = HalfCarParams { c2: STRONG_TYRE_DAMPING, c4: STRONG_TYRE_DAMPING, ..sc.sim.half_car };
    let delay = params.wheelbase_m() / (road.speed_kmh / 3.6);
    let response = |order: f64| {
        half_car_response_with_order(&params, order, road.omega_rad_s(), road.amplitude_m, delay).unwrap()
    };
    let no_tyre_damping = half_car_response_with_order(
        &HalfCarParams { c2: 0.0, c4: 0.0, ..params },
        0.5,
        road.omega_rad_s(),
        road.amplitude_m,
        delay,
    )
    .unwrap();
    let exact = response(0.5);
    let effect = worst_relative(&exact, &no_tyre_damping);
    assert!(
        exact.y_c < 0.95 * no_tyre_damping.y_c && exact.y1 < 0.95 * no_tyre_damping.y1,
        "{exact:?} vs {no_tyre_damping:?}"
    );

    let graph = |tag: &str, alpha: f64| {
        let run = GraphRun::new(tag, "half-car")
            .unwrap()
            .duration(30.0)
            .set(&format!("sim.half_car.c2={STRONG_TYRE_DAMPING}"))
            .set(&format!("sim.half_car.c4={STRONG_TYRE_DAMPING}"))
            .set(&format!("sim.half_car.alpha={alpha}"));
        run.run().unwrap();
        recorded_amplitudes(&run, &road)
    };
    let measured = graph("hcfrac", 0.5);
    let wrong_order = graph("hcfrac6", 0.6);
    let error = worst_relative(&measured, &exact);
    let (vs_low, vs_high) =
        (worst_relative(&measured, &response(0.4)), worst_relative(&measured, &response(0.6)));
    let wrong_error = worst_relative(&wrong_order, &exact);
    eprintln!(
        "c2 = c4 = {STRONG_TYRE_DAMPING}: recorded {measured:?}; exact {exact:?}; worst error {error:.2e} \
         (D^α moves the response by {effect:.3}); against α 0.4 {vs_low:.2e}, α 0.6 {vs_high:.2e}; \
         the α = 0.6 run against α = 0.5 {wrong_error:.2e}"
    );
    assert!(error < FRACTIONAL_FR_TOLERANCE, "recorded {measured:?} vs exact {exact:?}: {error:e}");
    for (what, e) in [("α 0.4", vs_low), ("α 0.6", vs_high), ("the α = 0.6 run", wrong_error)] {
        assert!(e > 10.0 * FRACTIONAL_FR_TOLERANCE, "{what} passes: {e:e}");
    }
}
