//! One whole graph in real time through `launch-scripts/run.sh` (iceoryx2 + ROS 2, its own
//! namespace and DDS domain), and what its recording's final status says: the sim loop's
//! lateness and overruns, and per input topic the ages of the samples applied.

use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{bail, Context, Result};
use fracsim_msgs::{SimStatus, STATUS_FLAG_FINISHED};
use fracsim_plot::recording::Recording;
use fracsim_plot::series::by_tick;
use serde::Serialize;

use crate::bare::LoopStats;

/// Ages (ticks) of one input topic's samples as the sim applied them, with what was held.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct InputAges {
    /// The topic.
    pub topic: &'static str,
    /// Median age.
    pub p50: i64,
    /// 99th percentile.
    pub p99: i64,
    /// Largest.
    pub max: i64,
    /// Ticks held (own sample late).
    pub held: u64,
    /// Times lost.
    pub lost: u64,
}

/// What one graph run measured.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GraphStats {
    /// The sim's tick loop.
    pub sim: LoopStats,
    /// Mean model step cost (µs, last status window).
    pub step_cost_us: f64,
    /// Samples dropped by the sim's publishers.
    pub dropped: u64,
    /// Per input topic of the scenario.
    pub inputs: Vec<InputAges>,
    /// The recording.
    pub recording: PathBuf,
}

/// Where the repository's launcher is.
pub fn launcher(repo: &Path) -> PathBuf {
    repo.join("launch-scripts/run.sh")
}

/// One graph run to make.
#[derive(Debug, Clone, Copy)]
pub struct GraphRun<'a> {
    /// Scenario name.
    pub scenario: &'a str,
    /// Seconds.
    pub duration_s: f64,
    /// Where the recording goes.
    pub recording: &'a Path,
    /// Namespace and iceoryx2 prefix of the run (isolates it).
    pub tag: &'a str,
    /// Its DDS domain.
    pub domain: u16,
    /// Extra `--set` overrides.
    pub sets: &'a [String],
}

/// Runs the scenario in real time with both transports; fails unless the run finished (a run
/// that did not is not a measurement).
pub fn run(repo: &Path, bin_dir: &Path, r: &GraphRun<'_>) -> Result<GraphStats> {
    let (scenario, recording, tag, domain) = (r.scenario, r.recording, r.tag, r.domain);
    let mut cmd = Command::new(launcher(repo));
    cmd.arg(scenario)
        .arg("--duration")
        .arg(r.duration_s.to_string())
        .arg("--out")
        .arg(recording)
        .args(["--set", "sim.mode=\"realtime\""])
        .args(["--set", "transport.transports=[\"iceoryx2\", \"ros2\"]"]);
    for kv in r.sets {
        cmd.arg("--set").arg(kv);
    }
    let out = cmd
        .env("FRACSIM_BIN_DIR", bin_dir)
        .env("FRACSIM_NAMESPACE", tag)
        .env("FRACSIM_IOX_PREFIX", format!("{tag}_"))
        .env("ROS_DOMAIN_ID", domain.to_string())
        .output()
        .with_context(|| format!("starting {}", launcher(repo).display()))?;
    // run.sh has stopped every node of the run; iceoryx2 keeps the prefix's management file.
    fracsim_transport::iox::remove_prefix_files(&format!("{tag}_"));
    if !out.status.success() {
        bail!(
            "run.sh {scenario} failed ({}): not a measurement\n{}\n{}",
            out.status,
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let rec = Recording::open(recording)?;
    let last = by_tick::<SimStatus>(&rec)?.last().copied().context("no sim status recorded")?;
    if last.flags & STATUS_FLAG_FINISHED == 0 {
        bail!("{}: the run did not finish (flags {:#x}): not a measurement", recording.display(), last.flags);
    }
    Ok(stats_of(&last, &rec, recording))
}

/// The measurement in a final status (inputs: those the recording carries).
pub fn stats_of(last: &SimStatus, rec: &Recording, recording: &Path) -> GraphStats {
    let all = [
        InputAges {
            topic: "/fracsim/road",
            p50: last.road_age_p50,
            p99: last.road_age_p99,
            max: last.road_age_max,
            held: last.road_held,
            lost: last.road_lost,
        },
        InputAges {
            topic: "/fracsim/command",
            p50: last.command_age_p50,
            p99: last.command_age_p99,
            max: last.command_age_max,
            held: last.command_held,
            lost: last.command_lost,
        },
        InputAges {
            topic: "/fracsim/reference",
            p50: last.reference_age_p50,
            p99: last.reference_age_p99,
            max: last.reference_age_max,
            held: last.reference_held,
            lost: last.reference_lost,
        },
    ];
    GraphStats {
        sim: LoopStats {
            ticks: last.seq,
            overruns: last.overruns,
            lateness_p50_us: last.lateness_p50_us,
            lateness_p99_us: last.lateness_p99_us,
            lateness_max_us: last.lateness_max_us,
        },
        step_cost_us: last.step_cost_us,
        dropped: last.dropped,
        inputs: all.into_iter().filter(|i| rec.topics.contains_key(i.topic)).collect(),
        recording: recording.to_path_buf(),
    }
}
