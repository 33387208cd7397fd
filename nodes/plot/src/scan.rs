//! What the summary and the plots take from a recording while it streams: per topic a
//! [`TopicTally`] (count, ticks covered, repeats, in [`SeqRuns`]), the shape of the model's and
//! the reference's series ([`SeriesShape`]: first and last tick, road crossings, the reference's
//! first step), and the sim's last status — memory that does not grow with the run. On request
//! ([`Scan::new`]`(true)`, for tests and small files) it also keeps the [`Row`]s (a few fields per
//! tick). The PNG's second pass is [`decimated`]; the summary's second pass
//! ([`crate::metrics_pass`]) takes what the metrics need and, where a topic repeats ticks, hashes
//! the repeated ones ([`ConflictCheck`]) to tell identical repeats (a restarted road) from
//! different ones (two runs mixed).

use std::collections::{BTreeMap, HashMap};
use std::hash::{DefaultHasher, Hash, Hasher};
use std::path::Path;

use fracsim_msgs::{
    FaultStatus, Message, ParameterChange, Reference, RosMessage, SimStatus, PARAMETER_NODE_CONTROLLER,
    PARAMETER_NODE_ROAD, STATUS_FLAGS_FINAL,
};

use crate::metrics::{Crossings, StepFinder};
use crate::recording::{decode_cdr, stream_messages, RecordingError, RecordingInfo};
use crate::seq_runs::SeqRuns;
use crate::series::{
    detect_model, model_of_topic, reference_row, Decimated, RecordedModel, RecordedState, Row, TickSeries,
};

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

/// The shape of one series while it streams. Rows are taken "in order" when their tick is newer
/// than every tick before (the sim publishes in order; a repeat or a late arrival is not taken):
/// the road crossings, the reference's step and the row index ([`SeriesShape::in_order`]) count
/// those, as a second pass over the same file does.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SeriesShape {
    /// The row of the smallest tick.
    pub first: Option<Row>,
    /// The row of the largest tick (the last received of it).
    pub last: Option<Row>,
    /// Rows taken in order.
    pub in_order: usize,
    /// Rising zero crossings of the road column (vehicle models).
    pub crossings: Crossings,
    /// The first step of the reference column (MSD state, reference topic).
    pub steps: StepFinder,
}

impl SeriesShape {
    /// Adds a row; whether it was taken in order.
    pub fn add(&mut self, row: &Row, road_column: Option<usize>, reference_column: Option<usize>) -> bool {
        if self.first.is_none_or(|f| row.seq < f.seq) {
            self.first = Some(*row);
        }
        let in_order = self.last.is_none_or(|l| row.seq > l.seq);
        if self.last.is_none_or(|l| row.seq >= l.seq) {
            self.last = Some(*row);
        }
        if in_order {
            self.in_order += 1;
            if let Some(c) = road_column {
                self.crossings.add(row.t_s, row.values[c]);
            }
            if let Some(c) = reference_column {
                self.steps.add(row.values[c]);
            }
        }
        in_order
    }

    /// Record length (s), first to last tick.
    pub fn duration_s(&self) -> f64 {
        self.first.zip(self.last).map_or(0.0, |(f, l)| l.t_s - f.t_s)
    }
}

/// Everything one streaming pass collects (see the module documentation).
#[derive(Debug, Clone, Default)]
pub struct Scan {
    keep_rows: bool,
    /// Per-topic tallies by topic name.
    pub topics: BTreeMap<String, TopicTally>,
    states: BTreeMap<&'static str, (RecordedModel, SeriesShape, Vec<Row>)>,
    references: (SeriesShape, Vec<Row>),
    last_status: Option<SimStatus>,
    last_faults: Option<FaultStatus>,
    /// Every parameter change recorded, in order.
    parameter_changes: Vec<ParameterChange>,
    /// (record seq, final) of the last two statuses, the last one last.
    status_tail: [Option<(u32, bool)>; 2],
}

impl Scan {
    /// A pass that keeps every row of the model and the reference if `keep_rows` (tests, small
    /// files), only their shapes if not (the summary and the PNG).
    pub fn new(keep_rows: bool) -> Self {
        Self { keep_rows, ..Self::default() }
    }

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
        } else if topic == FaultStatus::TOPIC {
            let s = decode_cdr::<FaultStatus>(data).map_err(failure(FaultStatus::ROS_TYPE))?;
            if self.last_faults.is_none_or(|l| s.seq >= l.seq) {
                self.last_faults = Some(s);
            }
        } else if topic == ParameterChange::TOPIC {
            let c = decode_cdr::<ParameterChange>(data).map_err(failure(ParameterChange::ROS_TYPE))?;
            self.parameter_changes.push(c);
        } else if topic == Reference::TOPIC {
            let row = reference_row(data).map_err(failure(Reference::ROS_TYPE))?;
            self.references.0.add(&row, None, Some(0));
            if self.keep_rows {
                self.references.1.push(row);
            }
        } else if let Some(model) = model_of_topic(topic) {
            let row = model.row(data).map_err(failure(model.ros_type()))?;
            let (_, shape, rows) = self
                .states
                .entry(model.state_topic())
                .or_insert_with(|| (model, SeriesShape::default(), Vec::new()));
            shape.add(&row, model.road_column(), model.reference_column());
            if self.keep_rows {
                rows.push(row);
            }
        }
        Ok(())
    }

    /// Ends the pass: applies the final-status exemption and sorts the rows kept by tick.
    pub fn finish(mut self) -> ScanResult {
        if let ([Some((before, false)), Some((last, true))], Some(t)) =
            (self.status_tail, self.topics.get_mut(SimStatus::TOPIC))
        {
            if before == last {
                t.repeats -= 1;
                t.exempt = Some(t.count - 1);
            }
        }
        let model = detect_model(|topic| self.states.contains_key(topic));
        let (shape, states) = model
            .and_then(|m| self.states.remove(m.state_topic()))
            .map(|(_, shape, rows)| (shape, TickSeries::by_tick(rows)))
            .unwrap_or_default();
        let (reference_shape, reference_rows) = self.references;
        ScanResult {
            topics: self.topics,
            model,
            shape,
            reference_shape,
            states,
            references: TickSeries::by_tick(reference_rows),
            last_status: self.last_status,
            last_faults: self.last_faults,
            changed_while_running: changed_while_running(&self.parameter_changes),
        }
    }
}

/// The changes of a parameter after the tick of its first recorded value (the one it started
/// with), as `road speed_kmh = [30.0] from tick 810`.
fn changed_while_running(changes: &[ParameterChange]) -> Vec<String> {
    let mut first_tick = std::collections::BTreeMap::new();
    let mut out = Vec::new();
    for c in changes {
        let node = match c.node {
            PARAMETER_NODE_ROAD => "road",
            PARAMETER_NODE_CONTROLLER => "controller",
            _ => "node ?",
        };
        let start = *first_tick.entry((c.node, c.name())).or_insert(c.seq);
        if c.seq > start {
            out.push(format!("{node} {} = {:?} from tick {}", c.name(), c.values(), c.seq));
        }
    }
    out
}

/// The result of a [`Scan`].
#[derive(Debug, Clone, Default)]
pub struct ScanResult {
    /// Per-topic tallies by topic name.
    pub topics: BTreeMap<String, TopicTally>,
    /// The model recorded (the first of [`RecordedModel::ALL`] with a state message).
    pub model: Option<RecordedModel>,
    /// The shape of its state series.
    pub shape: SeriesShape,
    /// The shape of the `/fracsim/reference` series.
    pub reference_shape: SeriesShape,
    /// Its state rows by tick (kept only by a [`Scan::new`]`(true)`).
    pub states: TickSeries,
    /// The `/fracsim/reference` rows by tick (kept only by a [`Scan::new`]`(true)`).
    pub references: TickSeries,
    /// The sim's last status: the latest tick, the last received of that tick.
    pub last_status: Option<SimStatus>,
    /// The fault counts of the latest tick (`/fracsim/faults`), if faults were injected.
    pub last_faults: Option<FaultStatus>,
    /// Parameters changed while the run went on (ROS 2 parameters), one line each.
    pub changed_while_running: Vec<String>,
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

/// Streams `path` through a [`Scan`] (keeping every model and reference row if `keep_rows`).
pub fn scan(path: &Path, keep_rows: bool) -> Result<(RecordingInfo, ScanResult), RecordingError> {
    let mut scan = Scan::new(keep_rows);
    let info = stream_messages(path, |channel, m| {
        scan.add(&channel.topic, &channel.schema_name, m.sequence, &m.data).map_err(|f| decode_error(path, f))
    })?;
    Ok((info, scan.finish()))
}

/// A [`DecodeFailure`] in `path` as a [`RecordingError`].
pub fn decode_error(path: &Path, f: DecodeFailure) -> RecordingError {
    RecordingError::Decode {
        path: path.to_path_buf(),
        topic: f.topic,
        index: usize::try_from(f.index).unwrap_or(usize::MAX),
        ros_type: f.ros_type.to_string(),
        message: f.message,
    }
}

/// A second pass over `path` decimating the model's state and the reference (as `scan` found
/// them) to `buckets` pixel columns, for the plots.
pub fn decimated(
    path: &Path,
    scan: &ScanResult,
    buckets: usize,
) -> Result<(Decimated, Decimated), RecordingError> {
    let over = |shape: &SeriesShape| {
        let (t0, t1) = shape.first.zip(shape.last).map_or((0.0, 0.0), |(f, l)| (f.t_s, l.t_s));
        Decimated::new(t0, t1, buckets)
    };
    let (mut states, mut references) = (over(&scan.shape), over(&scan.reference_shape));
    let model = scan.model;
    stream_messages(path, |channel, m| {
        let topic = channel.topic.as_str();
        let row = if model.is_some_and(|md| md.state_topic() == topic) {
            model.map(|md| (md.row(&m.data), md.ros_type(), &mut states))
        } else if topic == Reference::TOPIC {
            Some((reference_row(&m.data), Reference::ROS_TYPE, &mut references))
        } else {
            None
        };
        if let Some((row, ros_type, into)) = row {
            let failure = |message| DecodeFailure { topic: topic.to_string(), index: 0, ros_type, message };
            into.add(&row.map_err(failure).map_err(|f| decode_error(path, f))?);
        }
        Ok::<_, RecordingError>(())
    })?;
    Ok((states, references))
}
