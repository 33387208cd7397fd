//! What the live view did, printed when it ends.

use std::fmt;

use crate::taps::TopicCounts;

/// The counts of one live-view run.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LiveSummary {
    /// The URL it served at.
    pub url: String,
    /// Clients connected when it stopped.
    pub clients_at_end: usize,
    /// Per topic, in channel order.
    pub topics: Vec<TopicCounts>,
    /// It ended on the sim's final status (not on a signal).
    pub finished: bool,
}

impl LiveSummary {
    /// Samples lost before the live view, over every topic.
    pub fn lost_before(&self) -> u64 {
        self.topics.iter().map(|t| t.lost_before).sum()
    }
}

impl fmt::Display for LiveSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let ended = if self.finished { "the sim's final status" } else { "a signal" };
        writeln!(
            f,
            "live view {} ended on {ended}; {} client(s) connected at the end",
            self.url, self.clients_at_end
        )?;
        let width = self.topics.iter().map(|t| t.topic.len()).max().unwrap_or(5).max(5);
        writeln!(
            f,
            "  {:<width$} {:>10} {:>10} {:>12} {:>10}",
            "topic", "received", "served", "lost before", "decimated"
        )?;
        for t in &self.topics {
            writeln!(
                f,
                "  {:<width$} {:>10} {:>10} {:>12} {:>10}",
                t.topic, t.received, t.served, t.lost_before, t.decimated
            )?;
        }
        Ok(())
    }
}
