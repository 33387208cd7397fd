//! Reading a recording: the whole file in memory, a first pass that learns its channels, message
//! counts and log-time span (and where a file cut by a crash ends), then any number of plays.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use byteorder::{BigEndian, LittleEndian};
use serde::de::DeserializeOwned;

use crate::ReplayError;

/// The CDR encapsulation header's first two bytes for little-endian plain CDR.
pub const CDR_LE_KIND: [u8; 2] = [0x00, 0x01];
/// The CDR encapsulation header's first two bytes for big-endian plain CDR.
pub const CDR_BE_KIND: [u8; 2] = [0x00, 0x00];
/// Length of the CDR encapsulation header before every payload (bytes).
pub const CDR_HEADER_BYTES: usize = 4;

/// One channel of the recording that holds messages.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChannelInfo {
    /// MCAP channel id.
    pub id: u16,
    /// Topic name.
    pub topic: String,
    /// Schema name (`pkg/msg/Type`); empty when the channel has no schema.
    pub schema_name: String,
    /// Message encoding (`cdr` for ROS 2 recordings).
    pub message_encoding: String,
    /// Messages on this channel (up to a truncation point).
    pub messages: u64,
}

/// A recording read into memory.
#[derive(Debug, Clone)]
pub struct Recording {
    path: PathBuf,
    bytes: Vec<u8>,
    /// Channels with at least one message, by id.
    pub channels: BTreeMap<u16, ChannelInfo>,
    /// Messages in the file (up to a truncation point).
    pub messages: u64,
    /// Log time of the first message in file order (ns).
    pub first_log_ns: u64,
    /// Largest log time of any message (ns).
    pub last_log_ns: u64,
    /// Why reading stopped early (a file cut by a crash); `None` when the file reads to its end.
    pub truncated: Option<String>,
}

impl Recording {
    /// Reads `path` and scans it once. A missing or unreadable file and a file that is not MCAP
    /// are errors; a file cut short keeps the messages before the cut ([`Recording::truncated`]).
    pub fn open(path: &Path) -> Result<Self, ReplayError> {
        let bytes =
            std::fs::read(path).map_err(|source| ReplayError::Read { path: path.to_path_buf(), source })?;
        let not_mcap = |detail: String| ReplayError::NotMcap { path: path.to_path_buf(), detail };
        if !bytes.starts_with(mcap::MAGIC) {
            return Err(not_mcap("the file does not start with the MCAP magic bytes".into()));
        }
        let mut recording = Self {
            path: path.to_path_buf(),
            bytes: Vec::new(),
            channels: BTreeMap::new(),
            messages: 0,
            first_log_ns: 0,
            last_log_ns: 0,
            truncated: None,
        };
        let stream = mcap::MessageStream::new(&bytes).map_err(|e| not_mcap(e.to_string()))?;
        for item in stream {
            let message = match item {
                Ok(m) => m,
                Err(e) => {
                    recording.truncated = Some(e.to_string());
                    break;
                }
            };
            let channel = &message.channel;
            let info = recording.channels.entry(channel.id).or_insert_with(|| ChannelInfo {
                id: channel.id,
                topic: channel.topic.clone(),
                schema_name: channel.schema.as_ref().map(|s| s.name.clone()).unwrap_or_default(),
                message_encoding: channel.message_encoding.clone(),
                messages: 0,
            });
            info.messages += 1;
            if recording.messages == 0 {
                recording.first_log_ns = message.log_time;
            }
            recording.messages += 1;
            recording.last_log_ns = recording.last_log_ns.max(message.log_time);
        }
        recording.bytes = bytes;
        Ok(recording)
    }

    /// The file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Log-time span from the first message to the latest log time (s).
    pub fn span_s(&self) -> f64 {
        self.last_log_ns.saturating_sub(self.first_log_ns) as f64 * 1e-9
    }

    /// The topics of the recording, each once, in channel-id order.
    pub fn topics(&self) -> Vec<&str> {
        let mut topics: Vec<&str> = Vec::new();
        for c in self.channels.values() {
            if !topics.contains(&c.topic.as_str()) {
                topics.push(&c.topic);
            }
        }
        topics
    }

    /// Every message in file order as (channel id, log time ns, payload), up to the truncation
    /// point found by [`Recording::open`].
    pub fn messages(&self) -> impl Iterator<Item = (u16, u64, std::borrow::Cow<'_, [u8]>)> + '_ {
        let stream = mcap::MessageStream::new(&self.bytes).ok();
        stream
            .into_iter()
            .flatten()
            .map_while(Result::ok)
            .take(usize::try_from(self.messages).unwrap_or(usize::MAX))
            .map(|m| (m.channel.id, m.log_time, m.data))
    }
}

/// Decodes one payload: the 4-byte CDR encapsulation header (little- or big-endian plain CDR),
/// then the message.
pub fn decode_cdr<M: DeserializeOwned>(data: &[u8]) -> Result<M, String> {
    let (header, body) =
        data.split_at_checked(CDR_HEADER_BYTES).ok_or("shorter than the 4-byte CDR encapsulation header")?;
    let decoded = if header[..2] == CDR_LE_KIND {
        cdr_encoding::from_bytes::<M, LittleEndian>(body)
    } else if header[..2] == CDR_BE_KIND {
        cdr_encoding::from_bytes::<M, BigEndian>(body)
    } else {
        return Err(format!("encapsulation {header:02x?} is not plain CDR"));
    };
    decoded.map(|(m, _)| m).map_err(|e| e.to_string())
}
