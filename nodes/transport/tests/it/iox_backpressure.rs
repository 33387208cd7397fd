//! iceoryx2 delivery: back-pressure (lockstep) loses nothing to a slow subscriber and gives up
//! on a stuck one after its timeout, counting the drop; overwrite-oldest (real time) never waits.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use fracsim_msgs::RoadInput;
use fracsim_transport::config::{Iceoryx2Config, IoxDelivery};
use fracsim_transport::iox::IoxNode;
use fracsim_transport::{Publisher, Subscriber};

const TOPIC: &str = "/fracsim/road";

fn node(test: &str, role: &str, delivery: IoxDelivery, buffer: usize, timeout_ms: u64) -> IoxNode {
    let settings = Iceoryx2Config {
        subscriber_buffer: buffer,
        delivery: Some(delivery),
        backpressure_timeout_ms: timeout_ms,
        ..Iceoryx2Config::default()
    };
    let ns = format!("bp-{}-{test}", std::process::id());
    IoxNode::new(&format!("fracsim_bp_{test}_{role}"), &ns, &settings).unwrap()
}

fn road(seq: u64) -> RoadInput {
    RoadInput { seq, u1: seq as f64, ..RoadInput::default() }
}

/// A subscriber attaches to a publisher that appeared after it on its next receive; until then
/// a full queue drops (iceoryx2 never blocks towards a receiver that has not attached).
fn attach(sub: &mut impl Subscriber<RoadInput>) {
    assert_eq!(sub.try_recv().unwrap(), None);
}

fn drain(sub: &mut impl Subscriber<RoadInput>, until: u64) -> Vec<u64> {
    let mut seqs = Vec::new();
    let start = Instant::now();
    while seqs.len() < until as usize && start.elapsed() < Duration::from_secs(20) {
        match sub.try_recv().unwrap() {
            Some(m) => seqs.push(m.seq),
            None => std::thread::sleep(Duration::from_micros(200)),
        }
    }
    seqs
}

#[test]
fn backpressure_loses_nothing_to_a_slow_subscriber() {
    const BUFFER: usize = 8;
    const N: u64 = 2000;
    let sub_node = node("slow", "sub", IoxDelivery::Backpressure, BUFFER, 5000);
    let mut sub = sub_node.subscriber::<RoadInput>(TOPIC).unwrap();
    let pub_node = node("slow", "pub", IoxDelivery::Backpressure, BUFFER, 5000);
    let mut publisher = pub_node.publisher::<RoadInput>(TOPIC).unwrap();
    assert_eq!(publisher.delivery(), IoxDelivery::Backpressure);
    attach(&mut sub);
    let sent = Arc::new(AtomicU64::new(0));
    let sent_in_thread = Arc::clone(&sent);
    let writer = std::thread::spawn(move || {
        for seq in 0..N {
            publisher.publish(&road(seq)).unwrap();
            sent_in_thread.store(seq + 1, Ordering::Release);
        }
        publisher.dropped()
    });
    // Nobody reads yet: the writer can get at most one queue ahead, however fast it runs.
    std::thread::sleep(Duration::from_millis(200));
    let ahead = sent.load(Ordering::Acquire);
    assert!(ahead <= BUFFER as u64, "publisher ran {ahead} samples ahead of an {BUFFER}-deep queue");
    let seqs = drain(&mut sub, N);
    let dropped = writer.join().unwrap();
    assert_eq!(seqs, (0..N).collect::<Vec<_>>(), "every sample, in order");
    assert_eq!((sub.missed(), dropped), (0, 0));
}

#[test]
fn backpressure_gives_up_on_a_stuck_subscriber_and_counts() {
    // Stuck: attached, then never reads again (a stopped process not yet cleaned up).
    const BUFFER: usize = 4;
    const TIMEOUT_MS: u64 = 50;
    let sub_node = node("stuck", "sub", IoxDelivery::Backpressure, BUFFER, TIMEOUT_MS);
    let mut sub = sub_node.subscriber::<RoadInput>(TOPIC).unwrap();
    let pub_node = node("stuck", "pub", IoxDelivery::Backpressure, BUFFER, TIMEOUT_MS);
    let mut publisher = pub_node.publisher::<RoadInput>(TOPIC).unwrap();
    attach(&mut sub);
    let start = Instant::now();
    for seq in 0..BUFFER as u64 + 2 {
        publisher.publish(&road(seq)).unwrap();
    }
    // The two samples beyond the queue each waited the whole timeout, then were dropped.
    assert!(start.elapsed() >= Duration::from_millis(2 * TIMEOUT_MS), "{:?}", start.elapsed());
    assert_eq!(publisher.dropped(), 2);
    assert_eq!(drain(&mut sub, BUFFER as u64), (0..BUFFER as u64).collect::<Vec<_>>());
    assert_eq!(sub.try_recv().unwrap(), None);
}

#[test]
fn overwrite_oldest_never_waits_and_keeps_the_newest() {
    const BUFFER: usize = 8;
    let sub_node = node("ovw", "sub", IoxDelivery::OverwriteOldest, BUFFER, 5000);
    let mut sub = sub_node.subscriber::<RoadInput>(TOPIC).unwrap();
    let pub_node = node("ovw", "pub", IoxDelivery::OverwriteOldest, BUFFER, 5000);
    let mut publisher = pub_node.publisher::<RoadInput>(TOPIC).unwrap();
    for seq in 0..100 {
        publisher.publish(&road(seq)).unwrap();
    }
    assert_eq!(drain(&mut sub, BUFFER as u64), (100 - BUFFER as u64..100).collect::<Vec<_>>());
    assert_eq!(publisher.dropped(), 0, "overwriting is not a publisher drop");
}

#[test]
fn the_creator_fixes_the_overflow_and_others_still_connect() {
    // A real-time node created the service; a lockstep node opens it without an error and is
    // told its publisher overwrites.
    let first = node("mixed", "first", IoxDelivery::OverwriteOldest, 8, 5000);
    let mut sub = first.subscriber::<RoadInput>(TOPIC).unwrap();
    let second = node("mixed", "second", IoxDelivery::Backpressure, 8, 5000);
    let mut publisher = second.publisher::<RoadInput>(TOPIC).unwrap();
    assert_eq!(publisher.delivery(), IoxDelivery::OverwriteOldest);
    for seq in 0..20 {
        publisher.publish(&road(seq)).unwrap();
    }
    assert_eq!(drain(&mut sub, 8), (12..20).collect::<Vec<_>>());
    // And the other way round: a back-pressure service opened by a default node.
    let third = node("mixed2", "first", IoxDelivery::Backpressure, 8, 5000);
    let _sub = third.subscriber::<RoadInput>(TOPIC).unwrap();
    let fourth = node("mixed2", "second", IoxDelivery::OverwriteOldest, 8, 5000);
    let publisher = fourth.publisher::<RoadInput>(TOPIC).unwrap();
    assert_eq!(publisher.delivery(), IoxDelivery::OverwriteOldest);
}
