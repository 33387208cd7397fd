//! What the summary and the plots take from a recording while it streams, in memory that does
//! not grow with the payloads: per topic a [`TopicTally`] (count, ticks covered, repeats, in
//! [`SeqRuns`]), the model's and the reference's [`Row`]s (a few fields per tick), and the sim's
//! last status. Repeats are rare; only when there are some does [`ConflictCheck`] read the file a
//! second time, keeping a payload hash per repeated tick, to tell identical repeats (a restarted
//! road) from different ones (two runs mixed).

use std::collections::{BTreeMap, HashMap};
use std::hash::{DefaultHasher, Hash, Hasher};

use fracsim_msgs::{Message, Reference, RosMessage, SimStatus, STATUS_FLAGS_FINAL};

use std::path::Path;

use crate::recording::{decode_cdr, stream_messages, RecordingError, RecordingInfo};
use crate::seq_runs::SeqRuns;
use crate::series::{reference_row, RecordedModel, Row, TickSeries};

/// A message that does not decode as its topic's type.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DecodeFailure {
    /// The topic.
    pub topic: String,
    /// The message's index in the topic.
    pub index: u64,
    /// The type it was decoded as.
    pub ros_type: &'static str,
    /// What is wrong.
    pub message: String,
}

/// Count and tick coverage of one topic, counted as the file streams.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct TopicTally {
    /// Schema name of the topic's channel.
    pub schema_name: String,
    /// Messages recorded.
    pub count: u64,
    /// Distinct record sequence numbers.
    pub seqs: SeqRuns,
    /// Messages whose sequence number came before (identical or not), the exempt one excluded.
    pub repeats: u64,
    /// Sequence numbers recorded more than once.
    pub repeated: SeqRuns,
    /// Index of a message exempt from the repeat rules: a final status that repeats the tick of
    /// the periodic status just before it, as the last status of the topic (a sim stopped right
    /// after a periodic status sends its final status with that tick).
    pub exempt: Option<u64>,
}

impl TopicTally {
    fn add(&mut self, seq: u32) {
        if !self.seqs.insert(seq) {
            self.repeats += 1;
            self.repeated.insert(seq);
        }
        self.count += 1;
    }
}

/// Everything one streaming pass collects (see the module documentation).
#[derive(Debug, Clone, Default)]
pub struct Scan {
    /// Per-topic tallies by topic name.
    pub topics: BTreeMap<String, TopicTally>,
    states: BTreeMap<&'static str, (RecordedModel, Vec<Row>)>,
    references: Vec<Row>,
    last_status: Option<SimStatus>,
    /// (record seq, final) of the last two statuses, the last one last.
    status_tail: [Option<(u32, bool)>; 2],
}

impl Scan {
    /// Adds one message of `topic` (channel schema `schema_name`, record sequence `seq`, whole
    /// CDR `data`). A message of a tracked topic (a model state, the reference, the sim status)
    /// that does not decode is an error.
    pub fn add(
        &mut self,
        topic: &str,
        schema_name: &str,
        seq: u32,
        data: &[u8],
    ) -> Result<(), DecodeFailure> {
        let tally = self
            .topics
            .entry(topic.to_string())
            .or_insert_with(|| TopicTally { schema_name: schema_name.to_string(), ..TopicTally::default() });
        let index = tally.count;
        tally.add(seq);
        let failure = |ros_type: &'static str| {
            move |message| DecodeFailure { topic: topic.to_string(), index, ros_type, message }
        };
        if topic == SimStatus::TOPIC {
            let s = decode_cdr::<SimStatus>(data).map_err(failure(SimStatus::ROS_TYPE))?;
            // The run's last status: the latest tick, the last received of that tick.
            if self.last_status.is_none_or(|l| s.seq >= l.seq) {
                self.last_status = Some(s);
            }
            self.status_tail = [self.status_tail[1], Some((seq, s.flags & STATUS_FLAGS_FINAL != 0))];
        } else if topic == Reference::TOPIC {
            self.references.push(reference_row(data).map_err(failure(Reference::ROS_TYPE))?);
        } else if let Some(model) = RecordedModel::ALL.into_iter().find(|m| m.state_topic() == topic) {
            let row = model.row(data).map_err(failure(model.ros_type()))?;
            self.states.entry(model.state_topic()).or_insert_with(|| (model, Vec::new())).1.push(row);
        }
        Ok(())
    }

    /// Ends the pass: applies the final-status exemption and sorts the series by tick.
    pub fn finish(mut self) -> ScanResult {
        if let ([Some((before, false)), Some((last, true))], Some(t)) =
            (self.status_tail, self.topics.get_mut(SimStatus::TOPIC))
        {
            if before == last {
                t.repeats -= 1;
                t.exempt = Some(t.count - 1);
            }
        }
        let model = RecordedModel::detect(|topic| self.states.contains_key(topic));
        let states = model
            .and_then(|m| self.states.remove(m.state_topic()))
            .map(|(_, rows)| TickSeries::by_tick(rows))
            .unwrap_or_default();
        ScanResult {
            topics: self.topics,
            model,
            states,
            references: TickSeries::by_tick(self.references),
            last_status: self.last_status,
        }
    }
}

/// The result of a [`Scan`].
#[derive(Debug, Clone, Default)]
pub struct ScanResult {
    /// Per-topic tallies by topic name.
    pub topics: BTreeMap<String, TopicTally>,
    /// The model recorded (the first of [`RecordedModel::ALL`] with a state message).
    pub model: Option<RecordedModel>,
    /// Its state rows by tick (empty without a model).
    pub states: TickSeries,
    /// The `/fracsim/reference` rows by tick.
    pub references: TickSeries,
    /// The sim's last status: the latest tick, the last received of that tick.
    pub last_status: Option<SimStatus>,
}

impl ScanResult {
    /// Whether any topic holds a repeated sequence number (then [`ConflictCheck`] is needed).
    pub fn has_repeats(&self) -> bool {
        self.topics.values().any(|t| !t.repeated.is_empty())
    }
}

/// One topic in the second pass: messages seen, and per repeated seq its first payload hash and
/// whether a later payload differed.
#[derive(Debug, Default)]
struct RepeatedPayloads {
    index: u64,
    first: HashMap<u32, (u64, bool)>,
}

/// The second pass: payload hashes of the repeated ticks only, to count the ticks recorded with
/// different contents. Equal 64-bit hashes are taken as equal payloads.
#[derive(Debug, Default)]
pub struct ConflictCheck {
    topics: HashMap<String, RepeatedPayloads>,
}

impl ConflictCheck {
    /// Adds one message (the same stream as the [`Scan`] that made `scan`).
    pub fn add(&mut self, scan: &ScanResult, topic: &str, seq: u32, data: &[u8]) {
        let Some(tally) = scan.topics.get(topic).filter(|t| !t.repeated.is_empty()) else { return };
        let seen = self.topics.entry(topic.to_string()).or_default();
        let i = seen.index;
        seen.index += 1;
        if tally.exempt == Some(i) || !tally.repeated.contains(seq) {
            return;
        }
        let mut h = DefaultHasher::new();
        data.hash(&mut h);
        let hash = h.finish();
        seen.first
            .entry(seq)
            .and_modify(|(first, conflicting)| *conflicting |= *first != hash)
            .or_insert((hash, false));
    }

    /// Sequence numbers recorded with different contents, per topic.
    pub fn conflicting(&self) -> BTreeMap<String, u64> {
        self.topics
            .iter()
            .map(|(topic, seen)| (topic.clone(), seen.first.values().filter(|(_, c)| *c).count() as u64))
            .collect()
    }
}

/// Streams `path` through a [`Scan`].
pub fn scan(path: &Path) -> Result<(RecordingInfo, ScanResult), RecordingError> {
    let mut scan = Scan::default();
    let info = stream_messages(path, |channel, m| {
        scan.add(&channel.topic, &channel.schema_name, m.sequence, &m.data).map_err(|f| {
            RecordingError::Decode {
                path: path.to_path_buf(),
                topic: f.topic,
                index: usize::try_from(f.index).unwrap_or(usize::MAX),
                ros_type: f.ros_type.to_string(),
                message: f.message,
            }
        })
    })?;
    Ok((info, scan.finish()))
}

/// Sequence numbers recorded with different contents, per topic: a second pass over `path`
/// through a [`ConflictCheck`] when `scan` found repeats, nothing to read otherwise.
pub fn conflicting(path: &Path, scan: &ScanResult) -> Result<BTreeMap<String, u64>, RecordingError> {
    let mut check = ConflictCheck::default();
    if scan.has_repeats() {
        stream_messages(path, |channel, m| {
            check.add(scan, &channel.topic, m.sequence, &m.data);
            Ok::<_, RecordingError>(())
        })?;
    }
    Ok(check.conflicting())
}
