//! The η sweep of seed 003's oscillator: every grid point from a small and from a large
//! initial amplitude, in parallel, plus the analytic roots and the instability band.

use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;

use fracsim_dynamics::analysis::amplitude_frequency::{trivial_instability_band, trivial_stability};
use fracsim_dynamics::error::{require_positive, ParamError};
use fracsim_dynamics::models::ThirdOrderParams;

use crate::analytic::{roots_at, AnalyticRoots};
use crate::numeric::{third_order_amplitude, OperatorChoice};
use crate::settle::{SettleConfig, SettledAmplitude};

/// Configuration section name used in errors.
const OWNER: &str = "sweep";

/// A small-IC run counts as "grew" (the trivial solution let go) when it settled at an
/// amplitude at least this many times its initial amplitude.
pub const GROWTH_FACTOR: f64 = 5.0;

/// Everything one sweep needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepConfig {
    /// Model parameters (their `eta` is overridden per grid point).
    pub params: ThirdOrderParams,
    /// Lowest η of the grid.
    pub eta_min: f64,
    /// Highest η of the grid (≥ `eta_min`; equal only with one point).
    pub eta_max: f64,
    /// Number of grid points (≥ 1), equally spaced, ends included.
    pub points: usize,
    /// Integration step (s).
    pub h: f64,
    /// Initial amplitude of the small-IC runs.
    pub small_ic: f64,
    /// Initial amplitude of the large-IC runs.
    pub large_ic: f64,
    /// D^p discretisation.
    pub operator: OperatorChoice,
    /// When each run stops.
    pub settle: SettleConfig,
}

impl SweepConfig {
    /// Checks ranges and counts; the model parameters and settling rules are checked too.
    pub fn validate(&self) -> Result<(), ParamError> {
        self.params.validate()?;
        self.settle.validate()?;
        require_positive(OWNER, "eta_min", self.eta_min)?;
        require_positive(OWNER, "eta_max", self.eta_max)?;
        require_positive(OWNER, "h", self.h)?;
        require_positive(OWNER, "small_ic", self.small_ic)?;
        require_positive(OWNER, "large_ic", self.large_ic)?;
        if self.points == 0 {
            return Err(ParamError::new(OWNER, "points", 0.0, "must be at least 1"));
        }
        if self.points == 1 && self.eta_max != self.eta_min {
            return Err(ParamError::new(OWNER, "points", 1.0, "one point needs eta_min = eta_max"));
        }
        if self.points > 1 && self.eta_max <= self.eta_min {
            return Err(ParamError::new(OWNER, "eta_max", self.eta_max, "must be > eta_min"));
        }
        if self.h > self.settle.max_time_s {
            return Err(ParamError::new(OWNER, "h", self.h, "must not exceed the settle time"));
        }
        Ok(())
    }

    /// The η grid.
    pub fn etas(&self) -> Vec<f64> {
        if self.points == 1 {
            return vec![self.eta_min];
        }
        let d = (self.eta_max - self.eta_min) / (self.points - 1) as f64;
        (0..self.points).map(|i| self.eta_min + d * i as f64).collect()
    }
}

/// One grid point's results.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepPoint {
    /// The frequency ratio η = Ω/(2ω).
    pub eta: f64,
    /// Run from the small initial amplitude.
    pub small: SettledAmplitude,
    /// Run from the large initial amplitude.
    pub large: SettledAmplitude,
    /// Roots of eq. 39 at η.
    pub analytic: AnalyticRoots,
    /// Linear growth rate of the trivial solution at η (1/s; > 0: unstable).
    pub trivial_growth_per_s: f64,
}

impl SweepPoint {
    /// The small-IC run settled at ≥ [`GROWTH_FACTOR`] × its initial amplitude.
    pub fn small_ic_grew(&self, small_ic: f64) -> bool {
        self.small.settled && self.small.amplitude >= GROWTH_FACTOR * small_ic
    }
}

/// A whole sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepResult {
    /// The configuration it ran with.
    pub config: SweepConfig,
    /// One entry per grid η, ascending.
    pub points: Vec<SweepPoint>,
    /// The band (η_low, η_high) where the trivial solution is unstable by eq. 39 at a → 0.
    pub analytic_band: Option<(f64, f64)>,
}

impl SweepResult {
    /// Runs of consecutive grid points where the small-IC response grew: the trivial solution
    /// is unstable there numerically. Each run is (first η, last η).
    pub fn numeric_bands(&self) -> Vec<(f64, f64)> {
        let mut bands: Vec<(f64, f64)> = Vec::new();
        let mut open = false;
        for p in &self.points {
            let grew = p.small_ic_grew(self.config.small_ic);
            match (grew, open, bands.last_mut()) {
                (true, true, Some(band)) => band.1 = p.eta,
                (true, _, _) => bands.push((p.eta, p.eta)),
                _ => {}
            }
            open = grew;
        }
        bands
    }

    /// How many runs (of 2 per point) reached the maximum time without settling.
    pub fn unsettled_runs(&self) -> usize {
        self.points.iter().map(|p| usize::from(!p.small.settled) + usize::from(!p.large.settled)).sum()
    }
}

/// Which of the two runs of a grid point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Start {
    Small,
    Large,
}

/// Runs the sweep: 2 × `points` independent runs spread over rayon's pool, a progress bar on
/// stderr (drawn only when stderr is a terminal).
pub fn run_sweep(config: &SweepConfig) -> Result<SweepResult, ParamError> {
    config.validate()?;
    let etas = config.etas();
    let tasks: Vec<(usize, Start)> =
        (0..etas.len()).flat_map(|i| [(i, Start::Small), (i, Start::Large)]).collect();
    let bar = ProgressBar::new(tasks.len() as u64);
    if let Ok(style) =
        ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} runs, eta {eta}")
    {
        bar.set_style(style.progress_chars("=> "));
    }
    let runs: Vec<SettledAmplitude> = tasks
        .par_iter()
        .map(|&(i, start)| {
            let params = ThirdOrderParams { eta: etas[i], ..config.params };
            let ic = match start {
                Start::Small => config.small_ic,
                Start::Large => config.large_ic,
            };
            let out = third_order_amplitude(params, config.h, ic, config.operator, &config.settle);
            bar.inc(1);
            out
        })
        .collect::<Result<_, _>>()?;
    bar.finish_and_clear();
    let mut points = Vec::with_capacity(etas.len());
    for (i, &eta) in etas.iter().enumerate() {
        let params = ThirdOrderParams { eta, ..config.params };
        points.push(SweepPoint {
            eta,
            small: runs[2 * i],
            large: runs[2 * i + 1],
            analytic: roots_at(&params, eta)?,
            trivial_growth_per_s: trivial_stability(&params, eta)?.growth_rate_per_s,
        });
    }
    Ok(SweepResult { config: *config, points, analytic_band: trivial_instability_band(&config.params)? })
}
