//! Steady-state amplitude of an oscillating signal: half the peak-to-peak excursion over the last
//! few periods (the papers' "amplitude").

use crate::error::{require_positive, ParamError};

/// Half peak-to-peak of the last `window_s` seconds of `samples` taken every `dt_s` seconds.
/// Pick `window_s` as a whole number of periods of the slowest component of interest.
/// Returns an error if `dt_s` or `window_s` is not positive or the window holds fewer than two
/// samples.
pub fn steady_state_amplitude(samples: &[f64], dt_s: f64, window_s: f64) -> Result<f64, ParamError> {
    require_positive("amplitude", "dt_s", dt_s)?;
    require_positive("amplitude", "window_s", window_s)?;
    let window = ((window_s / dt_s).round() as usize).min(samples.len());
    if window < 2 {
        return Err(ParamError::new(
            "amplitude",
            "window_s",
            window_s,
            "window must hold at least two samples of the signal",
        ));
    }
    let tail = &samples[samples.len() - window..];
    let (lo, hi) =
        tail.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| (lo.min(v), hi.max(v)));
    Ok(0.5 * (hi - lo))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sine_amplitude_over_whole_periods() {
        let dt = 1e-3;
        let x: Vec<f64> = (0..20_000)
            .map(|i| 1.0 + 0.3 * (2.0 * std::f64::consts::PI * 1.5 * i as f64 * dt).sin())
            .collect();
        let a = steady_state_amplitude(&x, dt, 4.0).unwrap();
        assert!((a - 0.3).abs() < 1e-5, "{a}");
    }

    #[test]
    fn rejects_empty_window() {
        assert!(steady_state_amplitude(&[1.0], 1e-3, 1.0).is_err());
        assert!(steady_state_amplitude(&[1.0, 2.0], 0.0, 1.0).is_err());
    }
}
