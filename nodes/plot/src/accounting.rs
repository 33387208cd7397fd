//! Where every sample of a run's per-tick topics went: of the ticks 0..=N of each topic, how
//! many the recording holds, and of those it lacks, how many its publisher never sent (the road
//! skips ticks already past in real time, and starts at the tick it joins), how many the
//! publisher dropped (and counted), and how many were sent but lost before the recorder read
//! them (its queue overwritten: in real time a recorder that falls behind loses its oldest
//! unread samples, and counts them). The publishers' counts come from their nodes' reports (the
//! supervisor reads them) or, for the sim's, from its final status; a topic whose publisher did
//! not report (an external node) says so rather than guess.

use std::collections::BTreeMap;
use std::fmt;

use fracsim_msgs::{DacOutput, FaultStatus, Message, SimStatus, CLOCK_TOPIC};

use crate::summary::{Summary, TopicStats};

/// What a topic's publisher says it did (its node's report, which the supervisor reads).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SourceCounts {
    /// Ticks it never sent: skipped as already past, or before it started.
    pub not_sent: u64,
    /// Samples its publisher dropped and counted.
    pub dropped: u64,
    /// Samples its mirror for outside tools did not send (`transport.ros2.mirror_rate_hz`).
    pub decimated: u64,
}

/// One topic's ticks, accounted for.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TopicAccount {
    /// The topic.
    pub topic: String,
    /// Ticks of the run that should have a sample (0..=N).
    pub expected: u64,
    /// Samples the recording holds (each tick once).
    pub recorded: u64,
    /// Ticks the recording lacks.
    pub missing: u64,
    /// Ticks the publisher never sent (skipped as past, or before it started); `None` when the
    /// publisher did not report.
    pub not_sent: Option<u64>,
    /// Samples the publisher dropped and counted; `None` when unknown.
    pub dropped: Option<u64>,
    /// What remains: sent, yet never read by the recorder (`None` when the publisher's counts
    /// are unknown).
    pub lost_before_recorder: Option<u64>,
    /// Ticks the recorder itself counted missing between its messages.
    pub recorder_counted: Option<u64>,
    /// Samples a mirror for outside tools did not send (ROS 2 `mirror_rate_hz`); not missing
    /// from the recording.
    pub decimated: Option<u64>,
}

impl TopicAccount {
    /// Whether the counts do not add up: the publisher says it sent fewer samples than the
    /// recording lacks can explain, or claims more losses than are missing.
    pub fn unexplained(&self) -> bool {
        match (self.not_sent, self.dropped) {
            (Some(n), Some(d)) => n + d > self.missing,
            _ => false,
        }
    }
}

/// The sim status field that counts `topic`'s publisher drops, if the sim publishes it.
fn sim_dropped(topic: &str, s: &SimStatus) -> Option<u64> {
    match topic {
        t if t == SimStatus::TOPIC => Some(s.dropped_status),
        t if t == FaultStatus::TOPIC => Some(s.dropped_fault_status),
        t if t == DacOutput::TOPIC => Some(s.dropped_dac),
        t if t == CLOCK_TOPIC => Some(s.dropped_clock),
        t if t.ends_with("/measured_state") => Some(s.dropped_measured_state),
        t if t.ends_with("/state") => Some(s.dropped_state),
        _ => None,
    }
}

/// The per-tick topics of `summary` (not the status, `/clock` or events), accounted for with
/// what their publishers reported (`sources`, by topic), over ticks 0..=N of the run's final
/// status. Empty when the recording has no final status.
pub fn accounts(summary: &Summary, sources: &BTreeMap<String, SourceCounts>) -> Vec<TopicAccount> {
    let Some(last) = summary.last_status.filter(|s| s.flags & fracsim_msgs::STATUS_FLAGS_FINAL != 0) else {
        return Vec::new();
    };
    let per_tick = |t: &&TopicStats| {
        !fracsim_msgs::STATUS_PERIOD_TOPICS.contains(&t.topic.as_str())
            && !fracsim_msgs::EVENT_TOPICS.contains(&t.topic.as_str())
            && t.topic != CLOCK_TOPIC
    };
    summary
        .topics
        .iter()
        .filter(per_tick)
        .map(|t| {
            let expected = last.seq + 1;
            // Samples of ticks after the last (the road runs ahead) are not the run's.
            let beyond = t.seq_range.map_or(0, |(_, hi)| u64::from(hi).saturating_sub(last.seq));
            let recorded = (t.count - t.duplicates).saturating_sub(beyond);
            let missing = expected.saturating_sub(recorded);
            let report = sources.get(&t.topic);
            let from_sim = sim_dropped(&t.topic, &last);
            let (not_sent, dropped) = match (report, from_sim) {
                (Some(r), _) => (Some(r.not_sent), Some(r.dropped)),
                // The sim sends every tick; its status counts what its publishers dropped.
                (None, Some(d)) => (Some(0), Some(d)),
                (None, None) => (None, None),
            };
            let lost_before_recorder = match (not_sent, dropped) {
                (Some(n), Some(d)) => Some(missing.saturating_sub(n + d)),
                _ => None,
            };
            TopicAccount {
                topic: t.topic.clone(),
                expected,
                recorded,
                missing,
                not_sent,
                dropped,
                lost_before_recorder,
                recorder_counted: summary.recorder_gaps.get(&t.topic).copied(),
                decimated: report.map(|r| r.decimated),
            }
        })
        .collect()
}

/// The accounting table, one line per topic.
pub struct Accounting<'a>(pub &'a [TopicAccount]);

impl fmt::Display for Accounting<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.0.is_empty() {
            return Ok(());
        }
        let width = self.0.iter().map(|t| t.topic.len()).max().unwrap_or(0).max(24);
        let opt = |v: Option<u64>| v.map_or("?".to_string(), |n| n.to_string());
        writeln!(
            f,
            "where the samples went (ticks 0..={}; ? = the publisher did not report: an external node):",
            self.0[0].expected.saturating_sub(1)
        )?;
        writeln!(
            f,
            "  {:<width$} {:>8} {:>8} {:>8} {:>9} {:>8} {:>14} {:>16}",
            "topic",
            "ticks",
            "recorded",
            "missing",
            "not sent",
            "dropped",
            "lost → recorder",
            "ROS 2 decimated"
        )?;
        for t in self.0 {
            let lost = match (t.lost_before_recorder, t.recorder_counted) {
                (Some(l), Some(c)) if l > 0 => format!("{l} ({c} counted)"),
                (l, _) => opt(l),
            };
            writeln!(
                f,
                "  {:<width$} {:>8} {:>8} {:>8} {:>9} {:>8} {:>14} {:>16}{}",
                t.topic,
                t.expected,
                t.recorded,
                t.missing,
                opt(t.not_sent),
                opt(t.dropped),
                lost,
                t.decimated.map_or("-".to_string(), |d| d.to_string()),
                if t.unexplained() { "  UNEXPLAINED: the counts do not add up" } else { "" }
            )?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn account(missing: u64, not_sent: u64, dropped: u64) -> TopicAccount {
        TopicAccount {
            topic: "/fracsim/road".into(),
            expected: 100_001,
            recorded: 100_001 - missing,
            missing,
            not_sent: Some(not_sent),
            dropped: Some(dropped),
            lost_before_recorder: Some(missing.saturating_sub(not_sent + dropped)),
            recorder_counted: Some(missing - not_sent),
            decimated: Some(0),
        }
    }

    #[test]
    fn what_is_missing_is_split_into_not_sent_dropped_and_lost_before_the_recorder() {
        // The 10 kHz half-car's road: 985 missing, 800 skipped as past, none dropped: 185 were
        // sent and overwritten before the recorder read them.
        let a = account(985, 800, 0);
        assert_eq!(a.lost_before_recorder, Some(185));
        assert!(!a.unexplained());
        let text = Accounting(&[a]).to_string();
        assert!(text.contains("985") && text.contains("800") && text.contains("185 (185 counted)"), "{text}");
        // A publisher claiming more losses than are missing does not add up.
        assert!(account(10, 8, 5).unexplained());
    }
}
