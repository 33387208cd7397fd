//! The benchmark's report: the machine, each case's control and graph, the ratio and the
//! targets, as JSON (serde) and a markdown table.

use std::fmt::Write as _;

use serde::Serialize;

use crate::bare::LoopStats;
use crate::graph::GraphStats;

/// Target of p99 lateness, sim over bare loop.
pub const TARGET_P99_RATIO: f64 = 1.5;
/// Target of the sim's overruns over the bare loop's (the mean of the two controls).
pub const TARGET_OVERRUN_RATIO: f64 = 2.0;
/// The bare loop's overrun count is floored at this for the target: a control that never
/// overran allows the graph one.
pub const OVERRUN_FLOOR: f64 = 1.0;
/// Target of the road and command ages at p99 over iceoryx2 (ticks).
pub const TARGET_AGE_P99_TICKS: i64 = 1;
/// The bare loop's p99 is floored at this (µs) for the ratio: a control that never woke late
/// would make any ratio infinite; 1 µs is the histogram's resolution here.
pub const RATIO_FLOOR_US: f64 = 1.0;

/// The machine the numbers were measured on.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Machine {
    /// CPU model (/proc/cpuinfo).
    pub cpu: String,
    /// Logical CPUs available.
    pub cpus: usize,
    /// Kernel release.
    pub kernel: String,
    /// Memory (MemTotal, kB).
    pub memory_kb: u64,
    /// When (UTC, RFC 3339).
    pub date_utc: String,
}

impl Machine {
    /// This machine, now.
    pub fn this() -> Self {
        let cpuinfo = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
        let cpu = cpuinfo
            .lines()
            .find_map(|l| {
                l.strip_prefix("model name")
                    .and_then(|r| r.split_once(':'))
                    .map(|(_, v)| v.trim().to_string())
            })
            .unwrap_or_else(|| "unknown".to_string());
        let meminfo = std::fs::read_to_string("/proc/meminfo").unwrap_or_default();
        let memory_kb = meminfo
            .lines()
            .find_map(|l| l.strip_prefix("MemTotal:"))
            .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
            .unwrap_or(0);
        Self {
            cpu,
            cpus: std::thread::available_parallelism().map_or(0, |n| n.get()),
            kernel: std::fs::read_to_string("/proc/sys/kernel/osrelease")
                .unwrap_or_default()
                .trim()
                .to_string(),
            memory_kb,
            date_utc: chrono::Utc::now().to_rfc3339_opts(chrono::SecondsFormat::Secs, true),
        }
    }
}

/// One scenario: its control, its graph, and how they compare.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Case {
    /// Scenario name.
    pub scenario: String,
    /// The bare loop just before the graph.
    pub control_before: LoopStats,
    /// The bare loop just after it.
    pub control_after: LoopStats,
    /// The mean of the two controls' p99 (µs): the reference of the ratio.
    pub control_p99_us: f64,
    /// The graph.
    pub graph: GraphStats,
    /// p99(sim) / max(`control_p99_us`, [`RATIO_FLOOR_US`]).
    pub p99_ratio: f64,
    /// `p99_ratio` ≤ [`TARGET_P99_RATIO`].
    pub meets_ratio: bool,
    /// Road and command p99 ages ≤ [`TARGET_AGE_P99_TICKS`].
    pub meets_age: bool,
    /// The graph's overruns ≤ [`TARGET_OVERRUN_RATIO`] × the controls' mean (at least
    /// [`OVERRUN_FLOOR`]).
    pub meets_overruns: bool,
}

impl Case {
    /// Compares `graph` with the controls run just before and just after it.
    pub fn new(
        scenario: &str,
        control_before: LoopStats,
        control_after: LoopStats,
        graph: GraphStats,
    ) -> Self {
        let control_p99_us = 0.5 * (control_before.lateness_p99_us + control_after.lateness_p99_us);
        let p99_ratio = graph.sim.lateness_p99_us / control_p99_us.max(RATIO_FLOOR_US);
        let control_overruns = 0.5 * (control_before.overruns + control_after.overruns) as f64;
        let meets_overruns =
            graph.sim.overruns as f64 <= TARGET_OVERRUN_RATIO * control_overruns.max(OVERRUN_FLOOR);
        let meets_age = graph
            .inputs
            .iter()
            .filter(|i| i.topic == "/fracsim/road" || i.topic == "/fracsim/command")
            .all(|i| i.p99 <= TARGET_AGE_P99_TICKS);
        Self {
            scenario: scenario.to_string(),
            control_before,
            control_after,
            control_p99_us,
            graph,
            p99_ratio,
            meets_ratio: p99_ratio <= TARGET_P99_RATIO,
            meets_age,
            meets_overruns,
        }
    }
}

/// The whole benchmark.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    /// Where it ran.
    pub machine: Machine,
    /// Tick rate (Hz).
    pub rate_hz: f64,
    /// Seconds per loop.
    pub duration_s: f64,
    /// Spin margin of both loops (µs).
    pub spin_margin_us: u64,
    /// SCHED_FIFO priority of the bare loop (0: none).
    pub control_priority: u8,
    /// Extra overrides of the graph runs.
    pub sets: Vec<String>,
    /// [`TARGET_P99_RATIO`].
    pub target_p99_ratio: f64,
    /// [`TARGET_AGE_P99_TICKS`].
    pub target_age_p99_ticks: i64,
    /// One per scenario.
    pub cases: Vec<Case>,
}

fn ages(g: &GraphStats, topic: &str) -> String {
    g.inputs.iter().find(|i| i.topic == topic).map_or("–".to_string(), |i| {
        format!("{} / {} / {} (held {}, lost {})", i.p50, i.p99, i.max, i.held, i.lost)
    })
}

impl Report {
    /// Whether every case met every target.
    pub fn meets_targets(&self) -> bool {
        self.cases.iter().all(|c| c.meets_ratio && c.meets_age && c.meets_overruns)
    }

    /// The markdown table (and the machine line above it).
    pub fn markdown(&self) -> String {
        let m = &self.machine;
        let mut s = format!(
            "{} logical CPUs ({}), {:.1} GiB, Linux {}, {}; {} Hz for {} s per loop, spin margin {} µs{}{}.\n\n",
            m.cpus,
            m.cpu,
            m.memory_kb as f64 / 1024.0 / 1024.0,
            m.kernel,
            m.date_utc,
            self.rate_hz,
            self.duration_s,
            self.spin_margin_us,
            if self.control_priority > 0 { format!(", bare loop on SCHED_FIFO {}", self.control_priority) } else { String::new() },
            if self.sets.is_empty() { String::new() } else { format!(", graph with --set {}", self.sets.join(" --set ")) }
        );
        s.push_str(
            "| scenario | loop | ticks | overruns | lateness p50 / p99 / max (µs) | p99 ratio | road age p50 / p99 / max (ticks) | command age p50 / p99 / max (ticks) |\n\
             |---|---|---:|---:|---|---:|---|---|\n",
        );
        for c in &self.cases {
            let row = |s: &mut String, what: &str, b: &LoopStats| {
                let _ = writeln!(
                    s,
                    "| {} | {what} | {} | {} | {:.1} / {:.1} / {:.1} | | | |",
                    c.scenario, b.ticks, b.overruns, b.lateness_p50_us, b.lateness_p99_us, b.lateness_max_us
                );
            };
            row(&mut s, "bare loop (control, before)", &c.control_before);
            let g = &c.graph.sim;
            let _ = writeln!(
                s,
                "| {} | sim in the graph | {} | {}{} | {:.1} / {:.1} / {:.1} | {:.2}{} | {} | {} |",
                c.scenario,
                g.ticks,
                g.overruns,
                if c.meets_overruns { "" } else { " (above 2× the control's)" },
                g.lateness_p50_us,
                g.lateness_p99_us,
                g.lateness_max_us,
                c.p99_ratio,
                if c.meets_ratio { "" } else { " (above 1.5)" },
                ages(&c.graph, "/fracsim/road"),
                ages(&c.graph, "/fracsim/command")
            );
            row(&mut s, "bare loop (control, after)", &c.control_after);
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::graph::InputAges;

    fn stats(p99: f64) -> LoopStats {
        LoopStats {
            ticks: 1000,
            overruns: 1,
            lateness_p50_us: 1.0,
            lateness_p99_us: p99,
            lateness_max_us: 100.0,
        }
    }

    fn graph(p99: f64, road_p99: i64) -> GraphStats {
        GraphStats {
            sim: stats(p99),
            step_cost_us: 1.0,
            dropped: 0,
            inputs: vec![InputAges {
                topic: "/fracsim/road",
                p50: 0,
                p99: road_p99,
                max: 3,
                held: 2,
                lost: 0,
            }],
            recording: "x.mcap".into(),
        }
    }

    #[test]
    fn ratio_and_targets() {
        // The controls bracket the run: the reference is their mean p99.
        let c = Case::new("half-car", stats(10.0), stats(30.0), graph(25.0, 0));
        assert!((c.p99_ratio - 1.25).abs() < 1e-12 && c.meets_ratio && c.meets_age);
        let c = Case::new("half-car", stats(20.0), stats(20.0), graph(40.0, 2));
        assert!(!c.meets_ratio && !c.meets_age);
        // One overrun each in the controls: two allowed.
        assert!(c.meets_overruns);
        let mut many = graph(25.0, 0);
        many.sim.overruns = 3;
        assert!(!Case::new("x", stats(10.0), stats(30.0), many).meets_overruns);
        // A control that never woke late does not make the ratio infinite.
        assert!((Case::new("x", stats(0.0), stats(0.0), graph(1.2, 0)).p99_ratio - 1.2).abs() < 1e-12);
    }

    #[test]
    fn the_table_has_both_loops_of_each_case() {
        let r = Report {
            machine: Machine::this(),
            rate_hz: 1000.0,
            duration_s: 60.0,
            spin_margin_us: 200,
            control_priority: 0,
            sets: Vec::new(),
            target_p99_ratio: TARGET_P99_RATIO,
            target_age_p99_ticks: TARGET_AGE_P99_TICKS,
            cases: vec![Case::new("half-car", stats(5.0), stats(35.0), graph(25.0, 0))],
        };
        let md = r.markdown();
        assert!(
            md.contains("| half-car | bare loop (control, before) | 1000 | 1 | 1.0 / 5.0 / 100.0 |"),
            "{md}"
        );
        assert!(
            md.contains("| half-car | bare loop (control, after) | 1000 | 1 | 1.0 / 35.0 / 100.0 |"),
            "{md}"
        );
        // (5 + 35) / 2 = 20 µs: 25 / 20.
        assert!(md.contains("| 1.25 | 0 / 0 / 3 (held 2, lost 0) | – |"), "{md}");
        assert!(serde_json::to_string(&r).unwrap().contains("\"p99_ratio\":1.25"));
    }
}
