//! One numerical run of seed 003's oscillator: integrate from a given initial amplitude until
//! the response amplitude settles.

use fracsim_dynamics::error::{require_positive, ParamError};
use fracsim_dynamics::fractional::soe::SoeConfig;
use fracsim_dynamics::fractional::{build_operator, OperatorKind, OperatorParams};
use fracsim_dynamics::models::{ThirdOrder, ThirdOrderParams};

use crate::settle::{settle_amplitude, SettleConfig, SettledAmplitude};

/// Configuration section name used in errors.
const OWNER: &str = "third_order_run";

/// Which discretisation of D^p x the runs use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum OperatorChoice {
    /// Bounded-memory fast L1 (sum of exponentials, kernel error 1e-8): O(1) per step.
    Fast,
    /// Full-memory L1: O(n) per step, O(n²) per run — only for short cross-checks.
    L1,
}

/// The initial state [x, x', x''] = [0, aω, 0]: exactly the free oscillation x = a sin ωt of
/// the linear part (nothing in its e^(−αt) mode), and x(0) = 0, so the Caputo derivative the
/// operators compute equals the paper's Riemann–Liouville one (they differ by
/// x(0)t^(−p)/Γ(1−p)).
pub fn initial_state(params: &ThirdOrderParams, amplitude: f64) -> [f64; 3] {
    [0.0, amplitude * params.omega, 0.0]
}

impl OperatorChoice {
    /// The operator kind this choice builds.
    pub fn kind(self) -> OperatorKind {
        match self {
            Self::Fast => OperatorKind::Fast,
            Self::L1 => OperatorKind::L1,
        }
    }
}

/// Integrates the oscillator with `params` (η included) on step `h` (s) from
/// [`initial_state`] with amplitude `ic_amplitude` > 0 until the half peak-to-peak of x settles
/// per `settle` (windows measured in response periods 2π/(Ω/2)).
pub fn third_order_amplitude(
    params: ThirdOrderParams,
    h: f64,
    ic_amplitude: f64,
    operator: OperatorChoice,
    settle: &SettleConfig,
) -> Result<SettledAmplitude, ParamError> {
    params.validate()?;
    require_positive(OWNER, "ic_amplitude", ic_amplitude)?;
    let op_params = OperatorParams::new(OWNER, params.p, h)?;
    let op = build_operator(operator.kind(), op_params, &SoeConfig::default())?;
    let mut model = ThirdOrder::new(params, h, initial_state(&params, ic_amplitude), move |_| Ok(op))?;
    settle_amplitude(
        || {
            model.step();
            model.state()[0]
        },
        h,
        params.response_period_s(),
        settle,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// With the fractional and nonlinear terms switched off and no excitation, x = a sin ωt
    /// exactly; RK4 at h = 0.01 keeps its amplitude to O(h⁴) per unit time (≪ 1e-6 over 300 s)
    /// and the sampled peaks are within 1 − cos(ωh/2) ≈ 1.3e-5 of it, so the run settles at a.
    #[test]
    fn free_linear_oscillation_keeps_its_amplitude() {
        let p = ThirdOrderParams { delta_p: 0.0, k: 0.0, h: 0.0, h2: 0.0, c: 0.0, ..Default::default() };
        let out =
            third_order_amplitude(p, 0.01, 0.3, OperatorChoice::Fast, &SettleConfig::default()).unwrap();
        assert!(out.settled, "{out:?}");
        assert!((out.amplitude - 0.3).abs() < 0.3 * 2e-5, "{out:?}");
    }

    /// Fast and full-memory L1 differ by the SOE kernel error (1e-8 relative) times the
    /// history's size: over 60 s (6000 steps) their amplitudes agree to 1e-7.
    #[test]
    fn fast_matches_full_memory_on_a_short_run() {
        let p = ThirdOrderParams::default();
        let cfg = SettleConfig { max_time_s: 60.0, ..SettleConfig::default() };
        let fast = third_order_amplitude(p, 0.01, 0.5, OperatorChoice::Fast, &cfg).unwrap();
        let full = third_order_amplitude(p, 0.01, 0.5, OperatorChoice::L1, &cfg).unwrap();
        assert!((fast.amplitude - full.amplitude).abs() < 1e-7, "{fast:?} vs {full:?}");
    }

    #[test]
    fn rejects_bad_arguments() {
        let p = ThirdOrderParams::default();
        let cfg = SettleConfig::default();
        assert!(third_order_amplitude(p, 0.0, 0.1, OperatorChoice::Fast, &cfg).is_err());
        assert!(third_order_amplitude(p, 0.01, -0.1, OperatorChoice::Fast, &cfg).is_err());
        let bad = ThirdOrderParams { eta: f64::NAN, ..p };
        assert!(third_order_amplitude(bad, 0.01, 0.1, OperatorChoice::Fast, &cfg).is_err());
    }
}
