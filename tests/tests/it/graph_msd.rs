//! Seed 001's mass–spring–damper through the whole graph (controller + sim + recorder processes
//! over iceoryx2, lockstep at pace max): the step metrics measured from the MCAP recording.
//!
//! References are closed forms: with poles at −10, −10 and N̄ scaling the loop is 100/(s+10)²,
//! y = 1 − (1 + 10t)e^{−10t}; open loop the plant is 1/(s+1)², y = 1 − (1 + t)e^{−t}.
//! Sampled at h = 1 ms with the command held over each tick (one-tick computational delay at
//! most), timing errors are O(h) = 1 ms on 0.34 s (0.3 %), so 2 % is a generous bound that
//! still catches a wrong gain (K off by 10 % moves the rise time by ~5 %).

use fracsim_msgs::MsdState;
use fracsim_plot::metrics::first_step_response;
use fracsim_plot::recording::Recording;
use fracsim_plot::series::{by_tick, msd_reference};
use fracsim_tests::graph::{bisect, GraphRun};

fn step_response(tag: &str, scenario: &str, duration_s: f64) -> fracsim_plot::metrics::StepResponse {
    let run = GraphRun::new(tag, scenario).unwrap().duration(duration_s);
    run.run().unwrap();
    let rec = Recording::open(&run.recording).unwrap();
    assert!(rec.finalised, "recording not finalised");
    let states = by_tick::<MsdState>(&rec).unwrap();
    // One state per tick 0..=N.
    let ticks = (duration_s * 1000.0).round() as u64;
    assert_eq!(states.len() as u64, ticks + 1, "state messages");
    assert_eq!(states.last().unwrap().seq, ticks);
    // y and r as the summary reads them, streamed.
    let (_, scan) = fracsim_plot::scan::scan(&rec.path, true).unwrap();
    assert!(scan.states.seqs().eq(states.iter().map(|m| m.seq)), "the scan's ticks");
    let y = scan.states.signal("y", 0);
    assert!(y.values.iter().eq(states.iter().map(|m| &m.y)));
    let r = msd_reference(&scan.references, &scan.states);
    first_step_response(&y, &r).expect("a step in the reference")
}

/// Rise (10→90 %) and 2 % settling time of 1 − (1 + t/τ)e^{−t/τ}, computed by bisection.
fn double_pole_reference(tau: f64) -> (f64, f64) {
    let y = |t: f64| 1.0 - (1.0 + t / tau) * (-t / tau).exp();
    let rise = bisect(y, 0.9, 0.0, 10.0 * tau) - bisect(y, 0.1, 0.0, 10.0 * tau);
    // Monotone approach: settling is where 1 − y falls to 0.02.
    let settle = bisect(|t| -(1.0 - y(t)), -0.02, 0.0, 20.0 * tau);
    (rise, settle)
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b
}

#[test]
fn state_feedback_meets_the_double_pole_closed_form() {
    let s = step_response("sf", "msd-state-feedback", 2.0);
    let (rise_ref, settle_ref) = double_pole_reference(0.1);
    let rise = s.metrics.rise_time_s.unwrap();
    let settle = s.metrics.settling_time_s.unwrap();
    eprintln!(
        "state feedback: rise {rise:.4} s (closed form {rise_ref:.4}), settling {settle:.4} s ({settle_ref:.4}), \
         overshoot {:.4} %, steady-state error {:.2e}",
        s.metrics.overshoot_pct, s.metrics.steady_state_error
    );
    assert!(rel(rise, rise_ref) < 0.02, "rise {rise} vs {rise_ref}");
    assert!(rel(settle, settle_ref) < 0.02, "settling {settle} vs {settle_ref}");
    // A critically damped loop does not overshoot; sampling can add at most O(h) ripple.
    assert!(s.metrics.overshoot_pct < 0.5, "overshoot {}", s.metrics.overshoot_pct);
    // After 2 s (20 time constants) the closed form is within 2e-7 of 1; N̄ = 100 makes the
    // static gain exactly 1, so what is left is the discretisation.
    assert!(s.metrics.steady_state_error.abs() < 1e-3, "sse {}", s.metrics.steady_state_error);
}

#[test]
fn pid_overshoots_like_the_paper() {
    let s = step_response("pid", "msd-pid", 6.0);
    eprintln!(
        "pid: rise {:?} s, settling {:?} s, overshoot {:.3} %, sse {:.2e}",
        s.metrics.rise_time_s,
        s.metrics.settling_time_s,
        s.metrics.overshoot_pct,
        s.metrics.steady_state_error
    );
    // Seed 001, Table 2: 13.5 %. The paper's Simulink PID (filter N = 100) at a variable step vs
    // our 1 kHz discrete PID: ±1 percentage point covers the derivative filter's discretisation.
    assert!((s.metrics.overshoot_pct - 13.5).abs() < 1.0, "overshoot {}", s.metrics.overshoot_pct);
}

#[test]
fn open_loop_rise_time_is_the_plants() {
    let s = step_response("ol", "msd-open-loop", 10.0);
    let (rise_ref, _) = double_pole_reference(1.0);
    let rise = s.metrics.rise_time_s.unwrap();
    eprintln!("open loop: rise {rise:.4} s (closed form {rise_ref:.4}, paper 3.36)");
    assert!(rel(rise, rise_ref) < 0.02, "rise {rise} vs {rise_ref}");
}
