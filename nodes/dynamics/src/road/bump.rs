//! A single (1 − cos) bump: u(x) = (H/2)(1 − cos(2π (x − x₀)/L_b)) for x₀ ≤ x ≤ x₀ + L_b, else 0,
//! driven over at constant speed v (x = v·t). u and du/dt are continuous everywhere (the bump
//! starts and ends with zero slope); d²u/dt² jumps by ±2π²H v²/L_b² at the two ends.

use std::f64::consts::PI;

use serde::{Deserialize, Serialize};

use super::profile::{rear_delay_from, RoadProfile, DEFAULT_SPEED_M_S, DEFAULT_WHEELBASE_M, OWNER};
use crate::error::{require_finite, require_non_negative, require_positive, ParamError};

/// Parameters of a single (1 − cos) bump (SI units).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BumpParams {
    /// Peak height H (m), finite; negative for a dip (pothole).
    pub height_m: f64,
    /// Length L_b of the bump along the road (m), > 0.
    pub length_m: f64,
    /// Road position x₀ where the bump starts (m), ≥ 0; the front wheel is at x = 0 at t = 0.
    pub start_m: f64,
    /// Vehicle speed v (m/s), > 0.
    pub speed_m_s: f64,
    /// Wheelbase (m), ≥ 0: the rear wheel meets the bump wheelbase / v after the front one.
    pub wheelbase_m: f64,
}

impl Default for BumpParams {
    /// A 5 cm high, 1 m long bump starting 5 m ahead, at the default speed (60 km/h) and
    /// seed 000's wheelbase.
    fn default() -> Self {
        Self {
            height_m: 0.05,
            length_m: 1.0,
            start_m: 5.0,
            speed_m_s: DEFAULT_SPEED_M_S,
            wheelbase_m: DEFAULT_WHEELBASE_M,
        }
    }
}

impl BumpParams {
    /// Parameters from timings instead of positions: the front wheel meets the bump at
    /// `start_s` (s, ≥ 0) and takes `duration_s` (s, > 0) to cross it, so x₀ = v·start_s and
    /// L_b = v·duration_s. Validates.
    pub fn from_timing(
        height_m: f64,
        duration_s: f64,
        start_s: f64,
        speed_m_s: f64,
        wheelbase_m: f64,
    ) -> Result<Self, ParamError> {
        let v = require_positive(OWNER, "speed_m_s", speed_m_s)?;
        let duration = require_positive(OWNER, "duration_s", duration_s)?;
        let start = require_non_negative(OWNER, "start_s", start_s)?;
        let params = Self { height_m, length_m: v * duration, start_m: v * start, speed_m_s: v, wheelbase_m };
        params.validate()?;
        Ok(params)
    }

    /// Rejects a non-finite height, length ≤ 0, start < 0, speed ≤ 0, wheelbase < 0 and any
    /// NaN or ±∞, naming the field (owner `road`).
    pub fn validate(&self) -> Result<(), ParamError> {
        require_finite(OWNER, "height_m", self.height_m)?;
        require_positive(OWNER, "length_m", self.length_m)?;
        require_non_negative(OWNER, "start_m", self.start_m)?;
        rear_delay_from(self.speed_m_s, self.wheelbase_m)?;
        Ok(())
    }
}

/// A validated single-bump road.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BumpRoad {
    params: BumpParams,
    rear_delay_s: f64,
}

impl BumpRoad {
    /// Validates `params` and builds the road.
    pub fn new(params: BumpParams) -> Result<Self, ParamError> {
        params.validate()?;
        let rear_delay_s = rear_delay_from(params.speed_m_s, params.wheelbase_m)?;
        Ok(Self { params, rear_delay_s })
    }

    /// The parameters the road was built from.
    pub fn params(&self) -> &BumpParams {
        &self.params
    }

    /// Time (s) at which the front wheel reaches the bump: x₀ / v.
    pub fn front_start_s(&self) -> f64 {
        self.params.start_m / self.params.speed_m_s
    }

    /// Time (s) the wheel takes to cross the bump: L_b / v.
    pub fn duration_s(&self) -> f64 {
        self.params.length_m / self.params.speed_m_s
    }

    /// Road height (m) and slope du/dx (dimensionless) at road position `x_m`.
    pub fn at_position(&self, x_m: f64) -> (f64, f64) {
        let p = &self.params;
        let s = (x_m - p.start_m) / p.length_m;
        if (0.0..=1.0).contains(&s) {
            let arg = 2.0 * PI * s;
            (0.5 * p.height_m * (1.0 - arg.cos()), PI * p.height_m / p.length_m * arg.sin())
        } else {
            (0.0, 0.0)
        }
    }
}

impl RoadProfile for BumpRoad {
    /// u₁ = u(v t), du₁/dt = v·du/dx; flat before t = 0 as everywhere off the bump.
    fn front(&self, t_s: f64) -> (f64, f64) {
        let v = self.params.speed_m_s;
        let (u, slope) = self.at_position(v * t_s);
        (u, v * slope)
    }

    fn rear_delay_s(&self) -> f64 {
        self.rear_delay_s
    }
}
