//! The `[foxglove]` section: the live view, a Foxglove WebSocket server (`fracsim-foxglove`)
//! that serves every topic of the graph as it is published.
//!
//! On by default in real time, at `ws://127.0.0.1:8765` (the port Foxglove's "Open connection"
//! dialog proposes); off by default in lockstep, where a run at pace max outruns any viewer.
//! The server reads the topics like any other subscriber: in real time the publishers overwrite
//! what it has not read (iceoryx2 safe overflow), so it never slows the tick.

use std::net::IpAddr;

use serde::{Deserialize, Serialize};

use crate::{Mode, ScenarioError};

/// Default `foxglove.port`: Foxglove's own default for a WebSocket connection.
pub const DEFAULT_FOXGLOVE_PORT: u16 = 8765;
/// Default `foxglove.port_retries`: how many following ports are tried when the port is taken,
/// so that two rigs started with the defaults on one host both get a live view.
pub const DEFAULT_FOXGLOVE_PORT_RETRIES: u16 = 9;
/// Default `foxglove.backlog`: messages queued per client before its oldest are dropped
/// (≈ 0.3 s of a 1 kHz half-car run's three streams).
pub const DEFAULT_FOXGLOVE_BACKLOG: usize = 1024;
/// Largest accepted `foxglove.backlog` (messages).
pub const MAX_FOXGLOVE_BACKLOG: usize = 1 << 20;
/// Largest accepted `foxglove.port_retries`.
pub const MAX_FOXGLOVE_PORT_RETRIES: u16 = 100;
/// Default `foxglove.rate_hz`: per-tick topics are served at most this often (Hz of simulation
/// time). A person watching needs no more, and at 10 kHz encoding and sending every sample cost
/// the live view a CPU of its own on a 2-core machine.
pub const DEFAULT_FOXGLOVE_RATE_HZ: u32 = 1000;

/// The `[foxglove]` section.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FoxgloveSection {
    /// Whether the graph runs the live-view server; unset: on in real time, off in lockstep.
    pub enabled: Option<bool>,
    /// The address the server binds: an IP address (`127.0.0.1` this host only, `0.0.0.0`
    /// every interface, `::` every IPv6 interface) or `localhost`.
    pub host: String,
    /// The TCP port (0: any free port, printed at start-up).
    pub port: u16,
    /// When `port` is taken, the following `port_retries` ports are tried in turn (0: fail).
    pub port_retries: u16,
    /// Messages queued per client before the oldest are dropped (a slow client loses data; the
    /// tick never waits for it).
    pub backlog: usize,
    /// Per-tick topics (states, road, commands) are served at most this often, in Hz of
    /// simulation time: every `sim.rate_hz / rate_hz`-th tick (seq a multiple of it); the rest
    /// is decimated, counted, and never missing from the recording. The status and events are
    /// served whole.
    pub rate_hz: u32,
}

impl Default for FoxgloveSection {
    fn default() -> Self {
        Self {
            enabled: None,
            host: "127.0.0.1".to_string(),
            port: DEFAULT_FOXGLOVE_PORT,
            port_retries: DEFAULT_FOXGLOVE_PORT_RETRIES,
            backlog: DEFAULT_FOXGLOVE_BACKLOG,
            rate_hz: DEFAULT_FOXGLOVE_RATE_HZ,
        }
    }
}

impl FoxgloveSection {
    /// Whether the live view runs for a sim in `mode` (the setting, else on in real time only).
    pub fn enabled_in(&self, mode: Mode) -> bool {
        self.enabled.unwrap_or(mode == Mode::Realtime)
    }

    /// The bind address, checked: an IP address, or `localhost` (127.0.0.1).
    pub fn host_addr(&self) -> Result<IpAddr, ScenarioError> {
        if self.host == "localhost" {
            return Ok(IpAddr::V4(std::net::Ipv4Addr::LOCALHOST));
        }
        self.host.parse().map_err(|_| {
            ScenarioError::invalid(
                "foxglove",
                "host",
                &self.host,
                "must be an IP address or localhost (127.0.0.1 for this host only, 0.0.0.0 for every interface)",
            )
        })
    }

    /// The live view serves a per-tick topic's sample of every this many ticks at `sim_rate_hz`.
    pub fn every_ticks(&self, sim_rate_hz: f64) -> u64 {
        decimation_ticks(sim_rate_hz, self.rate_hz)
    }

    /// Checks the address, the retries, the backlog and the rate.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        self.host_addr()?;
        if self.rate_hz == 0 {
            return Err(ScenarioError::invalid("foxglove", "rate_hz", self.rate_hz, "must be at least 1 Hz"));
        }
        if self.port_retries > MAX_FOXGLOVE_PORT_RETRIES {
            return Err(ScenarioError::invalid(
                "foxglove",
                "port_retries",
                self.port_retries,
                format!("must be in 0..={MAX_FOXGLOVE_PORT_RETRIES}"),
            ));
        }
        if !(1..=MAX_FOXGLOVE_BACKLOG).contains(&self.backlog) {
            return Err(ScenarioError::invalid(
                "foxglove",
                "backlog",
                self.backlog,
                format!("must be in 1..={MAX_FOXGLOVE_BACKLOG} messages"),
            ));
        }
        Ok(())
    }
}

/// Every how many ticks a stream at `sim_rate_hz` goes out to keep to `rate_hz`: the ratio
/// rounded, at least 1 (no decimation when the sim is slower than the rate).
pub fn decimation_ticks(sim_rate_hz: f64, rate_hz: u32) -> u64 {
    ((sim_rate_hz / f64::from(rate_hz.max(1))).round() as u64).max(1)
}
