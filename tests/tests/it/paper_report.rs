//! The paper report (`launch-scripts/reproduce.sh`, here `--short`: the same cases through the
//! graph with shorter runs and coarser grids) writes every figure it lists, and its table
//! numbers hold with the tolerances of the dynamics and graph tests.

use std::path::Path;

use fracsim_report::table::Comparison;
use fracsim_report::{Length, Options, Report};
use fracsim_tests::graph::{bin_dir, repo_root};

/// The figures the report's README must show (the list).
const FIGURES: [&str; 10] = [
    "seed000-time-histories.png",
    "seed000-sensitivity.png",
    "seed001-fig5-fig6.png",
    "seed001-fig7-fig8.png",
    "seed001-fig9-fig10.png",
    "seed002-phase-portraits.png",
    "seed002-dac.png",
    "seed003-families.png",
    "seed003-instability-regions.png",
    "seed003-fig7.png",
];

/// The one row whose quantity starts with `quantity`.
fn row<'a>(report: &'a Report, quantity: &str) -> &'a Comparison {
    let rows: Vec<_> =
        report.rows_matching(quantity).into_iter().filter(|r| r.quantity.starts_with(quantity)).collect();
    assert_eq!(rows.len(), 1, "one row '{quantity}' expected: {rows:?}");
    rows[0]
}

/// |ours/exact − 1| of the row `quantity`, which must have an exact value.
fn error_to_exact(report: &Report, quantity: &str) -> f64 {
    row(report, quantity)
        .relative_to_exact()
        .unwrap_or_else(|| panic!("'{quantity}' has no exact value"))
        .abs()
}

fn assert_within(report: &Report, quantity: &str, tolerance: f64) {
    let e = error_to_exact(report, quantity);
    assert!(
        e < tolerance,
        "{quantity}: {:?} is {e:.2e} from exact (tolerance {tolerance:e})",
        row(report, quantity)
    );
}

#[test]
fn short_report_reproduces_the_papers() {
    let dir = tempfile_dir("paper-report");
    let options = Options {
        out_dir: dir.clone(),
        length: Length::Short,
        repo: Some(repo_root()),
        bin_dir: Some(bin_dir()),
    };
    let mut progress = Vec::new();
    let report = fracsim_report::run(&options, &mut progress)
        .unwrap_or_else(|e| panic!("{e}\n{}", String::from_utf8_lossy(&progress)));
    let progress = String::from_utf8_lossy(&progress);
    eprintln!("{progress}");
    assert!(progress.contains("[43/43]"), "one progress line per graph run: {progress}");

    // Every figure is written and shown.
    let readme = std::fs::read_to_string(&report.readme).unwrap();
    for f in FIGURES {
        let size = std::fs::metadata(dir.join(f)).map(|m| m.len()).unwrap_or(0);
        assert!(size > 10_000, "{f}: {size} bytes");
        assert!(readme.contains(&format!("]({f})")), "README does not show {f}");
    }

    // Seed 000 over 12 s: the transients of the bounce mode (decay ≈ 1.2 /s) are ≤ 7e-4 of the
    // response in the second half; 2e-3 (the graph test's 2 % would not see a lost term).
    for v in ["25", "35", "50", "60"] {
        for q in ["y_C", "φ", "y₁", "y₂"] {
            assert_within(&report, &format!("{q} at {v} km/h"), 2e-3);
        }
    }
    // Seed 001: the open loop against its closed form (interpolated crossings at 1 ms: 1e-4);
    // the state feedback within the half-tick delay of a sampled controller (h/2 of 0.34 s:
    // 0.15 %, 0.5 % allowed); without N̄ the error is 1 − 1/100 exactly.
    assert_within(&report, "open loop: rise time", 1e-4);
    assert_within(&report, "open loop: settling time", 1e-4);
    assert_within(&report, "state feedback: rise time", 5e-3);
    assert_within(&report, "state feedback: settling time", 5e-3);
    assert_within(&report, "state feedback without N̄", 1e-9);
    // PID has no closed form: against the paper's Simulink numbers (printed to 3 digits; 1 %).
    for q in ["PID: rise time", "PID: settling time", "PID: overshoot"] {
        let r = row(&report, q);
        assert!(r.relative_to_paper().unwrap().abs() < 0.01, "{r:?}");
    }
    // Seed 002: γ_min within the bisection's ±0.005; the default solver and GL within 1 % of the
    // accurate solver at 5 ms (first order: 0.7 % / 0.8 % at worst, dynamics tests); the printed
    // CFE set 4× slow against the consistent one; the wide DAC scaling never clips.
    for mu in ["0.5", "1", "1.5", "1.9"] {
        let r = row(&report, &format!("γ_min at μ = {mu},"));
        assert!((r.ours - r.exact.unwrap()).abs() <= 0.005, "{r:?}");
    }
    for solver in ["fast L1 (default)", "GL (eqs. 4–5)"] {
        for r in report.rows_matching(solver) {
            assert!(r.relative_to_exact().unwrap().abs() < 0.01, "{r:?}");
        }
    }
    for r in report.rows_matching("period ratio") {
        assert!((r.ours / 4.0 - 1.0).abs() < 0.10, "{r:?}");
    }
    assert_eq!(row(&report, "DAC clipped samples, wide scaling").ours, 0.0);
    assert!(
        row(&report, "DAC clipped samples, paper scaling").ours > 0.0,
        "the paper's DAC scaling clips at μ = 3"
    );
    // Seed 003: eq. 39 is a first approximation, 2 % (as in the sweep tests).
    assert_within(&report, "graph run at η = 1", 0.02);
    assert!(row(&report, "Fig. 7: worst").ours < 0.02);
    let family_rows = report.rows_matching(": amplitude at η = 1");
    // One row per member of Figs. 1–3 but δ_p = 0.05, whose resonance eq. 53 moves past η = 1.
    assert_eq!(family_rows.len(), 9, "{family_rows:?}");
    for r in family_rows {
        assert!(r.relative_to_exact().unwrap().abs() < 0.02, "{r:?}");
    }
    // Errata: the corrected trapezoid on t² to its O(h^{2−α}) ≈ 3e-5; the printed one far off.
    assert_within(&report, "erratum 1: D^0.5 t² at t = 1, trapezoid with f̈", 1e-4);
    assert!(error_to_exact(&report, "erratum 1: the same with ḟ as printed") > 0.1);
    assert_within(&report, "found: the same with the default fast L1 operator", 1e-4);
    eprintln!("report written in {:.0} s: {}", report.wall_s, report.readme.display());
    // Passed: its 40 MB of recordings go (a failed run keeps them for inspection).
    let _ = std::fs::remove_dir_all(&dir);
}

/// A fresh directory under the target directory's tmp.
fn tempfile_dir(name: &str) -> std::path::PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}
