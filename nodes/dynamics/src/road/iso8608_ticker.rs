//! The ISO 8608 road sampled on a uniform tick grid t_k = k·h without trigonometry: each
//! harmonic's phasor e^{i(k_i x + φ_i)} is advanced per tick by the fixed rotation
//! e^{i k_i v h} (one complex multiply), and u, du/dt are read off as Σ a_i cos and
//! −v Σ a_i k_i sin. Every [`TICKER_RESYNC_TICKS`] ticks the phasors are recomputed exactly from
//! `sin_cos`, so rounding drift stays below ~`TICKER_RESYNC_TICKS`·few·ε relative to Σ a_i and
//! nothing grows with run time. Cost per tick: ~10N flops per wheel, plus N `sin_cos` per wheel
//! once per resync. The samples equal [`Iso8608Road::sample`] at t_k to ~1e-13 m (not
//! bit-for-bit); they are deterministic (same ops in the same order on every run).

use super::iso8608::Iso8608Road;
use super::profile::{RoadProfile, RoadSample, OWNER};
use crate::error::{require_positive, ParamError};

/// Ticks between exact re-evaluations of the phasors.
pub const TICKER_RESYNC_TICKS: u64 = 1000;

/// An ISO 8608 road stepped one tick at a time (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct Iso8608Ticker {
    road: Iso8608Road,
    step_s: f64,
    tick: u64,
    /// (cos, sin) of k_i v h.
    rotation: Vec<(f64, f64)>,
    /// (cos, sin) of k_i x + φ_i at the front wheel's position.
    front: Vec<(f64, f64)>,
    /// (cos, sin) of k_i x + φ_i at the rear wheel's position.
    rear: Vec<(f64, f64)>,
}

impl Iso8608Ticker {
    /// A ticker over `road` with tick length `step_s` (s, > 0), at tick 0 (t = 0).
    pub fn new(road: Iso8608Road, step_s: f64) -> Result<Self, ParamError> {
        let h = require_positive(OWNER, "step_s", step_s)?;
        let v = road.params().speed_m_s;
        let rotation =
            road.terms().iter().map(|t| (t.k_rad_m * v * h).sin_cos()).map(|(s, c)| (c, s)).collect();
        let mut ticker = Self { road, step_s: h, tick: 0, rotation, front: Vec::new(), rear: Vec::new() };
        ticker.resync();
        Ok(ticker)
    }

    /// The road being sampled.
    pub fn road(&self) -> &Iso8608Road {
        &self.road
    }

    /// Current tick index k.
    pub fn tick(&self) -> u64 {
        self.tick
    }

    /// Current time t_k = k·h (s).
    pub fn time_s(&self) -> f64 {
        self.tick as f64 * self.step_s
    }

    /// Both wheels' inputs at the current tick.
    pub fn sample(&self) -> RoadSample {
        let v = self.road.params().speed_m_s;
        let t = self.time_s();
        let (x_front, x_rear) = (v * t, v * (t - self.road.rear_delay_s()));
        let (u1, slope1) = self.evaluate(&self.front, x_front);
        let (u2, slope2) = self.evaluate(&self.rear, x_rear);
        RoadSample { u1, u2, du1: v * slope1, du2: v * slope2 }
    }

    /// Moves to the next tick.
    pub fn advance(&mut self) {
        self.tick += 1;
        if self.tick.is_multiple_of(TICKER_RESYNC_TICKS) {
            self.resync();
            return;
        }
        for phasors in [&mut self.front, &mut self.rear] {
            for (z, r) in phasors.iter_mut().zip(&self.rotation) {
                *z = (z.0 * r.0 - z.1 * r.1, z.0 * r.1 + z.1 * r.0);
            }
        }
    }

    /// Windowed u and du/dx at `x_m` from the phasors `z` there.
    fn evaluate(&self, z: &[(f64, f64)], x_m: f64) -> (f64, f64) {
        let (mut s, mut slope) = (0.0, 0.0);
        for (t, (cos, sin)) in self.road.terms().iter().zip(z) {
            s += t.a_m * cos;
            slope -= t.ak * sin;
        }
        self.road.windowed(x_m, s, slope)
    }

    /// Recomputes both phasor sets exactly at the current tick.
    fn resync(&mut self) {
        let v = self.road.params().speed_m_s;
        let t = self.time_s();
        let (x_front, x_rear) = (v * t, v * (t - self.road.rear_delay_s()));
        let exact = |x: f64| -> Vec<(f64, f64)> {
            self.road
                .terms()
                .iter()
                .map(|term| {
                    let (s, c) = (term.k_rad_m * x + term.phi_rad).sin_cos();
                    (c, s)
                })
                .collect()
        };
        let (front, rear) = (exact(x_front), exact(x_rear));
        self.front = front;
        self.rear = rear;
    }
}
