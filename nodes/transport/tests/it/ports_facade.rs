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
