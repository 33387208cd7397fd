//! Reading a recording: a first streaming pass that learns its channels, message counts and
//! log-time span (and where a file cut by a crash ends), then any number of plays, each
//! streaming the file again ([`fracsim_recording::McapStream`]): memory is one chunk, never the
//! whole file.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

pub use fracsim_recording::ChannelInfo;
use fracsim_recording::{McapMessage, McapStream, StreamEnd, StreamError};

use crate::ReplayError;

pub use fracsim_recording::{decode_cdr, CDR_HEADER_BYTES, CDR_LE_HEADER};

/// A recording scanned once; its messages are streamed from the file on each play.
#[derive(Debug, Clone)]
pub struct Recording {
    path: PathBuf,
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

fn stream_error(e: StreamError) -> ReplayError {
    match e {
        StreamError::Read { path, source } => ReplayError::Read { path, source },
        StreamError::NotMcap { path } => {
            ReplayError::NotMcap { path, detail: "the file does not start with the MCAP magic bytes".into() }
        }
    }
}

impl Recording {
    /// Scans `path` once. A missing or unreadable file and a file that is not MCAP are errors;
    /// a file cut short keeps the messages before the cut ([`Recording::truncated`]).
    pub fn open(path: &Path) -> Result<Self, ReplayError> {
        let mut stream = McapStream::open(path).map_err(stream_error)?;
        let mut recording = Self {
            path: path.to_path_buf(),
            channels: BTreeMap::new(),
            messages: 0,
            first_log_ns: 0,
            last_log_ns: 0,
            truncated: None,
        };
        while let Some(message) = stream.next_message().map_err(stream_error)? {
            let Some(channel) = stream.channel(message.channel_id) else { continue };
            recording.channels.entry(channel.id).or_insert_with(|| channel.clone());
            if recording.messages == 0 {
                recording.first_log_ns = message.log_time_ns;
            }
            recording.messages += 1;
            recording.last_log_ns = recording.last_log_ns.max(message.log_time_ns);
        }
        if let Some(StreamEnd::Unfinished(why)) = stream.end() {
            recording.truncated = Some(why.clone());
        }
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
    /// point found by [`Recording::open`], streamed from the file again. A file that no longer
    /// reads that far is an error ([`ReplayError::Changed`]), never a silently shorter play.
    pub fn messages(&self) -> impl Iterator<Item = Result<(u16, u64, Vec<u8>), ReplayError>> + '_ {
        let mut stream = Some(McapStream::open(&self.path).map_err(stream_error));
        let mut left = self.messages;
        std::iter::from_fn(move || {
            if left == 0 {
                return None;
            }
            let next = match stream.take()? {
                Ok(mut s) => match s.next_message() {
                    Ok(Some(m)) => {
                        stream = Some(Ok(s));
                        Ok(m)
                    }
                    Ok(None) => Err(ReplayError::Changed {
                        path: self.path.clone(),
                        detail: format!("{left} messages fewer than when it was scanned"),
                    }),
                    Err(e) => Err(stream_error(e)),
                },
                Err(e) => Err(e),
            };
            left -= 1;
            Some(next.map(|m: McapMessage| (m.channel_id, m.log_time_ns, m.data)))
        })
    }
}
