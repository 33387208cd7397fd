//! The `[recorder]` section: where and how the MCAP recording is written.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::ScenarioError;

/// Chunk compression.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Compression {
    /// zstd (default).
    #[default]
    Zstd,
    /// Uncompressed chunks.
    None,
}

/// The `[recorder]` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RecorderSection {
    /// Output file; default `recordings/<scenario>-<unix time>.mcap`.
    pub out: Option<PathBuf>,
    /// Chunk compression.
    pub compression: Compression,
    /// Chunk size (bytes) before a chunk is closed and written.
    pub chunk_size_bytes: u64,
    /// A chunk is closed at least this often (ms), bounding what a crash can lose.
    pub flush_interval_ms: u64,
    /// Topics to record; empty records every topic of the scenario.
    pub topics: Vec<String>,
    /// Replace an existing file at the output path (default: refuse, like `ros2 bag record -o`).
    pub overwrite: bool,
}

impl Default for RecorderSection {
    fn default() -> Self {
        Self {
            out: None,
            compression: Compression::default(),
            chunk_size_bytes: 256 * 1024,
            flush_interval_ms: 100,
            topics: Vec::new(),
            overwrite: false,
        }
    }
}

impl RecorderSection {
    /// Checks sizes and the output path's extension.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        if self.chunk_size_bytes < 1024 {
            return Err(ScenarioError::invalid(
                "recorder",
                "chunk_size_bytes",
                self.chunk_size_bytes,
                "must be >= 1024",
            ));
        }
        if self.flush_interval_ms == 0 {
            return Err(ScenarioError::invalid("recorder", "flush_interval_ms", 0, "must be at least 1"));
        }
        if let Some(out) = &self.out {
            if out.extension().and_then(|e| e.to_str()) != Some("mcap") {
                return Err(ScenarioError::invalid("recorder", "out", out.display(), "must end in .mcap"));
            }
        }
        Ok(())
    }
}
