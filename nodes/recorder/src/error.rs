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
    /// The MCAP writer failed.
    #[error("{path}: MCAP writer: {source}")]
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

impl NodeError {
    /// The process exit code for this error: [`EXIT_CONFIG`] for configuration errors,
    /// [`EXIT_RUNTIME`] otherwise.
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::Config(_) => EXIT_CONFIG,
            _ => EXIT_RUNTIME,
        }
    }
}
