//! Command-line interface of `fracsim-sweep`.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};

use crate::numeric::OperatorChoice;
use crate::settle::{DEFAULT_MAX_TIME_S, DEFAULT_REL_TOL, DEFAULT_SETTLE_WINDOWS, DEFAULT_WINDOW_PERIODS};

/// Parameter sweeps of fracsim's models, numerically and against the papers' analytic results.
#[derive(Debug, Clone, Parser)]
#[command(name = "fracsim-sweep", version, propagate_version = true)]
pub struct Cli {
    /// What to sweep.
    #[command(subcommand)]
    pub command: Command,
}

/// The available sweeps.
#[derive(Debug, Clone, Subcommand)]
pub enum Command {
    /// Seed 003's amplitude–frequency curve: sweep η = Ω/(2ω) for the third-order parametric
    /// oscillator, numerically and from eq. 39.
    #[command(long_about = THIRD_ORDER_ABOUT)]
    ThirdOrder(ThirdOrderArgs),
}

/// Long help of the `third-order` subcommand.
const THIRD_ORDER_ABOUT: &str = "\
Seed 003's amplitude–frequency curve: sweep η = Ω/(2ω) for the third-order parametric oscillator
x‴ + αx″ + ω²x′ + αω²x + ε[kx³ + hx′³ + h₂x′²·sign x′ + δ_p·D^p x − c·x·cos Ωt] = 0
(the paper's Section 4 parameters), numerically and from the paper's eq. 39.

At every grid point two runs start from x = a₀ sin ωt (x(0) = 0, x′(0) = a₀ω, x″(0) = 0) with
a₀ = --small-ic and a₀ = --large-ic. Each is integrated (RK4, step --h, D^p x by --operator)
until its amplitude — half the peak-to-peak of x over windows of --window-periods response
periods 4π/Ω — stays within --tol (relative) over --settle-windows consecutive windows, or
until --settle-s seconds. Runs go in parallel over the cores; the default sweep (82 runs) takes
about 15–20 s on 2 cores in a release build.

Writes --out, a CSV with columns
  eta,numeric_small_ic,numeric_large_ic,analytic_stable,analytic_unstable
(empty cell where eq. 39 has no root; where it has several stable or several unstable roots at
one η, extra rows with the same η carry them in ascending order, with empty numeric cells), and
--png: the numeric points over the eq. 39 curve (stable solid, unstable dashed).
Prints the band where the trivial solution x = 0 is unstable, from eq. 39 at a → 0 and from the
runs (grid points whose small-IC run settled at ≥ 5 × its initial amplitude).

Exit status: 0 on success, 2 on invalid arguments, 1 on any other failure.";

/// Options of `fracsim-sweep third-order`.
#[derive(Debug, Clone, Args)]
pub struct ThirdOrderArgs {
    /// Lowest η of the grid.
    #[arg(long, default_value_t = 0.98, value_name = "ETA")]
    pub eta_min: f64,
    /// Highest η of the grid.
    #[arg(long, default_value_t = 1.02, value_name = "ETA")]
    pub eta_max: f64,
    /// Number of grid points, equally spaced, both ends included.
    #[arg(long, default_value_t = 41, value_name = "N")]
    pub points: usize,
    /// Integration step (s).
    #[arg(long = "h", default_value_t = 0.01, value_name = "S")]
    pub h: f64,
    /// Longest integration of one run (s) if the amplitude does not settle before.
    #[arg(long, default_value_t = DEFAULT_MAX_TIME_S, value_name = "S")]
    pub settle_s: f64,
    /// Amplitude window length, in response periods 4π/Ω.
    #[arg(long, default_value_t = DEFAULT_WINDOW_PERIODS, value_name = "PERIODS")]
    pub window_periods: f64,
    /// Consecutive windows whose amplitudes must agree within --tol.
    #[arg(long, default_value_t = DEFAULT_SETTLE_WINDOWS, value_name = "N")]
    pub settle_windows: usize,
    /// Relative spread (max − min)/max allowed among those windows.
    #[arg(long, default_value_t = DEFAULT_REL_TOL, value_name = "REL")]
    pub tol: f64,
    /// Initial amplitude a₀ of the small-IC runs.
    #[arg(long, default_value_t = 0.01, value_name = "A")]
    pub small_ic: f64,
    /// Initial amplitude a₀ of the large-IC runs.
    #[arg(long, default_value_t = 1.0, value_name = "A")]
    pub large_ic: f64,
    /// Discretisation of D^p x (l1 is full memory, O(n) per step: short runs only).
    #[arg(long, value_enum, default_value_t = OperatorChoice::Fast)]
    pub operator: OperatorChoice,
    /// Fractional damping coefficient δ_p [default: 0.01, the paper's Section 4].
    #[arg(long, value_name = "DELTA")]
    pub delta_p: Option<f64>,
    /// Fractional order p, in (0, 1) [default: 0.5].
    #[arg(long, value_name = "P")]
    pub p: Option<f64>,
    /// Dynamic friction coefficient h₂ ≥ 0 [default: 0.01].
    #[arg(long, value_name = "H2")]
    pub h2: Option<f64>,
    /// CSV output path (parent directories are created).
    #[arg(long, default_value = "recordings/third-order-sweep.csv", value_name = "FILE")]
    pub out: PathBuf,
    /// PNG output path [default: the --out path with extension .png].
    #[arg(long, value_name = "FILE")]
    pub png: Option<PathBuf>,
    /// Worker threads [default: one per core].
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
}
