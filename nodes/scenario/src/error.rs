//! Scenario errors: every one names the file and, where it applies, section, field and value.

use std::fmt::Display;
use std::path::PathBuf;

use fracsim_dynamics::error::number_text;
use fracsim_dynamics::ranges::Range;
use fracsim_dynamics::ParamError;

/// What can be wrong with a scenario.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("{path}: cannot read scenario: {source}")]
    Read {
        /// The scenario file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file is not valid TOML, has an unknown key or a value of the wrong type.
    #[error("{path}: {message}")]
    Parse {
        /// The scenario file.
        path: PathBuf,
        /// The parser's message (it names the key).
        message: String,
    },
    /// A `--set` override is malformed.
    #[error("--set {spec}: {reason}")]
    Override {
        /// The override as given.
        spec: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A value is out of range.
    #[error("[{section}] {field} = {value}: {reason}")]
    Invalid {
        /// Section, e.g. `sim.half_car`.
        section: String,
        /// Field, e.g. `m1`.
        field: String,
        /// The rejected value.
        value: String,
        /// What it must satisfy.
        reason: String,
    },
    /// The `[transport]` section is invalid (the message names the field).
    #[error("[transport] {0}")]
    Transport(String),
    /// Any of the above, with the file it came from.
    #[error("{path}: {source}")]
    InFile {
        /// The scenario file.
        path: PathBuf,
        /// The error.
        source: Box<ScenarioError>,
    },
}

impl ScenarioError {
    /// An out-of-range value in `section.field`.
    pub fn invalid(section: &str, field: &str, value: impl Display, reason: impl Display) -> Self {
        Self::Invalid {
            section: section.to_string(),
            field: field.to_string(),
            value: value.to_string(),
            reason: reason.to_string(),
        }
    }

    /// `Ok` if `value` is in `range`, else the error for `[section] field = value` with the
    /// range's requirement.
    pub fn check_range(section: &str, field: &str, value: f64, range: &Range) -> Result<(), Self> {
        if range.contains(value) {
            Ok(())
        } else {
            Err(Self::invalid(section, field, number_text(&value), range.reason()))
        }
    }

    /// A dynamics parameter error, placed in `section` (e.g. `sim.half_car`).
    pub fn from_param(section: &str, e: ParamError) -> Self {
        Self::invalid(section, e.field, number_text(&e.value), e.reason)
    }
}
