//! Step-response metrics from a sampled response (t, y), as MATLAB's `stepinfo` with a given
//! final value: rise time (10 → 90 % of the step), settling time (last entry into the ±2 % band),
//! overshoot (%), peak, and steady-state error.
//!
//! The step is taken from y₀ = y(t₀) to the given final value y_f, and all levels are fractions of
//! the step A = y_f − y₀ (so responses that start away from zero or step downwards work). Level
//! crossings are located by linear interpolation between samples (error O(h²·|ÿ|) in the level,
//! i.e. a timing error far below h for smooth responses). Times are measured from t₀.

/// Levels that define the metrics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepMetricsOptions {
    /// Lower rise level as a fraction of the step (0.1).
    pub rise_low: f64,
    /// Upper rise level as a fraction of the step (0.9).
    pub rise_high: f64,
    /// Half-width of the settling band as a fraction of the step (0.02).
    pub settling_band: f64,
}

impl Default for StepMetricsOptions {
    /// 10 → 90 % rise, 2 % settling band (seed 001, Table 2).
    fn default() -> Self {
        Self { rise_low: 0.1, rise_high: 0.9, settling_band: 0.02 }
    }
}

/// Metrics of one step response.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepMetrics {
    /// Time from the first crossing of the low level to the first crossing of the high level (s);
    /// `None` if the response never reaches the high level in the record.
    pub rise_time_s: Option<f64>,
    /// Time after which the response stays within the band around y_f (s); `None` if the last
    /// sample is still outside the band.
    pub settling_time_s: Option<f64>,
    /// Overshoot beyond y_f in the step's direction, % of the step (0 if none).
    pub overshoot_pct: f64,
    /// Largest value in the step's direction.
    pub peak: f64,
    /// Time of the peak (s, from t₀).
    pub peak_time_s: f64,
    /// y_f − y(t_last): the error left at the end of the record.
    pub steady_state_error: f64,
}

/// Why the metrics could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StepMetricsError {
    /// `t` and `y` differ in length.
    #[error("t has {t} samples but y has {y}")]
    LengthMismatch {
        /// Samples in t.
        t: usize,
        /// Samples in y.
        y: usize,
    },
    /// Fewer than two samples.
    #[error("need at least two samples, got {0}")]
    TooShort(usize),
    /// A non-finite sample or final value.
    #[error("non-finite {what} at index {index}")]
    NonFinite {
        /// `t`, `y` or `final value`.
        what: &'static str,
        /// Index of the sample (0 for the final value).
        index: usize,
    },
    /// Time does not strictly increase.
    #[error("t is not strictly increasing at index {0}")]
    NotIncreasing(usize),
    /// The final value equals y(t₀): there is no step.
    #[error("final value equals the initial value {0}: no step to measure")]
    ZeroStep(f64),
    /// Option levels outside 0 < low < high ≤ 1 or band outside (0, 1).
    #[error("invalid levels: need 0 < rise_low < rise_high <= 1 and 0 < settling_band < 1")]
    InvalidOptions,
}

/// Metrics with the default levels (10–90 % rise, 2 % settling).
pub fn step_metrics(t: &[f64], y: &[f64], final_value: f64) -> Result<StepMetrics, StepMetricsError> {
    step_metrics_with(t, y, final_value, &StepMetricsOptions::default())
}

/// Metrics with the given levels.
pub fn step_metrics_with(
    t: &[f64],
    y: &[f64],
    final_value: f64,
    opts: &StepMetricsOptions,
) -> Result<StepMetrics, StepMetricsError> {
    validate_inputs(t, y, final_value, opts)?;
    let (t0, y0) = (t[0], y[0]);
    let step = final_value - y0;
    if step == 0.0 {
        return Err(StepMetricsError::ZeroStep(y0));
    }
    // Normalised response: 0 at the start, 1 at the final value, whatever the step's sign.
    let s: Vec<f64> = y.iter().map(|v| (v - y0) / step).collect();

    let rise_time_s = match (first_crossing(t, &s, opts.rise_low), first_crossing(t, &s, opts.rise_high)) {
        (Some(lo), Some(hi)) => Some(hi - lo),
        _ => None,
    };

    let (i_peak, s_peak) =
        s.iter()
            .copied()
            .enumerate()
            .fold((0, f64::NEG_INFINITY), |acc, (i, v)| if v > acc.1 { (i, v) } else { acc });
    let overshoot_pct = 100.0 * (s_peak - 1.0).max(0.0);

    let band = opts.settling_band;
    let outside = |v: f64| (v - 1.0).abs() > band;
    let settling_time_s = match s.iter().rposition(|&v| outside(v)) {
        None => Some(0.0),
        Some(i) if i + 1 == s.len() => None,
        Some(i) => {
            // Enter the band between samples i (outside) and i + 1 (inside).
            let edge = if s[i] > 1.0 { 1.0 + band } else { 1.0 - band };
            Some(interpolate_time(t[i], s[i], t[i + 1], s[i + 1], edge) - t0)
        }
    };

    Ok(StepMetrics {
        rise_time_s,
        settling_time_s,
        overshoot_pct,
        peak: y[i_peak],
        peak_time_s: t[i_peak] - t0,
        steady_state_error: final_value - y[y.len() - 1],
    })
}

/// Checks lengths, finiteness, monotone time and option ranges.
fn validate_inputs(
    t: &[f64],
    y: &[f64],
    final_value: f64,
    opts: &StepMetricsOptions,
) -> Result<(), StepMetricsError> {
    if t.len() != y.len() {
        return Err(StepMetricsError::LengthMismatch { t: t.len(), y: y.len() });
    }
    if t.len() < 2 {
        return Err(StepMetricsError::TooShort(t.len()));
    }
    if !final_value.is_finite() {
        return Err(StepMetricsError::NonFinite { what: "final value", index: 0 });
    }
    if let Some(i) = t.iter().position(|v| !v.is_finite()) {
        return Err(StepMetricsError::NonFinite { what: "t", index: i });
    }
    if let Some(i) = y.iter().position(|v| !v.is_finite()) {
        return Err(StepMetricsError::NonFinite { what: "y", index: i });
    }
    if let Some(i) = t.windows(2).position(|w| w[1] <= w[0]) {
        return Err(StepMetricsError::NotIncreasing(i + 1));
    }
    let levels_ok = opts.rise_low > 0.0 && opts.rise_low < opts.rise_high && opts.rise_high <= 1.0;
    let band_ok = opts.settling_band > 0.0 && opts.settling_band < 1.0;
    if !(levels_ok && band_ok) {
        return Err(StepMetricsError::InvalidOptions);
    }
    Ok(())
}

/// Absolute time at which the normalised response `s` first reaches `level` (interpolated).
fn first_crossing(t: &[f64], s: &[f64], level: f64) -> Option<f64> {
    if s[0] >= level {
        return Some(t[0]);
    }
    let i = s.iter().position(|&v| v >= level)?;
    Some(interpolate_time(t[i - 1], s[i - 1], t[i], s[i], level))
}

/// Time where the segment (ta, sa)–(tb, sb) takes the value `level`.
fn interpolate_time(ta: f64, sa: f64, tb: f64, sb: f64, level: f64) -> f64 {
    if sb == sa {
        return tb;
    }
    ta + (level - sa) / (sb - sa) * (tb - ta)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramp_metrics_are_exact() {
        // y = t on [0, 2] with final value 1: rise 0.1 → 0.9 takes exactly 0.8 s, linear
        // interpolation is exact on a ramp, the band is left at 1.02 → settling None.
        let t: Vec<f64> = (0..=20).map(|i| i as f64 * 0.1).collect();
        let y = t.clone();
        let m = step_metrics(&t, &y, 1.0).unwrap();
        assert!((m.rise_time_s.unwrap() - 0.8).abs() < 1e-12);
        assert_eq!(m.settling_time_s, None);
        assert!((m.overshoot_pct - 100.0).abs() < 1e-9);
    }

    #[test]
    fn never_reaching_ninety_percent_gives_none() {
        let t: Vec<f64> = (0..100).map(|i| i as f64 * 0.01).collect();
        let y: Vec<f64> = t.iter().map(|&t| 0.5 * t).collect();
        let m = step_metrics(&t, &y, 1.0).unwrap();
        assert_eq!(m.rise_time_s, None);
        assert_eq!(m.settling_time_s, None);
        assert_eq!(m.overshoot_pct, 0.0);
        assert!((m.steady_state_error - (1.0 - 0.5 * 0.99)).abs() < 1e-12);
    }

    #[test]
    fn downward_step_and_bad_inputs() {
        // y = 1 − min(t, 1) steps from 1 to 0: rise 0.8 s, settled at 0.98 s exactly.
        let t: Vec<f64> = (0..=200).map(|i| i as f64 * 0.01).collect();
        let y: Vec<f64> = t.iter().map(|&t| 1.0 - t.min(1.0)).collect();
        let m = step_metrics(&t, &y, 0.0).unwrap();
        assert!((m.rise_time_s.unwrap() - 0.8).abs() < 1e-9);
        assert!((m.settling_time_s.unwrap() - 0.98).abs() < 1e-9);
        assert!(matches!(step_metrics(&t, &y[1..], 0.0), Err(StepMetricsError::LengthMismatch { .. })));
        assert!(matches!(step_metrics(&[0.0], &[0.0], 1.0), Err(StepMetricsError::TooShort(1))));
        assert!(matches!(
            step_metrics(&[0.0, 0.0], &[0.0, 1.0], 1.0),
            Err(StepMetricsError::NotIncreasing(1))
        ));
        assert!(matches!(
            step_metrics(&[0.0, 1.0], &[0.0, f64::NAN], 1.0),
            Err(StepMetricsError::NonFinite { .. })
        ));
        assert!(matches!(step_metrics(&[0.0, 1.0], &[1.0, 1.0], 1.0), Err(StepMetricsError::ZeroStep(_))));
    }
}
