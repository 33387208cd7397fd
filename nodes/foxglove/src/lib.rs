//! fracsim live view: a Foxglove WebSocket server (the `foxglove` SDK, Foxglove WebSocket
//! protocol v1) serving every topic of a scenario's graph as it is published.
//!
//! - One channel per topic of [`fracsim_scenario::graph::live_topics`], named as in the
//!   recording (`/fracsim/half_car/state`, …), with the recording's schema (encoding `ros2msg`,
//!   name `fracsim_msgs/msg/X`, text from [`fracsim_msgs::ros2msg_schema`]) and message encoding
//!   `cdr` (the CDR encapsulation header, then little-endian CDR); log time = receive time. A
//!   Foxglove layout of `launch-scripts/foxglove/` opens the same plots on a live run and on its recording.
//! - The node reads the topics like any subscriber, over the graph's fastest transport. In real
//!   time the publishers overwrite what it has not read, so it never slows the tick; what it
//!   missed is counted per topic (gaps in `seq`) and told to the clients as a warning status.
//!   A client that reads too slowly loses its oldest queued messages beyond `foxglove.backlog`
//!   (the SDK drops them and logs "outbox for client … full"); the other clients and the graph
//!   are not held back. Samples are encoded only while some client subscribes to their topic.
//! - Per-tick topics are served at most `foxglove.rate_hz` (1000 Hz of simulation time by
//!   default): a 10 kHz run's states every 10th tick. What is not served is counted per topic
//!   (`decimated`); the recording, a subscriber of its own, has every sample.
//! - It binds `foxglove.host`:`foxglove.port`, or the next free one of the following
//!   `foxglove.port_retries` ports, prints `fracsim-foxglove: live view at ws://HOST:PORT`, then
//!   `fracsim-foxglove ready`; it ends on the sim's final status (after serving
//!   [`DRAIN_AFTER_FINAL_STATUS_MS`] more) or on SIGINT / SIGTERM / SIGHUP.
#![forbid(unsafe_code)]
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used, clippy::panic))]

mod error;
pub mod summary;
pub mod taps;

pub use error::{NodeError, EXIT_CONFIG, EXIT_RUNTIME};
pub use summary::LiveSummary;

use std::collections::HashMap;
use std::net::{IpAddr, SocketAddr, TcpListener};
use std::sync::Arc;
use std::time::{Duration, Instant};

use foxglove::websocket::Status;
use foxglove::{Context, WebSocketServer, WebSocketServerHandle};
use fracsim_scenario::graph::{live_topics, seq_stride};
use fracsim_scenario::Scenario;
use fracsim_transport::ports::{PortOpener, Transports};
use fracsim_transport::shutdown::Shutdown;

use crate::taps::{open_tap, LiveTap};

/// How long the live view goes on serving after the sim's final status (the last samples
/// arrive after it, and the clients' queues empty).
pub const DRAIN_AFTER_FINAL_STATUS_MS: u64 = 200;
/// Sleep when a pass found nothing: short against a 1 ms tick.
pub const IDLE_SLEEP_US: u64 = 500;
/// How often the clients are told, as a warning status, of samples the live view missed.
pub const LOSS_REPORT_INTERVAL_MS: u64 = 1000;

/// The ports to try: `port` and the `retries` following ones (only `0`, any free port, for 0).
fn candidate_ports(port: u16, retries: u16) -> std::ops::RangeInclusive<u16> {
    if port == 0 {
        0..=0
    } else {
        port..=port.saturating_add(retries)
    }
}

fn bind_error(host: IpAddr, ports: &std::ops::RangeInclusive<u16>, detail: String) -> NodeError {
    NodeError::Bind { host: host.to_string(), first_port: *ports.start(), last_port: *ports.end(), detail }
}

/// The live view with its server listening and its ports open.
pub struct LiveView {
    server: WebSocketServerHandle,
    addr: SocketAddr,
    taps: Vec<Box<dyn LiveTap>>,
    // Keeps the channels' context alive as long as the server.
    _context: Arc<Context>,
}

impl LiveView {
    /// Checks `[foxglove]`, subscribes to every topic of [`live_topics`], advertises a channel
    /// per topic and starts the server on the first free port of the range.
    pub fn open<R: PortOpener>(scenario: &Scenario, transports: &Transports<R>) -> Result<Self, NodeError> {
        let section = &scenario.foxglove;
        section.validate()?;
        let host = section.host_addr()?;
        let context = Context::new();
        let status_every = scenario.sim.status_every_ticks();
        let mut taps = Vec::new();
        let decimate = section.every_ticks(scenario.sim.rate_hz);
        for topic in live_topics(scenario) {
            let mut tap = open_tap(transports, &context, topic)?;
            let stride = seq_stride(topic, status_every, scenario.clock_every_ticks());
            tap.set_seq_stride(stride);
            // Per-tick topics only: the status and the events are served whole.
            if stride == 1 {
                tap.set_decimation(decimate);
            }
            taps.push(tap);
        }
        if decimate > 1 {
            tracing::info!(
                every_ticks = decimate,
                rate_hz = section.rate_hz,
                "live view: per-tick topics served every {decimate}th tick (foxglove.rate_hz); the recording has every tick"
            );
        }
        let info = HashMap::from([
            ("scenario".to_string(), scenario.scenario.name.clone()),
            ("model".to_string(), scenario.sim.model.name().to_string()),
            ("rate_hz".to_string(), scenario.sim.rate_hz.to_string()),
            ("namespace".to_string(), scenario.transport.namespace.clone()),
        ]);
        let ports = candidate_ports(section.port, section.port_retries);
        let mut last_error = String::new();
        for port in ports.clone() {
            let started = WebSocketServer::new()
                .name(format!("fracsim {}", scenario.scenario.name))
                .context(&context)
                .bind(host.to_string(), port)
                .message_backlog_size(section.backlog)
                .server_info(info.clone())
                .start_blocking();
            match started {
                Ok(server) => {
                    let addr = SocketAddr::new(host, server.port());
                    if port != section.port {
                        tracing::warn!("foxglove.port {} is taken: serving on {}", section.port, addr.port());
                    }
                    return Ok(Self { server, addr, taps, _context: context });
                }
                Err(e) => last_error = e.to_string(),
            }
        }
        Err(bind_error(host, &ports, last_error))
    }

    /// The address the server listens on.
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// The URL a Foxglove client opens: `ws://HOST:PORT`.
    pub fn url(&self) -> String {
        format!("ws://{}", self.addr)
    }

    /// The served topics, in channel order.
    pub fn topics(&self) -> Vec<&'static str> {
        self.taps.iter().map(|t| t.topic()).collect()
    }

    fn pass(&mut self, final_status: &mut bool) -> Result<usize, NodeError> {
        let mut samples = 0;
        for tap in &mut self.taps {
            let drained = tap.drain()?;
            samples += drained.samples;
            *final_status |= drained.final_status;
        }
        Ok(samples)
    }

    /// Serves until the sim's final status (then [`DRAIN_AFTER_FINAL_STATUS_MS`] more) or a
    /// shutdown request (then one last pass), stops the server and returns the counts.
    pub fn run(mut self, shutdown: &Shutdown) -> Result<LiveSummary, NodeError> {
        let outcome = self.serve(shutdown);
        let summary = LiveSummary {
            url: self.url(),
            clients_at_end: self.server.client_count(),
            topics: self.taps.iter().map(|t| t.counts()).collect(),
            finished: matches!(outcome, Ok(true)),
        };
        self.server.stop().wait_blocking();
        outcome.map(|_| summary)
    }

    /// Whether the run ended on the sim's final status (`false`: on a signal).
    fn serve(&mut self, shutdown: &Shutdown) -> Result<bool, NodeError> {
        let mut final_status = false;
        let mut drain_until: Option<Instant> = None;
        let mut next_report = Instant::now() + Duration::from_millis(LOSS_REPORT_INTERVAL_MS);
        let mut reported_lost = 0;
        loop {
            let samples = self.pass(&mut final_status)?;
            let now = Instant::now();
            if now >= next_report {
                reported_lost = self.report_losses(reported_lost);
                next_report = now + Duration::from_millis(LOSS_REPORT_INTERVAL_MS);
            }
            if final_status {
                let until = *drain_until
                    .get_or_insert_with(|| now + Duration::from_millis(DRAIN_AFTER_FINAL_STATUS_MS));
                if now >= until {
                    self.report_losses(reported_lost);
                    return Ok(true);
                }
            }
            if shutdown.requested() {
                self.pass(&mut final_status)?;
                return Ok(final_status);
            }
            if samples == 0 {
                std::thread::sleep(Duration::from_micros(IDLE_SLEEP_US));
            }
        }
    }

    /// Tells the clients (a warning status) how many samples the live view has missed, when
    /// that grew since `reported`; returns the new total.
    fn report_losses(&self, reported: u64) -> u64 {
        let counts: Vec<_> = self.taps.iter().map(|t| t.counts()).collect();
        let lost: u64 = counts.iter().map(|c| c.lost_before).sum();
        if lost > reported {
            let each: Vec<String> = counts
                .iter()
                .filter(|c| c.lost_before > 0)
                .map(|c| format!("{} {}", c.topic, c.lost_before))
                .collect();
            let text = format!("fracsim live view fell behind: samples lost before it: {}", each.join(", "));
            tracing::warn!("{text}");
            self.server.publish_status(Status::warning(text).with_id("fracsim-live-losses"));
        }
        lost
    }
}

/// What `fracsim-foxglove --check` does: the `[foxglove]` section, the topics it would serve,
/// that some port of the range is free now (bound and closed at once), and the transports'
/// settings and environment.
pub fn check(scenario: &Scenario) -> Result<(), NodeError> {
    let section = &scenario.foxglove;
    section.validate()?;
    let host = section.host_addr()?;
    if live_topics(scenario).is_empty() {
        return Err(NodeError::UnknownTopic("(none: the graph has no topic to serve)".into()));
    }
    let ports = candidate_ports(section.port, section.port_retries);
    let mut last_error = String::new();
    if !ports.clone().any(|p| match TcpListener::bind((host, p)) {
        Ok(_) => true,
        Err(e) => {
            last_error = e.to_string();
            false
        }
    }) {
        return Err(bind_error(host, &ports, last_error));
    }
    fracsim_transport::preflight::check_transports(&scenario.transport)?;
    Ok(())
}

/// Opens the live view ([`LiveView::open`]), calls `on_ready` once it listens, serves until the
/// run ends and returns the counts.
pub fn run<R: PortOpener>(
    scenario: &Scenario,
    transports: &Transports<R>,
    shutdown: &Shutdown,
    on_ready: impl FnOnce(&LiveView),
) -> Result<LiveSummary, NodeError> {
    let view = LiveView::open(scenario, transports)?;
    on_ready(&view);
    view.run(shutdown)
}
