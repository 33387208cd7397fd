//! Replay decodes every message type from a file written with the mcap crate and publishes it
//! typed on its topic (over the in-process bus), on deadlines that do not drift, and rejects bad
//! recordings naming the file, topic and value.

use std::time::Duration;

use crate::common::{payload, write_mcap, ChannelSpec};
use fracsim_msgs::{
    BagleyTorvikState, Clock, Command, DacOutput, FaultStatus, HalfCarState, Message, MsdState,
    ParameterChange, QuarterCarState, Reference, RoadInput, RosMessage, SimStatus, ThirdOrderState, Time,
    VdpState, CLOCK_TOPIC, PARAMETER_NODE_ROAD,
};
use fracsim_replay::outlets::PLAYABLE_TYPES;
use fracsim_replay::recording::decode_cdr;
use fracsim_replay::{Rate, Recording, Replay, ReplayError, ReplayOptions, StopReason, EXIT_INPUT};
use fracsim_transport::clock::MockClock;
use fracsim_transport::config::{TransportConfig, TransportKind};
use fracsim_transport::local::LocalBus;
use fracsim_transport::ports::Transports;
use fracsim_transport::shutdown::Shutdown;
use fracsim_transport::Subscriber;

fn bus_transports(bus: &LocalBus) -> Transports {
    let cfg = TransportConfig::with_transports(&[TransportKind::Crossbeam]);
    Transports::open("replay_test", &cfg, Some(bus.clone())).unwrap()
}

fn stamp(k: u64) -> Time {
    Time::from_tick(k, 1_000_000)
}

/// One message of every type, with every field distinct (so a field decoded in the wrong place
/// or with the wrong width shows up).
struct Samples {
    half_car: HalfCarState,
    quarter_car: QuarterCarState,
    msd: MsdState,
    vdp: VdpState,
    dac: DacOutput,
    third_order: ThirdOrderState,
    bagley_torvik: BagleyTorvikState,
    road: RoadInput,
    reference: Reference,
    command: Command,
    status: SimStatus,
    faults: FaultStatus,
    parameter: ParameterChange,
}

fn samples() -> Samples {
    Samples {
        half_car: HalfCarState {
            stamp: stamp(1),
            seq: 1,
            y_c: 0.1,
            phi: -0.2,
            y1: 0.3,
            y2: -0.4,
            dy_c: 0.5,
            dphi: -0.6,
            dy1: 0.7,
            dy2: -0.8,
            ddy_c: 0.9,
            u1: -1.0,
            u2: 1.1,
            f1: -1.2,
            f2: 1.3,
        },
        quarter_car: QuarterCarState {
            stamp: stamp(2),
            seq: 2,
            z_s: 2.1,
            z_u: -2.2,
            dz_s: 2.3,
            dz_u: -2.4,
            ddz_s: 2.5,
            u: -2.6,
            f: 2.7,
        },
        msd: MsdState { stamp: stamp(3), seq: 3, y: 3.1, dy: -3.2, u: 3.3, r: -3.4 },
        vdp: VdpState { stamp: stamp(4), seq: 4, x: 4.1, y: -4.2 },
        dac: DacOutput {
            stamp: stamp(5),
            seq: 5,
            code_x: 4095,
            code_y: 17,
            volts_x: 3.3,
            volts_y: 0.01,
            clipped: 7,
        },
        third_order: ThirdOrderState { stamp: stamp(6), seq: 6, x: 6.1, dx: -6.2, ddx: 6.3 },
        bagley_torvik: BagleyTorvikState { stamp: stamp(6), seq: 6, y: 6.4, dy: -6.5, ddy: 6.6, f: -6.7 },
        road: RoadInput { stamp: stamp(7), seq: 7, u1: 7.1, u2: -7.2, du1: 7.3, du2: -7.4 },
        reference: Reference { stamp: stamp(8), seq: 8, r: 8.1 },
        command: Command { stamp: stamp(9), seq: 9, u1: 9.1, u2: -9.2 },
        status: SimStatus {
            stamp: stamp(10),
            seq: 10,
            overruns: 11,
            lateness_p50_us: 12.5,
            lateness_p99_us: 13.5,
            lateness_max_us: 14.5,
            step_cost_us: 0.25,
            rtf: 1.5,
            stale_inputs: 15,
            dropped: 16,
            flags: 3,
            road_age_p50: 17,
            road_age_p99: -18,
            road_age_max: 19,
            road_held: 20,
            road_late: 21,
            road_lost: 22,
            road_resumed: 23,
            command_age_p50: -24,
            command_age_p99: 25,
            command_age_max: -26,
            command_held: 27,
            command_late: 28,
            command_lost: 29,
            command_resumed: 30,
            reference_age_p50: 31,
            reference_age_p99: -32,
            reference_age_max: 33,
            reference_held: 34,
            reference_late: 35,
            reference_lost: 36,
            reference_resumed: 37,
            dropped_state: 38,
            dropped_measured_state: 39,
            dropped_dac: 40,
            dropped_status: 41,
            dropped_fault_status: 42,
            dropped_clock: 43,
        },
        faults: FaultStatus {
            stamp: stamp(11),
            seq: 11,
            road_dropped: 41,
            road_delayed: 42,
            road_stuck: 43,
            road_noisy: 44,
            command_dropped: 45,
            command_delayed: 46,
            command_stuck: 47,
            command_noisy: 48,
            command_saturated: 49,
            command_rate_limited: 50,
            state_dropped: 51,
            state_delayed: 52,
            state_stuck: 53,
            state_noisy: 54,
        },
        parameter: ParameterChange::new(PARAMETER_NODE_ROAD, "speed_kmh", &[30.0], stamp(12), 12),
    }
}

fn expect_one<M: Message>(sub: &mut impl Subscriber<M>, want: &M) {
    let got = sub.try_recv().unwrap();
    assert_eq!(got.as_ref(), Some(want), "{}", M::ROS_TYPE);
    assert_eq!(sub.try_recv().unwrap(), None, "{}: exactly one", M::ROS_TYPE);
}

#[test]
fn every_type_is_decoded_and_published_typed_on_its_topic() {
    let s = samples();
    let clock = Clock { clock: stamp(42) };
    let channels = vec![
        ChannelSpec::of::<HalfCarState>(HalfCarState::TOPIC),
        ChannelSpec::of::<QuarterCarState>(QuarterCarState::TOPIC),
        ChannelSpec::of::<MsdState>(MsdState::TOPIC),
        ChannelSpec::of::<VdpState>(VdpState::TOPIC),
        ChannelSpec::of::<DacOutput>(DacOutput::TOPIC),
        ChannelSpec::of::<ThirdOrderState>(ThirdOrderState::TOPIC),
        ChannelSpec::of::<BagleyTorvikState>(BagleyTorvikState::TOPIC),
        ChannelSpec::of::<RoadInput>(RoadInput::TOPIC),
        ChannelSpec::of::<Reference>(Reference::TOPIC),
        ChannelSpec::of::<Command>(Command::TOPIC),
        ChannelSpec::of::<SimStatus>(SimStatus::TOPIC),
        ChannelSpec::of::<FaultStatus>(FaultStatus::TOPIC),
        ChannelSpec::of::<ParameterChange>(ParameterChange::TOPIC),
        ChannelSpec::of::<Clock>(CLOCK_TOPIC),
    ];
    let messages = vec![
        (0, 1_000, payload(&s.half_car)),
        (1, 2_000, payload(&s.quarter_car)),
        (2, 3_000, payload(&s.msd)),
        (3, 4_000, payload(&s.vdp)),
        (4, 5_000, payload(&s.dac)),
        (5, 6_000, payload(&s.third_order)),
        (6, 6_500, payload(&s.bagley_torvik)),
        (7, 7_000, payload(&s.road)),
        (8, 8_000, payload(&s.reference)),
        (9, 9_000, payload(&s.command)),
        (10, 10_000, payload(&s.status)),
        (11, 10_500, payload(&s.faults)),
        (12, 10_700, payload(&s.parameter)),
        (13, 11_000, payload(&clock)),
    ];
    // Every playable schema name is covered by this file.
    assert_eq!(channels.len(), PLAYABLE_TYPES.len());
    for name in PLAYABLE_TYPES {
        assert!(channels.iter().any(|c| c.schema_name == name), "{name} not covered");
    }
    let path = write_mcap("every-type", &channels, &messages);
    let bus = LocalBus::new(16);
    let transports = bus_transports(&bus);
    let mut half_car = bus.subscriber::<HalfCarState>(HalfCarState::TOPIC).unwrap();
    let mut quarter_car = bus.subscriber::<QuarterCarState>(QuarterCarState::TOPIC).unwrap();
    let mut msd = bus.subscriber::<MsdState>(MsdState::TOPIC).unwrap();
    let mut vdp = bus.subscriber::<VdpState>(VdpState::TOPIC).unwrap();
    let mut dac = bus.subscriber::<DacOutput>(DacOutput::TOPIC).unwrap();
    let mut third = bus.subscriber::<ThirdOrderState>(ThirdOrderState::TOPIC).unwrap();
    let mut bagley_torvik = bus.subscriber::<BagleyTorvikState>(BagleyTorvikState::TOPIC).unwrap();
    let mut road = bus.subscriber::<RoadInput>(RoadInput::TOPIC).unwrap();
    let mut reference = bus.subscriber::<Reference>(Reference::TOPIC).unwrap();
    let mut command = bus.subscriber::<Command>(Command::TOPIC).unwrap();
    let mut status = bus.subscriber::<SimStatus>(SimStatus::TOPIC).unwrap();
    let mut faults = bus.subscriber::<FaultStatus>(FaultStatus::TOPIC).unwrap();
    let mut parameter = bus.subscriber::<ParameterChange>(ParameterChange::TOPIC).unwrap();

    let options = ReplayOptions { rate: Rate::Max, ..ReplayOptions::default() };
    let replay = Replay::open(&path, options, &transports).unwrap();
    assert_eq!(replay.recording().messages, 14);
    // Without ROS 2 the recorded /clock has nowhere to go: 13 typed topics are played.
    assert_eq!(replay.topics().len(), 13, "{:?}", replay.topics());
    let summary = replay.run_with_clock(&MockClock::new(), &Shutdown::manual()).unwrap();
    assert_eq!(summary.stop, StopReason::Finished);
    assert_eq!(summary.total_published(), 13);
    assert!(summary.topic(CLOCK_TOPIC).is_none());

    expect_one(&mut half_car, &s.half_car);
    expect_one(&mut quarter_car, &s.quarter_car);
    expect_one(&mut msd, &s.msd);
    expect_one(&mut vdp, &s.vdp);
    expect_one(&mut dac, &s.dac);
    expect_one(&mut third, &s.third_order);
    expect_one(&mut bagley_torvik, &s.bagley_torvik);
    expect_one(&mut road, &s.road);
    expect_one(&mut reference, &s.reference);
    expect_one(&mut command, &s.command);
    expect_one(&mut status, &s.status);
    expect_one(&mut faults, &s.faults);
    expect_one(&mut parameter, &s.parameter);
    // The clock payload in the file decodes to what was written (ROS 2 would publish it).
    let rec = Recording::open(&path).unwrap();
    let clock_channel = rec.channels.values().find(|c| c.topic == CLOCK_TOPIC).unwrap().id;
    let (_, _, data) = rec.messages().map(Result::unwrap).find(|(c, _, _)| *c == clock_channel).unwrap();
    assert_eq!(decode_cdr::<Clock>(&data).unwrap(), clock);
    std::fs::remove_file(&path).unwrap();
}

/// 1001 MsdState messages logged 1 ms apart (1 s of recording), played at `rate` on a mock
/// clock: returns the mock time the pass took and the summary.
fn timed_pass(rate: f64, tag: &str) -> (Duration, fracsim_replay::ReplaySummary, Vec<u64>) {
    let t0_ns = 1_700_000_000_000_000_000u64;
    let messages: Vec<(usize, u64, Vec<u8>)> = (0..=1000u64)
        .map(|k| {
            let msg = MsdState { stamp: stamp(k), seq: k, y: k as f64, ..MsdState::default() };
            (0, t0_ns + k * 1_000_000, payload(&msg))
        })
        .collect();
    let path = write_mcap(tag, &[ChannelSpec::of::<MsdState>(MsdState::TOPIC)], &messages);
    let bus = LocalBus::new(2048);
    let transports = bus_transports(&bus);
    let mut sub = bus.subscriber::<MsdState>(MsdState::TOPIC).unwrap();
    let options = ReplayOptions { rate: Rate::Factor(rate), ..ReplayOptions::default() };
    let replay = Replay::open(&path, options, &transports).unwrap();
    let clock = MockClock::new();
    let summary = replay.run_with_clock(&clock, &Shutdown::manual()).unwrap();
    let mut seqs = Vec::new();
    while let Some(m) = sub.try_recv().unwrap() {
        seqs.push(m.seq);
    }
    std::fs::remove_file(&path).unwrap();
    (Duration::from_nanos(clock.now_ns()), summary, seqs)
}

#[test]
fn deadlines_follow_log_time_over_rate_without_drift() {
    for rate in [1.0, 2.0, 0.5] {
        let (elapsed, summary, seqs) = timed_pass(rate, "timed");
        // 1000 gaps of 1 ms of log time take 1 s / rate. The mock clock's sleeps are exact and
        // each spin step is 1 µs, so each deadline is met within 1 µs, and since deadlines are
        // absolute (start + offset / rate) that error does not accumulate: the whole pass ends
        // within 1 µs of 1 s / rate even after 1000 waits.
        let want = Duration::from_secs_f64(1.0 / rate);
        let err = elapsed.abs_diff(want);
        eprintln!(
            "rate {rate}: pass took {elapsed:?} (want {want:?}), achieved {:.6}x",
            summary.achieved_rate
        );
        assert!(err <= Duration::from_micros(1), "rate {rate}: {elapsed:?} vs {want:?}");
        assert!(summary.lateness.max_us <= 1.0 + 1e-3, "lateness {:?}", summary.lateness);
        assert!((summary.achieved_rate - rate).abs() / rate < 1e-5, "achieved {}", summary.achieved_rate);
        assert!((summary.recorded_s - 1.0).abs() < 1e-9, "recorded {}", summary.recorded_s);
        assert_eq!(seqs, (0..=1000).collect::<Vec<u64>>(), "every message, in order");
    }
}

#[test]
fn loop_replays_again_until_shutdown() {
    let messages: Vec<(usize, u64, Vec<u8>)> = (0..10u64)
        .map(|k| (0, k * 1_000_000, payload(&Reference { stamp: stamp(k), seq: k, r: 1.0 })))
        .collect();
    let path = write_mcap("loop", &[ChannelSpec::of::<Reference>(Reference::TOPIC)], &messages);
    let bus = LocalBus::new(4096);
    let transports = bus_transports(&bus);
    let mut sub = bus.subscriber::<Reference>(Reference::TOPIC).unwrap();
    let options = ReplayOptions { rate: Rate::Factor(1.0), looping: true, ..ReplayOptions::default() };
    let replay = Replay::open(&path, options, &transports).unwrap();
    let shutdown = Shutdown::manual();
    let clock = MockClock::new();
    // A thread requests shutdown once mock time passes 35 ms: passes of 9 ms each (10 messages
    // 1 ms apart, the next pass starting right after the last message) → 4 passes begun.
    let watcher = {
        let (clock, shutdown) = (clock.clone(), shutdown.clone());
        std::thread::spawn(move || {
            while clock.now_ns() < 35_000_000 {
                std::thread::yield_now();
            }
            shutdown.request();
        })
    };
    let summary = replay.run_with_clock(&clock, &shutdown).unwrap();
    watcher.join().unwrap();
    assert_eq!(summary.stop, StopReason::Shutdown);
    assert!(summary.passes >= 4, "passes {}", summary.passes);
    let mut seqs = Vec::new();
    while let Some(m) = sub.try_recv().unwrap() {
        seqs.push(m.seq);
    }
    // Each pass restarts seq at 0 and plays the messages in order.
    assert!(seqs.len() >= 36, "{}", seqs.len());
    assert!(seqs.iter().enumerate().all(|(i, s)| *s == (i as u64) % 10), "{seqs:?}");
    std::fs::remove_file(&path).unwrap();
}

fn open_err(path: &std::path::Path, options: ReplayOptions) -> ReplayError {
    let bus = LocalBus::new(16);
    Replay::open(path, options, &bus_transports(&bus)).err().expect("rejected")
}

#[test]
fn bad_recordings_are_input_errors_naming_file_topic_and_value() {
    let missing = crate::common::temp_path("missing", "mcap");
    let e = open_err(&missing, ReplayOptions::default());
    assert_eq!(e.exit_code(), EXIT_INPUT);
    assert!(e.to_string().contains(&missing.display().to_string()), "{e}");

    let text = crate::common::temp_path("text", "mcap");
    std::fs::write(&text, "[scenario]\nname = \"x\"\n").unwrap();
    let e = open_err(&text, ReplayOptions::default());
    assert!(matches!(e, ReplayError::NotMcap { .. }) && e.exit_code() == EXIT_INPUT, "{e}");
    assert!(e.to_string().contains("not an MCAP file"), "{e}");
    std::fs::remove_file(&text).unwrap();

    let unknown = write_mcap(
        "unknown",
        &[
            ChannelSpec::of::<MsdState>(MsdState::TOPIC),
            ChannelSpec::raw("/imu", "sensor_msgs/msg/Imu", "cdr"),
        ],
        &[(0, 1, payload(&MsdState::default())), (1, 2, vec![0, 1, 0, 0])],
    );
    let e = open_err(&unknown, ReplayOptions::default());
    let t = e.to_string();
    assert!(t.contains("/imu") && t.contains("sensor_msgs/msg/Imu") && t.contains("schema name"), "{t}");
    assert_eq!(e.exit_code(), EXIT_INPUT);
    // Filtering the unknown channel out makes the file playable.
    let only_msd = ReplayOptions { topics: vec![MsdState::TOPIC.to_string()], ..ReplayOptions::default() };
    let bus = LocalBus::new(16);
    assert!(Replay::open(&unknown, only_msd, &bus_transports(&bus)).is_ok());
    // A filter topic that the recording does not hold is named, with what it does hold.
    let e = open_err(&unknown, ReplayOptions { topics: vec!["/nope".into()], ..ReplayOptions::default() });
    let t = e.to_string();
    assert!(t.contains("/nope") && t.contains("/fracsim/msd/state") && e.exit_code() == EXIT_INPUT, "{t}");
    std::fs::remove_file(&unknown).unwrap();

    let json = write_mcap(
        "json",
        &[ChannelSpec::raw(MsdState::TOPIC, MsdState::ROS_TYPE, "json")],
        &[(0, 1, b"{}".to_vec())],
    );
    let t = open_err(&json, ReplayOptions::default()).to_string();
    assert!(t.contains("message encoding") && t.contains("json"), "{t}");
    std::fs::remove_file(&json).unwrap();
}

#[test]
fn an_undecodable_payload_names_topic_and_index() {
    let good = payload(&Command::default());
    let path = write_mcap(
        "bad-payload",
        &[ChannelSpec::of::<Command>(Command::TOPIC)],
        &[(0, 1, good.clone()), (0, 2, good[..10].to_vec())],
    );
    let bus = LocalBus::new(16);
    let replay =
        Replay::open(&path, ReplayOptions { rate: Rate::Max, ..Default::default() }, &bus_transports(&bus))
            .unwrap();
    let e = replay.run_with_clock(&MockClock::new(), &Shutdown::manual()).expect_err("decode error");
    let t = e.to_string();
    assert!(
        t.contains("/fracsim/command") && t.contains("message 1") && t.contains("fracsim_msgs/msg/Command"),
        "{t}"
    );
    assert_eq!(e.exit_code(), EXIT_INPUT);
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn a_file_cut_short_plays_its_complete_chunks() {
    // 200 messages in chunks of ~1 kB, then the file cut in the middle (as a crash leaves it).
    let messages: Vec<(usize, u64, Vec<u8>)> = (0..200u64)
        .map(|k| (0, k * 1_000, payload(&VdpState { stamp: stamp(k), seq: k, x: 0.5, y: -0.5 })))
        .collect();
    let path = crate::common::temp_path("cut", "mcap");
    {
        let file = std::io::BufWriter::new(std::fs::File::create(&path).unwrap());
        let mut w = mcap::WriteOptions::new().profile("ros2").chunk_size(Some(1024)).create(file).unwrap();
        let c = ChannelSpec::of::<VdpState>(VdpState::TOPIC);
        let schema = w.add_schema(&c.schema_name, "ros2msg", c.schema_text.as_bytes()).unwrap();
        let ch = w.add_channel(schema, &c.topic, "cdr", &Default::default()).unwrap();
        for (i, (_, log, data)) in messages.iter().enumerate() {
            let h = mcap::records::MessageHeader {
                channel_id: ch,
                sequence: i as u32,
                log_time: *log,
                publish_time: *log,
            };
            w.write_to_known_channel(&h, data).unwrap();
        }
        w.finish().unwrap();
    }
    let full = std::fs::read(&path).unwrap();
    std::fs::write(&path, &full[..full.len() / 2]).unwrap();
    let rec = Recording::open(&path).unwrap();
    assert!(rec.truncated.is_some());
    // Half the bytes hold roughly half the messages; at least one complete chunk survives.
    assert!(rec.messages > 0 && rec.messages < 200, "{}", rec.messages);
    let bus = LocalBus::new(256);
    let mut sub = bus.subscriber::<VdpState>(VdpState::TOPIC).unwrap();
    let replay = Replay::from_recording(
        rec.clone(),
        ReplayOptions { rate: Rate::Max, ..Default::default() },
        &bus_transports(&bus),
    )
    .unwrap();
    let summary = replay.run_with_clock(&MockClock::new(), &Shutdown::manual()).unwrap();
    assert_eq!(summary.total_published(), rec.messages);
    let mut n = 0;
    while let Some(m) = sub.try_recv().unwrap() {
        assert_eq!(m.seq, n);
        n += 1;
    }
    assert_eq!(n, rec.messages);
    // Cut again after the scan (a file replaced or truncated under a running replay): the play
    // stops with an error naming the file, not a silently shorter run.
    std::fs::write(&path, &full[..full.len() / 4]).unwrap();
    let replay = Replay::from_recording(
        rec.clone(),
        ReplayOptions { rate: Rate::Max, ..Default::default() },
        &bus_transports(&bus),
    )
    .unwrap();
    let err = replay.run_with_clock(&MockClock::new(), &Shutdown::manual()).unwrap_err();
    assert!(matches!(err, ReplayError::Changed { .. }), "{err}");
    assert!(err.to_string().contains(&path.display().to_string()), "{err}");
    assert_eq!(err.exit_code(), fracsim_replay::EXIT_RUNTIME);
    std::fs::remove_file(&path).unwrap();
}
