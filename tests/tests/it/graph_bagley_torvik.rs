//! The sixth model, added through the model list: the Bagley–Torvik oscillator through sim +
//! recorder processes, its recorded steady state against the frequency response
//! H(iω) = 1/(k − mω² + c(iω)^{3/2}).

use std::f64::consts::PI;

use fracsim_dynamics::models::BagleyTorvikParams;
use fracsim_msgs::BagleyTorvikState;
use fracsim_plot::recording::Recording;
use fracsim_plot::series::by_tick;
use fracsim_scenario::Scenario;
use fracsim_tests::graph::{repo_root, GraphRun};

/// Periods fitted at the end of the run.
const FIT_PERIODS: f64 = 5.0;
/// Amplitude (relative) and phase (rad) tolerance: the model alone is within 1.2e-6 and
/// 4.5e-6 of H(iω) at 1 kHz over 200 s (nodes/dynamics bagley_torvik_response); the graph must
/// record exactly what it steps. β = 1.4 or 1.6 moves them by ≥ 2.9e-2.
const TOLERANCE: f64 = 2e-5;

/// (amplitude, phase) of y ≈ a sin ωt + b cos ωt over the last periods of the recorded states.
fn fitted(states: &[BagleyTorvikState], omega: f64) -> (f64, f64) {
    let end_s = states.last().unwrap().stamp.as_secs_f64();
    let from_s = end_s - FIT_PERIODS * 2.0 * PI / omega;
    let (mut ss, mut sc, mut cc, mut ys, mut yc) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for m in states.iter().filter(|m| m.stamp.as_secs_f64() > from_s) {
        let t = m.stamp.as_secs_f64();
        let (s, c) = ((omega * t).sin(), (omega * t).cos());
        (ss, sc, cc, ys, yc) = (ss + s * s, sc + s * c, cc + c * c, ys + m.y * s, yc + m.y * c);
    }
    let det = ss * cc - sc * sc;
    let (a, b) = ((ys * cc - yc * sc) / det, (yc * ss - ys * sc) / det);
    (a.hypot(b), b.atan2(a))
}

#[test]
fn the_recorded_steady_state_is_the_frequency_response() {
    let sc = Scenario::load(&repo_root().join("launch-scripts/scenarios/bagley-torvik.toml"), &[]).unwrap();
    let params: BagleyTorvikParams = sc.sim.bagley_torvik;
    let omega = params.omega_rad_s;
    let run = GraphRun::new("bt", "bagley-torvik").unwrap();
    run.run().unwrap();
    let states = by_tick::<BagleyTorvikState>(&Recording::open(&run.recording).unwrap()).unwrap();
    assert_eq!(states.len() as u64, sc.ticks() + 1, "one state per tick");
    // The forcing recorded is F₀ sin ωt at the state's own time.
    let worst_force = states
        .iter()
        .map(|m| (m.f - params.force_n * (omega * m.stamp.as_secs_f64()).sin()).abs())
        .fold(0.0, f64::max);
    assert!(worst_force < 1e-9, "forcing off by {worst_force}");

    let (amplitude, phase) = fitted(&states, omega);
    let exact = params.response(omega) * params.force_n;
    let (amp_err, phase_err) = ((amplitude - exact.norm()) / exact.norm(), phase - exact.arg());
    eprintln!(
        "Bagley–Torvik through the graph: amplitude {amplitude:.6} (exact {:.6}, {amp_err:+.2e}), \
         phase {phase:.6} rad (exact {:.6}, {phase_err:+.2e})",
        exact.norm(),
        exact.arg()
    );
    assert!(amp_err.abs() < TOLERANCE && phase_err.abs() < TOLERANCE, "{amp_err:e}, {phase_err:e}");
    for order in [1.4, 1.6] {
        let wrong = BagleyTorvikParams { order, ..params }.response(omega);
        let miss = ((amplitude - wrong.norm()) / wrong.norm()).abs().max((phase - wrong.arg()).abs());
        assert!(miss > 100.0 * TOLERANCE, "β = {order} would pass: {miss:e}");
    }
}
