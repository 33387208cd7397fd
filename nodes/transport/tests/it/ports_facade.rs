//! The facade: config-driven fan-out publishers and merging subscribers.

use std::time::Duration;

use fracsim_msgs::{Message, MsdState};
use fracsim_transport::config::{TransportConfig, TransportKind};
use fracsim_transport::local::LocalBus;
use fracsim_transport::ports::Transports;
use fracsim_transport::{Publisher, Subscriber, TransportError};

fn config(kinds: &[TransportKind], test: &str) -> TransportConfig {
    let mut c = TransportConfig::with_transports(kinds);
    c.namespace = format!("facade_{}_{test}", std::process::id());
    c
}

#[test]
fn fan_out_reaches_each_transport_and_merge_delivers_each_seq_once() {
    let both = config(&[TransportKind::Iceoryx2, TransportKind::Crossbeam], "fanout");
    let bus = LocalBus::new(256);
    let tx = Transports::open("fracsim_facade_tx", &both, Some(bus.clone())).unwrap();
    let rx = Transports::open("fracsim_facade_rx", &both, Some(bus.clone())).unwrap();
    let mut publ = tx.publisher::<MsdState>(MsdState::TOPIC).unwrap();
    assert_eq!(publ.kinds().collect::<Vec<_>>(), [TransportKind::Iceoryx2, TransportKind::Crossbeam]);
    let mut merged = rx.subscriber::<MsdState>(MsdState::TOPIC).unwrap();
    // Single-transport subscribers see every sample on their own transport.
    let mut iox_only =
        Transports::open("fracsim_facade_iox", &config(&[TransportKind::Iceoryx2], "fanout"), None)
            .unwrap()
            .subscriber::<MsdState>(MsdState::TOPIC)
            .unwrap();
    let mut local_only = bus.subscriber::<MsdState>(MsdState::TOPIC).unwrap();

    let n = 50u64;
    for seq in 0..n {
        publ.publish(&MsdState { seq, y: seq as f64, ..MsdState::default() }).unwrap();
    }
    let collect = |sub: &mut dyn Subscriber<MsdState>| {
        let mut v = Vec::new();
        while let Some(m) = sub.recv_timeout(Duration::from_millis(20)).unwrap() {
            v.push(m.seq);
        }
        v
    };
    let all: Vec<u64> = (0..n).collect();
    assert_eq!(collect(&mut merged), all, "each seq once, in order");
    // Each sample came over both transports: one copy delivered, one discarded.
    assert_eq!(merged.duplicates(), n);
    assert_eq!(collect(&mut iox_only), all);
    assert_eq!(collect(&mut local_only), all);
    assert_eq!(publ.dropped(), 0);
}

#[test]
fn one_transport_delivers_a_repeated_newest_sample_once() {
    let one = config(&[TransportKind::Crossbeam], "repeat");
    let bus = LocalBus::new(256);
    let tx = Transports::open("fracsim_facade_rep_tx", &one, Some(bus.clone())).unwrap();
    let rx = Transports::open("fracsim_facade_rep_rx", &one, Some(bus.clone())).unwrap();
    let mut publ = tx.publisher::<MsdState>(MsdState::TOPIC).unwrap();
    let mut sub = rx.subscriber::<MsdState>(MsdState::TOPIC).unwrap();
    // State 0 written three times (a publisher repeating its newest for newcomers), then 1, 2;
    // another sample of tick 2 (other contents: a second graph on the namespace) and a restarted
    // publisher's 0 are not repeats.
    let sent = [(0, 0.5), (0, 0.5), (0, 0.5), (1, 0.5), (2, 0.5), (2, 0.7), (0, 0.5)];
    for (seq, y) in sent {
        publ.publish(&MsdState { seq, y, ..MsdState::default() }).unwrap();
    }
    let mut got = Vec::new();
    while let Some(m) = sub.recv_timeout(Duration::from_millis(20)).unwrap() {
        got.push((m.seq, m.y));
    }
    assert_eq!(got, [(0, 0.5), (1, 0.5), (2, 0.5), (2, 0.7), (0, 0.5)]);
    assert_eq!(sub.duplicates(), 2);
}

#[test]
fn ros2_selected_without_a_ros2_context_is_a_clear_error() {
    let c = config(&[TransportKind::Crossbeam, TransportKind::Ros2], "noros2");
    let t = Transports::open("fracsim_facade_noros2", &c, None).unwrap();
    let err = t.publisher::<MsdState>(MsdState::TOPIC).err().unwrap();
    assert!(matches!(err, TransportError::Unavailable { transport: "ros2", .. }), "{err:?}");
    assert!(err.to_string().contains(MsdState::TOPIC), "{err}");
}

#[test]
fn invalid_config_is_rejected_at_open() {
    let mut c = config(&[TransportKind::Crossbeam], "invalid");
    c.crossbeam.capacity = 0;
    let err = Transports::open("fracsim_facade_invalid", &c, None).unwrap_err();
    assert!(err.to_string().contains("transport.crossbeam.capacity"), "{err}");
}

/// Polls `matched` until it reports at least `want`, at most `timeout`; the last count.
fn wait_matched(matched: impl Fn() -> Option<usize>, want: usize, timeout: Duration) -> usize {
    let start = std::time::Instant::now();
    loop {
        let n = matched().unwrap_or(0);
        if n >= want || start.elapsed() >= timeout {
            return n;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn the_fastest_subscriber_opens_no_ros2_reader_that_the_graphs_writers_would_feed() {
    let domain = fracsim_transport::ros2::claim_domain().unwrap();
    let mut c = config(&[TransportKind::Iceoryx2, TransportKind::Ros2], "fastest");
    c.ros2.domain_id = Some(domain);
    let tx = Transports::open_node("facade_fastest_tx", &c).unwrap();
    let publ = tx.publisher::<MsdState>(MsdState::TOPIC).unwrap();
    let matched = || publ.matched_subscribers();
    // A node of the graph: it reads over iceoryx2 only, so the writer never matches it.
    let graph_node = Transports::open_node("facade_fastest_graph", &c).unwrap();
    let _fastest = graph_node.fastest_subscriber::<MsdState>(MsdState::TOPIC).unwrap();
    assert_eq!(wait_matched(matched, 1, Duration::from_millis(2000)), 0, "no ROS 2 reader in the graph");
    // The control: an outside ROS 2 reader, opened the same way, matches within that time.
    let outside = Transports::open_node("facade_fastest_outside", &c).unwrap();
    let _merged = outside.subscriber::<MsdState>(MsdState::TOPIC).unwrap();
    let start = std::time::Instant::now();
    assert_eq!(wait_matched(matched, 1, Duration::from_secs(10)), 1, "the outside reader matches");
    assert!(start.elapsed() < Duration::from_millis(2000), "matched only after {:?}", start.elapsed());
}
