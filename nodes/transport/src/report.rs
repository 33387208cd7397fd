//! What a node did to its streams, as it exits, for its supervisor: the line
//! `fracsim-<node> report: <json>` on stdout, per topic it published: samples published,
//! dropped by its publisher, decimated on an outside mirror, skipped at the source. The
//! supervisor sets these beside the recording, so every sample missing from it is accounted
//! for (docs/recording.md).

use serde::{Deserialize, Serialize};

/// One topic a node published.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct TopicReport {
    /// The topic (as in the recording: without the run's namespace).
    pub topic: String,
    /// Samples published (offered to every transport).
    pub published: u64,
    /// Samples its publisher dropped on the way to slow consumers (counted by the publisher).
    pub dropped: u64,
    /// Samples a mirror for outside tools did not send to keep to its rate (never a loss of
    /// the recording).
    pub decimated: u64,
    /// Samples never published because their tick had already passed (the road in real time).
    pub skipped: u64,
}

/// Everything a node reports.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct NodeReport {
    /// Per topic it published.
    pub topics: Vec<TopicReport>,
}

impl NodeReport {
    /// The stdout line of `program` (`fracsim-road`) carrying this report.
    pub fn line(&self, program: &str) -> String {
        let json = serde_json::to_string(self).unwrap_or_else(|_| "{}".to_string());
        format!("{program} report: {json}")
    }

    /// The report in a line's JSON.
    pub fn parse(json: &str) -> Result<Self, serde_json::Error> {
        serde_json::from_str(json)
    }

    /// The report of `topic`, if the node published it.
    pub fn topic(&self, topic: &str) -> Option<&TopicReport> {
        self.topics.iter().find(|t| t.topic == topic)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_report_goes_out_as_one_line_and_comes_back_the_same() {
        let r = NodeReport {
            topics: vec![TopicReport {
                topic: "/fracsim/road".into(),
                published: 9016,
                skipped: 985,
                ..Default::default()
            }],
        };
        let line = r.line("fracsim-road");
        let json = line.strip_prefix("fracsim-road report: ").unwrap();
        assert!(!json.contains('\n'));
        assert_eq!(NodeReport::parse(json).unwrap(), r);
        assert_eq!(r.topic("/fracsim/road").map(|t| t.skipped), Some(985));
    }
}
