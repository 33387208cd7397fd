//! The documented physical range of every model parameter and control-design input.
//!
//! Each range is generous for real use (a microgram to a million tonnes, a stiffness up to a
//! steel bar's 1e12 N/m) and narrow enough that a typo's 1e300 or 1e-300 is refused by the
//! validator of the field it was written in, naming it: past these bounds the numbers reach the
//! design routines (a controllability matrix holding d/m² at m = 1e-300, an LQR on a plant of
//! 1e300 kg "not stabilisable") and overflow there, where the error would name a field the user
//! did not touch. Bounds are inclusive; a range whose lower bound is 0 accepts 1e-300 (as good as
//! 0: a plant without that spring or damper).
//!
//! The bounds are constants with their unit in the name; [`Range`] pairs them for validation
//! ([`Range::check`]) and for the message ("must be finite and in [1e-9, 1e9] kg").

use std::borrow::Cow;

use crate::error::ParamError;

/// Smallest mass (kg), a microgram. Far below it the design breaks down: d/m², an entry of the
/// MSD's controllability matrix [B, AB], overflows at m ≈ 1e-154 (d = 2), 1/m at m ≈ 5.6e-309.
pub const MIN_MASS_KG: f64 = 1e-9;
/// Largest mass (kg), a million tonnes (as far above 1 kg as [`MIN_MASS_KG`] is below); near
/// 1e306 kg state-feedback gains (≈ m·|p|²) overflow.
pub const MAX_MASS_KG: f64 = 1e9;
/// Smallest pitch inertia (kg·m²).
pub const MIN_INERTIA_KG_M2: f64 = 1e-9;
/// Largest pitch inertia (kg·m²).
pub const MAX_INERTIA_KG_M2: f64 = 1e9;
/// Largest spring stiffness (N/m): a short steel bar; 0 (no spring) is allowed.
pub const MAX_STIFFNESS_N_PER_M: f64 = 1e12;
/// Softest tyre (N/m), a hundredth of a bicycle tyre's ~1e5 N/m (a car's is 2–5e5). The vehicle
/// stands on its tyres: the actuator's forces act between body and wheel, so with k_t = 0 the
/// car's height is an uncontrollable mode (the LQR refuses the plant as not stabilisable), and
/// below ~30 N/m the seed-000 quarter-car's Riccati equation no longer solves to tolerance.
pub const MIN_TYRE_STIFFNESS_N_PER_M: f64 = 1e3;
/// Largest viscous damping (N·s/m); 0 (no damper) is allowed.
pub const MAX_DAMPING_N_S_PER_M: f64 = 1e12;
/// Largest fractional damping coefficient (N·s^α/m); 0 is allowed.
pub const MAX_FRACTIONAL_DAMPING_N_S_ALPHA_PER_M: f64 = 1e12;
/// Smallest vehicle length (axle distance) or road length (wavelength, bump length) (m), a
/// micrometre.
pub const MIN_LENGTH_M: f64 = 1e-6;
/// Largest vehicle length or road length, height or amplitude (m), a kilometre.
pub const MAX_LENGTH_M: f64 = 1e3;
/// Farthest point along the road a profile may place something (m): 1000 km/h for 365 days.
pub const MAX_ROAD_DISTANCE_M: f64 = 1e10;
/// Slowest vehicle speed (km/h), a millimetre in 3.6 s; slower, the rear wheel's delay
/// (wheelbase / speed) outlasts any run.
pub const MIN_SPEED_KMH: f64 = 1e-3;
/// Fastest vehicle speed (km/h).
pub const MAX_SPEED_KMH: f64 = 1e3;
/// Smallest fractional order α of a tyre damper, of the VdP (γ) and of the third-order
/// oscillator (p): closer to 0 or 1 than 1e-6 is the integer-order limit.
pub const MIN_FRACTIONAL_ORDER: f64 = 1e-6;
/// Largest fractional order in (0, 1).
pub const MAX_FRACTIONAL_ORDER: f64 = 0.999_999;
/// Smallest Bagley–Torvik order β, in (1, 2).
pub const MIN_BAGLEY_TORVIK_ORDER: f64 = 1.000_001;
/// Largest Bagley–Torvik order β.
pub const MAX_BAGLEY_TORVIK_ORDER: f64 = 1.999_999;
/// Largest magnitude of a force: a forcing amplitude, a PID output limit (N).
pub const MAX_FORCE_N: f64 = 1e12;
/// Largest magnitude of an initial position or a reference (m).
pub const MAX_POSITION_M: f64 = 1e6;
/// Largest magnitude of an initial velocity (m/s).
pub const MAX_VELOCITY_M_PER_S: f64 = 1e6;
/// Largest magnitude of an initial state component of the dimensionless oscillators (the VdP's
/// x, y; the third-order oscillator's x, x′, x″).
pub const MAX_OSCILLATOR_STATE: f64 = 1e6;
/// Smallest (positive) angular frequency or rate (rad/s, 1/s): ω, a filter or tracking rate.
pub const MIN_FREQUENCY_RAD_S: f64 = 1e-6;
/// Largest angular frequency or rate (rad/s, 1/s).
pub const MAX_FREQUENCY_RAD_S: f64 = 1e6;
/// Largest magnitude of a dimensionless or per-second coefficient of the oscillators (the VdP's
/// μ; the third-order's α, ε, δ_p, k, h, h₂, c, η).
pub const MAX_OSCILLATOR_COEFFICIENT: f64 = 1e6;
/// Smallest small parameter ε of the third-order oscillator and frequency ratio η (> 0).
pub const MIN_POSITIVE_COEFFICIENT: f64 = 1e-9;
/// Smallest DAC full-scale voltage (V).
pub const MIN_DAC_FULL_SCALE_V: f64 = 1e-3;
/// Largest DAC full-scale voltage (V).
pub const MAX_DAC_FULL_SCALE_V: f64 = 1e3;
/// Largest magnitude of a DAC channel offset (V).
pub const MAX_DAC_OFFSET_V: f64 = 1e3;
/// Smallest DAC attenuation divisor.
pub const MIN_DAC_DIVISOR: f64 = 1e-6;
/// Largest DAC attenuation divisor.
pub const MAX_DAC_DIVISOR: f64 = 1e6;
/// Largest magnitude of a PID gain (Kp in N/m, Ki in N/(m·s), Kd in N·s/m on the MSD).
pub const MAX_PID_GAIN: f64 = 1e12;
/// Largest magnitude of a closed-loop pole's real or imaginary part (rad/s): a time constant
/// of a microsecond.
pub const MAX_POLE_RAD_S: f64 = 1e6;
/// Smallest magnitude of a closed-loop pole's (negative) real part (rad/s): a time constant of
/// 11.6 days. Nearer 0 the loop is marginal.
pub const MIN_POLE_DECAY_RAD_S: f64 = 1e-6;
/// Largest LQR weight (diagonal of Q or R); a state weight may be 0.
pub const MAX_LQR_WEIGHT: f64 = 1e12;
/// Smallest LQR input weight (diagonal of R, > 0): K grows as 1/√R.
pub const MIN_LQR_INPUT_WEIGHT: f64 = 1e-12;

/// A closed range [min, max] of a parameter and the unit its bounds are in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    /// Smallest accepted value.
    pub min: f64,
    /// Largest accepted value.
    pub max: f64,
    /// The unit (`kg`, `N/m`; empty for a dimensionless value).
    pub unit: &'static str,
}

impl Range {
    /// [min, max] in `unit`.
    pub const fn new(min: f64, max: f64, unit: &'static str) -> Self {
        Self { min, max, unit }
    }

    /// [−max, max] in `unit`.
    pub const fn symmetric(max: f64, unit: &'static str) -> Self {
        Self { min: -max, max, unit }
    }

    /// Whether `value` is in the range (NaN never is).
    pub fn contains(&self, value: f64) -> bool {
        value >= self.min && value <= self.max
    }

    /// The range as written in messages: `[1e-9, 1e9] kg`.
    pub fn interval(&self) -> String {
        let unit = if self.unit.is_empty() { String::new() } else { format!(" {}", self.unit) };
        format!("[{}, {}]{unit}", bound_text(self.min), bound_text(self.max))
    }

    /// The requirement in words: `must be finite and in [1e-9, 1e9] kg`.
    pub fn reason(&self) -> String {
        format!("must be finite and in {}", self.interval())
    }

    /// `value` if it is in the range, else the error for `owner.field = value`.
    pub fn check(&self, owner: &'static str, field: &'static str, value: f64) -> Result<f64, ParamError> {
        if self.contains(value) {
            Ok(value)
        } else {
            Err(ParamError::new(owner, field, value, Cow::Owned(self.reason())))
        }
    }
}

/// A bound as written in the constants: `1e-9`, `1e3`, `0`, `0.999999`.
fn bound_text(x: f64) -> String {
    let magnitude = x.abs();
    if magnitude != 0.0 && !(1e-2..1e3).contains(&magnitude) {
        format!("{x:e}")
    } else {
        x.to_string()
    }
}

/// Masses (kg).
pub const MASS_KG: Range = Range::new(MIN_MASS_KG, MAX_MASS_KG, "kg");
/// Pitch inertia (kg·m²).
pub const INERTIA_KG_M2: Range = Range::new(MIN_INERTIA_KG_M2, MAX_INERTIA_KG_M2, "kg·m²");
/// Spring stiffness (N/m).
pub const STIFFNESS_N_PER_M: Range = Range::new(0.0, MAX_STIFFNESS_N_PER_M, "N/m");
/// Tyre stiffness (N/m).
pub const TYRE_STIFFNESS_N_PER_M: Range =
    Range::new(MIN_TYRE_STIFFNESS_N_PER_M, MAX_STIFFNESS_N_PER_M, "N/m");
/// Viscous damping (N·s/m).
pub const DAMPING_N_S_PER_M: Range = Range::new(0.0, MAX_DAMPING_N_S_PER_M, "N·s/m");
/// Fractional damping (N·s^α/m).
pub const FRACTIONAL_DAMPING: Range = Range::new(0.0, MAX_FRACTIONAL_DAMPING_N_S_ALPHA_PER_M, "N·s^α/m");
/// Vehicle and road lengths (m).
pub const LENGTH_M: Range = Range::new(MIN_LENGTH_M, MAX_LENGTH_M, "m");
/// Fractional orders in (0, 1).
pub const FRACTIONAL_ORDER: Range = Range::new(MIN_FRACTIONAL_ORDER, MAX_FRACTIONAL_ORDER, "");
/// The Bagley–Torvik order β in (1, 2).
pub const BAGLEY_TORVIK_ORDER: Range = Range::new(MIN_BAGLEY_TORVIK_ORDER, MAX_BAGLEY_TORVIK_ORDER, "");
/// A signed force (N).
pub const FORCE_N: Range = Range::symmetric(MAX_FORCE_N, "N");
/// An initial position or a reference (m).
pub const POSITION_M: Range = Range::symmetric(MAX_POSITION_M, "m");
/// An initial velocity (m/s).
pub const VELOCITY_M_PER_S: Range = Range::symmetric(MAX_VELOCITY_M_PER_S, "m/s");
/// An initial state of a dimensionless oscillator.
pub const OSCILLATOR_STATE: Range = Range::symmetric(MAX_OSCILLATOR_STATE, "");
/// A positive angular frequency (rad/s).
pub const FREQUENCY_RAD_S: Range = Range::new(MIN_FREQUENCY_RAD_S, MAX_FREQUENCY_RAD_S, "rad/s");
/// A positive rate (1/s): a derivative filter or anti-windup tracking gain.
pub const RATE_PER_S: Range = Range::new(MIN_FREQUENCY_RAD_S, MAX_FREQUENCY_RAD_S, "1/s");
/// A forcing frequency that may be 0 (a constant force) (rad/s).
pub const FORCING_FREQUENCY_RAD_S: Range = Range::new(0.0, MAX_FREQUENCY_RAD_S, "rad/s");
/// A signed oscillator coefficient.
pub const OSCILLATOR_COEFFICIENT: Range = Range::symmetric(MAX_OSCILLATOR_COEFFICIENT, "");
/// A signed oscillator coefficient in 1/s (the third-order's α).
pub const OSCILLATOR_RATE_PER_S: Range = Range::symmetric(MAX_OSCILLATOR_COEFFICIENT, "1/s");
/// A non-negative oscillator coefficient (the VdP's μ, the third-order's h₂).
pub const NON_NEGATIVE_COEFFICIENT: Range = Range::new(0.0, MAX_OSCILLATOR_COEFFICIENT, "");
/// A positive oscillator coefficient (the third-order's ε, η).
pub const POSITIVE_COEFFICIENT: Range = Range::new(MIN_POSITIVE_COEFFICIENT, MAX_OSCILLATOR_COEFFICIENT, "");
/// Vehicle speed (km/h).
pub const SPEED_KMH: Range = Range::new(MIN_SPEED_KMH, MAX_SPEED_KMH, "km/h");
/// A non-negative road amplitude (m).
pub const ROAD_AMPLITUDE_M: Range = Range::new(0.0, MAX_LENGTH_M, "m");
/// A signed road height (m): a bump or a pothole, a step up or down.
pub const ROAD_HEIGHT_M: Range = Range::symmetric(MAX_LENGTH_M, "m");
/// A distance along the road (m).
pub const ROAD_DISTANCE_M: Range = Range::new(0.0, MAX_ROAD_DISTANCE_M, "m");
/// DAC full scale (V).
pub const DAC_FULL_SCALE_V: Range = Range::new(MIN_DAC_FULL_SCALE_V, MAX_DAC_FULL_SCALE_V, "V");
/// DAC channel offset (V).
pub const DAC_OFFSET_V: Range = Range::symmetric(MAX_DAC_OFFSET_V, "V");
/// DAC attenuation divisor.
pub const DAC_DIVISOR: Range = Range::new(MIN_DAC_DIVISOR, MAX_DAC_DIVISOR, "");
/// PID proportional gain (N/m on the MSD).
pub const PID_KP: Range = Range::symmetric(MAX_PID_GAIN, "N/m");
/// PID integral gain (N/(m·s) on the MSD).
pub const PID_KI: Range = Range::symmetric(MAX_PID_GAIN, "N/(m·s)");
/// PID derivative gain (N·s/m on the MSD).
pub const PID_KD: Range = Range::symmetric(MAX_PID_GAIN, "N·s/m");
/// A pole's real or imaginary part as loaded (rad/s); the design also requires a real part of
/// at most −[`MIN_POLE_DECAY_RAD_S`].
pub const POLE_RAD_S: Range = Range::symmetric(MAX_POLE_RAD_S, "rad/s");
/// A stable pole's real part (rad/s).
pub const STABLE_POLE_RAD_S: Range = Range::new(-MAX_POLE_RAD_S, -MIN_POLE_DECAY_RAD_S, "rad/s");
/// An LQR state weight (diagonal of Q).
pub const LQR_STATE_WEIGHT: Range = Range::new(0.0, MAX_LQR_WEIGHT, "");
/// An LQR input weight (diagonal of R).
pub const LQR_INPUT_WEIGHT: Range = Range::new(MIN_LQR_INPUT_WEIGHT, MAX_LQR_WEIGHT, "");

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_give_the_bounds_as_the_constants_write_them() {
        assert_eq!(MASS_KG.reason(), "must be finite and in [1e-9, 1e9] kg");
        assert_eq!(STIFFNESS_N_PER_M.reason(), "must be finite and in [0, 1e12] N/m");
        assert_eq!(FRACTIONAL_ORDER.reason(), "must be finite and in [1e-6, 0.999999]");
        assert_eq!(STABLE_POLE_RAD_S.reason(), "must be finite and in [-1e6, -1e-6] rad/s");
        assert_eq!(DAC_FULL_SCALE_V.reason(), "must be finite and in [1e-3, 1e3] V");
    }

    #[test]
    fn bounds_are_inclusive_and_nan_is_outside() {
        assert!(MASS_KG.contains(MIN_MASS_KG) && MASS_KG.contains(MAX_MASS_KG));
        assert!(!MASS_KG.contains(f64::NAN) && !MASS_KG.contains(f64::INFINITY));
        let e = MASS_KG.check("msd", "m", 1e300).unwrap_err();
        assert_eq!(e.to_string(), "msd.m = 1e300: must be finite and in [1e-9, 1e9] kg");
    }
}
