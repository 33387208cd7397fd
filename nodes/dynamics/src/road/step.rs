//! A road step of height H that the front wheel meets at t₀, with an optional smooth rise:
//! u(t) = H·(1 − cos(π (t − t₀)/T))/2 over t₀ ≤ t ≤ t₀ + T (a half-cosine, C¹: du/dt is
//! continuous, zero at both ends and peaks at πH/(2T)), u = 0 before and H after.
//!
//! Rise time T = 0 is an ideal step: u jumps from 0 to H at t₀ and du/dt is reported as 0
//! everywhere — the Dirac impulse H·δ(t − t₀) of the true derivative cannot be sampled. The
//! consequences for the consumers: (1) a sim that interpolates the road between ticks with
//! cubic Hermite (u, du) sees the jump smeared over the one tick that contains t₀, with a shape
//! fixed by du = 0 at both ends, so the result depends on the tick length h; (2) anything that
//! integrates du (or a viscous term c·du) misses the impulse entirely; (3) a fractional tyre
//! term c·D^α(y − u) of a jump is singular like (t − t₀)^(−α)/Γ(1 − α) right after it, which
//! every discretisation resolves only to O(h^(1−α)). Use T of a few ticks or more when the
//! response right after the step matters; T = 0 is for comparison with textbook step responses.
//! The rise length along the road is v·T.

use serde::{Deserialize, Serialize};

use super::profile::{
    half_cosine_rise, rear_delay_from, RoadProfile, DEFAULT_SPEED_M_S, DEFAULT_WHEELBASE_M, OWNER,
};
use crate::error::{require_finite, require_non_negative, ParamError};

/// Parameters of a road step (SI units).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StepParams {
    /// Final height H (m), finite; negative for a step down.
    pub height_m: f64,
    /// Time t₀ (s) at which the front wheel meets the step, ≥ 0.
    pub start_s: f64,
    /// Rise time T (s) of the half-cosine ramp, ≥ 0; 0 gives an ideal step (see the module docs).
    pub rise_s: f64,
    /// Vehicle speed v (m/s), > 0: sets the rear-wheel delay wheelbase / v.
    pub speed_m_s: f64,
    /// Wheelbase (m), ≥ 0.
    pub wheelbase_m: f64,
}

impl Default for StepParams {
    /// A 5 cm step at t₀ = 0.5 s rising over 10 ms, at the default speed (60 km/h) and
    /// seed 000's wheelbase.
    fn default() -> Self {
        Self {
            height_m: 0.05,
            start_s: 0.5,
            rise_s: 0.01,
            speed_m_s: DEFAULT_SPEED_M_S,
            wheelbase_m: DEFAULT_WHEELBASE_M,
        }
    }
}

impl StepParams {
    /// Rejects a non-finite height, start < 0, rise < 0, speed ≤ 0, wheelbase < 0 and any NaN
    /// or ±∞, naming the field (owner `road`).
    pub fn validate(&self) -> Result<(), ParamError> {
        require_finite(OWNER, "height_m", self.height_m)?;
        require_non_negative(OWNER, "start_s", self.start_s)?;
        require_non_negative(OWNER, "rise_s", self.rise_s)?;
        rear_delay_from(self.speed_m_s, self.wheelbase_m)?;
        Ok(())
    }
}

/// A validated step road.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepRoad {
    params: StepParams,
    rear_delay_s: f64,
}

impl StepRoad {
    /// Validates `params` and builds the road.
    pub fn new(params: StepParams) -> Result<Self, ParamError> {
        params.validate()?;
        let rear_delay_s = rear_delay_from(params.speed_m_s, params.wheelbase_m)?;
        Ok(Self { params, rear_delay_s })
    }

    /// The parameters the road was built from.
    pub fn params(&self) -> &StepParams {
        &self.params
    }

    /// Largest rate |du/dt| (m/s) of the front input: π|H|/(2T), or 0 for an ideal step.
    pub fn peak_rate_m_s(&self) -> f64 {
        let p = &self.params;
        if p.rise_s > 0.0 {
            std::f64::consts::FRAC_PI_2 * p.height_m.abs() / p.rise_s
        } else {
            0.0
        }
    }
}

impl RoadProfile for StepRoad {
    fn front(&self, t_s: f64) -> (f64, f64) {
        let p = &self.params;
        let dt = t_s - p.start_s;
        if p.rise_s > 0.0 {
            let (r, dr) = half_cosine_rise(dt / p.rise_s);
            (p.height_m * r, p.height_m * dr / p.rise_s)
        } else if dt >= 0.0 {
            (p.height_m, 0.0)
        } else {
            (0.0, 0.0)
        }
    }

    fn rear_delay_s(&self) -> f64 {
        self.rear_delay_s
    }
}
