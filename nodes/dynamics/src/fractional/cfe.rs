//! Seed 002's first-order continued-fraction (CFE) approximation of s^(±γ), discretised with the
//! Al-Alaoui operator s = 8(z − 1)/(T(7z + 1)) (eqs. 7–9): an O(1)-per-step, band-limited
//! realisation of the fractional integral 1/s^γ and derivative s^γ.
//!
//! The s-domain approximation (eq. 7) is the [1/1] Padé approximant of s^(−γ) about s = 1:
//!
//! 1/s^γ ≈ ((1 − γ)s + (1 + γ)) / ((1 + γ)s + (1 − γ)).
//!
//! It matches value, slope and curvature of s^(−γ) at the real point s = 1, not on the jω axis:
//! DC gain (1+γ)/(1−γ) instead of ∞, high-frequency gain (1−γ)/(1+γ) instead of 0, magnitude
//! exact at ω = 1 rad/s but phase off there by 1.6° (γ = 0.95), 4.2° (0.85), 8.1° (0.5).
//! Band where the magnitude error is < 10 % and the phase error < 5° (continuous eq. 7):
//! γ = 0.98: 0.085–11.7 rad/s; 0.95: 0.16–6.4 rad/s; 0.85: 0.45–2.1 rad/s; for γ ≲ 0.6 no
//! such band (γ = 0.5: magnitude within 10 % only for 0.69–1.39 rad/s). The Al-Alaoui
//! discretisation adds a phase lag ≈ ⅜·ωT rad and a magnitude error O((ωT)²) (0.22° and 0.05 %
//! at ω = 1, T = 0.01). Checked on the discrete filter in `tests/cfe_operator.rs`. In the VdP oscillator (ω ≈ 1 rad/s) it shifts amplitude
//! and period by up to ~17 % at the paper's cases (measured in `tests/vdp_solvers.rs`). Use it to
//! reproduce seed 002's digital realisation, not as a reference.
//!
//! Substituting the Al-Alaoui operator and multiplying by T(7z + 1) gives
//! 1/s^γ ≈ (m3 + m2 z⁻¹)/(m6 + m5 z⁻¹) with
//! m2 = −8 + 8γ + T + Tγ, m3 = 8 − 8γ + 7T + 7Tγ, m5 = −8 − 8γ + T − Tγ, m6 = 8 + 8γ + 7T − 7Tγ
//! (DESIGN erratum 2). The paper prints m3 and m6 with T in place of 7T: that is the Tustin
//! transform s = 2(z − 1)/((T/4)(z + 1)), i.e. a correct discretisation at step T/4, so a solver
//! that uses it and reads time as t = nT runs 4× slow. Both sets are offered by
//! [`CfeCoefficientSet`]; [`CfeCoefficients`] is the single place the formulas live (used here
//! and by the CFE commensurate solver).

use super::{Definition, FractionalOperator, OperatorParams, Sample};

/// Which coefficient set of seed 002's eq. 9 to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum CfeCoefficientSet {
    /// m3, m6 re-derived from the stated Al-Alaoui operator (7T terms; DESIGN erratum 2).
    #[default]
    Consistent,
    /// m3, m6 as printed in the paper (T terms): a Tustin transform at step T/4.
    Printed,
}

/// The four coefficients of seed 002's eq. 9 for order γ and sampling time T.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CfeCoefficients {
    /// m2 = −8 + 8γ + T + Tγ (numerator, z⁻¹ term, of the integrator).
    pub m2: f64,
    /// m3 = 8 − 8γ + 7T + 7Tγ (numerator, z⁰ term, of the integrator; `T` instead of `7T` printed).
    pub m3: f64,
    /// m5 = −8 − 8γ + T − Tγ (denominator, z⁻¹ term, of the integrator).
    pub m5: f64,
    /// m6 = 8 + 8γ + 7T − 7Tγ (denominator, z⁰ term, of the integrator; `T` instead of `7T` printed).
    pub m6: f64,
}

/// A first-order recursive filter out[n] = b0·in[n] + b1·in[n−1] − a1·out[n−1].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FirstOrderFilter {
    /// Weight of the current input.
    pub b0: f64,
    /// Weight of the previous input.
    pub b1: f64,
    /// Weight of the previous output (with a minus sign).
    pub a1: f64,
}

impl FirstOrderFilter {
    /// One output for the current input `input`, previous input `prev_input` and previous
    /// output `prev_output`.
    pub fn output(&self, input: f64, prev_input: f64, prev_output: f64) -> f64 {
        self.b0 * input + self.b1 * prev_input - self.a1 * prev_output
    }
}

impl CfeCoefficients {
    /// Coefficients for order `gamma` and sampling time `t_s` (not validated: callers validate).
    pub fn new(gamma: f64, t_s: f64, set: CfeCoefficientSet) -> Self {
        let t_z0 = match set {
            CfeCoefficientSet::Consistent => 7.0 * t_s,
            CfeCoefficientSet::Printed => t_s,
        };
        Self {
            m2: -8.0 + 8.0 * gamma + t_s + t_s * gamma,
            m3: 8.0 - 8.0 * gamma + t_z0 + t_z0 * gamma,
            m5: -8.0 - 8.0 * gamma + t_s - t_s * gamma,
            m6: 8.0 + 8.0 * gamma + t_z0 - t_z0 * gamma,
        }
    }

    /// The fractional integrator 1/s^γ ≈ (m3 + m2 z⁻¹)/(m6 + m5 z⁻¹) (eq. 8's recurrence).
    pub fn integrator(&self) -> FirstOrderFilter {
        FirstOrderFilter { b0: self.m3 / self.m6, b1: self.m2 / self.m6, a1: self.m5 / self.m6 }
    }

    /// The fractional differentiator s^γ ≈ (m6 + m5 z⁻¹)/(m3 + m2 z⁻¹) (the inverse filter).
    pub fn differentiator(&self) -> FirstOrderFilter {
        FirstOrderFilter { b0: self.m6 / self.m3, b1: self.m5 / self.m3, a1: self.m2 / self.m3 }
    }
}

/// D^α by seed 002's CFE + Al-Alaoui first-order filter: O(1) memory and cost per step,
/// band-limited (see the module docs for the valid band and its error).
///
/// The filter is applied to f − f(0), so constants have zero derivative: an approximation of
/// the **Caputo** derivative. `evaluate(1, at)` is the filter's next output for input `at`;
/// `evaluate(0, _)` the last output; for θ ∈ (0, 1) the input is assumed linear over the step
/// (extrapolated from `at` to t_n + h) and the output is interpolated linearly between the last
/// output and that next output — exact at both ends, first-order in between.
#[derive(Debug, Clone)]
pub struct CfeAlAlaoui {
    params: OperatorParams,
    set: CfeCoefficientSet,
    filter: FirstOrderFilter,
    /// f(0), subtracted from every input.
    first: f64,
    /// Last committed input f_n − f(0).
    last_input: f64,
    /// Last output (D^α f at t_n).
    last_output: f64,
    len: usize,
}

impl CfeAlAlaoui {
    /// A new operator of order α on step h (the paper's T) with the given coefficient set.
    pub fn new(params: OperatorParams, set: CfeCoefficientSet) -> Self {
        let filter = CfeCoefficients::new(params.alpha, params.h, set).differentiator();
        Self { params, set, filter, first: 0.0, last_input: 0.0, last_output: 0.0, len: 0 }
    }

    /// The coefficient set in use.
    pub fn coefficient_set(&self) -> CfeCoefficientSet {
        self.set
    }

    fn next_output(&self, value: f64) -> f64 {
        self.filter.output(value - self.first, self.last_input, self.last_output)
    }
}

impl FractionalOperator for CfeAlAlaoui {
    fn order(&self) -> f64 {
        self.params.alpha
    }

    fn step_size(&self) -> f64 {
        self.params.h
    }

    fn definition(&self) -> Definition {
        Definition::Caputo
    }

    fn len(&self) -> usize {
        self.len
    }

    fn evaluate(&self, theta: f64, at: Sample) -> f64 {
        if self.len == 0 {
            return 0.0;
        }
        let theta = theta.clamp(0.0, 1.0);
        if theta == 0.0 {
            return self.last_output;
        }
        let last = self.last_input + self.first;
        let extrapolated = last + (at.value - last) / theta;
        (1.0 - theta) * self.last_output + theta * self.next_output(extrapolated)
    }

    fn push(&mut self, sample: Sample) {
        if self.len == 0 {
            self.first = sample.value;
            self.last_input = 0.0;
            self.last_output = 0.0;
        } else {
            self.last_output = self.next_output(sample.value);
            self.last_input = sample.value - self.first;
        }
        self.len += 1;
    }

    fn reset(&mut self) {
        self.first = 0.0;
        self.last_input = 0.0;
        self.last_output = 0.0;
        self.len = 0;
    }

    fn memory_bytes(&self) -> usize {
        core::mem::size_of::<Self>()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use nalgebra::Complex;

    /// The filter's transfer function (m3 + m2 z⁻¹)/(m6 + m5 z⁻¹) at a complex z.
    fn filter_tf(c: &CfeCoefficients, z: Complex<f64>) -> Complex<f64> {
        (z * c.m3 + c.m2) / (z * c.m6 + c.m5)
    }

    /// eq. 7's continuous approximation at a complex s.
    fn cfe_tf(g: f64, s: Complex<f64>) -> Complex<f64> {
        (s * (1.0 - g) + (1.0 + g)) / (s * (1.0 + g) + (1.0 - g))
    }

    /// The consistent set is eq. 7 under s = 8(z−1)/(T(7z+1)); the printed set is eq. 7 under
    /// Tustin at T/4, s = 2(z−1)/((T/4)(z+1)) — checked at arbitrary complex z (round-off only).
    #[test]
    fn consistent_is_al_alaoui_and_printed_is_tustin_at_quarter_step() {
        let (g, t) = (0.95, 0.01);
        let consistent = CfeCoefficients::new(g, t, CfeCoefficientSet::Consistent);
        let printed = CfeCoefficients::new(g, t, CfeCoefficientSet::Printed);
        for z in [Complex::new(0.3, 0.8), Complex::new(-1.7, 0.2), Complex::from_polar(1.0, 0.4)] {
            let one = Complex::new(1.0, 0.0);
            let s_al_alaoui = (z - one) * 8.0 / ((z * 7.0 + one) * t);
            let s_tustin_quarter = (z - one) * 2.0 / ((z + one) * (t / 4.0));
            let e1 = (filter_tf(&consistent, z) - cfe_tf(g, s_al_alaoui)).norm();
            let e2 = (filter_tf(&printed, z) - cfe_tf(g, s_tustin_quarter)).norm();
            assert!(e1 < 1e-12 && e2 < 1e-12, "{e1} {e2}");
            // …and the printed set is not the Al-Alaoui discretisation.
            assert!((filter_tf(&printed, z) - cfe_tf(g, s_al_alaoui)).norm() > 1e-4);
        }
    }

    /// The integrator and differentiator filters are inverses: their DC gains multiply to 1.
    #[test]
    fn integrator_and_differentiator_are_inverse() {
        let c = CfeCoefficients::new(0.7, 0.01, CfeCoefficientSet::Consistent);
        let dc = |f: FirstOrderFilter| (f.b0 + f.b1) / (1.0 + f.a1);
        assert!((dc(c.integrator()) * dc(c.differentiator()) - 1.0).abs() < 1e-12);
        // DC gain of the integrator is the continuous (1+γ)/(1−γ): Al-Alaoui maps z = 1 to s = 0.
        assert!((dc(c.integrator()) - 1.7 / 0.3).abs() < 1e-12);
    }
}
