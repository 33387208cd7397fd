//! Per-step cost and memory of the fast (sum-of-exponentials) L1 operator against the
//! full-memory L1, at history lengths n = 10³ … 10⁶ (full) and 10³ … 10⁷ (fast), plus one step of
//! the bounded-memory Van der Pol solver.
//!
//! Run: `cargo bench -p fracsim-dynamics --bench fast_kernel -- --warm-up-time 1`
//! (sample size 10, 2 s measurement per point: the whole run takes ~1 minute). Besides
//! criterion's report it prints a markdown table and writes it to `target/bench-fast-kernel.md`.
//!
//! What a "step" is: for the fast operator one `evaluate(θ = 1)` (an RK stage / implicit
//! solve) plus one `push` — its full per-step work. For full memory only the `evaluate`, the
//! O(n) part (its `push` is an amortised O(1) Vec push), so the ratio is conservative.
#![forbid(unsafe_code)]

use criterion::{black_box, Criterion};
use fracsim_dynamics::fractional::soe::SoeConfig;
use fracsim_dynamics::fractional::{FastL1, FractionalOperator, L1Caputo, OperatorParams, Sample};
use fracsim_dynamics::integrators::fast_l1_solver::FastL1Solver;
use fracsim_dynamics::integrators::CommensurateSolver;
use std::cell::RefCell;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// Step h (s) of the benchmarked operators: 1 kHz, the real-time default.
const STEP_S: f64 = 1e-3;
/// Order α of the benchmarked operators.
const ALPHA: f64 = 0.5;
/// History lengths measured for both operators.
const SHARED_LENGTHS: [usize; 4] = [1_000, 10_000, 100_000, 1_000_000];
/// History length measured for the fast operator only.
const FAST_ONLY_LENGTH: usize = 10_000_000;

/// Every (time, iterations) batch criterion's `iter_custom` ran for one benchmark (warm-up
/// included).
#[derive(Default)]
struct Tally {
    batches: RefCell<Vec<(Duration, u64)>>,
}

impl Tally {
    fn add(&self, time: Duration, iterations: u64) {
        self.batches.borrow_mut().push((time, iterations));
    }

    /// Median time per iteration (ns), each batch weighted by its iteration count — robust to
    /// the stalls of a shared VM. `None` if fewer than 10 iterations ran (as under
    /// `cargo test --benches`, where criterion runs each benchmark once).
    fn median_ns(&self) -> Option<f64> {
        let mut batches: Vec<(f64, u64)> = self
            .batches
            .borrow()
            .iter()
            .filter(|(_, n)| *n > 0)
            .map(|(t, n)| (t.as_secs_f64() * 1e9 / *n as f64, *n))
            .collect();
        let total: u64 = batches.iter().map(|(_, n)| n).sum();
        if total < 10 {
            return None;
        }
        batches.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut seen = 0;
        batches.into_iter().find_map(|(ns, n)| {
            seen += n;
            (2 * seen >= total).then_some(ns)
        })
    }
}

/// One row of the results table.
struct Row {
    n: usize,
    fast: Tally,
    fast_bytes: usize,
    full: Option<(Tally, usize)>,
}

/// Samples cycled through inside the timed loops, so that no loop pays for `sin` of a large
/// argument (whose cost grows with t and would blur the n-dependence being measured).
const SIGNAL_PERIOD: usize = 4096;

fn signal(i: usize) -> f64 {
    ((i % SIGNAL_PERIOD) as f64 * STEP_S).sin()
}

fn signal_table() -> Vec<f64> {
    (0..SIGNAL_PERIOD).map(signal).collect()
}

fn prefilled<O: FractionalOperator>(mut op: O, n: usize) -> O {
    for i in 0..n {
        op.push(Sample::value(signal(i)));
    }
    op
}

fn bench_operators(c: &mut Criterion, rows: &mut [Row]) {
    let params = OperatorParams { alpha: ALPHA, h: STEP_S };
    let mut group = c.benchmark_group("l1_step");
    for row in rows.iter_mut() {
        let Ok(fast) = FastL1::caputo(params, SoeConfig::default()) else {
            return;
        };
        let mut fast = prefilled(fast, row.n);
        row.fast_bytes = fast.memory_bytes();
        let tally = &row.fast;
        let values = signal_table();
        group.bench_function(format!("fast/{}", row.n), |b| {
            b.iter_custom(|iters| {
                let start = Instant::now();
                for i in 0..iters {
                    let x = Sample::value(values[(row.n + i as usize) % SIGNAL_PERIOD]);
                    black_box(fast.evaluate(1.0, black_box(x)));
                    fast.push(x);
                }
                let elapsed = start.elapsed();
                tally.add(elapsed, iters);
                elapsed
            });
        });
        if let Some((tally, bytes)) = row.full.as_mut() {
            let full = prefilled(L1Caputo::new(params), row.n);
            *bytes = full.memory_bytes();
            let tally = &*tally;
            group.bench_function(format!("full/{}", row.n), |b| {
                b.iter_custom(|iters| {
                    let x = Sample::value(signal(row.n));
                    let start = Instant::now();
                    for _ in 0..iters {
                        black_box(full.evaluate(1.0, black_box(x)));
                    }
                    let elapsed = start.elapsed();
                    tally.add(elapsed, iters);
                    elapsed
                });
            });
        }
    }
    group.finish();
}

/// One step of the bounded-memory VdP solver (μ = 1, γ = 0.98, h = 0.01) after 10⁴ steps.
fn bench_solver(c: &mut Criterion, tally: &Tally) {
    let Ok(mut solver) = FastL1Solver::fast(0.98, 0.01, [0.5, 0.0], SoeConfig::default()) else {
        return;
    };
    let mut rhs = |_t: f64, s: &[f64; 2]| [s[1], (1.0 - s[0] * s[0]) * s[1] - s[0]];
    for _ in 0..10_000 {
        solver.step(&mut rhs);
    }
    c.bench_function("vdp_fast_l1_solver_step", |b| {
        b.iter_custom(|iters| {
            let start = Instant::now();
            for _ in 0..iters {
                solver.step(&mut rhs);
            }
            let elapsed = start.elapsed();
            tally.add(elapsed, iters);
            black_box(solver.state());
            elapsed
        });
    });
}

fn format_ns(ns: Option<f64>) -> String {
    ns.map_or_else(
        || "–".to_owned(),
        |ns| if ns >= 1e4 { format!("{:.1} µs", ns / 1e3) } else { format!("{ns:.0} ns") },
    )
}

fn table(rows: &[Row], solver: &Tally, n_exp: usize) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "Fast (SOE, ε = 1e-8, T_max = 24 h, N_exp = {n_exp}) vs full-memory L1, α = {ALPHA}, h = {STEP_S} s"
    );
    let _ = writeln!(out, "(weighted median time per step; fast step = evaluate + push; full = evaluate only, its O(n) part).\n");
    let _ = writeln!(out, "| n | fast step | full-memory evaluate | speed-up | fast bytes | full bytes |");
    let _ = writeln!(out, "|---:|---:|---:|---:|---:|---:|");
    for row in rows {
        let fast = row.fast.median_ns();
        let (full, full_bytes) = match &row.full {
            Some((t, b)) => (t.median_ns(), b.to_string()),
            None => (None, "–".to_owned()),
        };
        let speedup = fast.zip(full).map_or_else(|| "–".to_owned(), |(f, g)| format!("{:.0}×", g / f));
        let _ = writeln!(
            out,
            "| {} | {} | {} | {speedup} | {} | {full_bytes} |",
            row.n,
            format_ns(fast),
            format_ns(full),
            row.fast_bytes
        );
    }
    let at = |n: usize| rows.iter().find(|r| r.n == n).and_then(|r| r.fast.median_ns());
    if let (Some(a), Some(b)) = (at(FAST_ONLY_LENGTH), at(10_000)) {
        let _ = writeln!(out, "\nfast cost(1e7)/cost(1e4) = {:.2} (target ≤ 1.2)", a / b);
    }
    if let Some(r) = rows.iter().find(|r| r.n == 1_000_000) {
        if let (Some(f), Some((t, _))) = (r.fast.median_ns(), &r.full) {
            if let Some(g) = t.median_ns() {
                let _ = writeln!(out, "speed-up at n = 1e6: {:.0}× (target ≥ 1000×)", g / f);
            }
        }
    }
    let first_last = (rows.first().map(|r| r.fast_bytes), rows.last().map(|r| r.fast_bytes));
    if let (Some(a), Some(b)) = first_last {
        let _ = writeln!(out, "fast bytes at n = 1e3: {a}, at n = 1e7: {b} (equal: {})", a == b);
    }
    let _ = writeln!(out, "VdP fast L1 solver step (N = 2, γ = 0.98): {}", format_ns(solver.median_ns()));
    out
}

/// `target/` of the workspace: $CARGO_TARGET_DIR, else `<workspace>/target`.
fn target_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../target"))
}

fn main() {
    let mut c = Criterion::default()
        .sample_size(10)
        .measurement_time(Duration::from_secs(2))
        .warm_up_time(Duration::from_secs(1))
        .configure_from_args();
    let mut rows: Vec<Row> = SHARED_LENGTHS
        .iter()
        .map(|&n| Row { n, fast: Tally::default(), fast_bytes: 0, full: Some((Tally::default(), 0)) })
        .chain([Row { n: FAST_ONLY_LENGTH, fast: Tally::default(), fast_bytes: 0, full: None }])
        .collect();
    bench_operators(&mut c, &mut rows);
    let solver = Tally::default();
    bench_solver(&mut c, &solver);
    c.final_summary();
    let n_exp = FastL1::caputo(OperatorParams { alpha: ALPHA, h: STEP_S }, SoeConfig::default())
        .map_or(0, |op| op.n_exp());
    if rows.iter().all(|r| r.fast.median_ns().is_none()) {
        return; // `cargo test --benches` or a filter that matched nothing: no table.
    }
    let md = table(&rows, &solver, n_exp);
    println!("\n{md}");
    let path = target_dir().join("bench-fast-kernel.md");
    match std::fs::write(&path, &md) {
        Ok(()) => println!("written to {}", path.display()),
        Err(e) => eprintln!("could not write {}: {e}", path.display()),
    }
}
