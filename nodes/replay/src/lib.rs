//! fracsim replay node: plays an MCAP recording (as written by `fracsim-recorder`, or any ROS 2
//! profile MCAP of `fracsim_msgs` types) back onto the same topics over iceoryx2 and ROS 2, so a
//! recorded road or state stream can drive a controller or a ROS 2 consumer.
//!
//! - Channels with schema `fracsim_msgs/msg/X` (and `rosgraph_msgs/msg/Clock`) and message
//!   encoding `cdr` are decoded (after the 4-byte encapsulation header) into the matching struct
//!   and published typed on the channel's topic through a [`FanoutPublisher`] of every selected
//!   transport ([`outlets`]).
//! - Messages go out in file order on absolute deadlines `start + (logTime − logTime₀) / rate`
//!   ([`schedule`]); `rate` max sends them as fast as possible.
//! - `/clock` (ROS 2 only): the recording's own `/clock` channel if it has one, else derived
//!   from the messages' header stamps (sim time), published whenever the stamp advances.
//! - `--loop` starts over at the first message after the last (seq and `/clock` restart).
//! - `--follow-sim` feeds a live sim instead, on its time base ([`follow`]): each recorded
//!   input sample (road, command, reference) goes out once the sim's states have reached its
//!   tick − lookahead, so the sim applies recorded sample k at its tick k.
//!
//! [`FanoutPublisher`]: fracsim_transport::ports::FanoutPublisher
#![forbid(unsafe_code)]
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used, clippy::panic))]

mod error;
pub mod follow;
pub mod outlets;
pub mod recording;
pub mod schedule;
pub mod summary;

pub use error::{OptionError, ReplayError, EXIT_INPUT, EXIT_RUNTIME};
pub use recording::{ChannelInfo, Recording};
pub use schedule::{parse_topics, Rate, Schedule};
pub use summary::{ReplaySummary, StopReason, TopicCount};

use std::collections::BTreeMap;
use std::path::Path;
use std::time::Duration;

use fracsim_msgs::{Clock, RosMessage, Time, CLOCK_TOPIC};
use fracsim_scenario::{Scenario, ScenarioError};
use fracsim_transport::clock::{duration_ns, LatenessStats, MonotonicClock, SystemClock};
use fracsim_transport::config::{TransportConfig, TransportKind};
use fracsim_transport::ports::{PortOpener, Transports};
use fracsim_transport::ros2::{open_clock, ClockOpener, Ros2Publisher};
use fracsim_transport::shutdown::Shutdown;

use crate::follow::{header_seq, Gate, SimFollower, INPUT_TOPICS};
use crate::outlets::{open_outlet, Outlet, OutletError, PLAYABLE_TYPES};
use crate::schedule::wait_until;

/// The node's name (`fracsim-replay`, ROS 2 node `fracsim_replay`).
pub const NODE_NAME: &str = "replay";
/// The line printed on stdout once every port is open.
pub const READY_LINE: &str = "fracsim-replay ready";
/// The message encoding replay decodes.
pub const MESSAGE_ENCODING: &str = "cdr";
/// The scenario replay reads `--set transport.*` overrides into when no `--scenario` is given
/// (only its `[transport]` section is used).
pub const DEFAULT_SCENARIO_TOML: &str = "[scenario]\nname = \"replay\"\nduration_s = 1.0\n";

/// What to play and how.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayOptions {
    /// Speed.
    pub rate: Rate,
    /// Start over after the last message until shutdown.
    pub looping: bool,
    /// Topics to play; empty plays every channel. `/clock` is always accepted (it is derived
    /// from the stamps when the recording has no `/clock` channel).
    pub topics: Vec<String>,
    /// Feed a live sim on its time base, this many ticks ahead of its states ([`follow`]);
    /// then only input topics are played and `rate`, `looping` and `/clock` do not apply.
    pub follow: Option<u64>,
}

impl Default for ReplayOptions {
    fn default() -> Self {
        Self { rate: Rate::Factor(1.0), looping: false, topics: Vec::new(), follow: None }
    }
}

impl ReplayOptions {
    fn selects(&self, topic: &str) -> bool {
        let listed = self.topics.is_empty() || self.topics.iter().any(|t| t == topic);
        listed && (self.follow.is_none() || INPUT_TOPICS.contains(&topic))
    }
}

/// The transport configuration: the `[transport]` section of `scenario` (or the defaults)
/// with `overrides` (`section.key=value`, the scenario crate's override syntax: a run's join
/// line) applied; the whole scenario is validated with them.
pub fn transport_config(
    scenario: Option<&Path>,
    overrides: &[String],
) -> Result<TransportConfig, ReplayError> {
    let scenario = match scenario {
        Some(path) => Scenario::load(path, overrides)?,
        None => Scenario::from_toml_str(DEFAULT_SCENARIO_TOML, Path::new("(replay defaults)"), overrides)?,
    };
    Ok(scenario.transport)
}

/// Refuses a transport set that reaches no other process: crossbeam channels only connect
/// threads of one process, so `transports = ["crossbeam"]` would play into the void.
pub fn check_reaches_other_processes(transport: &TransportConfig) -> Result<(), ReplayError> {
    if transport.uses(TransportKind::Iceoryx2) || transport.uses(TransportKind::Ros2) {
        return Ok(());
    }
    let listed: Vec<&str> = transport.transports.iter().map(|k| k.name()).collect();
    Err(ScenarioError::invalid(
        "transport",
        "transports",
        format!("{listed:?}"),
        "crossbeam only reaches threads of one process, and replay plays to other processes: select \
         \"iceoryx2\" (one host) or \"ros2\" (any host)",
    )
    .into())
}

/// `/clock` derived from the header stamps: published whenever the stamp advances.
struct DerivedClock {
    port: Ros2Publisher<Clock>,
    last: Option<Time>,
    published: u64,
}

impl DerivedClock {
    fn observe(&mut self, stamp: Time) -> Result<(), ReplayError> {
        if self.last.is_none_or(|last| stamp > last) {
            self.port.offer(&Clock { clock: stamp })?;
            self.last = Some(stamp);
            self.published += 1;
        }
        Ok(())
    }
}

/// A recording with the ports to play it on.
pub struct Replay {
    recording: Recording,
    options: ReplayOptions,
    outlets: BTreeMap<u16, Box<dyn Outlet>>,
    derived_clock: Option<DerivedClock>,
    follower: Option<SimFollower>,
}

impl Replay {
    /// Reads `path` ([`Recording::open`]) and opens its ports ([`Replay::from_recording`]).
    pub fn open<R: PortOpener + ClockOpener>(
        path: &Path,
        options: ReplayOptions,
        transports: &Transports<R>,
    ) -> Result<Self, ReplayError> {
        Self::from_recording(Recording::open(path)?, options, transports)
    }

    /// Checks the topic filter and every selected channel (schema name one of
    /// [`PLAYABLE_TYPES`], encoding `cdr`) before opening any port, then opens one publisher
    /// per selected channel and the `/clock` publisher.
    pub fn from_recording<R: PortOpener + ClockOpener>(
        recording: Recording,
        options: ReplayOptions,
        transports: &Transports<R>,
    ) -> Result<Self, ReplayError> {
        if let Some(reason) = &recording.truncated {
            tracing::warn!(path = %recording.path().display(), %reason, "recording cut short: playing the messages before the cut");
        }
        let topics = recording.topics();
        if let Some(bad) = options.topics.iter().find(|t| *t != CLOCK_TOPIC && !topics.contains(&t.as_str()))
        {
            return Err(ReplayError::Topics {
                value: bad.clone(),
                reason: format!(
                    "not a topic of {} (one of {})",
                    recording.path().display(),
                    topics.join(", ")
                ),
            });
        }
        if options.follow.is_some() {
            if let Some(bad) = options.topics.iter().find(|t| !INPUT_TOPICS.contains(&t.as_str())) {
                return Err(ReplayError::Topics {
                    value: bad.clone(),
                    reason: format!(
                        "--follow-sim feeds a live sim its inputs ({}); it publishes {bad} itself",
                        INPUT_TOPICS.join(", ")
                    ),
                });
            }
        }
        let selected: Vec<&ChannelInfo> =
            recording.channels.values().filter(|c| options.selects(&c.topic)).collect();
        for c in &selected {
            let unknown = |what: &'static str, value: &str, expected: String| ReplayError::UnknownChannel {
                path: recording.path().to_path_buf(),
                topic: c.topic.clone(),
                what,
                value: value.to_string(),
                expected,
            };
            if c.message_encoding != MESSAGE_ENCODING {
                return Err(unknown("message encoding", &c.message_encoding, MESSAGE_ENCODING.to_string()));
            }
            if !PLAYABLE_TYPES.contains(&c.schema_name.as_str()) {
                return Err(unknown(
                    "schema name",
                    &c.schema_name,
                    format!("one of {}", PLAYABLE_TYPES.join(", ")),
                ));
            }
        }
        // Only channels holding a message are listed: none selected, nothing to play.
        if selected.is_empty() {
            return Err(ReplayError::NothingToPlay {
                path: recording.path().to_path_buf(),
                selection: if options.topics.is_empty() {
                    "any channel".to_string()
                } else {
                    options.topics.join(", ")
                },
                truncated: recording.truncated.clone(),
            });
        }
        let mut outlets = BTreeMap::new();
        for c in selected {
            match open_outlet(transports, &c.schema_name, &c.topic)? {
                Some(outlet) => {
                    outlets.insert(c.id, outlet);
                }
                None => {
                    tracing::warn!(topic = %c.topic, "no ROS 2 transport selected: the recorded /clock is not replayed")
                }
            }
        }
        let has_clock = recording.channels.values().any(|c| c.schema_name == Clock::ROS_TYPE);
        // Following a live sim: the sim is the one `/clock` writer.
        let derived_clock = if has_clock || !options.selects(CLOCK_TOPIC) || options.follow.is_some() {
            None
        } else {
            open_clock(transports)?.map(|port| DerivedClock { port, last: None, published: 0 })
        };
        let follower =
            options.follow.map(|lookahead| SimFollower::open(transports, lookahead)).transpose()?;
        Ok(Self { recording, options, outlets, derived_clock, follower })
    }

    /// The recording.
    pub fn recording(&self) -> &Recording {
        &self.recording
    }

    /// The topics played, in channel order (`/clock` last when derived from the stamps).
    pub fn topics(&self) -> Vec<&str> {
        let mut topics: Vec<&str> = self.outlets.values().map(|o| o.topic()).collect();
        if self.derived_clock.is_some() {
            topics.push(CLOCK_TOPIC);
        }
        topics
    }

    /// Plays on the host's monotonic clock until the end (every pass with `looping`) or a
    /// shutdown request.
    pub fn run(self, shutdown: &Shutdown) -> Result<ReplaySummary, ReplayError> {
        self.run_with_clock(&SystemClock::new(), shutdown)
    }

    /// Plays with deadlines on `clock` (a mock clock in tests).
    pub fn run_with_clock<C: MonotonicClock>(
        self,
        clock: &C,
        shutdown: &Shutdown,
    ) -> Result<ReplaySummary, ReplayError> {
        let Self { recording, options, mut outlets, mut derived_clock, mut follower } = self;
        let mut lateness = LatenessStats::new()?;
        let mut passes = 0;
        let mut recorded_ns = 0u64;
        let mut sent_span: Option<(Duration, Duration)> = None;
        // Log-time range of the messages sent in the current pass.
        let mut pass_log: Option<(u64, u64)> = None;
        let stop = 'passes: loop {
            recorded_ns += pass_log.take().map_or(0, |(lo, hi)| hi - lo);
            passes += 1;
            if passes > 1 {
                tracing::info!(pass = passes, "--loop: starting over at the first message (seq restarts)");
            }
            let schedule = Schedule::new(clock.now(), recording.first_log_ns, options.rate);
            let mut counts: BTreeMap<u16, u64> = BTreeMap::new();
            for message in recording.messages() {
                let (channel, log_ns, data) = message?;
                let Some(outlet) = outlets.get_mut(&channel) else { continue };
                if shutdown.requested() {
                    break 'passes StopReason::Shutdown;
                }
                if let Some(f) = follower.as_mut() {
                    let seq = header_seq(&data).ok_or_else(|| ReplayError::Decode {
                        path: recording.path().to_path_buf(),
                        topic: outlet.topic().to_string(),
                        index: counts.get(&channel).copied().unwrap_or(0),
                        ros_type: outlet.ros_type().to_string(),
                        detail: "no stamp/seq header to follow the sim by".to_string(),
                    })?;
                    match f.gate(seq, clock, shutdown)? {
                        Gate::Send => {}
                        Gate::Past => continue,
                        Gate::SimEnded => break 'passes StopReason::SimEnded,
                        Gate::Shutdown => break 'passes StopReason::Shutdown,
                    }
                } else if let Some(due) = schedule.due(log_ns) {
                    if !wait_until(clock, due, || shutdown.requested()) {
                        break 'passes StopReason::Shutdown;
                    }
                    lateness.record(duration_ns(clock.now().saturating_sub(due)), false);
                }
                let index = counts.entry(channel).or_insert(0);
                let stamp = outlet.play(&data).map_err(|e| match e {
                    OutletError::Transport(e) => ReplayError::Transport(e),
                    OutletError::Decode(detail) => ReplayError::Decode {
                        path: recording.path().to_path_buf(),
                        topic: outlet.topic().to_string(),
                        index: *index,
                        ros_type: outlet.ros_type().to_string(),
                        detail,
                    },
                })?;
                *index += 1;
                if let (Some(derived), false) = (derived_clock.as_mut(), outlet.is_clock()) {
                    derived.observe(stamp)?;
                }
                let now = clock.now();
                sent_span = Some(sent_span.map_or((now, now), |(first, _)| (first, now)));
                pass_log =
                    Some(pass_log.map_or((log_ns, log_ns), |(lo, hi)| (lo.min(log_ns), hi.max(log_ns))));
            }
            if !options.looping || pass_log.is_none() {
                break StopReason::Finished;
            }
            if shutdown.requested() {
                break StopReason::Shutdown;
            }
            if let Some(derived) = derived_clock.as_mut() {
                derived.last = None;
            }
        };
        // The last pass, also when a shutdown cut it short.
        recorded_ns += pass_log.map_or(0, |(lo, hi)| hi - lo);
        let wall_s = sent_span.map_or(0.0, |(first, last)| (last - first).as_secs_f64());
        let recorded_s = recorded_ns as f64 * 1e-9;
        let mut topics: Vec<TopicCount> = outlets
            .values()
            .map(|o| TopicCount {
                topic: o.topic().to_string(),
                ros_type: o.ros_type().to_string(),
                published: o.published(),
                dropped: o.dropped(),
                derived: false,
            })
            .collect();
        if let Some(d) = &derived_clock {
            topics.push(TopicCount {
                topic: CLOCK_TOPIC.to_string(),
                ros_type: Clock::ROS_TYPE.to_string(),
                published: d.published,
                dropped: d.port.lost(),
                derived: true,
            });
        }
        Ok(ReplaySummary {
            path: recording.path().to_path_buf(),
            stop,
            passes,
            wall_s,
            recorded_s,
            achieved_rate: if wall_s > 0.0 && recorded_s > 0.0 { recorded_s / wall_s } else { 0.0 },
            lateness: lateness.summary(),
            topics,
            followed: follower.map(|f| (f.last_seen(), f.skipped())),
        })
    }
}

/// Opens the replay ([`Replay::open`]), calls `on_ready` once every port is open, plays and
/// returns the summary.
pub fn run<R: PortOpener + ClockOpener>(
    path: &Path,
    options: ReplayOptions,
    transports: &Transports<R>,
    shutdown: &Shutdown,
    on_ready: impl FnOnce(&Replay),
) -> Result<ReplaySummary, ReplayError> {
    let replay = Replay::open(path, options, transports)?;
    on_ready(&replay);
    replay.run(shutdown)
}
