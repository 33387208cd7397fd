//! The numbers a user checks a run by: steady-state amplitudes over whole road periods beside
//! the frequency response and the paper, step-response metrics, limit-cycle growth.

use std::f64::consts::PI;

use fracsim_dynamics::analysis::frequency_response::{half_car_response, quarter_car_response};
use fracsim_dynamics::analysis::step_metrics::{step_metrics, StepMetrics};
use fracsim_dynamics::models::{HalfCarParams, QuarterCarParams};
use fracsim_dynamics::ParamError;

use crate::series::Signal;

/// Seed 000's steady-state amplitudes: (speed km/h, y_C m, φ rad) — DESIGN §4.1.
pub const PAPER_HALF_CAR_AMPLITUDES: [(f64, f64, f64); 4] =
    [(25.0, 0.052, 0.021), (35.0, 0.065, 0.022), (50.0, 0.091, 0.023), (60.0, 0.15, 0.024)];

/// A speed within this of one of the paper's (km/h) is compared with the paper.
pub const PAPER_SPEED_TOLERANCE_KMH: f64 = 0.5;

/// The paper's (y_C, φ) amplitudes at `speed_kmh`, if it is one of the paper's speeds.
pub fn paper_half_car(speed_kmh: f64) -> Option<(f64, f64)> {
    PAPER_HALF_CAR_AMPLITUDES
        .iter()
        .find(|(v, _, _)| (v - speed_kmh).abs() < PAPER_SPEED_TOLERANCE_KMH)
        .map(|&(_, y, p)| (y, p))
}

/// Slack on window edges (s): a sample this close to an edge is inside.
pub const WINDOW_EDGE_S: f64 = 1e-9;

/// Half peak-to-peak of the samples with `lo_s` ≤ t < `hi_s`; `None` if fewer than two.
pub fn window_amplitude(signal: &Signal, lo_s: f64, hi_s: f64) -> Option<f64> {
    let (lo, hi, n) = signal
        .t_s
        .iter()
        .zip(&signal.values)
        .filter(|(t, _)| **t >= lo_s && **t < hi_s)
        .fold((f64::INFINITY, f64::NEG_INFINITY, 0usize), |(lo, hi, n), (_, v)| {
            (lo.min(*v), hi.max(*v), n + 1)
        });
    (n >= 2).then_some(0.5 * (hi - lo))
}

/// Start of the window of `window_s` ending at the last sample `t_end_s` (edge slack included).
pub fn tail_start(t_end_s: f64, window_s: f64) -> f64 {
    t_end_s - window_s - WINDOW_EDGE_S
}

/// Half peak-to-peak of the samples with t ≥ t_last − `window_s`; `None` if fewer than two.
pub fn tail_amplitude(signal: &Signal, window_s: f64) -> Option<f64> {
    let t_end = *signal.t_s.last()?;
    window_amplitude(signal, tail_start(t_end, window_s), f64::INFINITY)
}

/// The averaging window for a periodic steady state: the largest whole number of `period_s`
/// that fits in the second half of a record of `duration_s` (one period if that is all there
/// is, `None` if not even one fits).
pub fn whole_periods_window(duration_s: f64, period_s: f64) -> Option<(u32, f64)> {
    if !(period_s > 0.0 && duration_s >= period_s) {
        return None;
    }
    let n = ((0.5 * duration_s / period_s).floor() as u32).max(1);
    Some((n, f64::from(n) * period_s))
}

/// Rising zero crossings of a signal fed sample by sample in time order (located by linear
/// interpolation), for its period; memory does not grow with the samples.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Crossings {
    previous: Option<(f64, f64)>,
    first_s: Option<f64>,
    last_s: f64,
    count: u64,
}

impl Crossings {
    /// Adds the next sample (t, value).
    pub fn add(&mut self, t: f64, v: f64) {
        if let Some((t0, v0)) = self.previous {
            if v0 < 0.0 && v >= 0.0 {
                let at = t0 + (t - t0) * (-v0) / (v - v0);
                self.first_s.get_or_insert(at);
                self.last_s = at;
                self.count += 1;
            }
        }
        self.previous = Some((t, v));
    }

    /// Mean interval between the crossings; `None` with fewer than two.
    pub fn period_s(&self) -> Option<f64> {
        let first = self.first_s?;
        (self.count >= 2).then(|| (self.last_s - first) / (self.count - 1) as f64)
    }
}

/// The period of a sampled signal from its rising zero crossings (mean of crossing intervals,
/// crossings located by linear interpolation); `None` with fewer than two crossings.
pub fn period_from_crossings(signal: &Signal) -> Option<f64> {
    let mut c = Crossings::default();
    for (t, v) in signal.t_s.iter().zip(&signal.values) {
        c.add(*t, *v);
    }
    c.period_s()
}

/// The harmonic road a vehicle model was driven over.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RoadExcitation {
    /// Vehicle speed (km/h).
    pub speed_kmh: f64,
    /// Amplitude A (m).
    pub amplitude_m: f64,
    /// Wavelength L (m).
    pub wavelength_m: f64,
}

impl RoadExcitation {
    /// Road period L/v (s).
    pub fn period_s(&self) -> f64 {
        self.wavelength_m / (self.speed_kmh / 3.6)
    }

    /// Excitation frequency 2πv/L (rad/s).
    pub fn omega_rad_s(&self) -> f64 {
        2.0 * PI / self.period_s()
    }
}

/// Half-car steady state from a recording beside the frequency response and the paper.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HalfCarSteadyState {
    /// Whole road periods averaged over.
    pub periods: u32,
    /// The window (s), ending at the last sample.
    pub window_s: f64,
    /// Measured y_C amplitude (m).
    pub y_c: f64,
    /// Measured φ amplitude (rad).
    pub phi: f64,
    /// Frequency-response y_C amplitude (m).
    pub fr_y_c: f64,
    /// Frequency-response φ amplitude (rad).
    pub fr_phi: f64,
    /// The paper's (y_C, φ) at this speed, if it is one of the paper's.
    pub paper: Option<(f64, f64)>,
}

/// Measures the half-car's steady state over whole road periods of the record.
pub fn half_car_steady_state(
    y_c: &Signal,
    phi: &Signal,
    road: &RoadExcitation,
    params: &HalfCarParams,
) -> Result<Option<HalfCarSteadyState>, ParamError> {
    let duration = y_c.t_s.last().copied().unwrap_or(0.0) - y_c.t_s.first().copied().unwrap_or(0.0);
    let Some((periods, window_s)) = whole_periods_window(duration, road.period_s()) else {
        return Ok(None);
    };
    let (Some(a_y), Some(a_phi)) = (tail_amplitude(y_c, window_s), tail_amplitude(phi, window_s)) else {
        return Ok(None);
    };
    let delay_s = params.wheelbase_m() / (road.speed_kmh / 3.6);
    let fr = half_car_response(params, road.omega_rad_s(), road.amplitude_m, delay_s)?;
    Ok(Some(HalfCarSteadyState {
        periods,
        window_s,
        y_c: a_y,
        phi: a_phi,
        fr_y_c: fr.y_c,
        fr_phi: fr.phi,
        paper: paper_half_car(road.speed_kmh),
    }))
}

/// Quarter-car steady state: measured sprung-mass amplitude and the passive frequency response.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuarterCarSteadyState {
    /// The window (s), whole road periods ending at the last sample.
    pub window_s: f64,
    /// Measured z_s amplitude (m).
    pub z_s: f64,
    /// Passive frequency-response z_s amplitude (m) — the active loop should beat it.
    pub fr_z_s_passive: f64,
}

/// Measures the quarter-car's sprung-mass amplitude over whole road periods.
pub fn quarter_car_steady_state(
    z_s: &Signal,
    road: &RoadExcitation,
    params: &QuarterCarParams,
) -> Result<Option<QuarterCarSteadyState>, ParamError> {
    let duration = z_s.t_s.last().copied().unwrap_or(0.0) - z_s.t_s.first().copied().unwrap_or(0.0);
    let Some((_, window_s)) = whole_periods_window(duration, road.period_s()) else {
        return Ok(None);
    };
    let Some(a) = tail_amplitude(z_s, window_s) else {
        return Ok(None);
    };
    let fr = quarter_car_response(params, road.omega_rad_s(), road.amplitude_m)?;
    Ok(Some(QuarterCarSteadyState { window_s, z_s: a, fr_z_s_passive: fr.z_s }))
}

/// The first step of a reference signal: from the first tick where r differs from r₀ (or from
/// the start when r is constant, a step at t = 0 from y₀) until r changes again.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepResponse {
    /// When the step starts (s).
    pub start_s: f64,
    /// The reference after the step.
    pub final_value: f64,
    /// Rise, settling, overshoot, steady-state error of y over the segment.
    pub metrics: StepMetrics,
}

/// Where the first step of a reference is, by sample index: from `start` (the sample before r
/// first differs from r₀, or 0 when r never changes) until `end` (exclusive: where r changes
/// again, or the end), towards `level`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepSpan {
    /// First sample of the step's segment.
    pub start: usize,
    /// One past its last sample.
    pub end: usize,
    /// The reference after the step.
    pub level: f64,
}

/// Finds the first step of a reference fed sample by sample (see [`StepSpan`]); memory does not
/// grow with the samples.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StepFinder {
    r0: Option<f64>,
    samples: usize,
    /// Index and value of the first sample that differs from r₀.
    first_change: Option<(usize, f64)>,
    /// Index of the first sample after that one that differs from its value.
    second_change: Option<usize>,
}

impl StepFinder {
    /// Adds the next reference sample.
    pub fn add(&mut self, r: f64) {
        let i = self.samples;
        self.samples += 1;
        let Some(r0) = self.r0 else {
            self.r0 = Some(r);
            return;
        };
        match self.first_change {
            None if r != r0 => self.first_change = Some((i, r)),
            Some((_, level)) if self.second_change.is_none() && r != level => self.second_change = Some(i),
            _ => {}
        }
    }

    /// The step within the first `n` samples (`n` ≥ 2, at most the samples added).
    pub fn span(&self, n: usize) -> Option<StepSpan> {
        let r0 = self.r0?;
        if n < 2 || n > self.samples {
            return None;
        }
        Some(match self.first_change.filter(|(i, _)| *i < n) {
            Some((i, level)) => {
                StepSpan { start: i - 1, end: self.second_change.map_or(n, |j| j.min(n)), level }
            }
            // r never changes within n: a step at t = 0 from y₀ to r₀.
            None => StepSpan { start: 0, end: n, level: r0 },
        })
    }
}

/// Step metrics of the segment `t_s`, `y` (the samples of a [`StepSpan`]) towards `level`.
pub fn step_response(t_s: &[f64], y: &[f64], level: f64) -> Option<StepResponse> {
    let metrics = step_metrics(t_s, y, level).ok()?;
    Some(StepResponse { start_s: *t_s.first()?, final_value: level, metrics })
}

/// Step metrics of `y` against the first step of `r` (both by tick, same length).
pub fn first_step_response(y: &Signal, r: &Signal) -> Option<StepResponse> {
    let n = y.values.len().min(r.values.len());
    let mut finder = StepFinder::default();
    for v in &r.values[..n] {
        finder.add(*v);
    }
    let span = finder.span(n)?;
    step_response(&y.t_s[span.start..span.end], &y.values[span.start..span.end], span.level)
}

/// Amplitude of an oscillation in the last and the previous quarter of the record: a limit
/// cycle keeps them equal; growth or decay shows as a ratio away from 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OscillationGrowth {
    /// Half peak-to-peak over the third quarter of the record.
    pub previous: f64,
    /// Half peak-to-peak over the last quarter.
    pub last: f64,
}

impl OscillationGrowth {
    /// last / previous.
    pub fn ratio(&self) -> f64 {
        self.last / self.previous
    }
}

/// The third and the last quarter of a record from `t0_s` to `t1_s`: (start of the third, start
/// of the last), edge slack included.
pub fn quarter_edges(t0_s: f64, t1_s: f64) -> (f64, f64) {
    let quarter = 0.25 * (t1_s - t0_s);
    (t1_s - 2.0 * quarter - WINDOW_EDGE_S, t1_s - quarter - WINDOW_EDGE_S)
}

/// Amplitudes over the third and the last quarter of `signal`.
pub fn oscillation_growth(signal: &Signal) -> Option<OscillationGrowth> {
    let (third, last) = quarter_edges(*signal.t_s.first()?, *signal.t_s.last()?);
    Some(OscillationGrowth {
        previous: window_amplitude(signal, third, last)?,
        last: window_amplitude(signal, last, f64::INFINITY)?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sampled(f: impl Fn(f64) -> f64, dt: f64, n: usize) -> Signal {
        let t_s: Vec<f64> = (0..n).map(|i| i as f64 * dt).collect();
        Signal { name: "s".into(), values: t_s.iter().map(|t| f(*t)).collect(), t_s }
    }

    #[test]
    fn sine_amplitude_and_period() {
        // 0.9 s period sampled at 1 kHz: the extremes are within (π·dt/T)²/2 ≈ 2e-5 of ±A.
        let s = sampled(|t| 0.3 * (2.0 * PI * t / 0.9).sin(), 1e-3, 10_000);
        let a = tail_amplitude(&s, 2.7).unwrap();
        assert!((a - 0.3).abs() < 1e-5, "{a}");
        let p = period_from_crossings(&s).unwrap();
        assert!((p - 0.9).abs() < 1e-6, "{p}");
        assert_eq!(whole_periods_window(10.0, 0.9), Some((5, 0.9 * 5.0)));
        assert_eq!(whole_periods_window(0.5, 0.9), None);
    }

    #[test]
    fn step_of_a_first_order_lag() {
        // y = 1 − e^{−t/τ}: rise 10→90 % = τ ln 9, no overshoot.
        let tau = 0.5;
        let y = sampled(|t| 1.0 - (-t / tau).exp(), 1e-3, 6000);
        let r = sampled(|_| 1.0, 1e-3, 6000);
        let s = first_step_response(&y, &r).unwrap();
        let rise = s.metrics.rise_time_s.unwrap();
        assert!((rise - tau * 9f64.ln()).abs() < 1e-4, "{rise}");
        assert_eq!(s.start_s, 0.0);
        assert!(s.metrics.overshoot_pct < 1e-9);
    }

    /// The plain definition of the first step, on a whole reference.
    fn span_by_definition(r: &[f64]) -> (usize, usize, f64) {
        let n = r.len();
        let start = r.iter().position(|v| *v != r[0]).map_or(0, |i| i - 1);
        let level = r[(start + 1).min(n - 1)];
        let end = r[start + 1..].iter().position(|v| *v != level).map_or(n, |i| start + 1 + i);
        (start, end, level)
    }

    #[test]
    fn the_step_finder_agrees_with_the_definition() {
        let levels = [0.0, 1.0, -2.0];
        let mut x: u64 = 12345;
        for case in 0..5000 {
            let n = 2 + case % 40;
            let r: Vec<f64> = (0..n)
                .map(|_| {
                    x ^= x << 13;
                    x ^= x >> 7;
                    x ^= x << 17;
                    // Mostly runs: a change in one sample of eight.
                    if x.is_multiple_of(8) {
                        levels[(x / 8 % 3) as usize]
                    } else {
                        f64::NAN
                    }
                })
                .scan(0.0, |last, v| {
                    if !v.is_nan() {
                        *last = v;
                    }
                    Some(*last)
                })
                .collect();
            let mut f = StepFinder::default();
            r.iter().for_each(|v| f.add(*v));
            for m in 2..=n {
                let s = f.span(m).unwrap();
                assert_eq!(
                    (s.start, s.end, s.level),
                    span_by_definition(&r[..m]),
                    "case {case}: {:?}",
                    &r[..m]
                );
            }
        }
    }

    #[test]
    fn growth_compares_the_third_quarter_with_the_last() {
        // Amplitude 1 until t = 7.5, then 2: third quarter (5..7.5) 1, last (7.5..10) 2.
        let s = sampled(|t| if t < 7.5 { 1.0 } else { 2.0 } * (2.0 * PI * t).sin(), 1e-3, 10_001);
        let g = oscillation_growth(&s).unwrap();
        assert!((g.previous - 1.0).abs() < 1e-4 && (g.last - 2.0).abs() < 1e-4, "{g:?}");
    }

    #[test]
    fn paper_speeds_are_matched() {
        assert_eq!(paper_half_car(60.0), Some((0.15, 0.024)));
        assert_eq!(paper_half_car(42.0), None);
    }
}
