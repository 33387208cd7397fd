//! The memory and file descriptors of a running process, from /proc: what the soak samples of
//! every node over the run, to show they do not grow.

use std::path::Path;

use serde::Serialize;

/// One sample of one process.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct ProcSample {
    /// Seconds since the soak started.
    pub t_s: u64,
    /// Resident set size (kB, `VmRSS`).
    pub rss_kb: u64,
    /// Open file descriptors.
    pub fds: u64,
}

/// `pid`'s RSS and open descriptors at `t_s`, or `None` once it is gone.
pub fn sample(pid: u32, t_s: u64) -> Option<ProcSample> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let rss_kb = status
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())?;
    let fds = std::fs::read_dir(Path::new(&format!("/proc/{pid}/fd"))).ok()?.count() as u64;
    Some(ProcSample { t_s, rss_kb, fds })
}

/// Pids of the processes whose command line starts with a `fracsim-<node>` binary and mentions
/// `needle` (the run's namespace), with the node's name; the `--check` runs are left out.
pub fn nodes_of_run(needle: &str) -> Vec<(String, u32)> {
    let Ok(entries) = std::fs::read_dir("/proc") else { return Vec::new() };
    let mut found = Vec::new();
    for e in entries.flatten() {
        let Some(pid) = e.file_name().to_str().and_then(|n| n.parse::<u32>().ok()) else { continue };
        let Ok(raw) = std::fs::read(e.path().join("cmdline")) else { continue };
        let args: Vec<String> =
            raw.split(|b| *b == 0).map(|a| String::from_utf8_lossy(a).into_owned()).collect();
        let Some(binary) = args.first().and_then(|a| Path::new(a).file_name()).and_then(|n| n.to_str())
        else {
            continue;
        };
        let Some(node) = binary.strip_prefix("fracsim-") else { continue };
        if node == "run" || args.iter().any(|a| a == "--check") || !args.iter().any(|a| a.contains(needle)) {
            continue;
        }
        found.push((node.to_string(), pid));
    }
    found.sort();
    found
}

/// Whether `samples` (one process, in time order) stayed flat once it had run `warm_up_s`
/// (a node opens its DDS sockets and threads as it starts): RSS at most `rss_slack` more than
/// its least in the first third after warm-up (plus 2 MB), open descriptors within 4 of their
/// first count then.
pub fn flat(samples: &[ProcSample], warm_up_s: u64, rss_slack: f64) -> bool {
    let born = samples.first().map_or(0, |s| s.t_s);
    let settled: Vec<&ProcSample> = samples.iter().filter(|s| s.t_s >= born + warm_up_s).collect();
    if settled.len() < 3 {
        return true;
    }
    let third = (settled.len() / 3).max(1);
    let base_rss = settled[..third].iter().map(|s| s.rss_kb).min().unwrap_or(0);
    let last_rss = settled[settled.len() - third..].iter().map(|s| s.rss_kb).min().unwrap_or(0);
    let base_fds = settled[0].fds;
    let fds_ok = settled.iter().all(|s| s.fds.abs_diff(base_fds) <= 4);
    last_rss as f64 <= base_rss as f64 * (1.0 + rss_slack) + 2048.0 && fds_ok
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(t_s: u64, rss_kb: u64, fds: u64) -> ProcSample {
        ProcSample { t_s, rss_kb, fds }
    }

    #[test]
    fn this_process_can_be_sampled() {
        let me = sample(std::process::id(), 0).unwrap();
        assert!(me.rss_kb > 0 && me.fds >= 3, "{me:?}");
    }

    #[test]
    fn a_leak_is_growth_past_the_warm_up_and_noise_is_not() {
        let flat_run: Vec<_> = (0..60).map(|i| s(i * 10, 20_000 + (i % 3) * 100, 12)).collect();
        assert!(flat(&flat_run, 30, 0.1));
        let leak: Vec<_> = (0..60).map(|i| s(i * 10, 20_000 + i * 200, 12)).collect();
        assert!(!flat(&leak, 30, 0.1));
        let fd_leak: Vec<_> = (0..60).map(|i| s(i * 10, 20_000, 12 + i / 5)).collect();
        assert!(!flat(&fd_leak, 30, 0.1));
    }
}
