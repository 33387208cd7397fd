//! The graph as the demo runs it: real time, default transports (iceoryx2 + ROS 2), with a ROS 2
//! consumer outside the graph on the same DDS domain. The recording accounts for every tick
//! (recorded or counted missing), the run takes its simulated time in wall time, and the ROS 2
//! consumer gets the state stream.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use fracsim_msgs::{HalfCarState, Message, SimStatus, STATUS_FLAGS_FINAL, STATUS_FLAG_FINISHED};
use fracsim_plot::recording::Recording;
use fracsim_plot::series::by_tick;
use fracsim_tests::graph::GraphRun;
use fracsim_transport::ros2::{Ros2Node, TopicQos};

const DURATION_S: f64 = 2.0;
/// Ticks of the run at 1 kHz, state 0 included.
const STATES: u64 = 2001;
/// Best-effort DDS on loopback loses only to stalls of the DDS threads longer than the history
/// (64 samples here, 64 ms at 1 kHz; DESIGN §8 measured VM stalls of 12–28 ms): 90 % tolerates
/// a few such stalls and still fails a stream that loses a tenth.
const ROS2_MIN_FRACTION: f64 = 0.90;
/// The recorder reads iceoryx2 (64-deep queues, overwrite-oldest in real time): the same
/// stalls can cost it samples, which it must then count; 95 % fails a recorder that falls
/// behind for good.
const RECORDED_MIN_FRACTION: f64 = 0.95;

/// A domain of this test's own, no other process holds.
fn domain() -> u16 {
    fracsim_transport::ros2::claim_domain().expect("a free DDS domain")
}

#[test]
fn realtime_default_transports_reach_the_recorder_and_a_ros2_consumer() {
    let domain = domain();
    let run = GraphRun::new("rt", "half-car")
        .unwrap()
        .set("sim.mode=\"realtime\"")
        .set("transport.transports=[\"iceoryx2\", \"ros2\"]")
        .duration(DURATION_S);

    // The outside consumer: subscribed before the graph starts, on the graph's domain and in
    // its namespace (the run's topics are /<namespace>/fracsim/...).
    let node = Ros2Node::in_namespace("test_rt_consumer", domain, &run.id).unwrap();
    let sub = node.create_subscriber::<HalfCarState>(HalfCarState::TOPIC, TopicQos::STATE, 4096).unwrap();
    let stop = Arc::new(AtomicBool::new(false));
    let stop_rx = Arc::clone(&stop);
    let consumer = std::thread::spawn(move || {
        let mut seqs = Vec::new();
        while !stop_rx.load(Ordering::Acquire) {
            if let Some(m) = sub.recv_timeout(Duration::from_millis(50)).unwrap() {
                seqs.push(m.seq);
            }
        }
        while let Some(m) = sub.recv_timeout(Duration::from_millis(300)).unwrap() {
            seqs.push(m.seq);
        }
        seqs
    });

    let out = run.command().env("ROS_DOMAIN_ID", domain.to_string()).output().unwrap();
    stop.store(true, Ordering::Release);
    let seqs = consumer.join().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "run.sh: {stderr}\n{}", String::from_utf8_lossy(&out.stdout));

    let rec = Recording::open(&run.recording).unwrap();
    assert!(rec.finalised);
    let states = by_tick::<HalfCarState>(&rec).unwrap();
    let recorded = states.len() as u64;
    assert!(states.iter().all(|s| s.seq < STATES), "seq beyond the run");
    assert!(
        recorded as f64 >= RECORDED_MIN_FRACTION * STATES as f64,
        "recorded {recorded} of {STATES} states"
    );
    let last_status = *by_tick::<SimStatus>(&rec).unwrap().last().unwrap();
    assert_eq!((last_status.seq, last_status.flags & STATUS_FLAGS_FINAL), (STATES - 1, STATUS_FLAG_FINISHED));
    // Real time: the ticks were spread over the wall-clock duration (log times are receive
    // times). A lower bound only — a slow machine makes it longer, never shorter.
    let log = &rec.topics[HalfCarState::TOPIC].messages;
    let span_s = (log.last().unwrap().log_time_ns - log.first().unwrap().log_time_ns) as f64 * 1e-9;
    assert!(span_s > 0.9 * DURATION_S, "{recorded} states recorded within {span_s:.3} s of wall time");

    // The ROS 2 consumer: in order, no duplicates, most of the stream.
    assert!(seqs.windows(2).all(|w| w[0] < w[1]), "ROS 2 stream out of order");
    assert!(
        seqs.len() as f64 >= ROS2_MIN_FRACTION * STATES as f64,
        "ROS 2 consumer got {} of {STATES} states",
        seqs.len()
    );
    eprintln!(
        "realtime half-car: recorded {recorded}/{STATES} states over {span_s:.3} s; ROS 2 consumer {}/{STATES}; \
         final status {last_status:?}",
        seqs.len()
    );
}
