//! What a replay did: messages per topic, wall duration, achieved rate and lateness.

use std::fmt;
use std::path::PathBuf;

use fracsim_transport::clock::LatenessSummary;

/// Why the replay stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopReason {
    /// Every message was played (once, or the last pass of a loop ended by a signal).
    Finished,
    /// SIGINT / SIGTERM (or [`fracsim_transport::shutdown::Shutdown::request`]) mid-pass.
    Shutdown,
    /// `--follow-sim`: the live sim sent its final status.
    SimEnded,
}

impl StopReason {
    /// Lower-case name, as printed.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Finished => "finished",
            Self::Shutdown => "shutdown",
            Self::SimEnded => "the sim ended",
        }
    }
}

/// One played topic.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TopicCount {
    /// Topic name.
    pub topic: String,
    /// ROS 2 type name.
    pub ros_type: String,
    /// Messages published.
    pub published: u64,
    /// Samples the publishers dropped.
    pub dropped: u64,
    /// `/clock` derived from the header stamps (the recording has no `/clock` channel).
    pub derived: bool,
}

/// A finished replay.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplaySummary {
    /// The recording.
    pub path: PathBuf,
    /// Why it stopped.
    pub stop: StopReason,
    /// Passes started over the recording (more than 1 with `--loop`).
    pub passes: u64,
    /// Wall time from the first message sent to the last (s).
    pub wall_s: f64,
    /// Recorded (log) time covered by the messages sent, summed over passes (s).
    pub recorded_s: f64,
    /// Achieved rate: `recorded_s / wall_s` (0 when either is 0).
    pub achieved_rate: f64,
    /// Lateness of the messages sent against their deadlines (zeros at `--rate max`).
    pub lateness: LatenessSummary,
    /// Per played topic, in channel order (the derived `/clock` last).
    pub topics: Vec<TopicCount>,
    /// `--follow-sim`: the newest state seq seen, and the samples not sent because the sim had
    /// stepped past their tick.
    pub followed: Option<(Option<u64>, u64)>,
}

impl ReplaySummary {
    /// Messages published over all topics.
    pub fn total_published(&self) -> u64 {
        self.topics.iter().map(|t| t.published).sum()
    }

    /// The entry for `topic`, if played.
    pub fn topic(&self, topic: &str) -> Option<&TopicCount> {
        self.topics.iter().find(|t| t.topic == topic)
    }
}

impl fmt::Display for ReplaySummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "fracsim-replay: {} (stopped: {}, {} pass(es), {} messages in {:.3} s wall for {:.3} s recorded, \
             achieved rate {:.3}x, lateness p50 {:.0} us p99 {:.0} us max {:.0} us)",
            self.path.display(),
            self.stop.name(),
            self.passes,
            self.total_published(),
            self.wall_s,
            self.recorded_s,
            self.achieved_rate,
            self.lateness.p50_us,
            self.lateness.p99_us,
            self.lateness.max_us
        )?;
        writeln!(f, "  {:<32} {:<34} {:>9} {:>8}", "topic", "type", "published", "dropped")?;
        for t in &self.topics {
            let topic = if t.derived { format!("{} (from stamps)", t.topic) } else { t.topic.clone() };
            writeln!(f, "  {:<32} {:<34} {:>9} {:>8}", topic, t.ros_type, t.published, t.dropped)?;
        }
        if let Some((seen, skipped)) = self.followed {
            let seen = seen.map_or("none".to_string(), |s| s.to_string());
            writeln!(
                f,
                "  followed the sim to state {seen}; {skipped} samples not sent (their tick was past)"
            )?;
        }
        Ok(())
    }
}
