//! The `[controller]` section: feedback law, gain design and the reference generator.

use fracsim_dynamics::control::PidParams;
use fracsim_dynamics::error::number_text;
use fracsim_dynamics::ranges;
use serde::{Deserialize, Serialize};

use crate::{ModelKind, ScenarioError, MAX_TIME_S};

/// What the controller node does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ControllerMode {
    /// No controller node (models without actuators).
    #[default]
    None,
    /// Zero force every tick (a passive suspension in lockstep).
    Passive,
    /// u = r: the reference itself is the force (seed 001's open-loop run).
    OpenLoop,
    /// Full-state feedback u = −K·x + N̄·r, K from Ackermann or LQR.
    StateFeedback,
    /// PID on the output error (baseline).
    Pid,
}

/// How state-feedback gains are designed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GainDesign {
    /// Ackermann when `poles` are given (single-input plants), LQR otherwise.
    #[default]
    Auto,
    /// Ackermann pole placement at `poles` (+ `poles_im`).
    Ackermann,
    /// Continuous-time LQR with diagonal `lqr_q`, `lqr_r`.
    Lqr,
}

/// How the reference enters a state-feedback law u = −K·x + G·r.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ReferenceGain {
    /// G = N̄ = N_u + K·N_x, so that y → r in steady state (seed 001: N̄ = 100).
    #[default]
    NBar,
    /// G = 1: the reference unscaled, as in seed 001's Fig. 6 (steady-state error 0.99).
    Unity,
}

/// Shape of the reference r(t).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ReferenceKind {
    /// r = 0.
    #[default]
    Zero,
    /// r = amplitude from start_s on.
    Step,
    /// Square wave between offset − amplitude... (offset + amplitude for the first half period).
    Square,
}

/// `[controller.reference]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ReferenceSection {
    /// The shape.
    pub kind: ReferenceKind,
    /// Step height or square-wave half peak-to-peak (m), |amplitude| ≤ 1e6
    /// ([`ranges::POSITION_M`]).
    pub amplitude: f64,
    /// Square-wave centre (m), |offset| ≤ 1e6.
    pub offset: f64,
    /// When the step or the wave starts (s).
    pub start_s: f64,
    /// Square-wave period (s).
    pub period_s: f64,
}

impl Default for ReferenceSection {
    fn default() -> Self {
        Self { kind: ReferenceKind::Zero, amplitude: 1.0, offset: 0.0, start_s: 0.0, period_s: 10.0 }
    }
}

/// The `[controller]` section.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ControllerSection {
    /// What the controller does.
    pub mode: ControllerMode,
    /// Gain design for `state_feedback`.
    pub design: GainDesign,
    /// How the reference enters `state_feedback` (the MSD; the vehicles have no reference).
    pub reference_gain: ReferenceGain,
    /// Desired closed-loop poles, real parts (Ackermann, rad/s): each in [−1e6, −1e-6]
    /// ([`ranges::STABLE_POLE_RAD_S`]; loading checks |p| ≤ 1e6, the design the sign).
    pub poles: Vec<f64>,
    /// Imaginary parts of `poles` (rad/s, same length, conjugate pairs), each |·| ≤ 1e6
    /// ([`ranges::POLE_RAD_S`]); empty means all real.
    pub poles_im: Vec<f64>,
    /// LQR state weights (diagonal of Q), one per state, each in [0, 1e12]
    /// ([`ranges::LQR_STATE_WEIGHT`]).
    pub lqr_q: Vec<f64>,
    /// LQR input weights (diagonal of R), one per input, each in [1e-12, 1e12]
    /// ([`ranges::LQR_INPUT_WEIGHT`]).
    pub lqr_r: Vec<f64>,
    /// PID gains and limits.
    pub pid: PidParams,
    /// The reference generator.
    pub reference: ReferenceSection,
    /// Real-time knob (off when 0): in real time, the controller's loop thread on SCHED_FIFO
    /// at this priority (1..=99), as `sim.priority` does for the sim's tick thread. At 10 kHz
    /// a state comes every 100 µs and the answer is due before the next. Without CAP_SYS_NICE
    /// or a high enough RLIMIT_RTPRIO the controller warns and runs on.
    pub priority: u8,
}

impl ControllerSection {
    /// Checks the section against the model it will control (gain design itself is checked when
    /// the controller designs the gains at start-up).
    pub fn validate(&self, model: ModelKind) -> Result<(), ScenarioError> {
        let bad = |field: &str, value: String, reason: &str| {
            ScenarioError::invalid("controller", field, value, reason)
        };
        if self.priority > 99 {
            return Err(bad(
                "priority",
                self.priority.to_string(),
                "must be 0 (off) or a SCHED_FIFO priority 1..=99",
            ));
        }
        if self.mode != ControllerMode::None && model.inputs() == 0 {
            return Err(bad(
                "mode",
                format!("{:?}", self.mode),
                "this model has no actuator input; use \"none\"",
            ));
        }
        if matches!(self.mode, ControllerMode::OpenLoop | ControllerMode::Pid) && model != ModelKind::Msd {
            return Err(bad(
                "mode",
                format!("{:?}", self.mode),
                "open_loop and pid need a single-output plant (msd)",
            ));
        }
        if !self.poles_im.is_empty() && self.poles_im.len() != self.poles.len() {
            return Err(bad("poles_im", format!("{:?}", self.poles_im), "must be empty or as long as poles"));
        }
        for (field, values, range) in [
            ("poles", &self.poles, &ranges::POLE_RAD_S),
            ("poles_im", &self.poles_im, &ranges::POLE_RAD_S),
            ("lqr_q", &self.lqr_q, &ranges::LQR_STATE_WEIGHT),
            ("lqr_r", &self.lqr_r, &ranges::LQR_INPUT_WEIGHT),
        ] {
            for v in values {
                ScenarioError::check_range("controller", field, *v, range)?;
            }
        }
        if self.mode == ControllerMode::Pid {
            self.pid.validate().map_err(|e| ScenarioError::from_param("controller.pid", e))?;
        }
        let r = &self.reference;
        let section = "controller.reference";
        for (field, v) in [("amplitude", r.amplitude), ("offset", r.offset)] {
            ScenarioError::check_range(section, field, v, &ranges::POSITION_M)?;
        }
        if !(r.start_s.is_finite() && r.start_s.abs() <= MAX_TIME_S) {
            return Err(ScenarioError::invalid(
                section,
                "start_s",
                number_text(&r.start_s),
                format!("must be in [-{MAX_TIME_S}, {MAX_TIME_S}] s"),
            ));
        }
        if r.kind == ReferenceKind::Square
            && !(r.period_s.is_finite() && r.period_s > 0.0 && r.period_s <= MAX_TIME_S)
        {
            return Err(ScenarioError::invalid(
                section,
                "period_s",
                number_text(&r.period_s),
                format!("must be in (0, {MAX_TIME_S}] s"),
            ));
        }
        Ok(())
    }
}
