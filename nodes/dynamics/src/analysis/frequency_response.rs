//! Linear steady-state response of the vehicle models to a harmonic road, solved in the
//! frequency domain: (−ω²M + iωC + K + c_tyre·(iω)^α) X = F(ω). The Caputo derivative of e^{iωt}
//! in steady state is (iω)^α e^{iωt}; the rear wheel sees the front road delayed by τ, i.e.
//! multiplied by e^{−iωτ}.

use nalgebra::{Complex, Matrix2, Matrix4, Vector2, Vector4};

use crate::error::{require_non_negative, require_positive, ParamError};
use crate::models::{HalfCarParams, QuarterCarParams};

/// Configuration section name used in errors.
const OWNER: &str = "frequency_response";

/// (iω)^order = ω^order·e^{i·order·π/2}; `order` = 1 gives the viscous iω.
pub fn fractional_factor(omega_rad_s: f64, order: f64) -> Complex<f64> {
    Complex::from_polar(omega_rad_s.powf(order), order * std::f64::consts::FRAC_PI_2)
}

/// Steady-state amplitudes of the half-car's coordinates (m, rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HalfCarAmplitudes {
    /// |Y_C| (m).
    pub y_c: f64,
    /// |Φ| (rad).
    pub phi: f64,
    /// |Y₁| (m).
    pub y1: f64,
    /// |Y₂| (m).
    pub y2: f64,
}

/// Steady-state amplitudes of the quarter-car's coordinates (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuarterCarAmplitudes {
    /// |Z_s| (m).
    pub z_s: f64,
    /// |Z_u| (m).
    pub z_u: f64,
}

fn check_inputs(omega_rad_s: f64, amplitude_m: f64, order: f64) -> Result<(), ParamError> {
    require_positive(OWNER, "omega_rad_s", omega_rad_s)?;
    require_non_negative(OWNER, "amplitude_m", amplitude_m)?;
    if !(order.is_finite() && order > 0.0 && order <= 1.0) {
        return Err(ParamError::new(OWNER, "order", order, "must be in (0, 1]"));
    }
    Ok(())
}

fn singular(omega_rad_s: f64) -> ParamError {
    ParamError::new(OWNER, "omega_rad_s", omega_rad_s, "the system matrix is singular at this frequency")
}

/// Half-car response to u₁ = A e^{iωt}, u₂ = A e^{iω(t−τ)} with the tyre order of `params`.
pub fn half_car_response(
    params: &HalfCarParams,
    omega_rad_s: f64,
    amplitude_m: f64,
    rear_delay_s: f64,
) -> Result<HalfCarAmplitudes, ParamError> {
    params.validate()?;
    half_car_response_with_order(params, params.alpha, omega_rad_s, amplitude_m, rear_delay_s)
}

/// As [`half_car_response`] with the tyre order `order` ∈ (0, 1] instead of `params.alpha`
/// (`order` = 1 is the viscous tyre, the α → 1 limit). `params.alpha` is ignored.
pub fn half_car_response_with_order(
    params: &HalfCarParams,
    order: f64,
    omega_rad_s: f64,
    amplitude_m: f64,
    rear_delay_s: f64,
) -> Result<HalfCarAmplitudes, ParamError> {
    params.validate_ignoring_alpha()?;
    check_inputs(omega_rad_s, amplitude_m, order)?;
    let p = params;
    let s = Complex::new(0.0, omega_rad_s);
    let s2 = s * s;
    let sa = fractional_factor(omega_rad_s, order);
    let re = |x: f64| Complex::new(x, 0.0);
    // Suspension and tyre impedances.
    let sf = re(p.k1) + s * p.c1;
    let sr = re(p.k3) + s * p.c3;
    let tf = re(p.k2) + sa * p.c2;
    let tr = re(p.k4) + sa * p.c4;
    let (a1, a2) = (p.a1, p.a2);
    #[rustfmt::skip]
    let m = Matrix4::new(
        s2 * p.m + sf + sr, sf * a1 - sr * a2,                 -sf,             -sr,
        sf * a1 - sr * a2,  s2 * p.j + sf * a1 * a1 + sr * a2 * a2, -sf * a1,   sr * a2,
        -sf,                -sf * a1,                          s2 * p.m1 + sf + tf, re(0.0),
        -sr,                sr * a2,                           re(0.0),         s2 * p.m2 + sr + tr,
    );
    let delay = Complex::from_polar(1.0, -omega_rad_s * rear_delay_s);
    let f = Vector4::new(re(0.0), re(0.0), tf * amplitude_m, tr * delay * amplitude_m);
    let x = m.lu().solve(&f).ok_or_else(|| singular(omega_rad_s))?;
    Ok(HalfCarAmplitudes { y_c: x[0].norm(), phi: x[1].norm(), y1: x[2].norm(), y2: x[3].norm() })
}

/// Quarter-car response to u = A e^{iωt} with the tyre order of `params`.
pub fn quarter_car_response(
    params: &QuarterCarParams,
    omega_rad_s: f64,
    amplitude_m: f64,
) -> Result<QuarterCarAmplitudes, ParamError> {
    params.validate()?;
    quarter_car_response_with_order(params, params.alpha, omega_rad_s, amplitude_m)
}

/// As [`quarter_car_response`] with tyre order `order` ∈ (0, 1]; `params.alpha` is ignored.
pub fn quarter_car_response_with_order(
    params: &QuarterCarParams,
    order: f64,
    omega_rad_s: f64,
    amplitude_m: f64,
) -> Result<QuarterCarAmplitudes, ParamError> {
    QuarterCarParams { alpha: 0.5, ..*params }.validate()?;
    check_inputs(omega_rad_s, amplitude_m, order)?;
    let p = params;
    let s = Complex::new(0.0, omega_rad_s);
    let re = |x: f64| Complex::new(x, 0.0);
    let susp = re(p.k_s) + s * p.c_s;
    let tyre = re(p.k_t) + fractional_factor(omega_rad_s, order) * p.c_t;
    let m = Matrix2::new(s * s * p.m_s + susp, -susp, -susp, s * s * p.m_u + susp + tyre);
    let f = Vector2::new(re(0.0), tyre * amplitude_m);
    let x = m.lu().solve(&f).ok_or_else(|| singular(omega_rad_s))?;
    Ok(QuarterCarAmplitudes { z_s: x[0].norm(), z_u: x[1].norm() })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A soft body on a stiff tyre far below wheel hop: the quarter-car reduces to the 1-DOF
    /// base-excited oscillator, |Z_s/U| = |k_s + iωc_s| / |k_s − m_s ω² + iωc_s| to O(m_s ω²/k_t).
    #[test]
    fn quarter_car_low_frequency_limit() {
        let p = QuarterCarParams { m_u: 1e-3, k_t: 1e12, c_t: 0.0, ..QuarterCarParams::default() };
        let w = 3.0;
        let r = quarter_car_response(&p, w, 1.0).unwrap();
        let num = Complex::new(p.k_s, w * p.c_s).norm();
        let den = Complex::new(p.k_s - p.m_s * w * w, w * p.c_s).norm();
        assert!((r.z_s - num / den).abs() < 1e-6, "{} vs {}", r.z_s, num / den);
    }

    #[test]
    fn rejects_bad_frequency_and_order() {
        let p = HalfCarParams::default();
        assert_eq!(half_car_response(&p, 0.0, 0.05, 0.1).unwrap_err().field, "omega_rad_s");
        assert_eq!(half_car_response_with_order(&p, 1.5, 1.0, 0.05, 0.1).unwrap_err().field, "order");
    }
}
