//! In-process delivery: with back-pressure a publisher loses nothing to a slow subscriber and
//! gives up on a stuck one after its timeout, counting the drop; without, a full channel drops
//! at once.

use std::time::{Duration, Instant};

use fracsim_msgs::RoadInput;
use fracsim_transport::local::LocalBus;
use fracsim_transport::{Publisher, Subscriber};

const TOPIC: &str = "/fracsim/road";
const CAPACITY: usize = 4;

fn road(seq: u64) -> RoadInput {
    RoadInput { seq, u1: seq as f64, ..RoadInput::default() }
}

#[test]
fn backpressure_loses_nothing_to_a_slow_subscriber() {
    let bus = LocalBus::new(CAPACITY).with_backpressure(Duration::from_secs(5));
    let mut sub = bus.subscriber::<RoadInput>(TOPIC).unwrap();
    let mut publ = bus.publisher::<RoadInput>(TOPIC).unwrap();
    let writer = std::thread::spawn(move || {
        for seq in 0..200 {
            publ.publish(&road(seq)).unwrap();
        }
        publ.dropped()
    });
    let mut seqs = Vec::new();
    while seqs.len() < 200 {
        if let Some(m) = sub.recv_timeout(Duration::from_secs(5)).unwrap() {
            seqs.push(m.seq);
        }
        // Slower than the writer: its channel of 4 is full most of the time.
        std::thread::sleep(Duration::from_micros(200));
    }
    assert_eq!(writer.join().unwrap(), 0, "nothing dropped");
    assert_eq!(seqs, (0..200).collect::<Vec<_>>());
    assert_eq!(sub.missed(), 0);
}

#[test]
fn backpressure_gives_up_on_a_stuck_subscriber_after_its_timeout_and_counts() {
    let timeout = Duration::from_millis(30);
    let bus = LocalBus::new(CAPACITY).with_backpressure(timeout);
    let _stuck = bus.subscriber::<RoadInput>(TOPIC).unwrap();
    let mut publ = bus.publisher::<RoadInput>(TOPIC).unwrap();
    for seq in 0..CAPACITY as u64 {
        publ.publish(&road(seq)).unwrap();
    }
    assert_eq!(publ.dropped(), 0);
    let start = Instant::now();
    publ.publish(&road(CAPACITY as u64)).unwrap();
    assert!(start.elapsed() >= timeout, "waited {:?} for room", start.elapsed());
    assert_eq!(publ.dropped(), 1);
}

#[test]
fn without_backpressure_a_full_channel_drops_at_once() {
    let bus = LocalBus::new(CAPACITY);
    let mut sub = bus.subscriber::<RoadInput>(TOPIC).unwrap();
    let mut publ = bus.publisher::<RoadInput>(TOPIC).unwrap();
    for seq in 0..10 {
        publ.publish(&road(seq)).unwrap();
    }
    assert_eq!(publ.dropped(), 6);
    let got: Vec<u64> = std::iter::from_fn(|| sub.try_recv().unwrap()).map(|m| m.seq).collect();
    assert_eq!(got, [0, 1, 2, 3], "the older samples are kept");
}
