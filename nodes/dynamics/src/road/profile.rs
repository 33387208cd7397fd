//! The common interface of every road profile: the road under the front wheel as a function of
//! time, and both wheels' inputs with the rear wheel delayed by wheelbase / speed.

use crate::error::{require_non_negative, require_positive, ParamError};

/// Configuration section / error owner name of every road profile.
pub const OWNER: &str = "road";

/// Default vehicle speed (m/s): 60 km/h, the highest speed of seed 000's runs.
pub const DEFAULT_SPEED_M_S: f64 = 60.0 / 3.6;

/// Default wheelbase (m): a₁ + a₂ = 1.30556 + 1.04444 m of seed 000's half-car (DESIGN §4.1).
pub const DEFAULT_WHEELBASE_M: f64 = 1.30556 + 1.04444;

/// The road inputs of a two-axle vehicle at one instant: displacement and rate under the front
/// (1) and the rear (2) wheel — the fields of the `/fracsim/road` message.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RoadSample {
    /// Front road displacement u₁ (m).
    pub u1: f64,
    /// Rear road displacement u₂ (m).
    pub u2: f64,
    /// Front road rate du₁/dt (m/s).
    pub du1: f64,
    /// Rear road rate du₂/dt (m/s).
    pub du2: f64,
}

/// A road profile driven over at constant speed. The front wheel is at road position x = v·t;
/// the rear wheel follows the same track `rear_delay_s()` = wheelbase / v later and sees a flat
/// road (u₂ = du₂ = 0) until it reaches the start of the profile.
///
/// Implementors give `front`; `sample` combines it into both wheels' inputs. The functions are
/// pure: any time may be asked for in any order (RK4 stages, a road node running ahead of the
/// sim, replays).
pub trait RoadProfile {
    /// Front road displacement u₁ (m) and its rate du₁/dt (m/s) at time `t_s` (s).
    fn front(&self, t_s: f64) -> (f64, f64);

    /// Delay τ = wheelbase / speed (s) between the front and the rear wheel.
    fn rear_delay_s(&self) -> f64;

    /// Rear road u₂(t) = u₁(t − τ) and its rate; (0, 0) before t = τ.
    fn rear(&self, t_s: f64) -> (f64, f64) {
        let t = t_s - self.rear_delay_s();
        if t < 0.0 {
            (0.0, 0.0)
        } else {
            self.front(t)
        }
    }

    /// Both wheels' inputs at time `t_s` (s).
    fn sample(&self, t_s: f64) -> RoadSample {
        let (u1, du1) = self.front(t_s);
        let (u2, du2) = self.rear(t_s);
        RoadSample { u1, u2, du1, du2 }
    }
}

/// Validates the speed v (> 0, m/s) and the wheelbase (≥ 0, m) shared by every profile and
/// returns the rear-wheel delay wheelbase / v (s).
pub fn rear_delay_from(speed_m_s: f64, wheelbase_m: f64) -> Result<f64, ParamError> {
    let v = require_positive(OWNER, "speed_m_s", speed_m_s)?;
    let wheelbase = require_non_negative(OWNER, "wheelbase_m", wheelbase_m)?;
    Ok(wheelbase / v)
}

/// A C¹ half-cosine rise from 0 to 1 over `0 ≤ s ≤ 1`, and its derivative d/ds:
/// r(s) = (1 − cos πs)/2, r′(s) = (π/2) sin πs; r = 0 for s < 0 and r = 1 for s > 1, with
/// r′ = 0 at both ends, so a profile built from it has a continuous rate.
pub fn half_cosine_rise(s: f64) -> (f64, f64) {
    use std::f64::consts::PI;
    if s <= 0.0 {
        (0.0, 0.0)
    } else if s >= 1.0 {
        (1.0, 0.0)
    } else {
        (0.5 * (1.0 - (PI * s).cos()), 0.5 * PI * (PI * s).sin())
    }
}
