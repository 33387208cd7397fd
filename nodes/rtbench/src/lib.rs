//! `fracsim-rtbench`: the real-time benchmark. For each scenario (quarter-car-active and
//! half-car by default) it runs the control — a bare absolute-deadline loop ([`bare`]) — then the
//! whole graph in real time (sim, road, controller, recorder over iceoryx2 and ROS 2,
//! [`graph`]), then the control again, each at the same rate (1 kHz unless `--rate-hz`) for 60 s. This VM's timing drifts between
//! quieter and noisier minutes, so the control brackets the graph run and the reference is the
//! mean of its two p99s. It reports lateness p50/p99/max and overruns of each loop, the ratio
//! p99(sim)/p99(control) (target ≤ 1.5), the overruns against the control's (target ≤ 2×), and
//! per input topic the ages of the samples the sim applied (target: road and command p99 ≤ 1
//! tick), as JSON and as a markdown table with the machine described.
#![forbid(unsafe_code)]
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used, clippy::panic))]

pub mod bare;
pub mod graph;
pub mod report;
pub mod soak;

use std::path::PathBuf;
use std::time::Duration;

use anyhow::{Context, Result};

use crate::report::{Case, Machine, Report, TARGET_AGE_P99_TICKS, TARGET_P99_RATIO};

/// What to run.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// Scenario names (launch-scripts/scenarios).
    pub scenarios: Vec<String>,
    /// Seconds per loop.
    pub duration_s: f64,
    /// Tick rate of the bare loop and of the graph (`sim.rate_hz`).
    pub rate_hz: f64,
    /// Spin margin of both loops (µs).
    pub spin_margin_us: u64,
    /// SCHED_FIFO priority of the bare loop (0: none); the graph's knobs come in `sets`.
    pub control_priority: u8,
    /// Extra overrides for the graph runs.
    pub sets: Vec<String>,
    /// The repository (for launch-scripts/run.sh).
    pub repo: PathBuf,
    /// Where the fracsim-* binaries are.
    pub bin_dir: PathBuf,
    /// Where the recordings go (`<label>-<scenario>.mcap`, replaced on a rerun).
    pub out_dir: PathBuf,
    /// Names this configuration's recordings.
    pub label: String,
}

/// Runs every case, printing progress to stderr, and returns the report.
pub fn run(opts: &Options) -> Result<Report> {
    std::fs::create_dir_all(&opts.out_dir).with_context(|| format!("creating {}", opts.out_dir.display()))?;
    let duration = Duration::from_secs_f64(opts.duration_s);
    let mut cases = Vec::new();
    for (i, scenario) in opts.scenarios.iter().enumerate() {
        let step = |what: &str| {
            eprintln!(
                "rtbench [{}/{}] {scenario}: {what} ({} s)",
                i + 1,
                opts.scenarios.len(),
                opts.duration_s
            )
        };
        let margin = Duration::from_micros(opts.spin_margin_us);
        step("bare absolute-deadline loop (control, before)");
        let before = bare::run(opts.rate_hz, duration, margin, opts.control_priority)?;
        step("whole graph in real time over iceoryx2 + ROS 2");
        let tag = format!("rtbench{}x{i}", std::process::id());
        let recording = opts.out_dir.join(format!("{}-{scenario}.mcap", opts.label));
        let domain = u16::try_from(201 + (std::process::id() + i as u32) % 30).unwrap_or(201);
        // A run past its overload budget is measured, not stopped (`count`).
        let mut sets = vec![
            format!("sim.spin_margin_us={}", opts.spin_margin_us),
            format!("sim.rate_hz={}", opts.rate_hz),
            "sim.overload=\"count\"".to_string(),
            "recorder.overwrite=true".to_string(),
        ];
        sets.extend(opts.sets.iter().cloned());
        let run = graph::GraphRun {
            scenario,
            duration_s: opts.duration_s,
            recording: &recording,
            tag: &tag,
            domain,
            sets: &sets,
        };
        let graph = graph::run(&opts.repo, &opts.bin_dir, &run)?;
        step("bare absolute-deadline loop (control, after)");
        let after = bare::run(opts.rate_hz, duration, margin, opts.control_priority)?;
        cases.push(Case::new(scenario, before, after, graph));
    }
    Ok(Report {
        machine: Machine::this(),
        spin_margin_us: opts.spin_margin_us,
        control_priority: opts.control_priority,
        sets: opts.sets.clone(),
        rate_hz: opts.rate_hz,
        duration_s: opts.duration_s,
        target_p99_ratio: TARGET_P99_RATIO,
        target_age_p99_ticks: TARGET_AGE_P99_TICKS,
        cases,
    })
}
