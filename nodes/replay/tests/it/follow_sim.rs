//! `--follow-sim`: replay feeding a live sim on the sim's time base. The test plays the sim on
//! the in-process bus: recorded road sample j goes out only once state j − lookahead has been
//! seen, samples of ticks the sim has stepped past are skipped, nothing the sim publishes itself
//! (states, status, /clock) is replayed, and the sim's final status ends the replay.

use std::time::Duration;

use crate::common::{payload, write_mcap, ChannelSpec};
use fracsim_msgs::{
    HalfCarState, Message, QuarterCarState, RoadInput, SimStatus, Time, STATUS_FLAG_FINISHED,
};
use fracsim_replay::{Replay, ReplayError, ReplayOptions, StopReason};
use fracsim_transport::config::{TransportConfig, TransportKind};
use fracsim_transport::local::{LocalBus, LocalSubscriber};
use fracsim_transport::ports::Transports;
use fracsim_transport::shutdown::Shutdown;
use fracsim_transport::{Publisher, Subscriber};

const LOOKAHEAD: u64 = 8;
const TICKS: u64 = 200;

fn transports(bus: &LocalBus) -> Transports {
    let cfg = TransportConfig::with_transports(&[TransportKind::Crossbeam]);
    Transports::open("replay_follow", &cfg, Some(bus.clone())).unwrap()
}

fn stamp(k: u64) -> Time {
    Time::from_tick(k, 1_000_000)
}

/// A recording of a half-car run: road 0..TICKS, its states and a final status.
fn recording() -> std::path::PathBuf {
    let channels = [
        ChannelSpec::of::<RoadInput>(RoadInput::TOPIC),
        ChannelSpec::of::<HalfCarState>(HalfCarState::TOPIC),
        ChannelSpec::of::<SimStatus>(SimStatus::TOPIC),
    ];
    let mut messages = Vec::new();
    for k in 0..TICKS {
        let t = 1_000_000 * k;
        messages.push((
            0,
            t,
            payload(&RoadInput { stamp: stamp(k), seq: k, u1: k as f64, ..Default::default() }),
        ));
        messages.push((1, t, payload(&HalfCarState { stamp: stamp(k), seq: k, ..Default::default() })));
    }
    let fin =
        SimStatus { stamp: stamp(TICKS), seq: TICKS, flags: STATUS_FLAG_FINISHED, ..Default::default() };
    messages.push((2, 1_000_000 * TICKS, payload(&fin)));
    write_mcap("follow", &channels, &messages)
}

fn seqs(sub: &mut LocalSubscriber<RoadInput>, wait: Duration) -> Vec<u64> {
    let mut out = Vec::new();
    while let Some(m) = sub.recv_timeout(wait).unwrap() {
        assert_eq!(m.u1, m.seq as f64, "sample {} carries another tick's value", m.seq);
        out.push(m.seq);
    }
    out
}

#[test]
fn recorded_samples_go_out_on_the_live_sims_ticks() {
    let bus = LocalBus::new(1 << 12);
    let mut road = bus.subscriber::<RoadInput>(RoadInput::TOPIC).unwrap();
    let mut replayed_states = bus.subscriber::<HalfCarState>(HalfCarState::TOPIC).unwrap();
    let mut states = bus.publisher::<QuarterCarState>(QuarterCarState::TOPIC).unwrap();
    let mut status = bus.publisher::<SimStatus>(SimStatus::TOPIC).unwrap();
    let options = ReplayOptions { follow: Some(LOOKAHEAD), ..ReplayOptions::default() };
    let path = recording();
    let replay = Replay::open(&path, options, &transports(&bus)).unwrap();
    assert_eq!(replay.topics(), vec![RoadInput::TOPIC], "only the sim's inputs are fed to it");
    let shutdown = Shutdown::manual();
    let player = std::thread::spawn(move || replay.run(&shutdown));
    // No state yet: nothing goes out, whatever the recorded pace.
    assert!(seqs(&mut road, Duration::from_millis(300)).is_empty());
    let state = |seq: u64| QuarterCarState { stamp: stamp(seq), seq, ..Default::default() };
    states.publish(&state(0)).unwrap();
    assert_eq!(seqs(&mut road, Duration::from_millis(200)), (0..=LOOKAHEAD).collect::<Vec<_>>());
    states.publish(&state(1)).unwrap();
    assert_eq!(seqs(&mut road, Duration::from_millis(200)), vec![LOOKAHEAD + 1]);
    // The sim is at tick 100 (the replay stalled, or joined late): 10..=100 are past.
    states.publish(&state(100)).unwrap();
    assert_eq!(seqs(&mut road, Duration::from_millis(200)), (101..=100 + LOOKAHEAD).collect::<Vec<_>>());
    status.publish(&SimStatus { seq: 150, flags: STATUS_FLAG_FINISHED, ..Default::default() }).unwrap();
    let summary = player.join().unwrap().unwrap();
    let _ = std::fs::remove_file(&path);
    assert_eq!(summary.stop, StopReason::SimEnded);
    assert_eq!(summary.followed, Some((Some(100), 100 - LOOKAHEAD - 1)));
    assert_eq!(summary.topic(RoadInput::TOPIC).unwrap().published, 2 * LOOKAHEAD + 2);
    assert!(replayed_states.try_recv().unwrap().is_none(), "a state of the recording was replayed");
}

#[test]
fn following_refuses_topics_the_sim_publishes_itself() {
    let bus = LocalBus::new(16);
    let options = ReplayOptions {
        follow: Some(LOOKAHEAD),
        topics: vec![HalfCarState::TOPIC.to_string()],
        ..ReplayOptions::default()
    };
    let path = recording();
    let opened = Replay::open(&path, options, &transports(&bus));
    let _ = std::fs::remove_file(&path);
    let Err(e) = opened else { panic!("accepted") };
    assert!(matches!(e, ReplayError::Topics { .. }), "{e}");
    assert_eq!(e.exit_code(), 2);
    assert!(e.to_string().contains("/fracsim/half_car/state") && e.to_string().contains("itself"), "{e}");
}
