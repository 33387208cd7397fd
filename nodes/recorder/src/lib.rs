//! fracsim recorder node: subscribes to every topic of a scenario's graph and writes them to one
//! MCAP file in the ROS 2 profile (DESIGN §6, §8), readable by MCAP tools, Foxglove and rosbags.
//!
//! - Header profile `ros2`; one schema per message type (encoding `ros2msg`, name
//!   `fracsim_msgs/msg/X`, text from [`fracsim_msgs::ros2msg_schema`]); channels with message
//!   encoding `cdr` and `offered_qos_profiles` metadata; payload = [`sink::CDR_LE_HEADER`] ++
//!   little-endian CDR; MCAP sequence = `seq as u32`; log time = receive time, publish time =
//!   the sample's send time where the transport carries one (else the receive time).
//! - `/clock` (rosgraph_msgs/msg/Clock, ROS 2 only) when ros2 is selected and
//!   `recorder.record_clock` (default): channel `/clock`, ticks = stamp / step ([`clock_tap`]).
//! - Channel metadata `topic_type_hash` (RIHS01, [`type_hash`]) and, at finalisation, the
//!   `rosbag2` metadata record ([`rosbag2_metadata`]) so `ros2 bag info/play` rebuild the bag.
//! - Chunks (zstd or uncompressed) close at `recorder.chunk_size_bytes` and at least every
//!   `recorder.flush_interval_ms`, so a crash loses at most about one flush interval (plus one
//!   pass, [`IDLE_SLEEP_US`]); [`recover::recover`] (`fracsim-recorder recover IN OUT`) rewrites
//!   a cut file into a finalised one.
//! - With `recorder.rotate_size_bytes` / `recorder.rotate_duration_s` the run is split into
//!   complete files `<stem>_<index>.mcap` of a rosbag2 bag directory `<stem>/` with its
//!   `metadata.yaml` ([`rotation`]).
//! - Finalised (summary, metadata record `fracsim_recorder`, footer) on the sim's final
//!   SimStatus — FINISHED, STOPPED, DIVERGED or FAILED — (after draining
//!   [`DRAIN_AFTER_FINAL_STATUS_MS`] more), on SIGINT / SIGTERM / SIGHUP (after waiting up to
//!   [`SHUTDOWN_DRAIN_MS`] for the final status the sim sends on the same signal), and after a
//!   runtime error.
#![forbid(unsafe_code)]
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used, clippy::panic))]

pub mod clock_tap;
mod error;
pub mod recover;
pub mod recover_bag;
pub mod recover_report;
pub mod rest;
pub mod rosbag2_metadata;
pub mod rotation;
pub mod sink;
pub mod summary;
pub mod topics;
pub mod type_hash;

pub use error::{NodeError, EXIT_CONFIG, EXIT_RUNTIME};
pub use summary::{RecordedFile, RecordingSummary, StopReason, TopicSummary};

use std::path::Path;
use std::time::{Duration, Instant};

use fracsim_scenario::Scenario;
use fracsim_transport::config::TransportKind;
use fracsim_transport::ports::{PortOpener, Transports};
use fracsim_transport::shutdown::Shutdown;

use crate::clock_tap::ClockSubscriberOpener;
use crate::rotation::{RotatingSink, RotationPolicy};
use crate::sink::SinkOptions;
use crate::topics::{open_tap, recorded_topics, Tap};

/// How long the recorder keeps draining after the final SimStatus (the last state and any
/// in-flight samples arrive after it).
pub const DRAIN_AFTER_FINAL_STATUS_MS: u64 = 200;
/// Sleep when a pass found nothing: short against a 1 ms tick, and the subscriber queues
/// (iceoryx2 64, crossbeam 1024 samples by default) cover much longer stalls.
pub const IDLE_SLEEP_US: u64 = 500;

/// The recorder with its ports and file open.
pub struct Recorder {
    sink: RotatingSink,
    taps: Vec<Box<dyn Tap>>,
    /// Depth of the subscriber queues between the nodes (samples; see [`rest`]).
    queue_depth: usize,
}

impl Recorder {
    /// Checks the `[recorder]` section against the scenario's graph, subscribes to the recorded
    /// topics ([`topics::recorded_topics`], `/clock` included when ros2 is selected and
    /// `recorder.record_clock`) and creates the file at `scenario.recording_path(unix_time_s)`.
    pub fn open<R: PortOpener + ClockSubscriberOpener>(
        scenario: &Scenario,
        transports: &Transports<R>,
        unix_time_s: u64,
    ) -> Result<Self, NodeError> {
        scenario.recorder.validate()?;
        if scenario.recorder.record_clock && !scenario.transport.uses(TransportKind::Ros2) {
            tracing::info!("recorder.record_clock ignored: /clock is ROS 2 only and ros2 is not among [transport] transports");
        }
        let topics = recorded_topics(scenario)?;
        Self::open_topics(scenario, transports, &topics, unix_time_s)
    }

    /// Like [`Recorder::open`], recording exactly `topics` (each one of [`topics::ALL_TOPICS`]
    /// or `/clock`) whatever the scenario's graph: for graphs with outside publishers, and the
    /// benchmark.
    pub fn open_topics<R: PortOpener + ClockSubscriberOpener>(
        scenario: &Scenario,
        transports: &Transports<R>,
        topics: &[&'static str],
        unix_time_s: u64,
    ) -> Result<Self, NodeError> {
        scenario.recorder.validate()?;
        let path = scenario.recording_path(unix_time_s);
        let options = SinkOptions::from_scenario(scenario);
        let rotation = RotationPolicy::from_section(&scenario.recorder);
        // Refuse an existing file before opening any port.
        RotatingSink::prepare(&path, rotation, options.overwrite)?;
        let step_ns = scenario.step_ns();
        let mut taps =
            topics.iter().map(|&t| open_tap(transports, t, step_ns)).collect::<Result<Vec<_>, _>>()?;
        for tap in &mut taps {
            tap.set_seq_stride(options.seq_stride(tap.topic()));
        }
        let mut sink = RotatingSink::create(&path, &options, rotation)?;
        for tap in &mut taps {
            tap.register(&mut sink)?;
        }
        // Schemas and channels reach the disk at once: a crash before the first chunk still
        // leaves a file that names its topics.
        sink.flush()?;
        Ok(Self { sink, taps, queue_depth: scenario.transport.between_nodes_queue() })
    }

    /// The recording file being written (the current one of a rotated recording).
    pub fn path(&self) -> &Path {
        self.sink.path()
    }

    /// The recorded topics, in channel order.
    pub fn topics(&self) -> Vec<&'static str> {
        self.taps.iter().map(|t| t.topic()).collect()
    }

    /// Records until a final SimStatus (then drains [`DRAIN_AFTER_FINAL_STATUS_MS`] more) or a
    /// shutdown request (then one last pass), and finalises the file — also after a runtime
    /// error, which is then returned.
    pub fn run(mut self, shutdown: &Shutdown) -> Result<RecordingSummary, NodeError> {
        let outcome = self.record(shutdown);
        let missed: Vec<u64> = self.taps.iter().map(|t| t.missed()).collect();
        let stop = match &outcome {
            Ok(stop) => *stop,
            Err(_) => StopReason::Error,
        };
        let finished = self.sink.finish(stop, &missed);
        match (outcome, finished) {
            (Ok(_), finished) => finished,
            // The first error is the cause (e.g. "No space left on device"); finalising after
            // it usually fails too, with the writer's "attempted another write after a write
            // method failed", which must not hide it.
            (Err(cause), Ok(_)) => Err(cause),
            (Err(cause), Err(also)) => {
                tracing::warn!("the recording could not be finalised after the error: {also}");
                Err(cause)
            }
        }
    }

    /// One pass over every subscriber; returns the most samples drained from one of them.
    fn pass(&mut self, stop: &mut Option<StopReason>) -> Result<usize, NodeError> {
        let mut most = 0;
        for tap in &mut self.taps {
            let drained = tap.drain(&mut self.sink)?;
            most = most.max(drained.samples);
            if stop.is_none() {
                *stop = drained.stop;
            }
        }
        self.sink.flush_if_due(Instant::now())?;
        Ok(most)
    }

    /// After a signal: whatever arrived, and — when every node got the signal at once (a closed
    /// terminal, the launcher killed) — the sim's final status, which it sends on the same
    /// signal within a tick: passes go on until it is in or `wait` ([`SHUTDOWN_DRAIN_MS`]; none
    /// when the sim is gone) has passed.
    fn drain_on_shutdown(
        &mut self,
        mut final_status: Option<StopReason>,
        wait: Duration,
    ) -> Result<StopReason, NodeError> {
        let until = Instant::now() + wait;
        loop {
            let most = self.pass(&mut final_status)?;
            if most == 0 && (final_status.is_some() || Instant::now() >= until) {
                return Ok(final_status.unwrap_or(StopReason::Shutdown));
            }
            if most == 0 {
                std::thread::sleep(Duration::from_micros(IDLE_SLEEP_US));
            }
        }
    }

    fn record(&mut self, shutdown: &Shutdown) -> Result<StopReason, NodeError> {
        let mut final_status = None;
        let mut drain_until: Option<Instant> = None;
        let mut last_pass = Instant::now();
        loop {
            let pass_started = Instant::now();
            let most = self.pass(&mut final_status)?;
            if let Some(reason) = final_status {
                let until = *drain_until.get_or_insert_with(|| {
                    Instant::now() + Duration::from_millis(DRAIN_AFTER_FINAL_STATUS_MS)
                });
                if Instant::now() >= until {
                    return Ok(reason);
                }
            }
            if shutdown.requested() {
                // No final status is coming from a sim that is gone: take what arrived.
                let wait = if shutdown.sim_gone() {
                    Duration::ZERO
                } else {
                    Duration::from_millis(SHUTDOWN_DRAIN_MS)
                };
                return self.drain_on_shutdown(final_status, wait);
            }
            if let Some(rest) = rest::rest_after_pass(most, pass_started - last_pass, self.queue_depth) {
                std::thread::sleep(rest);
            }
            last_pass = pass_started;
        }
    }
}

/// Longest the recorder goes on after a signal waiting for the sim's final status (ms); it stops
/// as soon as the status is in. The sim sends it within a tick of the same signal and then
/// lingers 300 ms (`sim.linger_ms`), but a recorder starved of CPU can be behind by more than
/// that: with 250 ms, in one of five full test runs on the loaded 2-core machine (real-time
/// graphs and numeric tests side by side), two supervised runs were recorded without their
/// STOPPED status, the last ~50 states missing too.
/// Only a sim that died without one makes the recorder wait this long.
pub const SHUTDOWN_DRAIN_MS: u64 = 1000;

/// What `fracsim-recorder --check` does: the `[recorder]` section and the topics it would
/// record, the output file ([`sink::check_output`]: refused if it exists without
/// `recorder.overwrite`, its directory probed for a new file) and the transports' settings and
/// environment. Opens no port and creates no file or directory.
pub fn check(scenario: &Scenario) -> Result<(), NodeError> {
    scenario.recorder.validate()?;
    recorded_topics(scenario)?;
    let base = scenario.recording_path(fracsim_transport::unix_time_ns() / 1_000_000_000);
    let first = RotationPolicy::from_section(&scenario.recorder).file_path(&base, 0);
    sink::check_output(&first, scenario.recorder.overwrite)?;
    fracsim_transport::preflight::check_transports(&scenario.transport)?;
    Ok(())
}

/// Opens the recorder ([`Recorder::open`], file named after the current UNIX time), calls
/// `on_ready` once every port is open, records until the run ends and returns the summary.
pub fn run<R: PortOpener + ClockSubscriberOpener>(
    scenario: &Scenario,
    transports: &Transports<R>,
    shutdown: &Shutdown,
    on_ready: impl FnOnce(&Recorder),
) -> Result<RecordingSummary, NodeError> {
    let unix_s = fracsim_transport::unix_time_ns() / 1_000_000_000;
    let recorder = Recorder::open(scenario, transports, unix_s)?;
    on_ready(&recorder);
    recorder.run(shutdown)
}
