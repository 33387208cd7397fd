//! One conformance suite for every transport. A transport joins by implementing [`Harness`] and
//! calling each `pub fn` below from a `#[test]` (see `conformance_iox.rs`). Every test opens its
//! own topic (and the harness its own namespace), so the tests run in parallel.

use std::thread;
use std::time::{Duration, Instant};

use fracsim_msgs::{Command, RoadInput};
use fracsim_transport::clock::{FixedRateClock, OverrunPolicy, SystemClock};
use fracsim_transport::ports::PortOpener;
use fracsim_transport::{Publisher, Subscriber, TransportError};

/// Which samples a subscriber keeps when a burst exceeds its queue.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[allow(dead_code)] // each test binary constructs only its transport's variant
pub enum Overflow {
    /// The first `capacity` samples are kept, later ones dropped at the publisher (crossbeam).
    KeepOldest,
    /// The newest `capacity` samples are kept, older ones overwritten (iceoryx2 safe overflow).
    KeepNewest,
}

/// What opening a topic with another payload type does.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[allow(dead_code)] // each test binary constructs only its transport's variant
pub enum Mismatch {
    /// The open fails with `IncompatibleTypes` naming the topic and the type (iceoryx2,
    /// crossbeam).
    RefusedAtOpen,
    /// The open succeeds but no sample crosses between the two types (ROS 2 over RustDDS: a
    /// participant keys its topics by name only, so nothing is checked at open; the ports differ
    /// in QoS or wire size, so nothing matches or decodes).
    NotDelivered,
}

/// What a transport under test provides.
pub trait Harness {
    /// The transport's port opener.
    type Opener: PortOpener;
    /// A fresh opener isolated from every other test (own namespace / bus).
    fn opener(&self, test: &str) -> Self::Opener;
    /// Samples a subscriber queues before it loses any.
    fn capacity(&self) -> usize;
    /// What a burst beyond capacity keeps.
    fn overflow(&self) -> Overflow;
    /// What a wrong payload type on an open topic does.
    fn mismatch(&self) -> Mismatch {
        Mismatch::RefusedAtOpen
    }
    /// How long to wait after opening ports before the first sample (discovery), if at all.
    fn settle(&self) -> Duration {
        Duration::ZERO
    }
}

fn road(seq: u64) -> RoadInput {
    RoadInput { seq, u1: seq as f64 * 0.5, u2: -(seq as f64), du1: 1.0, du2: 2.0, ..RoadInput::default() }
}

fn drain<S: Subscriber<RoadInput> + ?Sized>(sub: &mut S, out: &mut Vec<RoadInput>) {
    while let Some(m) = sub.try_recv().unwrap() {
        out.push(m);
    }
}

/// Drains until `want` samples arrived or `limit` passed (for transports with latency).
fn drain_until<S: Subscriber<RoadInput> + ?Sized>(sub: &mut S, out: &mut Vec<RoadInput>, want: usize) {
    let limit = Instant::now() + Duration::from_secs(2);
    while out.len() < want && Instant::now() < limit {
        if let Some(m) = sub.recv_timeout(Duration::from_millis(10)).unwrap() {
            out.push(m);
        }
    }
    drain(sub, out);
}

fn seqs(v: &[RoadInput]) -> Vec<u64> {
    v.iter().map(|m| m.seq).collect()
}

/// 2000 samples published in chunks of half the queue and drained between chunks arrive
/// complete, in order, with every field intact.
pub fn ordering<H: Harness>(h: &H) {
    let o = h.opener("ordering");
    let topic = "/conf/ordering";
    let mut publ = o.open_publisher::<RoadInput>(topic).unwrap();
    let mut sub = o.open_subscriber::<RoadInput>(topic).unwrap();
    thread::sleep(h.settle());
    let total = 2000u64;
    let chunk = (h.capacity() / 2).max(1) as u64;
    let mut got = Vec::with_capacity(total as usize);
    let mut seq = 0;
    while seq < total {
        let end = (seq + chunk).min(total);
        for s in seq..end {
            publ.publish(&road(s)).unwrap();
        }
        seq = end;
        drain_until(sub.as_mut(), &mut got, seq as usize);
    }
    assert_eq!(seqs(&got), (0..total).collect::<Vec<_>>());
    assert!(got.iter().all(|m| *m == road(m.seq)), "a field changed in transit");
    assert_eq!(publ.dropped() + sub.missed(), 0);
}

/// A 1 kHz publisher (absolute deadlines) for 1 s and a consumer that polls once per ms: all
/// 1000 samples arrive in order, nothing dropped or missed.
pub fn no_loss_at_1khz<H: Harness>(h: &H) {
    let o = h.opener("no_loss");
    let topic = "/conf/no_loss";
    let mut publ = o.open_publisher::<RoadInput>(topic).unwrap();
    let mut sub = o.open_subscriber::<RoadInput>(topic).unwrap();
    thread::sleep(h.settle());
    let n = 1000u64;
    let producer = thread::spawn(move || {
        let mut clock = FixedRateClock::new(
            SystemClock::new(),
            Duration::from_millis(1),
            Duration::from_micros(200),
            OverrunPolicy::CatchUp,
        )
        .unwrap();
        for _ in 0..n {
            let tick = clock.wait();
            publ.publish(&road(tick.index)).unwrap();
        }
        publ.dropped()
    });
    let mut got = Vec::with_capacity(n as usize);
    let limit = Instant::now() + Duration::from_secs(5);
    while (got.len() as u64) < n && Instant::now() < limit {
        thread::sleep(Duration::from_millis(1));
        drain(sub.as_mut(), &mut got);
    }
    let dropped = producer.join().unwrap();
    assert_eq!(seqs(&got), (0..n).collect::<Vec<_>>());
    assert_eq!((dropped, sub.missed()), (0, 0));
}

/// Expected late-joiner behaviour (volatile, like ROS 2's default durability and iceoryx2 with
/// history 0): a subscriber that joins after samples 0..10 were published gets none of them and
/// every sample from 10 on.
pub fn late_joiner<H: Harness>(h: &H) {
    let o = h.opener("late_joiner");
    let topic = "/conf/late_joiner";
    let mut publ = o.open_publisher::<RoadInput>(topic).unwrap();
    thread::sleep(h.settle());
    for s in 0..10 {
        publ.publish(&road(s)).unwrap();
    }
    let mut sub = o.open_subscriber::<RoadInput>(topic).unwrap();
    thread::sleep(h.settle());
    for s in 10..20 {
        publ.publish(&road(s)).unwrap();
    }
    let mut got = Vec::new();
    drain_until(sub.as_mut(), &mut got, 10);
    assert_eq!(seqs(&got), (10..20).collect::<Vec<_>>());
}

/// A burst of exactly `capacity` undrained samples arrives whole; a burst of 10 000 keeps
/// `capacity` of them (the oldest or the newest, per transport) and every lost sample is counted
/// (dropped at the publisher or seen as a `seq` gap by the subscriber).
pub fn large_bursts<H: Harness>(h: &H) {
    let o = h.opener("bursts");
    let cap = h.capacity() as u64;
    let topic = "/conf/bursts";
    let mut publ = o.open_publisher::<RoadInput>(topic).unwrap();
    let mut sub = o.open_subscriber::<RoadInput>(topic).unwrap();
    thread::sleep(h.settle());
    // Up to the queue size: no loss.
    for s in 0..cap {
        publ.publish(&road(s)).unwrap();
    }
    let mut got = Vec::new();
    drain_until(sub.as_mut(), &mut got, cap as usize);
    assert_eq!(seqs(&got), (0..cap).collect::<Vec<_>>());
    assert_eq!(publ.dropped() + sub.missed(), 0);
    // Far beyond it: 10 000 more without draining.
    let burst = 10_000u64;
    let (first, end) = (cap, cap + burst);
    for s in first..end {
        publ.publish(&road(s)).unwrap();
    }
    got.clear();
    drain_until(sub.as_mut(), &mut got, cap as usize);
    let expected: Vec<u64> = match h.overflow() {
        Overflow::KeepOldest => (first..first + cap).collect(),
        Overflow::KeepNewest => (end - cap..end).collect(),
    };
    assert_eq!(seqs(&got), expected);
    // Every sample of the burst is either received or counted as lost.
    assert_eq!(publ.dropped() + sub.missed(), burst - got.len() as u64);
}

/// A second payload type on an open topic is refused at open with `IncompatibleTypes` naming
/// the topic (subscriber and publisher of the wrong type), or, where the transport cannot tell at
/// open ([`Mismatch::NotDelivered`]), never delivered in either direction.
pub fn type_mismatch<H: Harness>(h: &H) {
    match h.mismatch() {
        Mismatch::RefusedAtOpen => type_mismatch_refused(h),
        Mismatch::NotDelivered => type_mismatch_not_delivered(h),
    }
}

fn type_mismatch_refused<H: Harness>(h: &H) {
    let o = h.opener("mismatch");
    let topic = "/conf/mismatch";
    let _publ = o.open_publisher::<RoadInput>(topic).unwrap();
    let expect = |r: Result<(), TransportError>| {
        let err = r.unwrap_err();
        assert!(matches!(err, TransportError::IncompatibleTypes { .. }), "{err:?}");
        assert!(err.to_string().contains(topic), "{err}");
        assert!(err.to_string().contains("Command"), "{err}");
    };
    expect(o.open_subscriber::<Command>(topic).map(|_| ()));
    expect(o.open_publisher::<Command>(topic).map(|_| ()));
    // The right type still opens.
    assert!(o.open_subscriber::<RoadInput>(topic).is_ok());
}

/// Both types publish 10 samples on one topic: the `RoadInput` subscriber gets exactly its own
/// type's 10 (none of the `Command`s), the `Command` subscriber gets nothing at all.
fn type_mismatch_not_delivered<H: Harness>(h: &H) {
    let o = h.opener("mismatch");
    let topic = "/conf/mismatch";
    let mut road_pub = o.open_publisher::<RoadInput>(topic).unwrap();
    let mut road_sub = o.open_subscriber::<RoadInput>(topic).unwrap();
    let mut cmd_pub = o.open_publisher::<Command>(topic).unwrap();
    let mut cmd_sub = o.open_subscriber::<Command>(topic).unwrap();
    thread::sleep(h.settle());
    for s in 0..10 {
        road_pub.publish(&road(s)).unwrap();
        cmd_pub.publish(&Command { seq: 100 + s, u1: 1.0, ..Command::default() }).unwrap();
    }
    let mut got = Vec::new();
    drain_until(road_sub.as_mut(), &mut got, 20);
    assert_eq!(seqs(&got), (0..10).collect::<Vec<_>>(), "a Command arrived as a RoadInput");
    let mut wrong = Vec::new();
    while let Some(c) = cmd_sub.try_recv().unwrap() {
        wrong.push(c.seq);
    }
    assert!(wrong.is_empty(), "a RoadInput arrived as a Command: seqs {wrong:?}");
}
