//! Free-running models (no inputs): the VdP publishes its state and the DAC output of it; the
//! divergence guard stops a run with DIVERGED and an error.

use crate::common::{assert_finished, collect, drain_status, scenario, start_sim, BUS_CAPACITY};
use fracsim_msgs::{DacOutput, Message, SimStatus, ThirdOrderState, VdpState, STATUS_FLAG_DIVERGED};
use fracsim_sim::NodeError;
use fracsim_transport::local::LocalBus;

#[test]
fn vdp_publishes_state_and_dac_output() {
    let sc = scenario("[sim]\nmodel = \"vdp\"\n[sim.vdp]\nmu = 1.0\ngamma = 0.98\n");
    let n = sc.ticks();
    let bus = LocalBus::new(BUS_CAPACITY);
    let mut states = bus.subscriber::<VdpState>(VdpState::TOPIC).unwrap();
    let mut dac = bus.subscriber::<DacOutput>(DacOutput::TOPIC).unwrap();
    let mut status = bus.subscriber::<SimStatus>(SimStatus::TOPIC).unwrap();
    let summary = start_sim(&sc, &bus).join().unwrap();
    assert!(summary.finished && summary.ticks == n);
    let states = collect(&mut states, n);
    let dac = collect(&mut dac, n);
    assert_eq!((states[0].x, states[0].y), (0.1, 0.1), "initial state from [sim.vdp]");
    // It moves: x' ≈ y ≈ 0.1 at the start, so x gains ≈ 0.1 in the first second.
    let end = states[n as usize];
    assert!((end.x - 0.1).abs() > 0.05, "{end:?}");
    // Default DAC: x → (x + 2)/4 V, y → (y + 3)/6 V on 12 bits over 3.3 V; the code is the
    // nearest level, so the output is within half an LSB of the ideal voltage.
    let lsb = 3.3 / 4095.0;
    for (s, d) in states.iter().zip(&dac) {
        assert_eq!((d.seq, d.stamp), (s.seq, s.stamp));
        assert!(((s.x + 2.0) / 4.0 - d.volts_x).abs() <= 0.5 * lsb + 1e-12, "x at {}", s.seq);
        assert!(((s.y + 3.0) / 6.0 - d.volts_y).abs() <= 0.5 * lsb + 1e-12, "y at {}", s.seq);
        assert!((f64::from(d.code_x) * lsb - d.volts_x).abs() < 1e-12);
        assert_eq!(d.clipped, 0, "small limit cycle stays in range");
    }
    assert_finished(&drain_status(&mut status), n);
}

#[test]
fn divergence_guard_stops_with_diverged_status_and_error() {
    // x0 = 0.1 with a bound of 0.05: the first step leaves the bound.
    let sc = scenario("[sim]\nmodel = \"vdp\"\nstate_bound = 0.05\n");
    let bus = LocalBus::new(BUS_CAPACITY);
    let mut states = bus.subscriber::<VdpState>(VdpState::TOPIC).unwrap();
    let mut status = bus.subscriber::<SimStatus>(SimStatus::TOPIC).unwrap();
    let err = start_sim(&sc, &bus).join().unwrap_err();
    assert!(matches!(err, NodeError::Diverged { tick: 1, field: "x", .. }), "{err:?}");
    assert_eq!(err.exit_code(), 1);
    assert!(err.to_string().contains("state_bound"), "{err}");
    // The diverged state is published (the recording shows it), then the final status.
    let s = collect(&mut states, 1);
    assert!(s[1].x.abs() > 0.05);
    let statuses = drain_status(&mut status);
    let last = statuses.last().unwrap();
    assert_eq!(last.seq, 1);
    assert_ne!(last.flags & STATUS_FLAG_DIVERGED, 0, "{last:?}");
}

#[test]
fn third_order_runs_free_and_publishes_its_state() {
    let sc = scenario("[sim]\nmodel = \"third_order\"\nrate_hz = 100.0\n");
    let n = sc.ticks();
    let bus = LocalBus::new(BUS_CAPACITY);
    let mut states = bus.subscriber::<ThirdOrderState>(ThirdOrderState::TOPIC).unwrap();
    start_sim(&sc, &bus).join().unwrap();
    let s = collect(&mut states, n);
    // Starts at the default x0 = [0, 0.1, 0]; x' is the time derivative of x: the central
    // difference over 2h = 20 ms matches it to O(h²·|x'''|) ≈ 1e-4·0.1.
    assert_eq!((s[0].x, s[0].dx, s[0].ddx), (0.0, 0.1, 0.0));
    for k in 1..n as usize {
        let central = (s[k + 1].x - s[k - 1].x) / 0.02;
        assert!((central - s[k].dx).abs() < 1e-4, "dx at {k}: {central} vs {}", s[k].dx);
    }
}

/// Readers of the state and the DAC output that never read, on a bus that queues 16 samples:
/// all but 16 of the n + 1 samples of each are dropped. The status counts them per publisher
/// (`dropped_state`, `dropped_dac`; the statuses, which are read, lose nothing) at every
/// status, and the summary lists the same topics and counts.
#[test]
fn samples_a_slow_reader_misses_are_counted_per_topic_in_status_and_summary() {
    const CAPACITY: u64 = 16;
    let sc = scenario("[sim]\nmodel = \"vdp\"\n");
    let n = sc.ticks();
    let bus = LocalBus::new(CAPACITY as usize);
    let _stuck_state = bus.subscriber::<VdpState>(VdpState::TOPIC).unwrap();
    let _stuck_dac = bus.subscriber::<DacOutput>(DacOutput::TOPIC).unwrap();
    let mut status = bus.subscriber::<SimStatus>(SimStatus::TOPIC).unwrap();
    let summary = start_sim(&sc, &bus).join().unwrap();
    let statuses = drain_status(&mut status);
    assert_finished(&statuses, n);
    let each = n + 1 - CAPACITY;
    assert_eq!(summary.dropped_by_topic, [(VdpState::TOPIC, each), (DacOutput::TOPIC, each)]);
    assert_eq!(summary.dropped, 2 * each);
    for s in &statuses {
        // States and DAC frames 0..=seq were published before the status of tick seq.
        let lost = (s.seq + 1).saturating_sub(CAPACITY);
        assert_eq!((s.dropped_state, s.dropped_dac, s.dropped), (lost, lost, 2 * lost), "at tick {}", s.seq);
        let others = [s.dropped_measured_state, s.dropped_status, s.dropped_fault_status, s.dropped_clock];
        assert_eq!(others, [0; 4], "at tick {}", s.seq);
    }
    assert_eq!(statuses.last().map(|s| s.dropped_state), Some(each));
}
