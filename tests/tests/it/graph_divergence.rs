//! The divergence guard through the real graph: a state beyond `sim.state_bound` stops the run
//! with a clear error, a final DIVERGED status, a finalised recording that holds every state up
//! to the offending one, a non-zero exit code, and nothing left running.

use fracsim_msgs::{Message, SimStatus, VdpState, STATUS_FLAGS_FINAL, STATUS_FLAG_DIVERGED};
use fracsim_plot::recording::Recording;
use fracsim_plot::series::by_tick;
use fracsim_tests::graph::GraphRun;

/// Below the μ = 1 limit cycle (amplitude ≈ 2) and far above the start (0.1, 0.1): the growing
/// oscillation must cross it within the 60 s run.
const BOUND: f64 = 1.0;

#[test]
fn divergence_stops_the_graph_with_a_final_status_and_a_finalised_recording() {
    let run = GraphRun::new("div", "vdp").unwrap().set(&format!("sim.state_bound={BOUND}")).duration(60.0);
    let out = run.command().output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    // 1: a node failed (not 2, which is a rejected scenario).
    assert_eq!(out.status.code(), Some(1), "run.sh: {stderr}");
    assert!(stderr.contains("diverged") && stderr.contains("bound"), "{stderr}");
    assert!(run.processes_left().is_empty(), "left running: {:?}", run.processes_left());

    let rec = Recording::open(&run.recording).unwrap();
    assert!(rec.finalised, "no footer/summary");
    let states = by_tick::<VdpState>(&rec).unwrap();
    let last = *states.last().unwrap();
    // Every tick up to the divergence, none after it; the last state is the one out of bounds
    // and the one before it was still inside.
    assert_eq!(states.len() as u64, last.seq + 1, "states 0..={} without gaps", last.seq);
    assert!(last.x.abs() > BOUND || last.y.abs() > BOUND, "{last:?}");
    let before = states[states.len() - 2];
    assert!(before.x.abs() <= BOUND && before.y.abs() <= BOUND, "{before:?}");
    // 60 s at 200 Hz would be 12 000 ticks: the run stopped well before its end.
    assert!(last.seq < 12_000, "tick {}", last.seq);
    let statuses = by_tick::<SimStatus>(&rec).unwrap();
    let final_status = statuses.last().unwrap();
    assert_eq!(final_status.seq, last.seq);
    assert_eq!(final_status.flags & STATUS_FLAGS_FINAL, STATUS_FLAG_DIVERGED, "{final_status:?}");
    assert_eq!(rec.topics[VdpState::TOPIC].messages.len(), states.len());
}
