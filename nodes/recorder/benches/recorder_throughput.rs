//! Recorder write throughput (messages/s), zstd vs uncompressed:
//! 1. the MCAP sink alone (encode + chunk + compress + write), half-car graph topics round-robin;
//! 2. end to end over the crossbeam bus: a publisher thread sends every topic of the half-car
//!    graph at 10 kHz (in 1 ms bursts of 10 ticks) while the recorder runs; gaps and drops counted.
//!
//! `cargo bench -p fracsim-recorder --bench recorder_throughput`

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use fracsim_msgs::{
    Command, HalfCarState, Message, Reference, RoadInput, SimStatus, Time, STATUS_FLAG_FINISHED,
};
use fracsim_recorder::sink::{McapSink, SinkOptions};
use fracsim_recorder::StopReason;
use fracsim_scenario::{Compression, Scenario};
use fracsim_transport::local::LocalBus;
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
    };
    let mut sink = McapSink::create(&out, &options)?;
    let hs = sink.add_topic::<HalfCarState>(HalfCarState::TOPIC)?;
    let hr = sink.add_topic::<RoadInput>(RoadInput::TOPIC)?;
    let hc = sink.add_topic::<Command>(Command::TOPIC)?;
    let hf = sink.add_topic::<Reference>(Reference::TOPIC)?;
    let start = Instant::now();
    for k in 0..SINK_TICKS {
        let now = fracsim_recorder::topics::unix_now_ns();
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

fn end_to_end(compression: Compression) -> Result<(), Box<dyn std::error::Error>> {
    let out = path(&format!("e2e-{compression:?}"));
    let name = match compression {
        Compression::Zstd => "zstd",
        Compression::None => "none",
    };
    let text = format!(
        "[scenario]\nname = \"bench\"\nduration_s = {E2E_SECONDS}.0\n[sim]\nmodel = \"half_car\"\nrate_hz = {E2E_RATE_HZ}.0\n\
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
        fracsim_recorder::run(&sc, &transports, &sd, |_| {
            let _ = tx.send(());
        })
        .map_err(|e| e.to_string())
    });
    rx.recv_timeout(Duration::from_secs(10))?;
    let mut state = bus.publisher::<HalfCarState>(HalfCarState::TOPIC)?;
    let mut road = bus.publisher::<RoadInput>(RoadInput::TOPIC)?;
    let mut cmd = bus.publisher::<Command>(Command::TOPIC)?;
    let mut reference = bus.publisher::<Reference>(Reference::TOPIC)?;
    let mut status = bus.publisher::<SimStatus>(SimStatus::TOPIC)?;
    let ticks = E2E_RATE_HZ * E2E_SECONDS;
    let start = Instant::now();
    for k in 0..ticks {
        state.publish(&half_car(k))?;
        road.publish(&stamped(k, RoadInput { u1: k as f64, ..Default::default() }))?;
        reference.publish(&stamped(k, Reference::default()))?;
        cmd.publish(&stamped(k, Command { u1: 1.0, ..Default::default() }))?;
        if k % 1000 == 0 {
            status.publish(&stamped(k, SimStatus::default()))?;
        }
        if (k + 1) % BURST_TICKS == 0 {
            let due = start + Duration::from_nanos((k + 1) * 1_000_000_000 / E2E_RATE_HZ);
            std::thread::sleep(due.saturating_duration_since(Instant::now()));
        }
    }
    status.publish(&stamped(ticks, SimStatus { flags: STATUS_FLAG_FINISHED, ..Default::default() }))?;
    let publish_s = start.elapsed().as_secs_f64();
    let summary = recorder.join().map_err(|_| "recorder thread panicked")??;
    let dropped = state.dropped() + road.dropped() + cmd.dropped() + reference.dropped() + status.dropped();
    let n = summary.total_messages();
    println!(
        "e2e {compression:?}: {n} msgs over {publish_s:.2} s = {:.0} msg/s offered at {E2E_RATE_HZ} Hz x 4 topics; \
         dropped at the bus {dropped}, gaps {}, timed flushes {}, file {} bytes",
        n as f64 / publish_s,
        summary.total_gaps() - summary.topic(SimStatus::TOPIC).map_or(0, |t| t.gaps),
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
