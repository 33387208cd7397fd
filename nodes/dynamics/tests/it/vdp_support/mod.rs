//! Shared helpers for the VdP tests: run a model, measure amplitude and period of x.
#![allow(dead_code)]

use fracsim_dynamics::models::vdp::{Vdp, VdpParams};

/// A recorded run: x and y every step h, including t = 0.
pub struct Run {
    /// Step (s).
    pub h: f64,
    /// x samples.
    pub x: Vec<f64>,
    /// y samples.
    pub y: Vec<f64>,
}

/// Runs `params` to `t_end_s` and records every step.
pub fn run(params: VdpParams, t_end_s: f64) -> Run {
    let mut vdp = Vdp::new(params).expect("valid parameters");
    let steps = (t_end_s / params.h).round() as usize;
    let mut x = Vec::with_capacity(steps + 1);
    let mut y = Vec::with_capacity(steps + 1);
    for _ in 0..=steps {
        let [a, b] = vdp.state();
        x.push(a);
        y.push(b);
        vdp.step();
    }
    Run { h: params.h, x, y }
}

/// Indices of the window [t0, t1).
fn window(samples: &[f64], h: f64, t0: f64, t1: f64) -> &[f64] {
    let i0 = ((t0 / h).round() as usize).min(samples.len());
    let i1 = ((t1 / h).round() as usize).min(samples.len());
    &samples[i0..i1]
}

/// Half peak-to-peak of `samples` over [t0, t1).
pub fn amplitude(samples: &[f64], h: f64, t0: f64, t1: f64) -> f64 {
    let w = window(samples, h, t0, t1);
    let (lo, hi) = w.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, u), &v| (l.min(v), u.max(v)));
    0.5 * (hi - lo)
}

/// Times of upward zero crossings of `samples` (linear interpolation between samples).
pub fn upward_crossings(samples: &[f64], h: f64) -> Vec<f64> {
    samples
        .windows(2)
        .enumerate()
        .filter(|(_, w)| w[0] < 0.0 && w[1] >= 0.0)
        .map(|(i, w)| (i as f64 + w[0] / (w[0] - w[1])) * h)
        .collect()
}

/// Mean period from the upward zero crossings after `t0` (None with fewer than two).
pub fn period(samples: &[f64], h: f64, t0: f64) -> Option<f64> {
    let c: Vec<f64> = upward_crossings(samples, h).into_iter().filter(|&t| t >= t0).collect();
    if c.len() < 2 {
        return None;
    }
    Some((c[c.len() - 1] - c[0]) / (c.len() - 1) as f64)
}
