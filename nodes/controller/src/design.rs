//! Gain design at start-up, from the scenario's model and `[controller]` section.
//!
//! - `passive`: u = 0. `open_loop`: u₁ = r (MSD).
//! - `pid` (MSD): [`Pid`] with `controller.pid`, e = r − y, dt = h.
//! - `state_feedback`: u = −K x + N̄ r on the plant's (viscous, integer-order) state space:
//!   - MSD (single input): Ackermann at `controller.poles` (+ `poles_im`), default [−10, −10];
//!     N̄ from [`reference_scaling`] (seed 001: K = [99, 18], N̄ = 100).
//!   - quarter-car (actuator force f) and half-car (f₁, f₂): continuous LQR with
//!     Q = diag(`lqr_q`), R = diag(`lqr_r`). Empty weights take **Bryson's rule**,
//!     Q_ii = 1/x_i,max², R_jj = 1/u_j,max², with the maxima in the `BRYSON_*` constants
//!     (displacements 5 cm — the harmonic road's amplitude —, rates 0.5 m/s, pitch 0.02 rad and
//!     0.2 rad/s — seed 000's pitch amplitudes —, actuator force 1 kN). The vehicles are
//!     regulated about zero: their N̄ is 0 (the reference belongs to the MSD).
//!   - `design = "ackermann"` forces pole placement (single-input plants only), `"lqr"` forces
//!     LQR; `"auto"` uses Ackermann for the MSD or when `poles` are given, LQR otherwise.
//!
//! Every design error is a configuration error naming `[controller]` and the field.

use fracsim_dynamics::control::{
    ackermann, eigenvalues, lqr, reference_scaling, ControlError, Pid, StateSpace,
};
use fracsim_dynamics::error::number_text;
use fracsim_dynamics::ranges;
use fracsim_scenario::{ControllerMode, GainDesign, ModelKind, ReferenceGain, Scenario, ScenarioError};
use nalgebra::{Complex, DMatrix};

use crate::NodeError;

/// Default closed-loop poles of the MSD (seed 001).
pub const DEFAULT_MSD_POLES: [f64; 2] = [-10.0, -10.0];
/// Bryson's rule: largest acceptable vehicle displacement (m).
pub const BRYSON_DISPLACEMENT_M: f64 = 0.05;
/// Bryson's rule: largest acceptable vehicle vertical rate (m/s).
pub const BRYSON_RATE_M_S: f64 = 0.5;
/// Bryson's rule: largest acceptable body pitch (rad).
pub const BRYSON_PITCH_RAD: f64 = 0.02;
/// Bryson's rule: largest acceptable pitch rate (rad/s).
pub const BRYSON_PITCH_RATE_RAD_S: f64 = 0.2;
/// Bryson's rule: largest acceptable actuator force of a vehicle (N).
pub const BRYSON_FORCE_N: f64 = 1000.0;
/// Bryson's rule for an LQR on the MSD: position (m), rate (m/s) and force (N) maxima.
pub const BRYSON_MSD: [f64; 3] = [1.0, 1.0, 100.0];

/// Designed state-feedback gains.
#[derive(Debug, Clone, PartialEq)]
pub struct Gains {
    /// K (m×n) of u = −K x + N̄ r.
    pub k: DMatrix<f64>,
    /// N̄ (m entries, one per input).
    pub n_bar: Vec<f64>,
    /// Eigenvalues of A − B K.
    pub closed_loop_poles: Vec<Complex<f64>>,
    /// `ackermann` or `lqr`.
    pub method: &'static str,
}

/// The feedback law the node runs.
#[derive(Debug, Clone)]
pub enum ControlLaw {
    /// u = 0.
    Passive,
    /// u₁ = r.
    OpenLoop,
    /// u = −K x + N̄ r.
    StateFeedback(Gains),
    /// PID on e = r − y.
    Pid {
        /// The controller.
        pid: Pid,
        /// Its time step h (s).
        dt_s: f64,
    },
}

impl ControlLaw {
    /// Takes `new`'s gains from the next command on: a PID keeps its integral, derivative filter
    /// and previous sample ([`Pid::retune`]), any other law is replaced.
    pub fn adopt(&mut self, new: ControlLaw) {
        match (self, new) {
            (Self::Pid { pid, .. }, Self::Pid { pid: retuned, .. }) => {
                // Validated when `new` was designed.
                let _ = pid.retune(*retuned.params());
            }
            (this, new) => *this = new,
        }
    }

    /// The state-feedback gains, if that is the law.
    pub fn gains(&self) -> Option<&Gains> {
        match self {
            Self::StateFeedback(g) => Some(g),
            _ => None,
        }
    }

    /// The command [u₁, u₂] for state `x` (output y = x₀) and reference `r`.
    /// State feedback computes u_i = N̄_i·r − Σ_j K_ij·x_j, summing j in order.
    pub fn command(&mut self, x: &[f64], r: f64) -> Result<[f64; 2], ControlError> {
        match self {
            Self::Passive => Ok([0.0, 0.0]),
            Self::OpenLoop => Ok([r, 0.0]),
            Self::Pid { pid, dt_s } => Ok([pid.update(r, x.first().copied().unwrap_or(0.0), *dt_s)?, 0.0]),
            Self::StateFeedback(g) => {
                let mut u = [0.0; 2];
                for (i, ui) in u.iter_mut().enumerate().take(g.k.nrows()) {
                    let mut v = g.n_bar[i] * r;
                    for (j, xj) in x.iter().enumerate().take(g.k.ncols()) {
                        v -= g.k[(i, j)] * xj;
                    }
                    *ui = v;
                }
                Ok(u)
            }
        }
    }
}

fn bad(field: &str, value: impl std::fmt::Display, reason: impl std::fmt::Display) -> NodeError {
    NodeError::Config(ScenarioError::invalid("controller", field, value, reason))
}

/// The model's parameters that make up its plant (A, B), by name, with their values.
fn plant_parameters(scenario: &Scenario) -> Vec<(&'static str, f64)> {
    let s = &scenario.sim;
    match scenario.sim.model {
        ModelKind::Msd => vec![("m", s.msd.m), ("k", s.msd.k), ("d", s.msd.d)],
        ModelKind::QuarterCar => {
            let q = &s.quarter_car;
            vec![
                ("m_s", q.m_s),
                ("m_u", q.m_u),
                ("k_s", q.k_s),
                ("c_s", q.c_s),
                ("k_t", q.k_t),
                ("c_t", q.c_t),
            ]
        }
        ModelKind::HalfCar => {
            let h = &s.half_car;
            vec![
                ("m", h.m),
                ("j", h.j),
                ("m1", h.m1),
                ("m2", h.m2),
                ("k1", h.k1),
                ("c1", h.c1),
                ("k2", h.k2),
                ("c2", h.c2),
                ("k3", h.k3),
                ("c3", h.c3),
                ("k4", h.k4),
                ("c4", h.c4),
                ("a1", h.a1),
                ("a2", h.a2),
            ]
        }
        _ => Vec::new(),
    }
}

/// A design failure that is the plant's alone — (A, B) not controllable or not stabilisable —
/// named by the model's section and its parameters: no poles or weights can fix it.
fn plant_error(scenario: &Scenario, e: ControlError) -> NodeError {
    let params = plant_parameters(scenario);
    let names: Vec<&str> = params.iter().map(|(n, _)| *n).collect();
    let values: Vec<String> = params.iter().map(|(_, v)| number_text(v)).collect();
    NodeError::Config(ScenarioError::invalid(
        &format!("sim.{}", scenario.sim.model.name()),
        &format!("({})", names.join(", ")),
        format!("({})", values.join(", ")),
        format!("no gains can be designed for this plant: {e}"),
    ))
}

/// The plant the state feedback is designed on.
pub fn plant(scenario: &Scenario) -> Result<StateSpace, NodeError> {
    let model = scenario.sim.model;
    let sys = match model {
        ModelKind::Msd => {
            scenario.sim.msd.state_space().map_err(|e| ScenarioError::from_param("sim.msd", e))?
        }
        ModelKind::QuarterCar => {
            let ss = scenario.sim.quarter_car.viscous_state_space();
            StateSpace {
                a: DMatrix::from_iterator(4, 4, ss.a.iter().copied()),
                b: DMatrix::from_iterator(4, 1, ss.b_force.iter().copied()),
                c: DMatrix::from_row_slice(1, 4, &[1.0, 0.0, 0.0, 0.0]),
                d: DMatrix::zeros(1, 1),
            }
        }
        ModelKind::HalfCar => {
            let ss = scenario.sim.half_car.viscous_state_space();
            let mut c = DMatrix::zeros(2, 8);
            c[(0, 0)] = 1.0;
            c[(1, 1)] = 1.0;
            StateSpace {
                a: DMatrix::from_iterator(8, 8, ss.a.iter().copied()),
                b: DMatrix::from_iterator(8, 2, ss.b_force.iter().copied()),
                c,
                d: DMatrix::zeros(2, 2),
            }
        }
        // Every other model has no actuator input (`ModelKind::inputs` is 0).
        _ => {
            return Err(bad(
                "mode",
                "state_feedback",
                format!("model {} has no actuator input", model.name()),
            ))
        }
    };
    Ok(sys)
}

/// Bryson's-rule maxima (states, inputs) of a model.
fn bryson_maxima(model: ModelKind) -> (Vec<f64>, Vec<f64>) {
    let (d, v, p, w, f) =
        (BRYSON_DISPLACEMENT_M, BRYSON_RATE_M_S, BRYSON_PITCH_RAD, BRYSON_PITCH_RATE_RAD_S, BRYSON_FORCE_N);
    match model {
        ModelKind::QuarterCar => (vec![d, d, v, v], vec![f]),
        ModelKind::HalfCar => (vec![d, p, d, d, v, w, v, v], vec![f, f]),
        _ => (vec![BRYSON_MSD[0], BRYSON_MSD[1]], vec![BRYSON_MSD[2]]),
    }
}

/// Diagonal weight matrix from `given` (checked against `len`) or Bryson's rule on `maxima`.
fn weights(field: &str, given: &[f64], maxima: &[f64]) -> Result<DMatrix<f64>, NodeError> {
    if given.is_empty() {
        let diag: Vec<f64> = maxima.iter().map(|m| 1.0 / (m * m)).collect();
        return Ok(DMatrix::from_diagonal(&nalgebra::DVector::from_vec(diag)));
    }
    if given.len() != maxima.len() {
        return Err(bad(
            field,
            format!("{given:?}"),
            format!(
                "needs {} weights (one per {}), or none for Bryson's rule",
                maxima.len(),
                if field == "lqr_q" { "state" } else { "input" }
            ),
        ));
    }
    Ok(DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(given)))
}

/// Designs the law of the scenario's `[controller]` section for its model.
pub fn design(scenario: &Scenario) -> Result<ControlLaw, NodeError> {
    let c = &scenario.controller;
    let model = scenario.sim.model;
    match c.mode {
        ControllerMode::None => Err(bad("mode", "none", "the controller node is not part of this scenario")),
        ControllerMode::Passive => Ok(ControlLaw::Passive),
        ControllerMode::OpenLoop => Ok(ControlLaw::OpenLoop),
        ControllerMode::Pid => {
            let pid = Pid::new(c.pid).map_err(|e| ScenarioError::from_param("controller.pid", e))?;
            Ok(ControlLaw::Pid { pid, dt_s: scenario.step_s() })
        }
        ControllerMode::StateFeedback => {
            let sys = plant(scenario)?;
            let (n, m) = (sys.states(), sys.inputs());
            let use_ackermann = match c.design {
                GainDesign::Ackermann => true,
                GainDesign::Lqr => false,
                GainDesign::Auto => m == 1 && (model == ModelKind::Msd || !c.poles.is_empty()),
            };
            let (k, method) = if use_ackermann {
                (place_poles(scenario, &sys, n, m)?, "ackermann")
            } else {
                let (xmax, umax) = bryson_maxima(model);
                let q = weights("lqr_q", &c.lqr_q, &xmax)?;
                let r = weights("lqr_r", &c.lqr_r, &umax)?;
                // A plant that is not stabilisable is the plant's fault; any other failure (the
                // Riccati solve not converging) is the weights' and the plant's together.
                let sol = lqr(&sys.a, &sys.b, &q, &r).map_err(|e| match e {
                    ControlError::NotStabilisable { .. } => plant_error(scenario, e),
                    e => bad(
                        "(lqr_q, lqr_r)",
                        format!("({:?}, {:?})", c.lqr_q, c.lqr_r),
                        format!("LQR design failed: {e}"),
                    ),
                })?;
                (sol.k, "lqr")
            };
            let n_bar = if model == ModelKind::Msd && c.reference_gain == ReferenceGain::Unity {
                vec![1.0; m]
            } else if model == ModelKind::Msd {
                let rs = reference_scaling(&sys, &k)
                    .map_err(|e| bad("mode", "state_feedback", format!("reference scaling failed: {e}")))?;
                rs.n_bar.iter().copied().collect()
            } else {
                vec![0.0; m]
            };
            let acl = sys.closed_loop(&k).map_err(|e| bad("design", format!("{:?}", c.design), e))?;
            let closed_loop_poles =
                eigenvalues("A - B K", &acl).map_err(|e| bad("design", format!("{:?}", c.design), e))?;
            Ok(ControlLaw::StateFeedback(Gains { k, n_bar, closed_loop_poles, method }))
        }
    }
}

/// Ackermann's K at the configured poles (default [−10, −10] for the MSD).
fn place_poles(scenario: &Scenario, sys: &StateSpace, n: usize, m: usize) -> Result<DMatrix<f64>, NodeError> {
    let c = &scenario.controller;
    if m != 1 {
        return Err(bad(
            "design",
            "ackermann",
            format!("pole placement needs a single input; {} has {m}, use lqr", scenario.sim.model.name()),
        ));
    }
    let re: Vec<f64> = if c.poles.is_empty() && scenario.sim.model == ModelKind::Msd {
        DEFAULT_MSD_POLES.to_vec()
    } else {
        c.poles.clone()
    };
    if re.len() != n {
        return Err(bad(
            "poles",
            format!("{re:?}"),
            format!("{} needs {n} poles (one per state)", scenario.sim.model.name()),
        ));
    }
    // Loading checked |p| ≤ MAX_POLE_RAD_S; the loop must also decay, at MIN_POLE_DECAY_RAD_S
    // at least (a pole at −1e-300 is marginal, and the gains of one at 0 hold no stabilisation).
    let stable = ranges::STABLE_POLE_RAD_S;
    if let Some(p) = re.iter().find(|p| !stable.contains(**p)) {
        return Err(bad(
            "poles",
            number_text(p),
            format!("closed-loop poles must have a negative real part, in {}", stable.interval()),
        ));
    }
    let poles: Vec<Complex<f64>> = re
        .iter()
        .enumerate()
        .map(|(i, &r)| Complex::new(r, c.poles_im.get(i).copied().unwrap_or(0.0)))
        .collect();
    ackermann(&sys.a, &sys.b, &poles).map_err(|e| {
        // The field named is the one whose value is shown.
        if matches!(e, ControlError::PolesNotConjugateClosed { .. }) {
            bad("poles_im", format!("{:?}", c.poles_im), e)
        } else if matches!(e, ControlError::Uncontrollable { .. }) {
            plant_error(scenario, e)
        } else {
            bad("poles", format!("{re:?}"), e)
        }
    })
}
