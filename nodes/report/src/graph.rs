//! Running one paper case through the real node graph: `launch-scripts/run.sh` with the case's
//! scenario and overrides, its recording and log kept under the report's `runs/`.

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Instant;

use crate::ReportError;

/// One run of the graph.
#[derive(Debug, Clone, PartialEq)]
pub struct GraphCase {
    /// File stem of the recording and log (unique within a report).
    pub id: String,
    /// What the progress line calls it.
    pub label: String,
    /// Scenario name from `launch-scripts/scenarios/`.
    pub scenario: String,
    /// `--set section.key=value` overrides.
    pub sets: Vec<String>,
    /// Simulated duration (s).
    pub duration_s: f64,
}

impl GraphCase {
    /// A case of `scenario` for `duration_s` seconds.
    pub fn new(id: &str, label: &str, scenario: &str, duration_s: f64) -> Self {
        Self { id: id.into(), label: label.into(), scenario: scenario.into(), sets: Vec::new(), duration_s }
    }

    /// With one more override.
    pub fn set(mut self, kv: impl Into<String>) -> Self {
        self.sets.push(kv.into());
        self
    }
}

/// Where and how the graph runs.
#[derive(Debug, Clone)]
pub struct GraphRunner {
    /// The repository (for `launch-scripts/run.sh`).
    pub repo: PathBuf,
    /// Where recordings and logs go.
    pub runs_dir: PathBuf,
    /// The node binaries (`FRACSIM_BIN_DIR` for run.sh; None: run.sh's own default).
    pub bin_dir: Option<PathBuf>,
    /// Counts the cases run so far, for the progress line.
    pub done: usize,
    /// Cases this report runs in all (for the progress line).
    pub total: usize,
}

impl GraphRunner {
    /// Runs `case`; returns its recording. A run that does not exit 0 fails the report, naming
    /// the case and its log.
    pub fn run(&mut self, case: &GraphCase, progress: &mut dyn Write) -> Result<PathBuf, ReportError> {
        self.done += 1;
        let recording = self.runs_dir.join(format!("{}.mcap", case.id));
        let log = self.runs_dir.join(format!("{}.log", case.id));
        let _ = write!(progress, "[{}/{}] {} ({}) … ", self.done, self.total, case.label, case.scenario);
        let _ = progress.flush();
        let io = |source| ReportError::Io { path: log.clone(), source };
        let log_file = File::create(&log).map_err(io)?;
        let log_err = log_file.try_clone().map_err(io)?;
        let mut cmd = Command::new(self.repo.join("launch-scripts/run.sh"));
        cmd.arg(&case.scenario)
            .arg("--duration")
            .arg(case.duration_s.to_string())
            .arg("--out")
            .arg(&recording)
            .arg("--set")
            .arg("foxglove.enabled=false")
            // The report's own runs/ directory: a new report replaces the last one's recordings.
            .arg("--set")
            .arg("recorder.overwrite=true");
        for kv in &case.sets {
            cmd.arg("--set").arg(kv);
        }
        if let Some(dir) = &self.bin_dir {
            cmd.env("FRACSIM_BIN_DIR", dir);
        }
        // The nodes' own logs beside the run's, not in a temp directory of their own.
        cmd.env("FRACSIM_LOG_DIR", self.runs_dir.join(format!("{}.nodes", case.id)));
        let start = Instant::now();
        let status =
            cmd.stdin(Stdio::null()).stdout(log_file).stderr(log_err).status().map_err(|source| {
                ReportError::Io { path: self.repo.join("launch-scripts/run.sh"), source }
            })?;
        let wall = start.elapsed().as_secs_f64();
        if !status.success() {
            let _ = writeln!(progress, "failed after {wall:.1} s");
            return Err(ReportError::Run { case: case.label.clone(), status: status.to_string(), log });
        }
        let _ = writeln!(progress, "{wall:.1} s");
        Ok(recording)
    }
}

/// The repository root above `launch-scripts/` (the current directory's ancestors, then the
/// executable's).
pub fn find_repo() -> Option<PathBuf> {
    let has_scripts = |p: &Path| p.join("launch-scripts/run.sh").is_file();
    let cwd = std::env::current_dir().ok()?;
    cwd.ancestors().find(|p| has_scripts(p)).map(Path::to_path_buf).or_else(|| {
        let exe = std::env::current_exe().ok()?;
        exe.ancestors().find(|p| has_scripts(p)).map(Path::to_path_buf)
    })
}
