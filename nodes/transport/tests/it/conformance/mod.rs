//! One conformance suite for every transport. A transport joins by implementing [`Harness`] and
//! calling each `pub fn` below from a `#[test]` (see `conformance_iox.rs`). Every test opens its
//! own topic (and the harness its own namespace), so the tests run in parallel.

use std::thread;
use std::time::{Duration, Instant};

use fracsim_msgs::{Command, RoadInput};
use fracsim_transport::clock::{FixedRateClock, OverrunPolicy, SystemClock};
use fracsim_transport::ports::PortOpener;
use fracsim_transport::{unix_time_ns, Publisher, Subscriber, TransportError};

/// Which samples a subscriber keeps when a burst exceeds its queue.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[allow(dead_code)] // each test binary constructs only its transport's variant
pub enum Overflow {
    /// The first `capacity` samples are kept, later ones dropped at the publisher (crossbeam).
    RefuseNewest,
    /// The newest `capacity` samples are kept, older ones overwritten (iceoryx2 safe overflow).
    OverwriteOldest,
    /// Several queues in a row each keep their newest samples while threads drain them
    /// concurrently (ROS 2: publisher queue → best-effort DDS writer history → reader channel),
    /// so which samples in the middle survive depends on scheduling. The newest sample always
    /// arrives, and the subscriber counts every lost one as a `seq` gap.
    Interleaved,
}

/// What a transport under test provides.
pub trait Harness {
    /// The transport's port opener.
    type Opener: PortOpener;
    /// A fresh opener isolated from every other test (own namespace / bus).
    fn opener(&self, test: &str) -> Self::Opener;
    /// Samples a burst may hold and still arrive whole (the smallest queue on the way).
    fn capacity(&self) -> usize;
    /// What a burst beyond capacity keeps.
    fn overflow(&self) -> Overflow;
    /// How long to wait after opening ports before the first sample (discovery), if at all.
    fn settle(&self) -> Duration {
        Duration::ZERO
    }
    /// Whether a late subscriber gets exactly the samples published after it joined. `false`
    /// where publishing is asynchronous (ROS 2: a writer thread sends what `publish` queued, so
    /// samples published just before the join may still reach the new reader).
    fn late_join_is_exact(&self) -> bool {
        true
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

/// Publishes `range` in chunks of half the harness capacity, draining into `got` after each
/// chunk until it has arrived (so no queue on the way ever overflows).
fn publish_chunked<H: Harness, P, S>(
    h: &H,
    publ: &mut P,
    sub: &mut S,
    range: std::ops::Range<u64>,
    got: &mut Vec<RoadInput>,
) where
    P: Publisher<RoadInput> + ?Sized,
    S: Subscriber<RoadInput> + ?Sized,
{
    let chunk = (h.capacity() / 2).max(1) as u64;
    let mut seq = range.start;
    while seq < range.end {
        let end = (seq + chunk).min(range.end);
        for s in seq..end {
            publ.publish(&road(s)).unwrap();
        }
        let want = got.len() + (end - seq) as usize;
        seq = end;
        drain_until(sub, got, want);
    }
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
    let mut got = Vec::with_capacity(total as usize);
    publish_chunked(h, publ.as_mut(), sub.as_mut(), 0..total, &mut got);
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
    let s = seqs(&got);
    let lost: Vec<u64> = (0..n).filter(|q| s.binary_search(q).is_err()).collect();
    eprintln!(
        "1 kHz for {n} ticks: received {}, lost {lost:?}, missed {}, dropped {dropped}",
        s.len(),
        sub.missed()
    );
    assert_eq!(s, (0..n).collect::<Vec<_>>());
    assert_eq!((dropped, sub.missed()), (0, 0));
}

/// Expected late-joiner behaviour (volatile, like ROS 2's default durability and iceoryx2 with
/// history 0): a subscriber that joins (and, for DDS, has matched) after samples 0..10 were
/// published gets every sample from 10 on, nothing lost, and none of 0..10 — or, where
/// publishing is asynchronous, at most a tail of them still in flight at the join.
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
    let mut got = Vec::new();
    publish_chunked(h, publ.as_mut(), sub.as_mut(), 10..20, &mut got);
    // Anything still in flight from before the join would show up here.
    thread::sleep(Duration::from_millis(50));
    drain(sub.as_mut(), &mut got);
    let s = seqs(&got);
    if h.late_join_is_exact() {
        assert_eq!(s, (10..20).collect::<Vec<_>>());
    } else {
        // Whatever of 0..10 was still in flight may arrive, but from the first sample on the
        // stream is whole and in order, and every sample after the join is there.
        let first = s.first().copied().unwrap_or(u64::MAX);
        assert!(first <= 10, "{s:?}");
        assert_eq!(s, (first..20).collect::<Vec<_>>());
    }
    assert_eq!(sub.missed(), 0, "the join is not a gap: the first sample seen starts the count");
}

/// A burst of exactly `capacity` undrained samples arrives whole; a burst of 10 000 keeps
/// `capacity` of them (the oldest or the newest, per transport) and every lost sample is counted
/// once (dropped at the publisher or seen as a `seq` gap by the subscriber). For
/// [`Overflow::Interleaved`] the survivors are some increasing subset ending with the
/// newest sample, and the subscriber's gaps count every other one.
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
    let expected: Vec<u64> = match h.overflow() {
        Overflow::RefuseNewest => (first..first + cap).collect(),
        Overflow::OverwriteOldest => (end - cap..end).collect(),
        Overflow::Interleaved => return bursts_interleaved(publ.as_ref(), sub.as_mut(), first..end),
    };
    drain_until(sub.as_mut(), &mut got, cap as usize);
    assert_eq!(seqs(&got), expected);
    // Every sample of the burst is either received or counted as lost.
    assert_eq!(publ.dropped() + sub.missed(), burst - got.len() as u64);
}

/// The tail of [`large_bursts`] for [`Overflow::Interleaved`]: drain until the newest
/// sample of `burst` arrived, then check the accounting.
fn bursts_interleaved<P, S>(publ: &P, sub: &mut S, burst: std::ops::Range<u64>)
where
    P: Publisher<RoadInput> + ?Sized,
    S: Subscriber<RoadInput> + ?Sized,
{
    let newest = burst.end - 1;
    let mut got = Vec::new();
    let limit = Instant::now() + Duration::from_secs(5);
    while got.last().is_none_or(|m: &RoadInput| m.seq < newest) && Instant::now() < limit {
        if let Some(m) = sub.recv_timeout(Duration::from_millis(10)).unwrap() {
            got.push(m);
        }
    }
    let s = seqs(&got);
    let sent = burst.end - burst.start;
    let (received, missed, dropped) = (s.len() as u64, sub.missed(), publ.dropped());
    eprintln!("burst of {sent}: received {received}, missed (seq gaps) {missed}, dropped at the publisher {dropped}");
    assert_eq!(s.last(), Some(&newest), "the newest sample of the burst must arrive");
    assert!(s.windows(2).all(|w| w[0] < w[1]), "out of order or duplicated");
    assert!(s.first().is_some_and(|&f| f >= burst.start), "a sample from before the burst");
    // Each sample is received or counted as a gap, exactly once.
    assert_eq!(received + missed, sent);
    // The burst overflowed, and the publisher's own drops are among the gaps.
    assert!(missed > 0 && dropped <= missed, "missed {missed}, dropped at the publisher {dropped}");
}

/// A second payload type on an open topic is refused at open with `IncompatibleTypes` naming
/// the topic and our type (subscriber and publisher of the wrong type); the right type still
/// opens.
pub fn type_mismatch<H: Harness>(h: &H) {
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

/// Every received sample carries its send time, and it lies between the system clock just before
/// `publish` and just after the sample was received (same host, same clock). No tolerance: the
/// transports stamp at or after `publish` is called (ROS 2: RTPS time, 2^-32 s ≈ 0.23 ns
/// resolution, stamped at the DDS write, microseconds after `publish`).
pub fn send_times<H: Harness>(h: &H) {
    let o = h.opener("send_times");
    let topic = "/conf/send_times";
    let mut publ = o.open_publisher::<RoadInput>(topic).unwrap();
    let mut sub = o.open_subscriber::<RoadInput>(topic).unwrap();
    thread::sleep(h.settle());
    let n = 50u64;
    let mut latencies_ns = Vec::with_capacity(n as usize);
    for seq in 0..n {
        let before = unix_time_ns();
        publ.publish(&road(seq)).unwrap();
        let limit = Instant::now() + Duration::from_secs(2);
        let timed = loop {
            if let Some(t) = sub.try_recv_timed().unwrap() {
                break t;
            }
            assert!(Instant::now() < limit, "sample {seq} did not arrive");
            thread::yield_now();
        };
        let after = unix_time_ns();
        assert_eq!(timed.msg, road(seq));
        let sent = timed.send_time_ns.expect("the transport must carry a send time");
        assert!(before <= sent && sent <= after, "sent {sent} outside [{before}, {after}]");
        latencies_ns.push(after - sent);
    }
    latencies_ns.sort_unstable();
    eprintln!(
        "send → receive (µs): median {:.1}, max {:.1}",
        latencies_ns[latencies_ns.len() / 2] as f64 / 1e3,
        latencies_ns[latencies_ns.len() - 1] as f64 / 1e3
    );
}
