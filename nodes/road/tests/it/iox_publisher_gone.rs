//! The question behind road's and controller's exit (issue: do they lose their last samples?):
//! a publisher sends its last samples and is dropped at once, as a node does when it exits
//! right after the sim's final status. Does an iceoryx2 subscriber that drains afterwards still
//! get them? Measured with two iceoryx2 nodes in this process (the node's drop is what a clean
//! process exit runs), once for a subscriber that had already received from the publisher (the
//! recorder's situation: road and controller publish from their first tick on) and once for
//! one that had not (the sim's final-status case that made it linger).

use std::time::{Duration, Instant};

use fracsim_msgs::{Message, RoadInput, Time};
use fracsim_transport::config::Iceoryx2Config;
use fracsim_transport::iox::IoxNode;
use fracsim_transport::ports::PortMessage;
use fracsim_transport::{Publisher, Subscriber};

/// Samples sent just before the publisher goes away.
const LAST_SAMPLES: u64 = 50;
/// Queue deep enough for every sample of the test: nothing may be lost to overflow.
const SUBSCRIBER_BUFFER: usize = 256;
/// How long the subscriber drains after the publisher is gone.
const DRAIN_MS: u64 = 200;

fn settings(tag: &str) -> Iceoryx2Config {
    Iceoryx2Config {
        subscriber_buffer: SUBSCRIBER_BUFFER,
        file_prefix: Some(format!("fxgone{}{tag}_", std::process::id())),
        ..Iceoryx2Config::default()
    }
}

fn sample(seq: u64) -> RoadInput {
    let mut m = RoadInput { u1: seq as f64, ..RoadInput::default() };
    m.set_header(Time::from_tick(seq, 1_000_000), seq);
    m
}

/// Every seq received within `DRAIN_MS`.
fn drain(sub: &mut dyn Subscriber<RoadInput>) -> Vec<u64> {
    let mut got = Vec::new();
    let start = Instant::now();
    while start.elapsed() < Duration::from_millis(DRAIN_MS) {
        if let Some(m) = sub.recv_timeout(Duration::from_millis(5)).unwrap() {
            got.push(m.seq);
        }
    }
    got
}

/// Sends seq 0 (and, if `connect`, waits until the subscriber has received it), then seqs
/// 1..=LAST_SAMPLES, drops the publisher and its node, and returns what the subscriber drains.
fn last_samples_after_publisher_left(tag: &str, connect: bool) -> Vec<u64> {
    let cfg = settings(tag);
    let ns = format!("gone{tag}");
    let sub_node = IoxNode::new("fracsim_test_recorder", &ns, &cfg).unwrap();
    let mut sub = RoadInput::iox_subscriber(&sub_node, RoadInput::TOPIC).unwrap();
    let pub_node = IoxNode::new("fracsim_test_road", &ns, &cfg).unwrap();
    let mut publisher = RoadInput::iox_publisher(&pub_node, RoadInput::TOPIC).unwrap();
    publisher.publish(&sample(0)).unwrap();
    let mut got = Vec::new();
    if connect {
        let first = sub.recv_timeout(Duration::from_secs(2)).unwrap();
        assert_eq!(first.map(|m| m.seq), Some(0), "the subscriber never received seq 0");
        got.push(0);
    }
    for seq in 1..=LAST_SAMPLES {
        publisher.publish(&sample(seq)).unwrap();
    }
    drop(publisher);
    drop(pub_node);
    got.extend(drain(&mut sub));
    drop(sub);
    drop(sub_node);
    fracsim_transport::iox::remove_prefix_files(cfg.file_prefix.as_deref().unwrap_or_default());
    got
}

#[test]
fn a_connected_subscriber_gets_every_sample_of_a_publisher_that_has_left() {
    let got = last_samples_after_publisher_left("c", true);
    eprintln!("connected subscriber: {} of {} samples after the publisher left", got.len(), LAST_SAMPLES + 1);
    // Exact: the queue holds all of them, so anything missing was lost with the publisher.
    assert_eq!(got, (0..=LAST_SAMPLES).collect::<Vec<_>>());
}

#[test]
fn a_subscriber_that_never_received_gets_nothing_once_the_publisher_has_left() {
    let got = last_samples_after_publisher_left("n", false);
    eprintln!(
        "unconnected subscriber: {} of {} samples after the publisher left",
        got.len(),
        LAST_SAMPLES + 1
    );
    // The reason the sim lingers after its final status (nodes/sim, sim.linger_ms).
    assert!(got.is_empty(), "{got:?}");
}
