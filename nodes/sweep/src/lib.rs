//! `fracsim-sweep`: parameter sweeps of fracsim's models. The `third-order` sweep reproduces
//! seed 003's amplitude–frequency figure: the numeric steady amplitudes of the third-order
//! parametric oscillator from a small and a large initial condition across η, over the paper's
//! first-approximation curve (eq. 39), with the band where the trivial solution is unstable.
//!
//! `main.rs` only parses the command line and calls [`run`].
#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub mod analytic;
pub mod cli;
pub mod csv_output;
pub mod numeric;
pub mod plot;
pub mod settle;
pub mod sweep;

use std::fs;
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

use fracsim_dynamics::models::ThirdOrderParams;
use fracsim_dynamics::ParamError;

use crate::cli::{Cli, Command, ThirdOrderArgs};
use crate::numeric::OperatorChoice;
use crate::settle::SettleConfig;
use crate::sweep::{run_sweep, SweepConfig, SweepResult, GROWTH_FACTOR};

/// Exit status for invalid arguments (as clap uses for usage errors).
pub const EXIT_USAGE: u8 = 2;
/// Exit status for any other failure.
pub const EXIT_FAILURE: u8 = 1;

/// Why a sweep failed.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// An argument or parameter out of range.
    #[error("invalid argument: {0}")]
    Invalid(#[from] ParamError),
    /// Writing an output file failed.
    #[error("writing {path}: {source}")]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The underlying error.
        source: io::Error,
    },
    /// Drawing the PNG failed.
    #[error(transparent)]
    Plot(#[from] plot::PlotError),
    /// The worker thread pool could not be built.
    #[error("starting {threads} worker threads: {message}")]
    Threads {
        /// Requested thread count.
        threads: usize,
        /// rayon's reason.
        message: String,
    },
}

impl SweepError {
    /// The process exit status for this error: [`EXIT_USAGE`] for invalid arguments,
    /// [`EXIT_FAILURE`] otherwise.
    pub fn exit_code(&self) -> u8 {
        match self {
            SweepError::Invalid(_) => EXIT_USAGE,
            _ => EXIT_FAILURE,
        }
    }
}

/// What a finished run wrote.
#[derive(Debug, Clone)]
pub struct RunSummary {
    /// The sweep's results.
    pub result: SweepResult,
    /// The CSV written.
    pub csv: PathBuf,
    /// The PNG written.
    pub png: PathBuf,
    /// Wall-clock time of the whole command (s).
    pub elapsed_s: f64,
}

/// Runs the command; a human-readable report goes to `report`.
pub fn run(cli: &Cli, report: &mut impl Write) -> Result<RunSummary, SweepError> {
    match &cli.command {
        Command::ThirdOrder(args) => run_third_order(args, report),
    }
}

/// Builds the sweep configuration from the command-line options (validated).
pub fn sweep_config(args: &ThirdOrderArgs) -> Result<SweepConfig, ParamError> {
    let defaults = ThirdOrderParams::default();
    let params = ThirdOrderParams {
        delta_p: args.delta_p.unwrap_or(defaults.delta_p),
        p: args.p.unwrap_or(defaults.p),
        h2: args.h2.unwrap_or(defaults.h2),
        ..defaults
    };
    let config = SweepConfig {
        params,
        eta_min: args.eta_min,
        eta_max: args.eta_max,
        points: args.points,
        h: args.h,
        small_ic: args.small_ic,
        large_ic: args.large_ic,
        operator: args.operator,
        settle: SettleConfig {
            window_periods: args.window_periods,
            settle_windows: args.settle_windows,
            rel_tol: args.tol,
            max_time_s: args.settle_s,
        },
    };
    config.validate()?;
    if args.threads == Some(0) {
        return Err(ParamError::new("sweep", "threads", 0.0, "must be at least 1"));
    }
    Ok(config)
}

/// Creates the parent directory of `path` if it has one.
fn ensure_parent(path: &Path) -> Result<(), SweepError> {
    match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => {
            fs::create_dir_all(dir).map_err(|source| SweepError::Io { path: dir.to_path_buf(), source })
        }
        _ => Ok(()),
    }
}

/// Above this many steps per run, `--operator l1` (O(n²) per run) gets a warning.
const L1_WARN_STEPS: f64 = 100_000.0;

/// `fracsim-sweep third-order`.
fn run_third_order(args: &ThirdOrderArgs, report: &mut impl Write) -> Result<RunSummary, SweepError> {
    let start = Instant::now();
    let config = sweep_config(args)?;
    let png = args.png.clone().unwrap_or_else(|| args.out.with_extension("png"));
    let io_err = |path: &Path| {
        let path = path.to_path_buf();
        move |source| SweepError::Io { path, source }
    };
    // Fail on unwritable outputs before the sweep, not after it.
    ensure_parent(&args.out)?;
    ensure_parent(&png)?;
    let csv_file = fs::File::create(&args.out).map_err(io_err(&args.out))?;
    let steps_per_run = config.settle.max_time_s / config.h;
    if config.operator == OperatorChoice::L1 && steps_per_run > L1_WARN_STEPS {
        writeln!(
            report,
            "warning: --operator l1 keeps the full history (O(n) per step); up to {steps_per_run:.0} steps per run \
             will take very long — use --operator fast or a shorter --settle-s"
        )
        .map_err(io_err(Path::new("<report>")))?;
    }
    let result = match args.threads {
        Some(threads) => rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| SweepError::Threads { threads, message: e.to_string() })?
            .install(|| run_sweep(&config))?,
        None => run_sweep(&config)?,
    };
    let mut file = io::BufWriter::new(csv_file);
    csv_output::write_csv(&result, &mut file).map_err(io_err(&args.out))?;
    file.flush().map_err(io_err(&args.out))?;
    plot::write_png(&result, &png)?;
    let elapsed_s = start.elapsed().as_secs_f64();
    let threads = args.threads.unwrap_or_else(rayon::current_num_threads);
    write_report(&result, &args.out, &png, elapsed_s, threads, report)
        .map_err(io_err(Path::new("<report>")))?;
    Ok(RunSummary { result, csv: args.out.clone(), png, elapsed_s })
}

/// The human-readable report: one line per η, the bands, where the files went, the time.
fn write_report(
    result: &SweepResult,
    csv: &Path,
    png: &Path,
    elapsed_s: f64,
    threads: usize,
    out: &mut impl Write,
) -> io::Result<()> {
    let cfg = &result.config;
    writeln!(out, "    eta   small-IC  large-IC   eq.39 stable / unstable   (* = not settled)")?;
    for p in &result.points {
        let list = |v: &[f64]| v.iter().map(|a| format!("{a:.4}")).collect::<Vec<_>>().join(" ");
        writeln!(
            out,
            "{:.5}  {:>8.4}{} {:>8.4}{}   {} / {}",
            p.eta,
            p.small.amplitude,
            if p.small.settled { ' ' } else { '*' },
            p.large.amplitude,
            if p.large.settled { ' ' } else { '*' },
            if p.analytic.stable.is_empty() { "-".to_string() } else { list(&p.analytic.stable) },
            if p.analytic.unstable.is_empty() { "-".to_string() } else { list(&p.analytic.unstable) },
        )?;
    }
    match result.analytic_band {
        Some((lo, hi)) => {
            writeln!(out, "trivial solution unstable (eq. 39 at a -> 0): eta in ({lo:.5}, {hi:.5})")?
        }
        None => writeln!(out, "trivial solution unstable (eq. 39 at a -> 0): nowhere")?,
    }
    let bands = result.numeric_bands();
    if bands.is_empty() {
        writeln!(out, "numeric: the small-IC response grew (x{GROWTH_FACTOR}) at no grid point")?;
    }
    for (lo, hi) in bands {
        writeln!(
            out,
            "numeric: small-IC response grew (>= {GROWTH_FACTOR} x a0, settled) for eta in [{lo:.5}, {hi:.5}] (grid points)"
        )?;
    }
    let unsettled = result.unsettled_runs();
    if unsettled > 0 {
        writeln!(
            out,
            "{unsettled} of {} runs did not settle within {} s (their last window is reported)",
            2 * result.points.len(),
            cfg.settle.max_time_s
        )?;
    }
    writeln!(out, "wrote {} and {}", csv.display(), png.display())?;
    writeln!(
        out,
        "{} runs ({} eta x 2 ICs, h = {} s, up to {} s each) on {threads} threads in {elapsed_s:.1} s",
        2 * result.points.len(),
        result.points.len(),
        cfg.h,
        cfg.settle.max_time_s
    )?;
    Ok(())
}
