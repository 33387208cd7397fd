//! The command-line arguments every node binary (and the launcher) shares.

use std::path::PathBuf;

use clap::Args;

use crate::{Scenario, ScenarioError};

/// `--scenario FILE [--set section.key=value ...] [--duration S] [--out FILE.mcap]`.
#[derive(Debug, Clone, Args)]
pub struct ScenarioArgs {
    /// Scenario file (TOML), e.g. launch-scripts/scenarios/half-car.toml.
    #[arg(long, value_name = "FILE")]
    pub scenario: PathBuf,
    /// Override a key before validation, e.g. `--set road.speed_kmh=60` (repeatable).
    #[arg(long = "set", value_name = "SECTION.KEY=VALUE")]
    pub overrides: Vec<String>,
    /// Simulated duration (s); shorthand for `--set scenario.duration_s=S`.
    #[arg(long, value_name = "S")]
    pub duration: Option<f64>,
    /// Recording file; shorthand for `--set recorder.out=FILE`.
    #[arg(long, value_name = "FILE.mcap")]
    pub out: Option<PathBuf>,
    /// Only check: validate the scenario as this node would run it (its own section in depth,
    /// the transports' settings and environment, the output path), print "scenario ok" and exit
    /// 0, or name what is wrong and exit 2. Opens no port and leaves no file.
    #[arg(long)]
    pub check: bool,
}

impl ScenarioArgs {
    /// Every override, the shorthands last (so they win).
    pub fn all_overrides(&self) -> Vec<String> {
        let mut all = self.overrides.clone();
        if let Some(d) = self.duration {
            all.push(format!("scenario.duration_s={d:?}"));
        }
        if let Some(out) = &self.out {
            all.push(format!("recorder.out={:?}", out.display().to_string()));
        }
        all
    }

    /// Loads and validates the scenario with every override applied, for a node binary: the
    /// graph's nodes then run as separate processes, so a transport set that cannot connect
    /// processes is refused too ([`crate::graph::check_between_processes`]).
    pub fn load(&self) -> Result<Scenario, ScenarioError> {
        let scenario = Scenario::load(&self.scenario, &self.all_overrides())?;
        crate::graph::check_between_processes(&scenario)
            .map_err(|e| ScenarioError::InFile { path: self.scenario.clone(), source: Box::new(e) })?;
        Ok(scenario)
    }
}
