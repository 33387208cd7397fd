//! Reading a fracsim MCAP recording: [`stream_messages`] hands each message to a visitor while
//! the file streams ([`fracsim_recording::McapStream`], one record or chunk in memory), and says
//! whether the file was finalised (footer and closing magic reached); the summary and the plots
//! read this way. [`Recording`] keeps every message grouped by topic, for tests and small files.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use fracsim_msgs::Message;
use fracsim_recording::{ChannelInfo, McapItem, McapMessage, McapStream, StreamEnd, StreamError};
use serde::de::DeserializeOwned;

pub use fracsim_recording::{decode_cdr, CDR_LE_HEADER};

/// Name of the recorder's summary metadata record (`fracsim_recorder::sink::SUMMARY_METADATA_NAME`).
pub const RECORDER_METADATA_NAME: &str = "fracsim_recorder";

/// What can go wrong reading a recording.
#[derive(Debug, thiserror::Error)]
pub enum RecordingError {
    /// The file could not be read.
    #[error("{path}: cannot read recording: {source}")]
    Read {
        /// The recording.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file is not MCAP or its first record is damaged.
    #[error("{path}: not a readable MCAP file: {message}")]
    Mcap {
        /// The recording.
        path: PathBuf,
        /// The mcap crate's message.
        message: String,
    },
    /// A message's payload is not CDR of the expected type.
    #[error("{path}: topic {topic}, message {index}: cannot decode {ros_type}: {message}")]
    Decode {
        /// The recording.
        path: PathBuf,
        /// The topic.
        topic: String,
        /// The message's index in the topic.
        index: usize,
        /// The type it was decoded as.
        ros_type: String,
        /// What is wrong.
        message: String,
    },
}

/// One recorded message.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RecordedMessage {
    /// Receive time (ns since the UNIX epoch).
    pub log_time_ns: u64,
    /// Publish time (ns since the UNIX epoch).
    pub publish_time_ns: u64,
    /// The record's sequence field.
    pub sequence: u32,
    /// The whole message data (CDR encapsulation header included).
    pub data: Vec<u8>,
}

/// Every message of one topic, in file order.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct TopicRecording {
    /// Schema name, e.g. `fracsim_msgs/msg/HalfCarState`.
    pub schema_name: String,
    /// Channel message encoding (`cdr`).
    pub message_encoding: String,
    /// The messages.
    pub messages: Vec<RecordedMessage>,
}

/// A whole recording.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Recording {
    /// The file.
    pub path: PathBuf,
    /// File size (bytes).
    pub size_bytes: u64,
    /// Header profile (`ros2`).
    pub profile: String,
    /// Topics by name.
    pub topics: BTreeMap<String, TopicRecording>,
    /// The footer and summary section were read: the recorder finished the file.
    pub finalised: bool,
    /// Why reading stopped early (a file cut by a crash), if it did.
    pub truncated: Option<String>,
    /// Why the recorder closed the file (its `fracsim_recorder` record's `stop_reason`:
    /// `finished`, `rotated`, `shutdown`, ...), when the file is finalised.
    pub recorder_stop: Option<String>,
}

/// What a recording says about itself, apart from its messages.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RecordingInfo {
    /// The file.
    pub path: PathBuf,
    /// File size (bytes).
    pub size_bytes: u64,
    /// Header profile (`ros2`).
    pub profile: String,
    /// The footer and summary section were read: the recorder finished the file.
    pub finalised: bool,
    /// Why reading stopped early (a file cut by a crash), if it did.
    pub truncated: Option<String>,
    /// Why the recorder closed the file (its `fracsim_recorder` record's `stop_reason`), when the
    /// file is finalised.
    pub recorder_stop: Option<String>,
    /// Per topic, the ticks the recorder itself counted missing between its messages (its
    /// `fracsim_recorder` record's `<topic>.gaps`), when the file is finalised.
    pub recorder_gaps: BTreeMap<String, u64>,
}

/// Streams every message of `path`, in file order, to `visit` with its channel (messages of an
/// undeclared channel are skipped). A file cut short gives the messages before the cut and says
/// so in [`RecordingInfo::truncated`]; an error from `visit` stops the read and is returned.
pub fn stream_messages<E: From<RecordingError>>(
    path: &Path,
    mut visit: impl FnMut(&ChannelInfo, McapMessage) -> Result<(), E>,
) -> Result<RecordingInfo, E> {
    let stream_err = |e: StreamError| match e {
        StreamError::Read { path, source } => RecordingError::Read { path, source },
        e @ StreamError::NotMcap { .. } => {
            RecordingError::Mcap { path: path.to_path_buf(), message: e.to_string() }
        }
    };
    let mut stream = McapStream::open(path).map_err(stream_err)?;
    let mut profile = String::new();
    let mut recorder_stop = None;
    let mut recorder_gaps = BTreeMap::new();
    while let Some(item) = stream.next_item().map_err(stream_err)? {
        match item {
            McapItem::Header { profile: p } => profile = p,
            McapItem::Message(m) => {
                if let Some(channel) = stream.channel(m.channel_id) {
                    visit(channel, m)?;
                }
            }
            McapItem::Metadata { name, mut metadata } if name == RECORDER_METADATA_NAME => {
                recorder_stop = metadata.remove("stop_reason");
                recorder_gaps = metadata
                    .iter()
                    .filter_map(|(k, v)| Some((k.strip_suffix(".gaps")?.to_string(), v.parse().ok()?)))
                    .collect();
            }
            McapItem::Channel(_) | McapItem::Metadata { .. } => {}
        }
    }
    let (finalised, truncated) = match stream.end() {
        Some(StreamEnd::Finalised) => (true, None),
        Some(StreamEnd::Unfinished(why)) => (false, Some(why.clone())),
        None => (false, None),
    };
    Ok(RecordingInfo {
        path: path.to_path_buf(),
        size_bytes: stream.size_bytes(),
        profile,
        finalised,
        truncated,
        // The recorder's own record says why it closed the file (`rotated`: the run goes on).
        recorder_stop: if finalised { recorder_stop } else { None },
        recorder_gaps: if finalised { recorder_gaps } else { BTreeMap::new() },
    })
}

impl Recording {
    /// Reads every message of `path` into memory. A file cut short keeps the messages before
    /// the cut and says so in [`Recording::truncated`].
    pub fn open(path: &Path) -> Result<Self, RecordingError> {
        let mut topics: BTreeMap<String, TopicRecording> = BTreeMap::new();
        let info = stream_messages(path, |channel, m| {
            let topic = topics.entry(channel.topic.clone()).or_insert_with(|| TopicRecording {
                schema_name: channel.schema_name.clone(),
                message_encoding: channel.message_encoding.clone(),
                messages: Vec::new(),
            });
            topic.messages.push(RecordedMessage {
                log_time_ns: m.log_time_ns,
                publish_time_ns: m.publish_time_ns,
                sequence: m.sequence,
                data: m.data,
            });
            Ok::<_, RecordingError>(())
        })?;
        Ok(Self {
            path: info.path,
            size_bytes: info.size_bytes,
            profile: info.profile,
            topics,
            finalised: info.finalised,
            truncated: info.truncated,
            recorder_stop: info.recorder_stop,
        })
    }

    /// The messages of `M::TOPIC` decoded as `M` (empty if the topic was not recorded).
    pub fn decode<M: Message + DeserializeOwned>(&self) -> Result<Vec<M>, RecordingError> {
        self.decode_topic(M::TOPIC)
    }

    /// Every message of `topic`, which carries `M` (a measured-state topic carries its state's
    /// type), decoded, in file order; empty if the topic was not recorded.
    pub fn decode_topic<M: Message + DeserializeOwned>(&self, topic: &str) -> Result<Vec<M>, RecordingError> {
        let Some(recorded) = self.topics.get(topic) else {
            return Ok(Vec::new());
        };
        recorded
            .messages
            .iter()
            .enumerate()
            .map(|(index, m)| {
                decode_cdr::<M>(&m.data).map_err(|message| RecordingError::Decode {
                    path: self.path.clone(),
                    topic: topic.to_string(),
                    index,
                    ros_type: M::ROS_TYPE.to_string(),
                    message,
                })
            })
            .collect()
    }

    /// The payloads (CDR after the encapsulation header) of one topic, in file order.
    pub fn payloads(&self, topic: &str) -> Vec<&[u8]> {
        self.topics
            .get(topic)
            .map(|t| t.messages.iter().map(|m| m.data.get(CDR_LE_HEADER.len()..).unwrap_or(&[])).collect())
            .unwrap_or_default()
    }
}
