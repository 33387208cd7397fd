//! Lockstep MSD (seed 001) with the controller played by the test: rise time from the published
//! states against the closed form, the lockstep timeout, and determinism.

use std::thread::JoinHandle;

use crate::common::{assert_finished, drain_status, next, scenario, start_sim, BUS_CAPACITY};
use fracsim_dynamics::analysis::step_metrics::step_metrics;
use fracsim_dynamics::control::{ackermann, reference_scaling};
use fracsim_dynamics::models::MsdParams;
use fracsim_msgs::{
    Command, Message, MsdState, Reference, SimStatus, Time, STATUS_FLAGS_FINAL, STATUS_FLAG_FAILED,
};
use fracsim_sim::NodeError;
use fracsim_transport::local::LocalBus;
use fracsim_transport::{Publisher, TransportError};
use nalgebra::Complex;

const MSD_FEEDBACK: &str = "[sim]\nmodel = \"msd\"\nmode = \"lockstep\"\npace = \"max\"\n\
                            [controller]\nmode = \"state_feedback\"\npoles = [-10.0, -10.0]\n";

/// (K, N̄) for poles −10, −10 on seed 001's plant, designed with the library the controller
/// node uses.
fn gains() -> ([f64; 2], f64) {
    let ss = MsdParams::default().state_space().unwrap();
    let k = ackermann(&ss.a, &ss.b, &[Complex::new(-10.0, 0.0); 2]).unwrap();
    let n_bar = reference_scaling(&ss, &k).unwrap().n_bar[(0, 0)];
    ([k[(0, 0)], k[(0, 1)]], n_bar)
}

/// Plays the controller: for each state k (up to `answer_until`) publishes Reference k = 1 and
/// Command k = −K x + N̄ r; returns the states it saw (through state `last`) and the forces sent.
fn controller(bus: &LocalBus, last: u64, answer_until: u64) -> JoinHandle<(Vec<MsdState>, Vec<f64>)> {
    let mut states = bus.subscriber::<MsdState>(MsdState::TOPIC).unwrap();
    let mut commands = bus.publisher::<Command>(Command::TOPIC).unwrap();
    let mut references = bus.publisher::<Reference>(Reference::TOPIC).unwrap();
    let ([k1, k2], n_bar) = gains();
    std::thread::spawn(move || {
        let (mut seen, mut sent) = (Vec::new(), Vec::new());
        loop {
            let s = next(&mut states);
            seen.push(s);
            if s.seq <= answer_until && s.seq < last {
                let r = 1.0;
                let u = -k1 * s.y - k2 * s.dy + n_bar * r;
                references.publish(&Reference { stamp: s.stamp, seq: s.seq, r }).unwrap();
                commands.publish(&Command { stamp: s.stamp, seq: s.seq, u1: u, u2: 0.0 }).unwrap();
                sent.push(u);
            }
            if s.seq >= last.min(answer_until) {
                return (seen, sent);
            }
        }
    })
}

/// Closed loop with a double pole at −a: y(t) = 1 − (1 + a t) e^(−a t); the time it reaches
/// `level`, by bisection (y is increasing).
fn closed_form_crossing(a: f64, level: f64) -> f64 {
    let y = |t: f64| 1.0 - (1.0 + a * t) * (-a * t).exp();
    let (mut lo, mut hi) = (0.0, 10.0 / a);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if y(mid) < level {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[test]
fn state_feedback_rise_time_matches_the_closed_form() {
    let ([k1, k2], n_bar) = gains();
    assert!((k1 - 99.0).abs() < 1e-9 && (k2 - 18.0).abs() < 1e-9 && (n_bar - 100.0).abs() < 1e-9);
    let sc = scenario(MSD_FEEDBACK);
    let n = sc.ticks();
    let bus = LocalBus::new(BUS_CAPACITY);
    let mut status = bus.subscriber::<SimStatus>(SimStatus::TOPIC).unwrap();
    let ctrl = controller(&bus, n, u64::MAX);
    let sim = start_sim(&sc, &bus);
    let (states, sent) = ctrl.join().unwrap();
    let summary = sim.join().unwrap();
    assert!(summary.finished && summary.ticks == n, "{summary:?}");
    assert_eq!(states.len() as u64, n + 1);
    for (k, s) in states.iter().enumerate() {
        assert_eq!((s.seq, s.stamp), (k as u64, Time::from_tick(k as u64, sc.step_ns())));
    }
    // State k shows the force held over tick k−1 → k (Command k−1) and the reference of it.
    for k in 1..states.len() {
        assert_eq!(states[k].u, sent[k - 1], "u of state {k}");
        assert_eq!(states[k].r, 1.0);
    }
    let t: Vec<f64> = states.iter().map(|s| s.stamp.as_secs_f64()).collect();
    let y: Vec<f64> = states.iter().map(|s| s.y).collect();
    let m = step_metrics(&t, &y, 1.0).unwrap();
    let rise = m.rise_time_s.unwrap();
    let expected = closed_form_crossing(10.0, 0.9) - closed_form_crossing(10.0, 0.1);
    println!("rise {rise:.6} s, closed form {expected:.6} s, overshoot {:.4} %", m.overshoot_pct);
    assert!((expected - 0.3358).abs() < 1e-3, "{expected}");
    // The plant sees u held over each 1 ms tick (sampled-data loop): that delays the response
    // by ≈ h/2 at both crossings alike, so the rise time moves by O(h·(ah)) ≪ h; crossings are
    // interpolated (error O(h²)). 1 ms = h bounds all of it.
    assert!((rise - expected).abs() < 1e-3, "rise {rise} vs {expected}");
    assert!(m.overshoot_pct < 0.5, "{}", m.overshoot_pct);
    assert_finished(&drain_status(&mut status), n);
}

#[test]
fn lockstep_timeout_names_topic_and_tick() {
    let sc = scenario(&MSD_FEEDBACK.replace("[controller]", "input_timeout_ms = 200\n[controller]"));
    let bus = LocalBus::new(BUS_CAPACITY);
    let mut status = bus.subscriber::<SimStatus>(SimStatus::TOPIC).unwrap();
    // The controller answers states 0..=9 and then goes silent.
    let ctrl = controller(&bus, sc.ticks(), 9);
    let sim = start_sim(&sc, &bus);
    let err = sim.join().unwrap_err();
    ctrl.join().unwrap();
    // The run still ends with a final status, flagged FAILED at the tick reached, so the other
    // nodes and the recorder stop with it.
    let last = *drain_status(&mut status).last().expect("a final status");
    assert_eq!((last.seq, last.flags & STATUS_FLAGS_FINAL), (10, STATUS_FLAG_FAILED), "{last:?}");
    assert!(
        matches!(&err, NodeError::Transport(TransportError::Timeout { tick: 10, timeout_ms: 200, topic }) if topic == Command::TOPIC),
        "{err:?}"
    );
    let text = err.to_string();
    assert!(text.contains("/fracsim/command") && text.contains("tick 10"), "{text}");
    assert_eq!(err.exit_code(), 1);
}

#[test]
fn two_lockstep_runs_publish_identical_states() {
    let runs: Vec<Vec<MsdState>> = (0..2)
        .map(|_| {
            let sc = scenario(MSD_FEEDBACK);
            let bus = LocalBus::new(BUS_CAPACITY);
            let ctrl = controller(&bus, sc.ticks(), u64::MAX);
            let sim = start_sim(&sc, &bus);
            let (states, _) = ctrl.join().unwrap();
            sim.join().unwrap();
            states
        })
        .collect();
    assert_eq!(runs[0].len(), runs[1].len());
    for (a, b) in runs[0].iter().zip(&runs[1]) {
        let bits = |s: &MsdState| [s.y.to_bits(), s.dy.to_bits(), s.u.to_bits(), s.r.to_bits()];
        assert_eq!((a.seq, a.stamp, bits(a)), (b.seq, b.stamp, bits(b)));
    }
}
