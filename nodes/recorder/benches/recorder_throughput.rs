//! Recorder write throughput (messages/s), zstd vs uncompressed:
//! 1. the MCAP sink alone (encode + chunk + compress + write), half-car graph topics round-robin;
//! 2. end to end over the crossbeam bus: a publisher thread sends every topic of the contract
//!    (10 topics) at 10 kHz — 100 k msg/s, in 1 ms bursts of 10 ticks — while the recorder node's
//!    own loop records them; what it recorded, gaps and drops are counted.
//!
//! `cargo bench -p fracsim-recorder --bench recorder_throughput`
#![forbid(unsafe_code)]

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use fracsim_msgs::{
    Command, DacOutput, FaultStatus, HalfCarState, Message, MsdState, QuarterCarState, Reference, RoadInput,
    SimStatus, ThirdOrderState, Time, VdpState, STATUS_FLAG_FINISHED,
};
use fracsim_recorder::sink::{McapSink, SinkOptions};
use fracsim_recorder::topics::ALL_TOPICS;
use fracsim_recorder::{Recorder, StopReason};
use fracsim_scenario::{Compression, Scenario};
use fracsim_transport::local::{LocalBus, LocalPublisher};
use fracsim_transport::ports::Transports;
use fracsim_transport::shutdown::Shutdown;
use fracsim_transport::Publisher;

const SINK_TICKS: u64 = 50_000;
const E2E_RATE_HZ: u64 = 10_000;
const E2E_SECONDS: u64 = 3;
const BURST_TICKS: u64 = 10;

fn path(name: &str) -> PathBuf {
    let p = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("recorder-bench-{name}.mcap"));
    let _ = std::fs::remove_file(&p);
    p
}

fn stamped<M: Message>(k: u64, mut m: M) -> M {
    m.set_header(Time::from_tick(k, 100_000), k);
    m
}

fn half_car(k: u64) -> HalfCarState {
    let t = k as f64 * 1e-4;
    stamped(
        k,
        HalfCarState { y_c: 0.05 * t.sin(), phi: 0.02 * t.cos(), dy_c: t, u1: t.sin(), ..Default::default() },
    )
}

fn sink_only(compression: Compression) -> Result<(), Box<dyn std::error::Error>> {
    let out = path(&format!("sink-{compression:?}"));
    let options = SinkOptions {
        compression,
        chunk_size_bytes: 256 * 1024,
        flush_interval: Duration::from_millis(100),
        overwrite: true,
        status_every_ticks: 1,
        clock_every_ticks: 1,
        stream_delivery: fracsim_transport::ros2::Delivery::BestEffort,
        history_depth: fracsim_transport::config::DEFAULT_ROS2_HISTORY_DEPTH,
    };
    let mut sink = McapSink::create(&out, &options)?;
    let hs = sink.add_topic::<HalfCarState>(HalfCarState::TOPIC)?;
    let hr = sink.add_topic::<RoadInput>(RoadInput::TOPIC)?;
    let hc = sink.add_topic::<Command>(Command::TOPIC)?;
    let hf = sink.add_topic::<Reference>(Reference::TOPIC)?;
    let start = Instant::now();
    for k in 0..SINK_TICKS {
        let now = fracsim_transport::unix_time_ns();
        sink.write(hs, &half_car(k), now)?;
        sink.write(hr, &stamped(k, RoadInput { u1: k as f64, ..Default::default() }), now)?;
        sink.write(hc, &stamped(k, Command { u1: -(k as f64), ..Default::default() }), now)?;
        sink.write(hf, &stamped(k, Reference { r: 1.0, ..Default::default() }), now)?;
        sink.flush_if_due(Instant::now())?;
    }
    let summary = sink.finish(StopReason::Finished, &[])?;
    let secs = start.elapsed().as_secs_f64();
    let n = summary.total_messages();
    println!(
        "sink {compression:?}: {n} msgs in {:.3} s = {:.0} msg/s, file {} bytes ({:.1} B/msg)",
        secs,
        n as f64 / secs,
        summary.bytes,
        summary.bytes as f64 / n as f64
    );
    Ok(())
}

/// Publishes one sample of every topic for tick `k`.
struct AllTopics {
    road: LocalPublisher<RoadInput>,
    half_car: LocalPublisher<HalfCarState>,
    quarter_car: LocalPublisher<QuarterCarState>,
    msd: LocalPublisher<MsdState>,
    vdp: LocalPublisher<VdpState>,
    dac: LocalPublisher<DacOutput>,
    third_order: LocalPublisher<ThirdOrderState>,
    command: LocalPublisher<Command>,
    reference: LocalPublisher<Reference>,
    status: LocalPublisher<SimStatus>,
    faults: LocalPublisher<FaultStatus>,
}

impl AllTopics {
    fn open(bus: &LocalBus) -> Result<Self, Box<dyn std::error::Error>> {
        Ok(Self {
            road: bus.publisher(RoadInput::TOPIC)?,
            half_car: bus.publisher(HalfCarState::TOPIC)?,
            quarter_car: bus.publisher(QuarterCarState::TOPIC)?,
            msd: bus.publisher(MsdState::TOPIC)?,
            vdp: bus.publisher(VdpState::TOPIC)?,
            dac: bus.publisher(DacOutput::TOPIC)?,
            third_order: bus.publisher(ThirdOrderState::TOPIC)?,
            command: bus.publisher(Command::TOPIC)?,
            reference: bus.publisher(Reference::TOPIC)?,
            status: bus.publisher(SimStatus::TOPIC)?,
            faults: bus.publisher(FaultStatus::TOPIC)?,
        })
    }

    fn publish(&mut self, k: u64, status_flags: u32) -> Result<(), Box<dyn std::error::Error>> {
        let x = k as f64 * 1e-4;
        self.road.publish(&stamped(k, RoadInput { u1: x.sin(), u2: x.cos(), ..Default::default() }))?;
        self.half_car.publish(&half_car(k))?;
        self.quarter_car.publish(&stamped(k, QuarterCarState { z_s: x, ..Default::default() }))?;
        self.msd.publish(&stamped(k, MsdState { y: x, ..Default::default() }))?;
        self.vdp.publish(&stamped(k, VdpState { x, y: -x, ..Default::default() }))?;
        self.dac.publish(&stamped(k, DacOutput { code_x: (k % 4096) as u16, ..Default::default() }))?;
        self.third_order.publish(&stamped(k, ThirdOrderState { x, ..Default::default() }))?;
        self.command.publish(&stamped(k, Command { u1: -x, ..Default::default() }))?;
        self.reference.publish(&stamped(k, Reference { r: 1.0, ..Default::default() }))?;
        self.status.publish(&stamped(k, SimStatus { flags: status_flags, ..Default::default() }))?;
        self.faults.publish(&stamped(k, FaultStatus { command_saturated: k, ..Default::default() }))?;
        Ok(())
    }

    fn dropped(&self) -> u64 {
        self.road.dropped()
            + self.half_car.dropped()
            + self.quarter_car.dropped()
            + self.msd.dropped()
            + self.vdp.dropped()
            + self.dac.dropped()
            + self.third_order.dropped()
            + self.command.dropped()
            + self.reference.dropped()
            + self.status.dropped()
            + self.faults.dropped()
    }
}

/// The recorder node's own loop ([`Recorder::open_topics`] + `run`) records every topic while a
/// publisher thread offers all of them at [`E2E_RATE_HZ`] (10 ticks per 1 ms burst).
fn end_to_end(compression: Compression) -> Result<(), Box<dyn std::error::Error>> {
    let out = path(&format!("e2e-{compression:?}"));
    let name = match compression {
        Compression::Zstd => "zstd",
        Compression::None => "none",
    };
    // The status goes out every tick here, so the recorder counts its gaps with stride 1.
    let text = format!(
        "[scenario]\nname = \"bench\"\nduration_s = {E2E_SECONDS}.0\n[sim]\nmodel = \"half_car\"\n\
         rate_hz = {E2E_RATE_HZ}.0\nstatus_rate_hz = {E2E_RATE_HZ}.0\n\
         [controller]\nmode = \"passive\"\n[transport]\ntransports = [\"crossbeam\"]\n\
         [recorder]\nout = {out:?}\ncompression = \"{name}\"\n"
    );
    let scenario = Scenario::from_toml_str(&text, Path::new("bench.toml"), &[])?;
    // 64 samples per subscriber, like the iceoryx2 default buffer: the recorder must keep up.
    let bus = LocalBus::new(64);
    let shutdown = Shutdown::manual();
    let (tx, rx) = std::sync::mpsc::channel();
    let (sc, b, sd) = (scenario.clone(), bus.clone(), shutdown.clone());
    let recorder = std::thread::spawn(move || {
        let transports = Transports::open("recorder", &sc.transport, Some(b)).map_err(|e| e.to_string())?;
        let unix_s = fracsim_transport::unix_time_ns() / 1_000_000_000;
        let recorder =
            Recorder::open_topics(&sc, &transports, ALL_TOPICS, unix_s).map_err(|e| e.to_string())?;
        let _ = tx.send(());
        recorder.run(&sd).map_err(|e| e.to_string())
    });
    rx.recv_timeout(Duration::from_secs(10))?;
    let mut publishers = AllTopics::open(&bus)?;
    let ticks = E2E_RATE_HZ * E2E_SECONDS;
    let start = Instant::now();
    for k in 0..ticks {
        publishers.publish(k, 0)?;
        if (k + 1) % BURST_TICKS == 0 {
            let due = start + Duration::from_nanos((k + 1) * 1_000_000_000 / E2E_RATE_HZ);
            std::thread::sleep(due.saturating_duration_since(Instant::now()));
        }
    }
    publishers.publish(ticks, STATUS_FLAG_FINISHED)?;
    let publish_s = start.elapsed().as_secs_f64();
    let summary = recorder.join().map_err(|_| "recorder thread panicked")??;
    let offered = (ticks + 1) * ALL_TOPICS.len() as u64;
    let n = summary.total_messages();
    println!(
        "e2e {compression:?}: {n} of {offered} msgs over {publish_s:.2} s = {:.0} msg/s sustained \
         ({} topics at {E2E_RATE_HZ} Hz); dropped at the bus {}, gaps {}, timed flushes {}, file {} bytes",
        n as f64 / publish_s,
        ALL_TOPICS.len(),
        publishers.dropped(),
        summary.total_gaps(),
        summary.timed_flushes,
        summary.bytes
    );
    Ok(())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    for c in [Compression::Zstd, Compression::None] {
        sink_only(c)?;
    }
    for c in [Compression::Zstd, Compression::None] {
        end_to_end(c)?;
    }
    Ok(())
}
