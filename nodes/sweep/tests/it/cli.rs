//! The `fracsim-sweep` binary: a tiny sweep writes the CSV and the PNG; bad arguments exit 2.

use std::path::PathBuf;
use std::process::{Command, Output};

use fracsim_dynamics::analysis::amplitude_frequency::trivial_instability_band;
use fracsim_dynamics::models::ThirdOrderParams;

/// A fresh scratch directory for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("fracsim-sweep-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn sweep(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_fracsim-sweep")).args(args).output().unwrap()
}

#[test]
fn tiny_sweep_writes_csv_and_png() {
    let dir = scratch("tiny");
    let csv = dir.join("nested/sweep.csv");
    let png = dir.join("plot.png");
    let out = sweep(&[
        "third-order",
        "--eta-min",
        "0.99",
        "--eta-max",
        "1.01",
        "--points",
        "3",
        "--settle-s",
        "200",
        "--threads",
        "2",
        "--out",
        csv.to_str().unwrap(),
        "--png",
        png.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "stdout {stdout}\nstderr {}", String::from_utf8_lossy(&out.stderr));
    // The band printed is eq. 39's at a → 0, computed here (0.99468, 1.01230 at Section 4).
    let (lo, hi) = trivial_instability_band(&ThirdOrderParams::default()).unwrap().unwrap();
    let band = format!("trivial solution unstable (eq. 39 at a -> 0): eta in ({lo:.5}, {hi:.5})");
    assert!(stdout.contains(&band), "{band} not in {stdout}");

    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("eta,numeric_small_ic,numeric_large_ic,analytic_stable,analytic_unstable"));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    // Section 4 has at most one stable and one unstable root at these η: one row each.
    assert_eq!(rows.len(), 3, "{text}");
    for (row, eta) in rows.iter().zip([0.99, 1.0, 1.01]) {
        assert_eq!(row.len(), 5, "{row:?}");
        assert!((row[0].parse::<f64>().unwrap() - eta).abs() < 1e-9);
        for numeric in &row[1..3] {
            let a: f64 = numeric.parse().unwrap();
            assert!(a.is_finite() && a >= 0.0, "{row:?}");
        }
    }
    // η = 0.99 is left of the resonance (no root); η = 1.00 and 1.01 have one stable root each.
    assert_eq!(rows[0][3], "");
    assert_eq!(rows[0][4], "");
    let stable_at_1: f64 = rows[1][3].parse().unwrap();
    assert!((stable_at_1 - 0.6017).abs() < 1e-3, "{stable_at_1}");
    assert!(!rows[2][3].is_empty() && rows[2][4].is_empty());

    let bytes = std::fs::read(&png).unwrap();
    assert!(bytes.len() > 10_000, "PNG of {} bytes", bytes.len());
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_arguments_exit_2_with_a_message() {
    let dir = scratch("bad");
    let out_arg = dir.join("x.csv");
    let out_arg = out_arg.to_str().unwrap();
    for (args, needle) in [
        (vec!["third-order", "--points", "0"], "points"),
        (vec!["third-order", "--eta-min", "1.02", "--eta-max", "0.98"], "eta_max"),
        (vec!["third-order", "--h=-0.01"], "h"),
        (vec!["third-order", "--small-ic", "nan"], "small_ic"),
        (vec!["third-order", "--p", "1.5"], "third_order.p"),
        (vec!["third-order", "--settle-windows", "1"], "settle_windows"),
        (vec!["third-order", "--threads", "0"], "threads"),
        (vec!["third-order", "--operator", "magic"], "magic"),
        (vec!["third-order", "--points", "many"], "many"),
        (vec!["third-order", "--no-such-flag"], "no-such-flag"),
        (vec!["no-such-sweep"], "no-such-sweep"),
    ] {
        let mut full = args.clone();
        full.extend(["--out", out_arg]);
        let out = sweep(if args[0] == "third-order" { &full } else { &args });
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(needle), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
    }
    assert!(!dir.exists(), "nothing is written on bad arguments");
}

#[test]
fn help_describes_the_outputs() {
    let out = sweep(&["third-order", "--help"]);
    assert!(out.status.success());
    let help = String::from_utf8_lossy(&out.stdout);
    for needle in [
        "eta,numeric_small_ic,numeric_large_ic,analytic_stable",
        "--eta-min",
        "--settle-s",
        "--operator",
        "[default: 41]",
    ] {
        assert!(help.contains(needle), "missing {needle}: {help}");
    }
}

#[test]
fn unwritable_output_exits_1_before_sweeping() {
    let dir = scratch("unwritable");
    std::fs::create_dir_all(&dir).unwrap();
    let blocker = dir.join("file");
    std::fs::write(&blocker, b"not a directory").unwrap();
    let csv = blocker.join("x.csv");
    let out = sweep(&["third-order", "--out", csv.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stderr).contains("writing"));
    // Refused before sweeping: no result table was printed (the sweep prints it at the end).
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(!stdout.contains("small-IC") && !stdout.contains("trivial solution"), "{stdout}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `run` called directly (as main does): at η = 0.98, 1.00, 1.02 only the middle point lies
/// in eq. 39's band (0.99468, 1.01230), and only there does the small-IC run grow.
#[test]
fn run_finds_the_band_on_a_coarse_grid() {
    use clap::Parser;
    let dir = scratch("run");
    let csv = dir.join("coarse.csv");
    let cli = fracsim_sweep::cli::Cli::try_parse_from([
        "fracsim-sweep",
        "third-order",
        "--points",
        "3",
        "--settle-s",
        "2000",
        "--out",
        csv.to_str().unwrap(),
    ])
    .unwrap();
    let mut report = Vec::new();
    let summary = fracsim_sweep::run(&cli, &mut report).unwrap();
    let report = String::from_utf8(report).unwrap();
    assert_eq!(summary.result.numeric_bands(), vec![(1.0, 1.0)], "{report}");
    let (lo, hi) = summary.result.analytic_band.unwrap();
    assert!(lo > 0.98 && lo < 1.0 && hi > 1.0 && hi < 1.02);
    assert!(report.contains("small-IC response grew") && report.contains("[1.00000, 1.00000]"), "{report}");
    assert!(summary.png.exists() && summary.csv.exists());
    let _ = std::fs::remove_dir_all(&dir);
}
