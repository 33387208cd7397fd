//! The conformance suite over ROS 2 (ros2-client / RustDDS), one DDS domain per test.

use std::thread;
use std::time::{Duration, Instant};

use crate::conformance::{Harness, Overflow};
use fracsim_msgs::{MsdState, RoadInput};
use fracsim_transport::config::Ros2Config;
use fracsim_transport::ros2::{Ros2Node, TopicQos};

/// Time given to discovery after opening ports, before the first sample (see `discovery`).
const SETTLE_MS: u64 = 1500;

struct Ros2 {
    /// Claimed per test function, so no two tests (processes or threads) share a domain.
    domain: u16,
    settings: Ros2Config,
    /// The node's publishers write in batches, as a node whose ROS 2 topics only outside tools
    /// read does at pace max (`Ros2Node::set_mirror_only` with the fast lockstep wait on).
    batched: bool,
}

impl Ros2 {
    fn new(_k: u32) -> Self {
        Self {
            domain: fracsim_transport::ros2::claim_domain().unwrap(),
            settings: Ros2Config::default(),
            batched: false,
        }
    }

    /// [`Ros2::new`] with batched writes (each test runs in a process of its own: nextest).
    fn batched(k: u32) -> Self {
        fracsim_transport::set_fast_lockstep_wait(true);
        Self { batched: true, ..Self::new(k) }
    }

    /// The claimed domain (0 stays free for real ROS 2 graphs).
    fn domain(&self) -> u16 {
        self.domain
    }
}

impl Harness for Ros2 {
    type Opener = Ros2Node;
    fn opener(&self, test: &str) -> Ros2Node {
        let cfg = Ros2Config { domain_id: Some(self.domain()), ..self.settings.clone() };
        let mut node = Ros2Node::from_config(&format!("conf_{test}"), &cfg, "").unwrap();
        node.set_mirror_only(self.batched);
        node
    }
    /// The smallest queue on the way: the publisher queue, or the best-effort DDS writer's
    /// keep-last history (the topic's QoS depth, raised to `history_depth`); the reader holds
    /// at least as much.
    fn capacity(&self) -> usize {
        let writer = TopicQos::for_type::<RoadInput>().depth.max(self.settings.history_depth);
        writer.min(self.settings.queue)
    }
    fn overflow(&self) -> Overflow {
        Overflow::Interleaved
    }
    /// `publish` queues for the DDS writer thread (see [`crate::conformance::Harness::late_join_is_exact`]).
    fn late_join_is_exact(&self) -> bool {
        false
    }
    fn settle(&self) -> Duration {
        Duration::from_millis(SETTLE_MS)
    }
}

#[test]
fn ordering() {
    crate::conformance::ordering(&Ros2::new(0));
}

#[test]
fn no_loss_at_1khz() {
    crate::conformance::no_loss_at_1khz(&Ros2::new(1));
}

/// The batched writes of a mirror at pace max keep every promise of the suite: order, no loss
/// at 1 kHz, bursts within the queue whole and every loss beyond it counted.
#[test]
fn batched_ordering() {
    crate::conformance::ordering(&Ros2::batched(10));
}

#[test]
fn batched_no_loss_at_1khz() {
    crate::conformance::no_loss_at_1khz(&Ros2::batched(11));
}

#[test]
fn batched_large_bursts() {
    crate::conformance::large_bursts(&Ros2::batched(12));
}

#[test]
fn late_joiner() {
    crate::conformance::late_joiner(&Ros2::new(2));
}

#[test]
fn large_bursts() {
    crate::conformance::large_bursts(&Ros2::new(3));
}

#[test]
fn type_mismatch() {
    crate::conformance::type_mismatch(&Ros2::new(4));
}

#[test]
fn send_times() {
    crate::conformance::send_times(&Ros2::new(6));
}

/// Discovery within one participant completes well inside `SETTLE_MS`.
#[test]
fn discovery() {
    let h = Ros2::new(5);
    let node = h.opener("discovery");
    let t0 = Instant::now();
    let publ = node.create_publisher::<RoadInput>("/conf/discovery", TopicQos::STATE, 10).unwrap();
    let sub = node.create_subscriber::<RoadInput>("/conf/discovery", TopicQos::STATE, 10).unwrap();
    assert!(publ.wait_for_subscriptions(1, Duration::from_millis(SETTLE_MS)));
    let t_pub = t0.elapsed();
    assert!(sub.wait_for_publishers(1, Duration::from_millis(SETTLE_MS)));
    eprintln!("discovery: writer matched after {t_pub:?}, reader after {:?}", t0.elapsed());
}

/// Across participants (two nodes, as two processes would be). `MsdState` and `RoadInput` are
/// both best-effort state topics with the same CDR layout (stamp, seq, four f64), so only the
/// type name tells them apart. RustDDS 0.15 matches by topic name only — the `MsdState` writer
/// *is* matched (asserted, so a RustDDS that starts checking types shows up here) — and our
/// reader discards its samples by the type name the writer announced in discovery, counting them
/// (`wrong_type`), while the `RoadInput` writer on the same topic is received in full.
#[test]
fn type_mismatch_across_nodes_is_not_delivered() {
    let h = Ros2::new(7);
    let writer_node = h.opener("mismatch_writer");
    let reader_node = h.opener("mismatch_reader");
    let topic = "/conf/mismatch_nodes";
    let msd_pub = writer_node.create_publisher::<MsdState>(topic, TopicQos::STATE, 16).unwrap();
    let mut sub = reader_node.create_subscriber::<RoadInput>(topic, TopicQos::STATE, 16).unwrap();
    // The control: a second writer node with the right type, to know discovery has happened.
    let road_node = h.opener("mismatch_road");
    let road_pub = road_node.create_publisher::<RoadInput>(topic, TopicQos::STATE, 16).unwrap();
    assert!(
        sub.wait_for_publishers(1, Duration::from_millis(3 * SETTLE_MS)),
        "the RoadInput writer never matched"
    );
    thread::sleep(Duration::from_millis(SETTLE_MS));
    assert!(
        msd_pub.wait_for_subscriptions(1, Duration::from_millis(SETTLE_MS)),
        "RustDDS now checks type names"
    );
    for seq in 0..10 {
        msd_pub.offer(&MsdState { seq: 1000 + seq, y: 1.0, ..MsdState::default() }).unwrap();
        road_pub.offer(&RoadInput { seq, u1: 2.0, ..RoadInput::default() }).unwrap();
        thread::sleep(Duration::from_millis(2));
    }
    let mut got = Vec::new();
    let limit = Instant::now() + Duration::from_secs(2);
    while got.len() < 10 && Instant::now() < limit {
        if let Some(m) =
            fracsim_transport::Subscriber::recv_timeout(&mut sub, Duration::from_millis(10)).unwrap()
        {
            got.push(m.seq);
        }
    }
    thread::sleep(Duration::from_millis(100));
    while let Some(m) = sub.poll_next().unwrap() {
        got.push(m.seq);
    }
    assert_eq!(got, (0..10).collect::<Vec<_>>(), "an MsdState arrived as a RoadInput");
    assert_eq!(sub.counts().wrong_type, 10, "every MsdState sample discarded and counted");
    assert_eq!(fracsim_transport::Subscriber::missed(&sub), 0);
}

/// A batched mirror writes nothing while no subscription is matched (volatile: DDS would
/// deliver it to no one) and counts those samples; once a subscriber matched, every sample
/// reaches it.
#[test]
fn a_batched_mirror_writes_only_once_a_subscription_matched() {
    let h = Ros2::batched(13);
    let node = h.opener("unmatched");
    let topic = "/conf/unmatched";
    let road = |seq| RoadInput { seq, ..RoadInput::default() };
    let publ = node.create_publisher::<RoadInput>(topic, TopicQos::COMMAND, 256).unwrap();
    for s in 0..100 {
        publ.offer(&road(s)).unwrap();
    }
    assert!(publ.flush(Duration::from_secs(5)), "{:?}", publ.counts());
    let c = publ.counts();
    // Counted at the offer, never queued: the DDS thread had nothing to take.
    assert_eq!((c.queued, c.unmatched, c.written, c.dropped_full), (0, 100, 0, 0), "{c:?}");
    let sub = node.create_subscriber::<RoadInput>(topic, TopicQos::COMMAND, 256).unwrap();
    assert!(publ.wait_for_subscriptions(1, Duration::from_secs(10)), "never matched");
    for s in 100..200 {
        publ.offer(&road(s)).unwrap();
    }
    let mut got = Vec::new();
    let limit = Instant::now() + Duration::from_secs(10);
    while got.len() < 100 && Instant::now() < limit {
        if let Some(m) = sub.recv_timeout(Duration::from_millis(10)).unwrap() {
            got.push(m.seq);
        }
    }
    assert_eq!(got, (100..200).collect::<Vec<u64>>());
    let c = publ.counts();
    assert_eq!((c.unmatched, c.written), (100, 100), "{c:?}");
}

/// A volatile topic keeps nothing for a reader that matches after the sample was written: a
/// publisher with nothing new to send reaches it with `update_connections` (the sim waiting for
/// tick 0's inputs), which writes the newest sample again every `REPEAT_NEWEST_EVERY_MS`; the
/// merged subscriber delivers it once however often it came.
#[test]
fn update_connections_reaches_a_reader_matched_after_the_sample_was_written() {
    use fracsim_transport::ports::MergedSubscriber;
    use fracsim_transport::{config::TransportKind, Publisher, Subscriber};
    let h = Ros2::new(14);
    let writer_node = h.opener("repeat_writer");
    let topic = "/conf/repeat";
    let mut publ = writer_node.create_publisher::<MsdState>(topic, TopicQos::STATE, 16).unwrap();
    publ.publish(&MsdState { seq: 0, y: 0.25, ..MsdState::default() }).unwrap();
    assert!(publ.flush(Duration::from_secs(2)), "{:?}", publ.counts());
    let reader_node = h.opener("repeat_reader");
    let sub = reader_node.create_subscriber::<MsdState>(topic, TopicQos::STATE, 16).unwrap();
    assert!(publ.wait_for_subscriptions(1, Duration::from_millis(3 * SETTLE_MS)), "never matched");
    let mut merged = MergedSubscriber::from_ports(vec![(TransportKind::Ros2, Box::new(sub))]);
    thread::sleep(Duration::from_millis(200));
    assert_eq!(merged.try_recv().unwrap(), None, "volatile: the reader matched late has nothing yet");
    let mut got = Vec::new();
    let began = Instant::now();
    while began.elapsed() < Duration::from_millis(1000) {
        publ.update_connections().unwrap();
        while let Some(m) = merged.try_recv().unwrap() {
            got.push((m.seq, m.y));
        }
        thread::sleep(Duration::from_millis(1));
    }
    assert_eq!(got, [(0, 0.25)], "the newest sample once");
    // About one repeat every REPEAT_NEWEST_EVERY_MS (100 ms) over the second; the first call
    // starts the period.
    let repeats = merged.duplicates();
    assert!((5..=10).contains(&repeats), "{repeats} repeats delivered as duplicates");
}
