//! Integrating until an oscillation's amplitude settles.
//!
//! The signal is cut into consecutive windows of a few response periods; the amplitude of a
//! window is half its peak-to-peak excursion (the papers' "amplitude"). The run has settled
//! when the last `settle_windows` window amplitudes all lie within a relative band `rel_tol`
//! of each other: a span of several windows (not just two) keeps a slow oscillation of the
//! envelope from passing the test at one of its extrema, and bounds the drift still to come
//! when the envelope converges slowly.

use std::collections::VecDeque;

use fracsim_dynamics::error::{require_positive, ParamError};

/// Configuration section name used in errors.
const OWNER: &str = "settle";

/// Default window length, in response periods.
pub const DEFAULT_WINDOW_PERIODS: f64 = 4.0;
/// Default number of consecutive windows that must agree.
pub const DEFAULT_SETTLE_WINDOWS: usize = 12;
/// Default relative spread allowed among those windows.
pub const DEFAULT_REL_TOL: f64 = 1e-3;
/// Default longest integration per run (s).
pub const DEFAULT_MAX_TIME_S: f64 = 8000.0;

/// When to stop integrating.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SettleConfig {
    /// Window length in response periods (> 0).
    pub window_periods: f64,
    /// Number of consecutive window amplitudes that must agree (≥ 2).
    pub settle_windows: usize,
    /// Largest allowed (max − min)/max among those amplitudes (> 0).
    pub rel_tol: f64,
    /// Integration stops here if the amplitude has not settled (s, > 0).
    pub max_time_s: f64,
}

impl Default for SettleConfig {
    fn default() -> Self {
        Self {
            window_periods: DEFAULT_WINDOW_PERIODS,
            settle_windows: DEFAULT_SETTLE_WINDOWS,
            rel_tol: DEFAULT_REL_TOL,
            max_time_s: DEFAULT_MAX_TIME_S,
        }
    }
}

impl SettleConfig {
    /// Checks every field (finite, positive, at least two windows).
    pub fn validate(&self) -> Result<(), ParamError> {
        require_positive(OWNER, "window_periods", self.window_periods)?;
        require_positive(OWNER, "rel_tol", self.rel_tol)?;
        require_positive(OWNER, "max_time_s", self.max_time_s)?;
        if self.settle_windows < 2 {
            return Err(ParamError::new(
                OWNER,
                "settle_windows",
                self.settle_windows as f64,
                "must be at least 2",
            ));
        }
        Ok(())
    }
}

/// The outcome of one run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SettledAmplitude {
    /// Half peak-to-peak of the last complete window (of the partial one if none completed).
    pub amplitude: f64,
    /// The settling test passed before `max_time_s`.
    pub settled: bool,
    /// Simulated time when integration stopped (s).
    pub time_s: f64,
}

/// Runs `step` (one integration step of `step_s`, returning the signal after it) until the
/// amplitude settles per `cfg` or `cfg.max_time_s` is reached. `period_s` is the response
/// period the windows are measured in. Errors on invalid `cfg`, `step_s` or `period_s`, or
/// when a window would hold fewer than two samples.
pub fn settle_amplitude(
    mut step: impl FnMut() -> f64,
    step_s: f64,
    period_s: f64,
    cfg: &SettleConfig,
) -> Result<SettledAmplitude, ParamError> {
    cfg.validate()?;
    require_positive(OWNER, "step_s", step_s)?;
    require_positive(OWNER, "period_s", period_s)?;
    let window_steps = (cfg.window_periods * period_s / step_s).round();
    if window_steps < 2.0 {
        return Err(ParamError::new(
            OWNER,
            "window_periods",
            cfg.window_periods,
            "window must hold at least two steps",
        ));
    }
    let window_steps = window_steps as u64;
    let max_steps = (cfg.max_time_s / step_s).ceil() as u64;
    let mut recent: VecDeque<f64> = VecDeque::with_capacity(cfg.settle_windows);
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut in_window = 0_u64;
    let mut last_complete = None;
    for n in 1..=max_steps {
        let x = step();
        lo = lo.min(x);
        hi = hi.max(x);
        in_window += 1;
        if in_window < window_steps {
            continue;
        }
        let amplitude = 0.5 * (hi - lo);
        last_complete = Some(amplitude);
        (lo, hi, in_window) = (f64::INFINITY, f64::NEG_INFINITY, 0);
        if recent.len() == cfg.settle_windows {
            recent.pop_front();
        }
        recent.push_back(amplitude);
        if recent.len() == cfg.settle_windows && spread_within(&recent, cfg.rel_tol) {
            return Ok(SettledAmplitude { amplitude, settled: true, time_s: n as f64 * step_s });
        }
    }
    let amplitude = match last_complete {
        Some(a) => a,
        None if hi >= lo => 0.5 * (hi - lo),
        None => 0.0,
    };
    Ok(SettledAmplitude { amplitude, settled: false, time_s: max_steps as f64 * step_s })
}

/// (max − min) ≤ rel_tol·max over `values` (all non-negative amplitudes). A NaN never passes.
fn spread_within(values: &VecDeque<f64>, rel_tol: f64) -> bool {
    let (lo, hi) =
        values.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| (lo.min(v), hi.max(v)));
    hi - lo <= rel_tol * hi
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// Feeds `signal(t)` sampled every `dt` to [`settle_amplitude`].
    fn run(signal: impl Fn(f64) -> f64, dt: f64, cfg: &SettleConfig) -> SettledAmplitude {
        let mut n = 0_u64;
        settle_amplitude(
            || {
                n += 1;
                signal(n as f64 * dt)
            },
            dt,
            2.0 * PI,
            cfg,
        )
        .unwrap()
    }

    /// A sine whose envelope relaxes as 1 − 0.5e^(−t/τ), τ = 100 s. The first and last of 12
    /// windows (4·2π s each) peak 11 windows ≈ 276 s apart, so the test passes when
    /// 0.5e^(−t₁/τ)(1 − e^(−2.76)) ≤ 1e-3, t₁ ≈ 615 s, i.e. at t ≈ 891 s (+ one window of
    /// slack). The envelope is then 0.5e^(−8.9) ≈ 7e-5 short of its limit 1; the peaks are
    /// sampled every 0.01 rad (error ≤ 1.3e-5). 2e-4 covers both.
    #[test]
    fn relaxing_envelope_settles_near_its_limit() {
        let tau = 100.0;
        let cfg = SettleConfig::default();
        let out = run(|t| (1.0 - 0.5 * (-t / tau).exp()) * t.sin(), 0.01, &cfg);
        assert!(out.settled);
        assert!((out.amplitude - 1.0).abs() < 2e-4, "{out:?}");
        assert!(out.time_s > 860.0 && out.time_s < 930.0, "{out:?}");
    }

    /// A beating envelope (1 + 0.2 sin(2πt/300)) never stays within 0.1 % over 302 s, so the
    /// run goes to the maximum time and reports the last window.
    #[test]
    fn beating_envelope_does_not_settle() {
        let cfg = SettleConfig { max_time_s: 3000.0, ..SettleConfig::default() };
        let out = run(|t| (1.0 + 0.2 * (2.0 * PI * t / 300.0).sin()) * t.sin(), 0.01, &cfg);
        assert!(!out.settled);
        assert!((out.time_s - 3000.0).abs() < 0.011);
        assert!(out.amplitude > 0.75 && out.amplitude < 1.25, "{out:?}");
    }

    /// A DC offset does not count: half peak-to-peak of 3 + 0.25 sin t is 0.25 (to the peak
    /// sampling error, 1.3e-5 relative at dt = 0.01).
    #[test]
    fn offset_is_ignored() {
        let out = run(|t| 3.0 + 0.25 * t.sin(), 0.01, &SettleConfig::default());
        assert!(out.settled);
        assert!((out.amplitude - 0.25).abs() < 1e-5, "{out:?}");
    }

    #[test]
    fn rejects_bad_settings() {
        let ok = SettleConfig::default();
        let step = || 0.0;
        assert!(settle_amplitude(step, 0.0, 1.0, &ok).is_err());
        assert!(settle_amplitude(step, 0.01, f64::NAN, &ok).is_err());
        for bad in [
            SettleConfig { window_periods: 0.0, ..ok },
            SettleConfig { settle_windows: 1, ..ok },
            SettleConfig { rel_tol: -1.0, ..ok },
            SettleConfig { max_time_s: f64::INFINITY, ..ok },
        ] {
            assert!(settle_amplitude(step, 0.01, 1.0, &bad).is_err(), "{bad:?}");
        }
        // A window shorter than two steps.
        assert!(settle_amplitude(step, 1.0, 0.1, &ok).is_err());
    }
}
