//! Replay errors: each names the file, topic, field or value it concerns.

use std::path::PathBuf;

use fracsim_scenario::ScenarioError;
use fracsim_transport::TransportError;

/// An option given a value it cannot take.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("--{option} {value:?}: {reason}")]
pub struct OptionError {
    /// The option, without its dashes.
    pub option: &'static str,
    /// The value given.
    pub value: String,
    /// What it must be.
    pub reason: &'static str,
}

/// Exit code for bad input: a missing or unreadable recording, a file that is not MCAP, a
/// channel of unknown type, a bad option or transport configuration.
pub const EXIT_INPUT: u8 = 2;
/// Exit code for a runtime failure (transport, signal handler).
pub const EXIT_RUNTIME: u8 = 1;

/// What can stop the replay node.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// The recording could not be read.
    #[error("{path}: cannot read recording: {source}")]
    Read {
        /// The recording.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file is not MCAP (or its first records are unreadable).
    #[error("{path}: not an MCAP file: {detail}")]
    NotMcap {
        /// The recording.
        path: PathBuf,
        /// The reader's message.
        detail: String,
    },
    /// A channel to be played has a schema or message encoding replay cannot decode.
    #[error("{path}: channel {topic}: {what} {value:?} is not one replay can play ({expected})")]
    UnknownChannel {
        /// The recording.
        path: PathBuf,
        /// The channel's topic.
        topic: String,
        /// `schema name` or `message encoding`.
        what: &'static str,
        /// The value found in the file.
        value: String,
        /// What would have been accepted.
        expected: String,
    },
    /// A recorded payload could not be decoded as its channel's type.
    #[error("{path}: channel {topic}, message {index}: cannot decode {ros_type}: {detail}")]
    Decode {
        /// The recording.
        path: PathBuf,
        /// The channel's topic.
        topic: String,
        /// Index of the message within its channel (from 0).
        index: u64,
        /// The channel's type.
        ros_type: String,
        /// The decoder's message.
        detail: String,
    },
    /// No message on any selected channel: nothing would be played (a damaged file reads as
    /// cut short before its first message).
    #[error("{path}: nothing to play: no message on {selection}{}", .truncated.as_ref().map(|r| format!(" (reading stopped early: {r})")).unwrap_or_default())]
    NothingToPlay {
        /// The recording.
        path: PathBuf,
        /// The topics selected ("any channel" without `--topics`).
        selection: String,
        /// Why reading stopped early, if it did.
        truncated: Option<String>,
    },
    /// The recording no longer reads as it did when it was scanned (replaced, cut or deleted
    /// while it was played).
    #[error("{path}: the recording changed while it was played: {detail}")]
    Changed {
        /// The recording.
        path: PathBuf,
        /// What was found instead.
        detail: String,
    },
    /// A `--topics` entry is malformed or names no channel of the recording.
    #[error("--topics {value}: {reason}")]
    Topics {
        /// The rejected entry.
        value: String,
        /// What is wrong with it.
        reason: String,
    },
    /// An option's value is out of range (`--rate`).
    #[error(transparent)]
    Option(#[from] OptionError),
    /// A `--set` override or the `[transport]` section of `--scenario` is invalid.
    #[error(transparent)]
    Config(#[from] ScenarioError),
    /// A port could not be opened or used.
    #[error(transparent)]
    Transport(#[from] TransportError),
}

impl ReplayError {
    /// The process exit code: [`EXIT_INPUT`] for bad input, [`EXIT_RUNTIME`] otherwise.
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::Transport(TransportError::InvalidConfig { .. }) => EXIT_INPUT,
            Self::Transport(_) | Self::Changed { .. } => EXIT_RUNTIME,
            _ => EXIT_INPUT,
        }
    }
}
