//! What a recording holds: per-topic counts, sequence continuity and rates, and the file.

use std::fmt;
use std::path::PathBuf;

use fracsim_transport::SeqGapCounter;

/// Why the recorder stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopReason {
    /// The sim published a SimStatus with `STATUS_FLAG_FINISHED`.
    Finished,
    /// The sim published a SimStatus with `STATUS_FLAG_DIVERGED`.
    Diverged,
    /// The sim published a SimStatus with `STATUS_FLAG_FAILED` (it stopped on an error).
    SimFailed,
    /// The sim published a SimStatus with `STATUS_FLAG_STOPPED` (stopped by a signal before its
    /// last tick: the run is incomplete).
    SimStopped,
    /// SIGINT / SIGTERM (or [`fracsim_transport::shutdown::Shutdown::request`]).
    Shutdown,
    /// A runtime error stopped the loop (the file was still finalised).
    Error,
    /// The file was closed by rotation; the run went on in the next file.
    Rotated,
}

impl StopReason {
    /// Lower-case name, as printed and stored in the summary metadata record.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Finished => "finished",
            Self::Diverged => "diverged",
            Self::SimFailed => "sim_failed",
            Self::SimStopped => "sim_stopped",
            Self::Shutdown => "shutdown",
            Self::Error => "error",
            Self::Rotated => "rotated",
        }
    }
}

/// Where a topic's tick index (MCAP sequence, `first_seq`/`last_seq`, gaps) comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TickSource {
    /// The message's own `seq` field (every fracsim message).
    #[default]
    Seq,
    /// The message's stamp divided by the scenario's step, rounded: `/clock`
    /// (rosgraph_msgs/msg/Clock) has no `seq`, and the sim stamps tick k at k · step.
    Stamp {
        /// The step (ns), `Scenario::step_ns()`.
        step_ns: u64,
    },
}

impl TickSource {
    /// The tick of a sample stamped `stamp_ns` under this source (`None` for [`Self::Seq`]):
    /// `stamp_ns / step_ns` rounded to the nearest tick.
    pub fn tick_of_stamp_ns(self, stamp_ns: u64) -> Option<u64> {
        match self {
            Self::Seq => None,
            Self::Stamp { step_ns } => {
                let step = step_ns.max(1);
                Some(stamp_ns / step + u64::from(stamp_ns % step >= step.div_ceil(2)))
            }
        }
    }
}

impl fmt::Display for TickSource {
    /// `seq`, or `stamp/<step> ns` (as stored in the summary metadata record).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Seq => f.write_str("seq"),
            Self::Stamp { step_ns } => write!(f, "stamp/{step_ns} ns"),
        }
    }
}

/// Running statistics of one recorded topic.
#[derive(Debug, Clone)]
pub struct TopicStats {
    /// ROS 2 topic name.
    pub topic: String,
    /// ROS 2 type name (`pkg/msg/Name`).
    pub ros_type: String,
    /// MCAP channel id.
    pub channel_id: u16,
    /// Messages written.
    pub count: u64,
    /// `seq` of the first message written.
    pub first_seq: Option<u64>,
    /// Log time (ns since the UNIX epoch) of the first message.
    pub first_log_ns: u64,
    /// Log time (ns since the UNIX epoch) of the last message.
    pub last_log_ns: u64,
    /// Gaps in `seq` (missing ticks between consecutive messages).
    pub gaps: SeqGapCounter,
    /// Messages whose `seq` was not above the previous one (restarted or duplicated publisher).
    pub rewinds: u64,
    /// Where the tick (`seq`) of each message comes from.
    pub tick_source: TickSource,
}

impl TopicStats {
    /// Empty statistics for a topic whose `seq` steps by `seq_stride` (see
    /// [`SeqGapCounter::with_stride`]).
    pub fn new(topic: &str, ros_type: &str, channel_id: u16, seq_stride: u64) -> Self {
        Self {
            topic: topic.to_string(),
            ros_type: ros_type.to_string(),
            channel_id,
            count: 0,
            first_seq: None,
            first_log_ns: 0,
            last_log_ns: 0,
            gaps: SeqGapCounter::with_stride(seq_stride),
            rewinds: 0,
            tick_source: TickSource::Seq,
        }
    }

    /// These statistics with ticks taken from `tick_source`.
    pub fn with_tick_source(mut self, tick_source: TickSource) -> Self {
        self.tick_source = tick_source;
        self
    }

    /// Notes one written message.
    pub fn observe(&mut self, seq: u64, log_ns: u64) {
        if self.first_seq.is_none() {
            self.first_seq = Some(seq);
            self.first_log_ns = log_ns;
        }
        if self.gaps.last().is_some_and(|last| seq <= last) {
            self.rewinds += 1;
        }
        self.gaps.observe(seq);
        self.count += 1;
        self.last_log_ns = log_ns;
    }

    /// The summary of this topic; `transport_missed` is what the subscriber itself counted lost.
    pub fn summary(&self, transport_missed: u64) -> TopicSummary {
        let span_s = self.last_log_ns.saturating_sub(self.first_log_ns) as f64 * 1e-9;
        let rate_hz = if self.count > 1 && span_s > 0.0 { (self.count - 1) as f64 / span_s } else { 0.0 };
        TopicSummary {
            topic: self.topic.clone(),
            ros_type: self.ros_type.clone(),
            count: self.count,
            first_seq: self.first_seq,
            last_seq: self.gaps.last(),
            gaps: self.gaps.missed(),
            rewinds: self.rewinds,
            transport_missed,
            rate_hz,
            tick_source: self.tick_source,
        }
    }
}

/// One topic of a finished recording.
#[derive(Debug, Clone, PartialEq)]
pub struct TopicSummary {
    /// ROS 2 topic name.
    pub topic: String,
    /// ROS 2 type name.
    pub ros_type: String,
    /// Messages written.
    pub count: u64,
    /// `seq` of the first message (`None` if nothing arrived).
    pub first_seq: Option<u64>,
    /// `seq` of the last message.
    pub last_seq: Option<u64>,
    /// Ticks missing between consecutive messages (sum of `seq` jumps minus one).
    pub gaps: u64,
    /// Messages whose `seq` did not increase (a restarted or duplicating publisher).
    pub rewinds: u64,
    /// Samples the transport itself reported lost (e.g. overwritten iceoryx2 buffer slots).
    pub transport_missed: u64,
    /// Mean receive rate between the first and last message (Hz; 0 with fewer than 2).
    pub rate_hz: f64,
    /// Where the ticks (`first_seq`, `last_seq`, gaps) come from.
    pub tick_source: TickSource,
}

/// One file of a recording.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RecordedFile {
    /// The MCAP file.
    pub path: PathBuf,
    /// Its size (bytes).
    pub bytes: u64,
    /// Messages in it.
    pub messages: u64,
}

/// A finished recording.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordingSummary {
    /// The MCAP file (the first one of a rotated recording).
    pub path: PathBuf,
    /// Its size (bytes; of every file together when rotated).
    pub bytes: u64,
    /// Why recording stopped.
    pub stop: StopReason,
    /// Chunks closed by the flush interval (not by size).
    pub timed_flushes: u64,
    /// Per topic over the whole run (all files), in channel order.
    pub topics: Vec<TopicSummary>,
    /// Every file written, in order (one without rotation).
    pub files: Vec<RecordedFile>,
}

impl RecordingSummary {
    /// The topic named `topic`, if recorded.
    pub fn topic(&self, topic: &str) -> Option<&TopicSummary> {
        self.topics.iter().find(|t| t.topic == topic)
    }

    /// Messages written over all topics.
    pub fn total_messages(&self) -> u64 {
        self.topics.iter().map(|t| t.count).sum()
    }

    /// Gaps over all topics.
    pub fn total_gaps(&self) -> u64 {
        self.topics.iter().map(|t| t.gaps).sum()
    }
}

fn seq_text(seq: Option<u64>) -> String {
    seq.map_or_else(|| "-".to_string(), |s| s.to_string())
}

impl fmt::Display for RecordingSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "fracsim-recorder: {} ({} bytes, stopped: {}, {} messages, {} gaps)",
            self.path.display(),
            self.bytes,
            self.stop.name(),
            self.total_messages(),
            self.total_gaps()
        )?;
        if self.files.len() > 1 {
            for file in &self.files {
                writeln!(
                    f,
                    "  file {} ({} bytes, {} messages)",
                    file.path.display(),
                    file.bytes,
                    file.messages
                )?;
            }
        }
        writeln!(
            f,
            "  {:<28} {:>8} {:>9} {:>9} {:>6} {:>7} {:>10}",
            "topic", "count", "first_seq", "last_seq", "gaps", "missed", "rate_hz"
        )?;
        for t in &self.topics {
            writeln!(
                f,
                "  {:<28} {:>8} {:>9} {:>9} {:>6} {:>7} {:>10.1}",
                t.topic,
                t.count,
                seq_text(t.first_seq),
                seq_text(t.last_seq),
                t.gaps,
                t.transport_missed,
                t.rate_hz
            )?;
        }
        for t in &self.topics {
            if let TickSource::Stamp { step_ns } = t.tick_source {
                writeln!(
                    f,
                    "  {} has no seq: its tick is stamp / {step_ns} ns, and its gaps are missing ticks \
                     as for the other topics",
                    t.topic
                )?;
            }
            if let Some(first) = t.first_seq.filter(|&s| s > 0) {
                writeln!(
                    f,
                    "  {} starts at seq {first}: the ticks before it were not received (late start or \
                     leading loss, not counted as gaps)",
                    t.topic
                )?;
            }
        }
        Ok(())
    }
}
