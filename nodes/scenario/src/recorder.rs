//! The `[recorder]` section: where and how the MCAP recording is written.
//!
//! **Loss bound on a crash.** A chunk reaches the file only when it is closed; the recorder
//! closes the open chunk (and flushes it to the kernel) when it reaches `chunk_size_bytes` and
//! otherwise at the first pass at least `flush_interval_ms` after the last flush. A SIGKILL
//! therefore loses at most the messages received since the last flush: `flush_interval_ms` plus
//! one recorder pass (≤ one idle sleep of 0.5 ms plus the drain, ~1 ms) — about 100 ms with the
//! defaults. At the demo's rates (1 kHz half-car state + road + command, 10 Hz status:
//! ≈ 0.3 MB/s of records) 256 KiB take ≈ 0.85 s to fill, so the flush interval, not the chunk
//! size, closes the chunks; at 10 kHz a chunk fills in ≈ 85 ms and closes first. Every closed
//! chunk stays readable by streaming readers; `fracsim-recorder recover IN OUT` rewrites the
//! truncated file into a finalised one.
//!
//! **Rotation.** With `rotate_size_bytes` or `rotate_duration_s` set, the recording is split into
//! `<stem>_<index>.mcap` (index 0, 1, 2, …) in the rosbag2 bag directory `<stem>/` beside `out`
//! (with its `metadata.yaml`), each a complete MCAP file with every schema and channel. A file is
//! full at the first flush after it reaches the size on disk (so it may exceed it by about one
//! flush interval of data plus its summary), or once it has been open `rotate_duration_s`; the
//! next message starts the next file.

use crate::MAX_TIMEOUT_MS;
use fracsim_dynamics::error::number_text;
use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use fracsim_dynamics::error::require_non_negative;

use crate::ScenarioError;

/// Smallest non-zero `rotate_size_bytes` (bytes): one file holds at least a small chunk.
pub const MIN_ROTATE_SIZE_BYTES: u64 = 1024;
/// Largest accepted `chunk_size_bytes`: 64 MiB (the readers take chunks up to 256 MiB).
pub const MAX_CHUNK_SIZE_BYTES: u64 = 64 * 1024 * 1024;
/// Largest accepted `rotate_size_bytes`: 1 TiB.
pub const MAX_ROTATE_SIZE_BYTES: u64 = 1 << 40;
/// Largest accepted `rotate_duration_s` (s): 365 days. (1e20 s once panicked converting it to a
/// `Duration`.)
pub const MAX_ROTATE_DURATION_S: f64 = 365.0 * 86_400.0;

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
    /// Chunk size (bytes, uncompressed) at which a chunk is closed and written (default 256 KiB).
    pub chunk_size_bytes: u64,
    /// A non-empty chunk is closed and flushed at least this often (ms, default 100): a SIGKILL
    /// loses at most about this much of the most recent data (see the module docs).
    pub flush_interval_ms: u64,
    /// Start a new file `<stem>_<index>.mcap` once the current one holds this many bytes on disk
    /// (0 = no size rotation; otherwise at least 1024).
    pub rotate_size_bytes: u64,
    /// Start a new file `<stem>_<index>.mcap` after this many seconds (wall clock) in the current
    /// one (0 = no time rotation).
    pub rotate_duration_s: f64,
    /// Topics to record; empty records every topic of the scenario.
    pub topics: Vec<String>,
    /// Replace an existing file at the output path (default: refuse, like `ros2 bag record -o`).
    pub overwrite: bool,
    /// Record the sim's `/clock` (rosgraph_msgs/msg/Clock, ROS 2 only) as channel `/clock`
    /// (default true; ignored, with a log line, when `ros2` is not among `[transport] transports`).
    pub record_clock: bool,
}

impl Default for RecorderSection {
    fn default() -> Self {
        Self {
            out: None,
            compression: Compression::default(),
            chunk_size_bytes: 256 * 1024,
            flush_interval_ms: 100,
            rotate_size_bytes: 0,
            rotate_duration_s: 0.0,
            topics: Vec::new(),
            overwrite: false,
            record_clock: true,
        }
    }
}

impl RecorderSection {
    /// Whether the recording is split into `<stem>_<index>.mcap` files.
    pub fn rotates(&self) -> bool {
        self.rotate_size_bytes > 0 || self.rotate_duration_s > 0.0
    }

    /// Checks sizes, rotation limits and the output path's extension.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        if !(1024..=MAX_CHUNK_SIZE_BYTES).contains(&self.chunk_size_bytes) {
            return Err(ScenarioError::invalid(
                "recorder",
                "chunk_size_bytes",
                self.chunk_size_bytes,
                format!("must be in 1024..={MAX_CHUNK_SIZE_BYTES} (readers refuse chunks beyond 256 MiB)"),
            ));
        }
        if !(1..=MAX_TIMEOUT_MS).contains(&self.flush_interval_ms) {
            return Err(ScenarioError::invalid(
                "recorder",
                "flush_interval_ms",
                self.flush_interval_ms,
                format!("must be in 1..={MAX_TIMEOUT_MS}"),
            ));
        }
        if self.rotate_size_bytes > MAX_ROTATE_SIZE_BYTES {
            return Err(ScenarioError::invalid(
                "recorder",
                "rotate_size_bytes",
                self.rotate_size_bytes,
                format!("must be 0 (off) or in {MIN_ROTATE_SIZE_BYTES}..={MAX_ROTATE_SIZE_BYTES} (1 TiB)"),
            ));
        }
        if self.rotate_size_bytes != 0 && self.rotate_size_bytes < MIN_ROTATE_SIZE_BYTES {
            return Err(ScenarioError::invalid(
                "recorder",
                "rotate_size_bytes",
                self.rotate_size_bytes,
                format!("must be 0 (off) or >= {MIN_ROTATE_SIZE_BYTES}"),
            ));
        }
        require_non_negative("recorder", "rotate_duration_s", self.rotate_duration_s)
            .map_err(|e| ScenarioError::from_param("recorder", e))?;
        if self.rotate_duration_s > MAX_ROTATE_DURATION_S {
            return Err(ScenarioError::invalid(
                "recorder",
                "rotate_duration_s",
                number_text(&self.rotate_duration_s),
                format!("must be 0 (off) or at most {MAX_ROTATE_DURATION_S} s (365 days)"),
            ));
        }
        if let Some(out) = &self.out {
            if out.extension().and_then(|e| e.to_str()) != Some("mcap") {
                return Err(ScenarioError::invalid("recorder", "out", out.display(), "must end in .mcap"));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use crate::Scenario;

    fn load(recorder_lines: &str) -> Result<Scenario, String> {
        let text = format!(
            "[scenario]\nname = \"r\"\nduration_s = 1.0\n[sim]\nmodel = \"msd\"\n[recorder]\n{recorder_lines}"
        );
        Scenario::from_toml_str(&text, Path::new("rot.toml"), &[]).map_err(|e| e.to_string())
    }

    #[test]
    fn rotation_is_off_by_default_and_validated() {
        let sc = load("").unwrap();
        assert!(!sc.recorder.rotates());
        assert_eq!((sc.recorder.rotate_size_bytes, sc.recorder.rotate_duration_s), (0, 0.0));
        assert_eq!((sc.recorder.flush_interval_ms, sc.recorder.chunk_size_bytes), (100, 256 * 1024));
        assert!(load("rotate_size_bytes = 1024").unwrap().recorder.rotates());
        assert!(load("rotate_duration_s = 0.5").unwrap().recorder.rotates());
        let e = load("rotate_size_bytes = 10").unwrap_err();
        assert!(e.contains("[recorder] rotate_size_bytes = 10") && e.contains(">= 1024"), "{e}");
        for bad in ["-1.0", "nan", "inf", "1e20", "31536000.5"] {
            let e = load(&format!("rotate_duration_s = {bad}")).unwrap_err();
            assert!(e.contains("[recorder] rotate_duration_s"), "{bad}: {e}");
        }
        let e = load("rotate_duration_s = 1e20").unwrap_err();
        assert!(e.contains("at most 31536000 s"), "the range is named: {e}");
        assert!(load("rotate_duration_s = 31536000").unwrap().recorder.rotates());
        let e = load("rotate_every = 3").unwrap_err();
        assert!(e.contains("rotate_every"), "unknown keys are errors: {e}");
    }
}
