//! Our ROS 2 ports Rust → Rust (two nodes, two DDS participants in one process): values, order,
//! delivered fraction per QoS, drop accounting, and port validation.
//!
//! Each test has its own ROS_DOMAIN_ID and topic names of its own, so tests run in parallel.

use std::{
    thread,
    time::{Duration, Instant},
};

use fracsim_msgs::{Command, HalfCarState, Message};
use fracsim_tests::ros2_pattern::Pattern;
use fracsim_transport::{
    ros2::{Ros2Node, Ros2Publisher, Ros2Subscriber, TopicQos},
    Publisher, Subscriber,
};

/// Samples per stream: 1 s at 1 kHz.
const COUNT: u64 = 1000;
/// Discovery bound (s).
const MATCH_TIMEOUT_S: u64 = 15;
/// Best-effort state streams: loopback loses nothing on the wire; losses come from VM stalls of
/// the DDS threads (up to ~12–28 ms here, DESIGN §8) overflowing keep-last 5. 90 % tolerates a
/// few such stalls in a second and still fails a stream that loses a tenth.
const BEST_EFFORT_MIN_FRACTION: f64 = 0.90;
/// Reliable commands are repaired; only a stall longer than keep-last 10 can lose any.
const RELIABLE_MIN_FRACTION: f64 = 0.98;

/// A domain id no other process holds (each call claims another; `slot` names the caller).
fn test_domain(_slot: u32) -> u16 {
    fracsim_transport::ros2::claim_domain().expect("a free DDS domain")
}

/// Publishes seq = 1..=COUNT at 1 kHz on absolute deadlines, then flushes.
fn publish_pattern<M: Pattern>(publisher: &mut Ros2Publisher<M>) {
    let start = Instant::now();
    for seq in 1..=COUNT {
        let due = start + Duration::from_millis(seq - 1);
        if let Some(wait) = due.checked_duration_since(Instant::now()) {
            thread::sleep(wait);
        }
        publisher.publish(&M::pattern(seq)).expect("publish");
    }
    assert!(publisher.flush(Duration::from_secs(5)), "queue drained");
}

/// Receives until the stream has been idle for 500 ms; checks values and order; returns the
/// number of samples.
fn receive_pattern<M: Pattern>(subscriber: &mut Ros2Subscriber<M>) -> u64 {
    let mut last = 0;
    let mut n = 0;
    let mut gaps = Vec::new();
    let deadline = Instant::now() + Duration::from_secs(20);
    while let Some(m) = subscriber.recv_timeout(Duration::from_millis(500)).expect("alive") {
        assert_eq!(m, M::pattern(m.seq()), "every field follows the pattern");
        assert!(m.seq() > last, "in order, no duplicates: {} after {last}", m.seq());
        if m.seq() > last + 1 {
            gaps.push((last + 1, m.seq() - last - 1));
        }
        last = m.seq();
        n += 1;
        assert!(Instant::now() < deadline, "stream did not end");
    }
    println!("{}: {n} received; gaps (first missing seq, length): {gaps:?}", subscriber.topic());
    // try_recv is the real-time API: empty now, and never blocking.
    assert_eq!(subscriber.try_recv().expect("alive"), None);
    n
}

/// One stream of `M` between two nodes; returns the delivered fraction.
fn stream<M: Pattern>(slot: u32, topic: &str) -> f64 {
    let domain = test_domain(slot);
    let a = Ros2Node::with_domain("test_pub", domain).expect("node");
    let b = Ros2Node::with_domain("test_sub", domain).expect("node");
    assert_eq!((a.name(), a.domain_id()), ("fracsim_test_pub", domain));
    let qos = TopicQos::for_type::<M>();
    let mut publisher = a.create_publisher::<M>(topic, qos, 1000).expect("publisher");
    let mut subscriber = b.create_subscriber::<M>(topic, qos, 2000).expect("subscriber");
    let timeout = Duration::from_secs(MATCH_TIMEOUT_S);
    assert!(publisher.wait_for_subscriptions(1, timeout), "writer matched");
    assert!(subscriber.wait_for_publishers(1, timeout), "reader matched");
    let sender = thread::spawn(move || {
        publish_pattern(&mut publisher);
        publisher.counts()
    });
    let n = receive_pattern(&mut subscriber);
    let sent = sender.join().expect("publisher thread");
    // Nothing may be lost on our side: the queues hold a whole second.
    assert_eq!((sent.written, sent.dropped_full, sent.write_failures), (COUNT, 0, 0));
    assert_eq!(subscriber.dropped(), 0);
    n as f64 / COUNT as f64
}

#[test]
fn best_effort_state_stream_rust_to_rust() {
    let fraction = stream::<HalfCarState>(0, "/fracsim/test/ports/state");
    println!("HalfCarState best-effort: {fraction:.4} delivered");
    assert!(fraction >= BEST_EFFORT_MIN_FRACTION, "delivered {fraction:.3}");
}

#[test]
fn reliable_command_stream_rust_to_rust() {
    let fraction = stream::<Command>(1, "/fracsim/test/ports/command");
    println!("Command reliable: {fraction:.4} delivered");
    assert!(fraction >= RELIABLE_MIN_FRACTION, "delivered {fraction:.3}");
}

#[test]
fn full_queue_drops_are_counted_never_silent() {
    let node = Ros2Node::with_domain("test_drops", test_domain(2)).expect("node");
    let mut publisher = node
        .create_publisher::<HalfCarState>("/fracsim/test/ports/drops", TopicQos::STATE, 1)
        .expect("publisher");
    // A tight loop of try_send (tens of ns each) against a DDS write of microseconds into a
    // one-slot queue: most offers must be refused.
    const OFFERS: u64 = 20_000;
    let start = Instant::now();
    for seq in 1..=OFFERS {
        publisher.publish(&HalfCarState::pattern(seq)).expect("publish never fails on a full queue");
    }
    let offer_time = start.elapsed();
    assert!(publisher.flush(Duration::from_secs(5)));
    let c = publisher.counts();
    println!("{OFFERS} offers in {offer_time:?}: {c:?}");
    assert_eq!(c.queued + c.dropped_full, OFFERS, "every offer is either queued or counted");
    assert_eq!(c.written + c.write_failures, c.queued, "every queued sample reached DDS");
    assert!(c.dropped_full > 0, "a one-slot queue must overflow");
    assert_eq!(publisher.dropped(), c.dropped_full + c.write_failures);
}

#[test]
fn port_arguments_are_validated() {
    let mut node = Ros2Node::with_domain("test_validation", test_domain(3)).expect("node");
    let zero = node.create_publisher::<Command>("/fracsim/test/ports/v", TopicQos::COMMAND, 0);
    assert!(zero.is_err(), "capacity 0 would drop everything");
    let relative = node.create_subscriber::<Command>("relative/name", TopicQos::COMMAND, 10);
    assert!(relative.is_err(), "topic names are absolute");
    assert!(node.clock_publisher(10).is_ok());
    let second = node.clock_publisher(10);
    assert!(second.is_err(), "exactly one /clock publisher");
    assert!(Ros2Node::with_domain("test_validation", 233).is_err(), "domain ids end at 232");
    assert_eq!(Command::TOPIC, "/fracsim/command");
}
