//! Recorder errors: each names the file, topic or config field it concerns.

use std::path::PathBuf;

use fracsim_scenario::ScenarioError;
use fracsim_transport::TransportError;

/// Exit code for a bad scenario or recorder configuration.
pub const EXIT_CONFIG: u8 = 2;
/// Exit code for a runtime failure (I/O, MCAP, transport).
pub const EXIT_RUNTIME: u8 = 1;

/// What can stop the recorder.
#[derive(Debug, thiserror::Error)]
pub enum NodeError {
    /// The scenario or the `[recorder]` section is invalid (names section, field and value).
    #[error(transparent)]
    Config(#[from] ScenarioError),
    /// A port could not be opened or used.
    #[error(transparent)]
    Transport(#[from] TransportError),
    /// The output file could not be created or written.
    #[error("{path}: {source}")]
    Io {
        /// The recording file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The MCAP writer failed (with the OS error underneath, e.g. "No space left on device").
    #[error("{path}: MCAP writer: {}", with_causes(.source))]
    Mcap {
        /// The recording file.
        path: PathBuf,
        /// The writer's error.
        source: mcap::McapError,
    },
    /// A sample could not be CDR-encoded.
    #[error("topic {topic}: CDR encoding failed: {detail}")]
    Encode {
        /// The topic.
        topic: String,
        /// The encoder's message.
        detail: String,
    },
}

/// `e`'s message followed by those of its sources (": "-separated, each once): the mcap
/// crate's "I/O error from writing, or reading a compression stream" alone hides the OS error
/// (ENOSPC, EROFS, EACCES) that a user can act on.
pub fn with_causes(e: &(dyn std::error::Error + 'static)) -> String {
    let mut text = e.to_string();
    let mut source = e.source();
    while let Some(cause) = source {
        let part = cause.to_string();
        if !text.contains(&part) {
            text.push_str(": ");
            text.push_str(&part);
        }
        source = cause.source();
    }
    text
}

impl NodeError {
    /// The process exit code for this error: [`EXIT_CONFIG`] for configuration errors,
    /// [`EXIT_RUNTIME`] otherwise.
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::Config(_) | Self::Transport(TransportError::InvalidConfig { .. }) => EXIT_CONFIG,
            _ => EXIT_RUNTIME,
        }
    }
}
