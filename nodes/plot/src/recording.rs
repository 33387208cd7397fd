//! Reading a fracsim MCAP recording: every message grouped by topic, with its CDR payload, and
//! whether the file was finalised (footer and summary present).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use byteorder::LittleEndian;
use fracsim_msgs::Message;
use serde::de::DeserializeOwned;

/// The 4-byte CDR encapsulation header of plain little-endian CDR (RTPS CDR_LE, options 0).
pub const CDR_LE_HEADER: [u8; 4] = [0x00, 0x01, 0x00, 0x00];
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

impl Recording {
    /// Reads every message of `path`. A file cut short keeps the messages before the cut and
    /// says so in [`Recording::truncated`].
    pub fn open(path: &Path) -> Result<Self, RecordingError> {
        let bytes = std::fs::read(path)
            .map_err(|source| RecordingError::Read { path: path.to_path_buf(), source })?;
        let mcap_err =
            |e: mcap::McapError| RecordingError::Mcap { path: path.to_path_buf(), message: e.to_string() };
        let profile = match mcap::read::LinearReader::new(&bytes).map_err(mcap_err)?.next() {
            Some(Ok(mcap::records::Record::Header(h))) => h.profile,
            Some(Err(e)) => return Err(mcap_err(e)),
            _ => String::new(),
        };
        let summary = match mcap::read::footer(&bytes) {
            Ok(_) => mcap::read::Summary::read(&bytes).ok().flatten(),
            Err(_) => None,
        };
        let finalised = summary.is_some();
        // The recorder's own record says why it closed the file (`rotated`: the run goes on).
        let recorder_stop = summary.as_ref().and_then(|s| {
            let index = s.metadata_indexes.iter().find(|i| i.name == RECORDER_METADATA_NAME)?;
            let record = mcap::read::metadata(&bytes, index).ok()?;
            record.metadata.get("stop_reason").cloned()
        });
        let mut topics: BTreeMap<String, TopicRecording> = BTreeMap::new();
        let mut truncated = None;
        for item in mcap::MessageStream::new(&bytes).map_err(mcap_err)? {
            match item {
                Ok(m) => {
                    let topic = topics.entry(m.channel.topic.clone()).or_insert_with(|| TopicRecording {
                        schema_name: m.channel.schema.as_ref().map(|s| s.name.clone()).unwrap_or_default(),
                        message_encoding: m.channel.message_encoding.clone(),
                        messages: Vec::new(),
                    });
                    topic.messages.push(RecordedMessage {
                        log_time_ns: m.log_time,
                        publish_time_ns: m.publish_time,
                        sequence: m.sequence,
                        data: m.data.into_owned(),
                    });
                }
                Err(e) => {
                    truncated = Some(e.to_string());
                    break;
                }
            }
        }
        Ok(Self {
            path: path.to_path_buf(),
            size_bytes: bytes.len() as u64,
            profile,
            topics,
            finalised,
            truncated,
            recorder_stop,
        })
    }

    /// The messages of `M::TOPIC` decoded as `M` (empty if the topic was not recorded).
    pub fn decode<M: Message + DeserializeOwned>(&self) -> Result<Vec<M>, RecordingError> {
        let Some(topic) = self.topics.get(M::TOPIC) else {
            return Ok(Vec::new());
        };
        topic
            .messages
            .iter()
            .enumerate()
            .map(|(index, m)| {
                decode_cdr::<M>(&m.data).map_err(|message| RecordingError::Decode {
                    path: self.path.clone(),
                    topic: M::TOPIC.to_string(),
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

/// Decodes one message's data: checks the little-endian CDR header, then decodes the rest.
pub fn decode_cdr<M: DeserializeOwned>(data: &[u8]) -> Result<M, String> {
    let (header, body) = data.split_at_checked(CDR_LE_HEADER.len()).ok_or("shorter than the CDR header")?;
    if header[..2] != CDR_LE_HEADER[..2] {
        return Err(format!("encapsulation {header:02x?} is not little-endian CDR"));
    }
    cdr_encoding::from_bytes::<M, LittleEndian>(body).map(|(m, _)| m).map_err(|e| e.to_string())
}
