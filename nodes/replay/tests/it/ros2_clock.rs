//! Over ROS 2 (two DDS participants in this process, a domain of this test's own): replay
//! publishes the states typed on their topic and `/clock` derived from their header stamps.

use std::time::{Duration, Instant};

use crate::common::{payload, write_mcap, ChannelSpec};
use fracsim_msgs::{Clock, Message, MsdState, Time, CLOCK_TOPIC};
use fracsim_replay::{Rate, Replay, ReplayOptions, StopReason};
use fracsim_transport::config::{TransportConfig, TransportKind};
use fracsim_transport::ports::Transports;
use fracsim_transport::ros2::{Ros2Node, TopicQos};
use fracsim_transport::shutdown::Shutdown;
use fracsim_transport::Subscriber;

/// States in the recording: 0.5 s at 1 kHz.
const STATES: u64 = 501;
/// Best-effort over loopback loses samples only when a VM stall (up to ~28 ms here, DESIGN §8)
/// overflows a queue; 90 % tolerates a few stalls and still fails a stream that loses a tenth.
const MIN_FRACTION: f64 = 0.90;

/// Fraction of the `/clock` samples that must arrive (keep-last 1, see below).
const CLOCK_MIN_FRACTION: f64 = 0.5;

/// A DDS domain no other process holds (tests run in parallel processes).
fn domain() -> u16 {
    fracsim_transport::ros2::claim_domain().expect("a free DDS domain")
}

#[test]
fn states_and_a_clock_from_their_stamps_reach_a_ros2_subscriber() {
    let stamp = |k: u64| Time::from_tick(k, 1_000_000);
    let states: Vec<MsdState> = (0..STATES)
        .map(|k| MsdState { stamp: stamp(k), seq: k, y: 0.01 * k as f64, dy: 1.0, u: -2.0, r: 1.0 })
        .collect();
    let messages: Vec<(usize, u64, Vec<u8>)> =
        states.iter().map(|m| (0, 5_000_000_000 + m.seq * 1_000_000, payload(m))).collect();
    let path = write_mcap("ros2", &[ChannelSpec::of::<MsdState>(MsdState::TOPIC)], &messages);

    let dom = domain();
    let listener = Ros2Node::with_domain("replay_test_listener", dom).unwrap();
    let clock_sub = listener.create_subscriber::<Clock>(CLOCK_TOPIC, TopicQos::CLOCK, 4096).unwrap();
    let mut state_sub =
        listener.create_subscriber::<MsdState>(MsdState::TOPIC, TopicQos::STATE, 4096).unwrap();
    let cfg = TransportConfig::with_transports(&[TransportKind::Ros2]);
    let node = Ros2Node::with_domain("replay_test", dom).unwrap();
    let transports = Transports::with_ros2("replay_test", &cfg, None, Some(node)).unwrap();
    let replay = Replay::open(
        &path,
        ReplayOptions { rate: Rate::Factor(1.0), ..ReplayOptions::default() },
        &transports,
    )
    .unwrap();
    assert_eq!(replay.topics(), [MsdState::TOPIC, CLOCK_TOPIC]);
    // Volatile DDS: wait for discovery so nothing is published before the readers match.
    assert!(clock_sub.wait_for_publishers(1, Duration::from_secs(15)), "/clock matched");
    assert!(state_sub.wait_for_publishers(1, Duration::from_secs(15)), "state matched");
    let summary = replay.run(&Shutdown::manual()).unwrap();
    assert_eq!(summary.stop, StopReason::Finished);
    let clock_count = summary.topic(CLOCK_TOPIC).map(|t| (t.published, t.derived));
    // Every state advances the stamp by 1 ms: one clock sample per state.
    assert_eq!(clock_count, Some((STATES, true)));
    eprintln!("{summary}");

    let mut clocks = Vec::new();
    let mut got_states = Vec::new();
    let end = Instant::now() + Duration::from_secs(5);
    while Instant::now() < end {
        let mut idle = true;
        while let Some(c) = clock_sub.poll_next_unsequenced().unwrap() {
            clocks.push(c.clock);
            idle = false;
        }
        while let Some(s) = state_sub.try_recv().unwrap() {
            got_states.push(s);
            idle = false;
        }
        if idle && clocks.len() as u64 == STATES && got_states.len() as u64 == STATES {
            break;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    eprintln!("received {} of {STATES} clocks, {} of {STATES} states", clocks.len(), got_states.len());
    // /clock is keep-last 1 (DESIGN §6): it promises the newest time, not every sample, and its
    // one-deep DDS writer history loses samples a stalled DDS thread did not send in time
    // (measured: 445 of 501). Half of them, and the end of the run, must arrive.
    assert!(clocks.len() as f64 >= CLOCK_MIN_FRACTION * STATES as f64, "{} clocks", clocks.len());
    assert!(clocks.last().is_some_and(|c| c.as_nanos() >= 450_000_000), "last clock {:?}", clocks.last());
    assert!(got_states.len() as f64 >= MIN_FRACTION * STATES as f64, "{} states", got_states.len());
    // Clock = the states' stamps, strictly increasing, ending at the last state's (0.5 s).
    assert!(clocks.windows(2).all(|w| w[0] < w[1]), "clock not increasing");
    assert!(clocks.iter().all(|c| c.as_nanos() % 1_000_000 == 0 && c.as_nanos() <= 500_000_000));
    assert!(got_states.iter().all(|s| *s == states[s.seq() as usize]), "states decoded exactly");
    // Rate 1: 0.5 s of log time took 0.5 s of wall time; the host's sleep and VM stalls can make
    // individual messages late, but deadlines are absolute, so the pass as a whole is within a
    // stall (≤ 30 ms) of 0.5 s.
    assert!((summary.wall_s - 0.5).abs() < 0.03, "wall {}", summary.wall_s);
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn a_recorded_clock_is_played_as_recorded_and_no_second_one_is_derived() {
    // States stamped 0..0.2 s; the recorded /clock runs 7 s ahead of them, so a clock derived
    // from the state stamps (< 1 s) would be told apart from the recorded one (≥ 7 s).
    const N: u64 = 201;
    const OFFSET_NS: u64 = 7_000_000_000;
    let stamp = |k: u64| Time::from_tick(k, 1_000_000);
    let mut messages: Vec<(usize, u64, Vec<u8>)> = Vec::new();
    for k in 0..N {
        let log = 5_000_000_000 + k * 1_000_000;
        let state = MsdState { stamp: stamp(k), seq: k, y: k as f64, ..MsdState::default() };
        messages.push((0, log, payload(&state)));
        messages.push((1, log + 1, payload(&Clock { clock: Time::from_nanos(OFFSET_NS + k * 1_000_000) })));
    }
    let channels = [ChannelSpec::of::<MsdState>(MsdState::TOPIC), ChannelSpec::of::<Clock>(CLOCK_TOPIC)];
    let path = write_mcap("ros2-recorded-clock", &channels, &messages);

    let dom = domain();
    let listener = Ros2Node::with_domain("replay_test_clock_listener", dom).unwrap();
    let clock_sub = listener.create_subscriber::<Clock>(CLOCK_TOPIC, TopicQos::CLOCK, 4096).unwrap();
    let cfg = TransportConfig::with_transports(&[TransportKind::Ros2]);
    let node = Ros2Node::with_domain("replay_test_rec_clock", dom).unwrap();
    let transports = Transports::with_ros2("replay_test_rec_clock", &cfg, None, Some(node)).unwrap();
    let options = ReplayOptions { rate: Rate::Factor(1.0), ..ReplayOptions::default() };
    let replay = Replay::open(&path, options, &transports).unwrap();
    // The recorded channel, once: no derived /clock appended.
    assert_eq!(replay.topics(), [MsdState::TOPIC, CLOCK_TOPIC]);
    assert!(clock_sub.wait_for_publishers(1, Duration::from_secs(15)), "/clock matched");
    // Exactly one /clock writer in the graph (DESIGN §3).
    std::thread::sleep(Duration::from_millis(300));
    assert_eq!(clock_sub.matched_publishers(), 1);
    let summary = replay.run(&Shutdown::manual()).unwrap();
    let clock = summary.topic(CLOCK_TOPIC).unwrap();
    assert_eq!((clock.published, clock.derived), (N, false));
    let mut clocks = Vec::new();
    let end = Instant::now() + Duration::from_secs(3);
    while Instant::now() < end && (clocks.len() as u64) < N {
        while let Some(c) = clock_sub.poll_next_unsequenced().unwrap() {
            clocks.push(c.clock.as_nanos());
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    eprintln!("received {} of {N} recorded clocks", clocks.len());
    // Keep-last 1 may lose some (see above); every one that arrives is a recorded value.
    assert!(clocks.len() as f64 >= CLOCK_MIN_FRACTION * N as f64, "{} clocks", clocks.len());
    assert!(
        clocks.iter().all(|&c| c >= OFFSET_NS && (c - OFFSET_NS).is_multiple_of(1_000_000)),
        "{clocks:?}"
    );
    assert!(clocks.windows(2).all(|w| w[0] < w[1]));
    std::fs::remove_file(&path).unwrap();
}
