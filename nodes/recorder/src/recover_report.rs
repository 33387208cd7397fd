//! What `fracsim-recorder recover` reports: its errors (each naming the file, with the exit
//! code) and, on success, what it copied, per channel ([`crate::recover`]).

use std::fmt;
use std::path::PathBuf;

use crate::rosbag2_metadata::BagMetadata;

/// Exit code for a bad invocation: IN missing or not MCAP, OUT existing without `--force`.
pub const EXIT_RECOVER_USAGE: u8 = 2;
/// Exit code when reading IN or writing OUT fails part-way.
pub const EXIT_RECOVER_IO: u8 = 1;
/// Why a recovery failed; each names the file.
#[derive(Debug, thiserror::Error)]
pub enum RecoverError {
    /// IN cannot be opened (missing, unreadable).
    #[error("{path}: cannot open input: {source}")]
    Input {
        /// IN.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// IN does not start with the MCAP magic and a header record.
    #[error("{path}: not an MCAP file: {detail}")]
    NotMcap {
        /// IN.
        path: PathBuf,
        /// What is missing.
        detail: String,
    },
    /// OUT exists and `--force` was not given.
    #[error("{path}: output exists (pass --force to replace it)")]
    OutputExists {
        /// OUT.
        path: PathBuf,
    },
    /// OUT and IN are the same file.
    #[error("{path}: output is the input file")]
    SameFile {
        /// OUT.
        path: PathBuf,
    },
    /// Reading IN failed part-way (not a truncation: an I/O error).
    #[error("{path}: read error: {source}")]
    Read {
        /// IN.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// Creating or writing OUT failed.
    #[error("{path}: {detail}")]
    Write {
        /// OUT.
        path: PathBuf,
        /// The writer's or file system's message.
        detail: String,
    },
}

impl RecoverError {
    /// The process exit code: [`EXIT_RECOVER_USAGE`] for a bad IN or OUT, [`EXIT_RECOVER_IO`]
    /// for a failure part-way.
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::Input { .. } | Self::NotMcap { .. } | Self::OutputExists { .. } | Self::SameFile { .. } => {
                EXIT_RECOVER_USAGE
            }
            Self::Read { .. } | Self::Write { .. } => EXIT_RECOVER_IO,
        }
    }
}

/// Messages recovered on one channel.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChannelRecovery {
    /// MCAP channel id (the same in OUT).
    pub channel_id: u16,
    /// Topic.
    pub topic: String,
    /// Messages copied.
    pub messages: u64,
    /// Log time of the first message copied (ns), if any.
    pub first_log_time_ns: Option<u64>,
    /// Log time of the last message copied (ns), if any.
    pub last_log_time_ns: Option<u64>,
}

/// What [`recover`] copied.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RecoveryReport {
    /// IN.
    pub input: PathBuf,
    /// OUT.
    pub output: PathBuf,
    /// Size of IN (bytes).
    pub input_bytes: u64,
    /// Bytes of IN up to the end of the last complete record read.
    pub kept_bytes: u64,
    /// Bytes at the end of IN that were not a complete record (`input_bytes - kept_bytes`, or 0
    /// when IN was finalised: its summary is rebuilt, not dropped).
    pub dropped_tail_bytes: u64,
    /// Why reading stopped before the end (a cut-off or damaged record), `None` if IN ended
    /// cleanly.
    pub tail_error: Option<String>,
    /// Whether IN had its data end record (it was finalised already).
    pub input_finalised: bool,
    /// Complete chunks read.
    pub chunks: u64,
    /// Per channel, in id order.
    pub channels: Vec<ChannelRecovery>,
    /// Schemas copied.
    pub schemas: u64,
    /// Metadata records copied (IN's `rosbag2` records are not copied: OUT gets a rebuilt one).
    pub metadata_records: u64,
    /// `rosbag2` metadata records of IN replaced by the one rebuilt from the copied messages.
    pub rosbag2_replaced: u64,
    /// Attachments copied.
    pub attachments: u64,
    /// Messages on a channel never defined (skipped).
    pub orphan_messages: u64,
    /// Size of OUT (bytes).
    pub output_bytes: u64,
    /// OUT's rebuilt `rosbag2` metadata.
    pub bag: BagMetadata,
}

impl RecoveryReport {
    /// Messages copied over all channels.
    pub fn messages(&self) -> u64 {
        self.channels.iter().map(|c| c.messages).sum()
    }

    /// Log time of the last message copied on any channel (ns).
    pub fn last_log_time_ns(&self) -> Option<u64> {
        self.channels.iter().filter_map(|c| c.last_log_time_ns).max()
    }

    /// The channel on `topic`, if one was recovered.
    pub fn channel(&self, topic: &str) -> Option<&ChannelRecovery> {
        self.channels.iter().find(|c| c.topic == topic)
    }
}

impl fmt::Display for RecoveryReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "recovered {} -> {}: {} messages in {} chunks, {} schemas, {} channels, {} metadata, {} attachments",
            self.input.display(),
            self.output.display(),
            self.messages(),
            self.chunks,
            self.schemas,
            self.channels.len(),
            self.metadata_records,
            self.attachments
        )?;
        let tail = self.tail_error.as_deref().unwrap_or("none");
        writeln!(
            f,
            "  input {} bytes, kept {}, dropped at the tail {} (input finalised: {}; tail: {tail})",
            self.input_bytes, self.kept_bytes, self.dropped_tail_bytes, self.input_finalised
        )?;
        match self.last_log_time_ns() {
            Some(t) => writeln!(f, "  last log time {}.{:09} s", t / 1_000_000_000, t % 1_000_000_000)?,
            None => writeln!(f, "  no messages")?,
        }
        if self.orphan_messages > 0 {
            writeln!(f, "  {} messages on undefined channels skipped", self.orphan_messages)?;
        }
        writeln!(
            f,
            "  rosbag2 metadata record rebuilt from the {} messages copied (replaces {} of the input)",
            self.messages(),
            self.rosbag2_replaced
        )?;
        writeln!(f, "  {:<32} {:>9}  last_log_time_s", "topic", "messages")?;
        for c in &self.channels {
            let last =
                c.last_log_time_ns.map_or_else(|| "-".to_string(), |t| format!("{:.6}", t as f64 * 1e-9));
            writeln!(f, "  {:<32} {:>9}  {last}", c.topic, c.messages)?;
        }
        writeln!(f, "  output {} bytes", self.output_bytes)
    }
}
