//! Road inputs for the vehicle models: the reconstructed harmonic road of seed 000 and the cubic
//! Hermite interpolation the models use to get the road between two ticks.

use std::f64::consts::PI;

use crate::error::{require_finite, require_non_negative, require_positive, ParamError};

/// Road displacement under one wheel and its time derivative at one instant.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RoadPoint {
    /// Displacement u (m).
    pub u: f64,
    /// Rate du/dt (m/s).
    pub du: f64,
}

/// Cubic Hermite interpolation of the road between two ticks of length `h` (s), at fraction
/// θ ∈ [0, 1] of the tick: returns u and du/dt there. Exact for cubics; O(h⁴) in u for smooth
/// roads, O(h³) in du.
pub fn hermite(start: RoadPoint, end: RoadPoint, h: f64, theta: f64) -> RoadPoint {
    let t = theta;
    let t2 = t * t;
    let t3 = t2 * t;
    let (h00, h10, h01, h11) = (2.0 * t3 - 3.0 * t2 + 1.0, t3 - 2.0 * t2 + t, -2.0 * t3 + 3.0 * t2, t3 - t2);
    let (d00, d10, d01, d11) =
        (6.0 * t2 - 6.0 * t, 3.0 * t2 - 4.0 * t + 1.0, -6.0 * t2 + 6.0 * t, 3.0 * t2 - 2.0 * t);
    RoadPoint {
        u: h00 * start.u + h10 * h * start.du + h01 * end.u + h11 * h * end.du,
        du: (d00 * start.u + d01 * end.u) / h + d10 * start.du + d11 * end.du,
    }
}

/// Second derivative d²u/dt² of the Hermite interpolant at the end of the tick (θ = 1): an
/// O(h) estimate of ü there, used only to fill `Sample::accel` of the tyre deflection.
pub fn hermite_accel_at_end(start: RoadPoint, end: RoadPoint, h: f64) -> f64 {
    (6.0 * (start.u - end.u) + h * (2.0 * start.du + 4.0 * end.du)) / (h * h)
}

/// Default amplitude of the reconstructed road (m).
pub const HARMONIC_ROAD_AMPLITUDE_M: f64 = 0.05;
/// Default wavelength of the reconstructed road (m).
pub const HARMONIC_ROAD_WAVELENGTH_M: f64 = 15.0;

/// Seed 000's harmonic road as reconstructed in DESIGN §4.1: u₁(t) = A sin(2π v t / L) under the
/// front wheel and u₂(t) = u₁(t − τ), τ = wheelbase / v, under the rear one. Before the rear
/// wheel reaches the start of the profile (t < τ) the rear road is flat: u₂ = 0, du₂ = 0 (the
/// vehicle drives onto the profile). The steady state does not depend on this choice.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HarmonicRoad {
    /// Amplitude A (m).
    pub amplitude_m: f64,
    /// Wavelength L (m).
    pub wavelength_m: f64,
    /// Vehicle speed v (m/s).
    pub speed_m_s: f64,
    /// Wheelbase a₁ + a₂ (m): the rear wheel sees the front profile τ = wheelbase / v later.
    pub wheelbase_m: f64,
}

impl HarmonicRoad {
    /// The default road (A = 0.05 m, L = 15 m) at `speed_km_h` for a vehicle of `wheelbase_m`.
    pub fn new(speed_km_h: f64, wheelbase_m: f64) -> Result<Self, ParamError> {
        let road = Self {
            amplitude_m: HARMONIC_ROAD_AMPLITUDE_M,
            wavelength_m: HARMONIC_ROAD_WAVELENGTH_M,
            speed_m_s: speed_km_h / 3.6,
            wheelbase_m,
        };
        road.validate()?;
        Ok(road)
    }

    /// Checks A ≥ 0, L > 0, v > 0, wheelbase ≥ 0, all finite.
    pub fn validate(&self) -> Result<(), ParamError> {
        require_non_negative("road", "amplitude_m", self.amplitude_m)?;
        require_positive("road", "wavelength_m", self.wavelength_m)?;
        require_positive("road", "speed_m_s", self.speed_m_s)?;
        require_non_negative("road", "wheelbase_m", self.wheelbase_m)?;
        require_finite("road", "wheelbase_m", self.wheelbase_m)?;
        Ok(())
    }

    /// Angular frequency ω = 2π v / L of the excitation (rad/s).
    pub fn omega_rad_s(&self) -> f64 {
        2.0 * PI * self.speed_m_s / self.wavelength_m
    }

    /// Period L / v of the excitation (s).
    pub fn period_s(&self) -> f64 {
        self.wavelength_m / self.speed_m_s
    }

    /// Delay τ = wheelbase / v between the front and the rear wheel (s).
    pub fn rear_delay_s(&self) -> f64 {
        self.wheelbase_m / self.speed_m_s
    }

    /// Front road u₁ and du₁/dt at time `t_s`.
    pub fn front(&self, t_s: f64) -> RoadPoint {
        let w = self.omega_rad_s();
        RoadPoint { u: self.amplitude_m * (w * t_s).sin(), du: self.amplitude_m * w * (w * t_s).cos() }
    }

    /// Rear road u₂(t) = u₁(t − τ) and its rate; flat (zero) before t = τ.
    pub fn rear(&self, t_s: f64) -> RoadPoint {
        let t = t_s - self.rear_delay_s();
        if t < 0.0 {
            RoadPoint::default()
        } else {
            self.front(t)
        }
    }

    /// `[front, rear]` at time `t_s`.
    pub fn sample(&self, t_s: f64) -> [RoadPoint; 2] {
        [self.front(t_s), self.rear(t_s)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Hermite interpolation of sin at the half step: error ≤ h⁴/384·max|u⁗| (≈ 2.6e-7 for
    /// h = 0.1); du error O(h³).
    #[test]
    fn hermite_half_step_of_a_sine() {
        let h = 0.1;
        let p = |t: f64| RoadPoint { u: t.sin(), du: t.cos() };
        let mid = hermite(p(1.0), p(1.0 + h), h, 0.5);
        assert!((mid.u - 1.05f64.sin()).abs() < 3e-7, "{}", mid.u - 1.05f64.sin());
        assert!((mid.du - 1.05f64.cos()).abs() < 1e-4);
        let end = hermite(p(1.0), p(1.0 + h), h, 1.0);
        assert!((end.u - 1.1f64.sin()).abs() < 1e-15 && (end.du - 1.1f64.cos()).abs() < 1e-14);
        // ü estimate at the end is O(h): −sin(1.1) within h·max|u'''| = 0.1.
        assert!((hermite_accel_at_end(p(1.0), p(1.0 + h), h) + 1.1f64.sin()).abs() < 0.1);
    }

    #[test]
    fn harmonic_road_delay_and_validation() {
        let road = HarmonicRoad::new(36.0, 2.0).unwrap();
        assert!((road.rear_delay_s() - 0.2).abs() < 1e-15);
        assert_eq!(road.rear(0.1), RoadPoint::default());
        let (rear, front) = (road.rear(0.7), road.front(0.5));
        assert!((rear.u - front.u).abs() < 1e-15 && (rear.du - front.du).abs() < 1e-14);
        let err = HarmonicRoad::new(f64::NAN, 2.0).unwrap_err();
        assert_eq!(err.field, "speed_m_s");
    }
}
