//! Live-view errors: each names the topic, address or config field it concerns.

use fracsim_scenario::ScenarioError;
use fracsim_transport::TransportError;

/// Exit code for a bad scenario, a bad `[foxglove]` section or a port that cannot be bound.
pub const EXIT_CONFIG: u8 = 2;
/// Exit code for a runtime failure (transport, encoding).
pub const EXIT_RUNTIME: u8 = 1;

/// What can stop the live view.
#[derive(Debug, thiserror::Error)]
pub enum NodeError {
    /// The scenario or the `[foxglove]` section is invalid (names section, field and value).
    #[error(transparent)]
    Config(#[from] ScenarioError),
    /// A port could not be opened or used.
    #[error(transparent)]
    Transport(#[from] TransportError),
    /// No port of the range could be bound.
    #[error(
        "foxglove.port: cannot listen on {host} port {first_port}{}: {detail} (another run's live \
         view? set foxglove.port to a free port, 0 for any, or foxglove.enabled = false)",
        if *.last_port > *.first_port { format!("..={}", .last_port) } else { String::new() }
    )]
    Bind {
        /// The address.
        host: String,
        /// The first port tried.
        first_port: u16,
        /// The last port tried.
        last_port: u16,
        /// The last bind error.
        detail: String,
    },
    /// A channel could not be created.
    #[error("topic {topic}: Foxglove channel: {detail}")]
    Channel {
        /// The topic.
        topic: String,
        /// The SDK's message.
        detail: String,
    },
    /// A topic with no message type of ours.
    #[error("topic {0}: no message type of the contract carries it")]
    UnknownTopic(String),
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
    /// The process exit code for this error: [`EXIT_CONFIG`] for configuration and bind errors,
    /// [`EXIT_RUNTIME`] otherwise.
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::Config(_) | Self::Bind { .. } | Self::Transport(TransportError::InvalidConfig { .. }) => {
                EXIT_CONFIG
            }
            _ => EXIT_RUNTIME,
        }
    }
}
