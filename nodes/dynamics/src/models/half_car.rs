//! Seed 000's half-car: 4 DOF (body bounce y_C, pitch φ, front and rear wheels y₁, y₂) on
//! suspensions (k₁, c₁), (k₃, c₃) and tyres with fractional damping c·D^α (DESIGN §4.1), plus
//! optional actuator forces f₁, f₂ between body and wheel (active suspension).

use nalgebra::SMatrix;

use super::model::{operator_memory, BuildContext, FractionalMemory, Model, TickInputs};
use super::road::{hermite, hermite_accel_at_end, RoadPoint};
use super::staged_operator::StagedOperator;
use crate::error::ParamError;
use crate::fractional::{FractionalOperator, L1Caputo, OperatorParams, Sample};
use crate::integrators::rk4_step;
use crate::ranges;

/// Configuration section name used in parameter errors.
const OWNER: &str = "half_car";

/// Half-car parameters; `Default` gives seed 000's Table 1 with α = 0.5.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HalfCarParams {
    /// Body mass m (kg), in [`ranges::MASS_KG`].
    pub m: f64,
    /// Body pitch inertia J about C (kg·m²), in [`ranges::INERTIA_KG_M2`].
    pub j: f64,
    /// Front wheel mass m₁ (kg), in [`ranges::MASS_KG`].
    pub m1: f64,
    /// Rear wheel mass m₂ (kg), in [`ranges::MASS_KG`].
    pub m2: f64,
    /// Front suspension damping c₁ (N·s/m), in [`ranges::DAMPING_N_S_PER_M`].
    pub c1: f64,
    /// Front tyre fractional damping c₂ (N·s^α/m), in [`ranges::FRACTIONAL_DAMPING`].
    pub c2: f64,
    /// Rear suspension damping c₃ (N·s/m), in [`ranges::DAMPING_N_S_PER_M`].
    pub c3: f64,
    /// Rear tyre fractional damping c₄ (N·s^α/m), in [`ranges::FRACTIONAL_DAMPING`].
    pub c4: f64,
    /// Front suspension stiffness k₁ (N/m), in [`ranges::STIFFNESS_N_PER_M`].
    pub k1: f64,
    /// Front tyre stiffness k₂ (N/m), in [`ranges::TYRE_STIFFNESS_N_PER_M`].
    pub k2: f64,
    /// Rear suspension stiffness k₃ (N/m), in [`ranges::STIFFNESS_N_PER_M`].
    pub k3: f64,
    /// Rear tyre stiffness k₄ (N/m), in [`ranges::TYRE_STIFFNESS_N_PER_M`].
    pub k4: f64,
    /// Distance from C to the front axle a₁ (m), in [`ranges::LENGTH_M`].
    pub a1: f64,
    /// Distance from C to the rear axle a₂ (m), in [`ranges::LENGTH_M`].
    pub a2: f64,
    /// Fractional order α of the tyre damping, in [`ranges::FRACTIONAL_ORDER`] ⊂ (0, 1).
    pub alpha: f64,
}

impl Default for HalfCarParams {
    fn default() -> Self {
        Self {
            m: 1395.0,
            j: 642.0,
            m1: 80.0,
            m2: 80.0,
            c1: 1730.0,
            c2: 10.0,
            c3: 1730.0,
            c4: 10.0,
            k1: 43_436.0,
            k2: 284_000.0,
            k3: 54_294.0,
            k4: 520_000.0,
            a1: 1.30556,
            a2: 1.04444,
            alpha: 0.5,
        }
    }
}

impl HalfCarParams {
    /// Every field in its range ([`crate::ranges`]; NaN and ±∞ never): masses in
    /// [1e-9, 1e9] kg, J in [1e-9, 1e9] kg·m², suspension stiffnesses in [0, 1e12] N/m, tyre
    /// stiffnesses in [1e3, 1e12] N/m, dampings in
    /// [0, 1e12] N·s/m (N·s^α/m for the tyres), axle distances in [1e-6, 1e3] m, α in
    /// [1e-6, 0.999999]. The error names the first offending field.
    pub fn validate(&self) -> Result<(), ParamError> {
        for (field, v) in [("m", self.m), ("m1", self.m1), ("m2", self.m2)] {
            ranges::MASS_KG.check(OWNER, field, v)?;
        }
        ranges::INERTIA_KG_M2.check(OWNER, "j", self.j)?;
        for (field, v) in [("c1", self.c1), ("c3", self.c3)] {
            ranges::DAMPING_N_S_PER_M.check(OWNER, field, v)?;
        }
        for (field, v) in [("c2", self.c2), ("c4", self.c4)] {
            ranges::FRACTIONAL_DAMPING.check(OWNER, field, v)?;
        }
        ranges::STIFFNESS_N_PER_M.check(OWNER, "k1", self.k1)?;
        ranges::TYRE_STIFFNESS_N_PER_M.check(OWNER, "k2", self.k2)?;
        ranges::STIFFNESS_N_PER_M.check(OWNER, "k3", self.k3)?;
        ranges::TYRE_STIFFNESS_N_PER_M.check(OWNER, "k4", self.k4)?;
        ranges::LENGTH_M.check(OWNER, "a1", self.a1)?;
        ranges::LENGTH_M.check(OWNER, "a2", self.a2)?;
        ranges::FRACTIONAL_ORDER.check(OWNER, "alpha", self.alpha)?;
        Ok(())
    }

    /// [`HalfCarParams::validate`] for every field but α (for the α = 1 viscous references).
    pub fn validate_ignoring_alpha(&self) -> Result<(), ParamError> {
        Self { alpha: 0.5, ..*self }.validate()
    }

    /// Wheelbase a₁ + a₂ (m).
    pub fn wheelbase_m(&self) -> f64 {
        self.a1 + self.a2
    }

    /// Accelerations [ÿ_C, φ̈, ÿ₁, ÿ₂] for state q, tyre terms `d` = [D^α(y₁−u₁), D^α(y₂−u₂)],
    /// road displacements `u` = [u₁, u₂] and actuator forces `f` = [f₁, f₂] (N; positive pushes
    /// the body up and the wheel down).
    pub fn accelerations(&self, q: &[f64; 8], d: [f64; 2], u: [f64; 2], f: [f64; 2]) -> [f64; 4] {
        let [y_c, phi, y1, y2, dy_c, dphi, dy1, dy2] = *q;
        let r11 = self.k1 * (y_c + self.a1 * phi - y1);
        let r12 = self.c1 * (dy_c + self.a1 * dphi - dy1);
        let r21 = self.k2 * (y1 - u[0]);
        let r22 = self.c2 * d[0];
        let r31 = self.k3 * (y_c - self.a2 * phi - y2);
        let r32 = self.c3 * (dy_c - self.a2 * dphi - dy2);
        let r41 = self.k4 * (y2 - u[1]);
        let r42 = self.c4 * d[1];
        [
            (-r11 - r12 - r31 - r32 + f[0] + f[1]) / self.m,
            (-self.a1 * (r11 + r12) + self.a2 * (r31 + r32) + self.a1 * f[0] - self.a2 * f[1]) / self.j,
            (r11 + r12 - r21 - r22 - f[0]) / self.m1,
            (r31 + r32 - r41 - r42 - f[1]) / self.m2,
        ]
    }

    /// The integer-order (α → 1, viscous tyre c·ẇ) state space q̇ = A q + B_f f + B_r r with
    /// q as in [`HalfCar::state`], f = [f₁, f₂] and r = [u₁, u₂, u̇₁, u̇₂]. This is seed 000's
    /// eqs. 21–26 with D^α replaced by d/dt; use it for LQR/pole-placement design.
    pub fn viscous_state_space(&self) -> HalfCarStateSpace {
        let deriv = |q: &[f64; 8], r: [f64; 4], f: [f64; 2]| -> [f64; 8] {
            let d = [q[6] - r[2], q[7] - r[3]];
            let acc = self.accelerations(q, d, [r[0], r[1]], f);
            [q[4], q[5], q[6], q[7], acc[0], acc[1], acc[2], acc[3]]
        };
        let mut ss =
            HalfCarStateSpace { a: SMatrix::zeros(), b_force: SMatrix::zeros(), b_road: SMatrix::zeros() };
        for j in 0..8 {
            let mut e = [0.0; 8];
            e[j] = 1.0;
            ss.a.set_column(j, &SMatrix::<f64, 8, 1>::from(deriv(&e, [0.0; 4], [0.0; 2])));
        }
        for j in 0..2 {
            let mut e = [0.0; 2];
            e[j] = 1.0;
            ss.b_force.set_column(j, &SMatrix::<f64, 8, 1>::from(deriv(&[0.0; 8], [0.0; 4], e)));
        }
        for j in 0..4 {
            let mut e = [0.0; 4];
            e[j] = 1.0;
            ss.b_road.set_column(j, &SMatrix::<f64, 8, 1>::from(deriv(&[0.0; 8], e, [0.0; 2])));
        }
        ss
    }
}

/// Integer-order state-space matrices of the half-car (see [`HalfCarParams::viscous_state_space`]).
#[derive(Debug, Clone, PartialEq)]
pub struct HalfCarStateSpace {
    /// System matrix A (8×8).
    pub a: SMatrix<f64, 8, 8>,
    /// Actuator input matrix B_f (8×2), inputs [f₁, f₂] (N).
    pub b_force: SMatrix<f64, 8, 2>,
    /// Road input matrix B_r (8×4), inputs [u₁, u₂, u̇₁, u̇₂] (m, m/s).
    pub b_road: SMatrix<f64, 8, 4>,
}

/// The half-car stepped one tick at a time with RK4, the tyre derivatives D^α(yᵢ − uᵢ) taken
/// by caller-chosen [`FractionalOperator`]s evaluated at each stage (seed 000, eqs. 28–33).
#[derive(Debug)]
pub struct HalfCar {
    params: HalfCarParams,
    step_s: f64,
    steps: u64,
    /// [y_C, φ, y₁, y₂, ẏ_C, φ̇, ẏ₁, ẏ₂].
    state: [f64; 8],
    /// [ÿ_C, φ̈, ÿ₁, ÿ₂] at the committed point.
    accel: [f64; 4],
    /// Front and rear tyre dampers.
    tyres: [StagedOperator; 2],
    /// Road and forces of the last tick's end.
    road: [RoadPoint; 2],
    forces: [f64; 2],
}

impl HalfCar {
    /// A half-car at rest (q = 0) with step `h` (s); `make_operator` builds each tyre's D^α
    /// from the validated (α, h) — front first. The operator's step must equal h; its order is
    /// not checked, so a reference operator (e.g. a plain derivative for α → 1) may be used.
    pub fn new(
        params: HalfCarParams,
        h: f64,
        make_operator: impl FnMut(OperatorParams) -> Result<Box<dyn FractionalOperator>, ParamError>,
    ) -> Result<Self, ParamError> {
        Self::with_state(params, h, [0.0; 8], make_operator)
    }

    /// As [`HalfCar::new`] with the full-memory [`L1Caputo`] operator on both tyres.
    pub fn with_l1(params: HalfCarParams, h: f64) -> Result<Self, ParamError> {
        Self::new(params, h, |p| Ok(Box::new(L1Caputo::new(p)) as Box<dyn FractionalOperator>))
    }

    /// As [`HalfCar::new`] starting from state `q0` = [y_C, φ, y₁, y₂, ẏ_C, φ̇, ẏ₁, ẏ₂].
    pub fn with_state(
        params: HalfCarParams,
        h: f64,
        q0: [f64; 8],
        mut make_operator: impl FnMut(OperatorParams) -> Result<Box<dyn FractionalOperator>, ParamError>,
    ) -> Result<Self, ParamError> {
        params.validate()?;
        let op_params = OperatorParams::new(OWNER, params.alpha, h)?;
        for (i, v) in q0.iter().enumerate() {
            if !v.is_finite() {
                return Err(ParamError::new(OWNER, STATE_FIELDS[i], *v, "initial state must be finite"));
            }
        }
        let front = StagedOperator::new(make_operator(op_params)?, h, OWNER, "front_operator")?;
        let rear = StagedOperator::new(make_operator(op_params)?, h, OWNER, "rear_operator")?;
        Ok(Self {
            params,
            step_s: h,
            steps: 0,
            state: q0,
            accel: [0.0; 4],
            tyres: [front, rear],
            road: [RoadPoint::default(); 2],
            forces: [0.0; 2],
        })
    }

    /// Advances one tick from t_i to t_{i+1} = t_i + h. `start`/`end` are the road [front, rear]
    /// at t_i and t_{i+1} (the road between them is the cubic Hermite of (u, du) at both ends);
    /// `forces` = [f₁, f₂] (N) are held over the tick. The first call commits the initial state
    /// with `start` as the road at t = 0.
    pub fn step(&mut self, start: [RoadPoint; 2], end: [RoadPoint; 2], forces: [f64; 2]) {
        let h = self.step_s;
        let p = self.params;
        if !self.tyres[0].started() {
            self.commit_initial(start, forces);
        }
        let tyres = &self.tyres;
        let q1 = rk4_step(h, &self.state, |theta, q| {
            let road = [hermite(start[0], end[0], h, theta), hermite(start[1], end[1], h, theta)];
            let d = [
                tyres[0].stage(theta, q[2] - road[0].u, q[6] - road[0].du),
                tyres[1].stage(theta, q[3] - road[1].u, q[7] - road[1].du),
            ];
            let acc = p.accelerations(q, d, [road[0].u, road[1].u], forces);
            [q[4], q[5], q[6], q[7], acc[0], acc[1], acc[2], acc[3]]
        });
        let w = [q1[2] - end[0].u, q1[3] - end[1].u];
        let dw = [q1[6] - end[0].du, q1[7] - end[1].du];
        let d = [self.tyres[0].at_end(w[0], dw[0]), self.tyres[1].at_end(w[1], dw[1])];
        let acc = p.accelerations(&q1, d, [end[0].u, end[1].u], forces);
        for i in 0..2 {
            let ddu = hermite_accel_at_end(start[i], end[i], h);
            let sample = Sample { value: w[i], rate: dw[i], accel: acc[2 + i] - ddu };
            self.tyres[i].commit(sample, d[i]);
        }
        self.state = q1;
        self.accel = acc;
        self.road = end;
        self.forces = forces;
        self.steps += 1;
    }

    fn commit_initial(&mut self, road: [RoadPoint; 2], forces: [f64; 2]) {
        let q = self.state;
        // Caputo D^α vanishes at t = 0; the accelerations there use d = 0.
        let acc = self.params.accelerations(&q, [0.0; 2], [road[0].u, road[1].u], forces);
        for i in 0..2 {
            let sample =
                Sample { value: q[2 + i] - road[i].u, rate: q[6 + i] - road[i].du, accel: acc[2 + i] };
            self.tyres[i].start(sample);
        }
        let d = [self.tyres[0].current(), self.tyres[1].current()];
        self.accel = self.params.accelerations(&q, d, [road[0].u, road[1].u], forces);
        self.road = road;
        self.forces = forces;
    }

    /// State [y_C, φ, y₁, y₂, ẏ_C, φ̇, ẏ₁, ẏ₂] (m, rad, m/s, rad/s) at [`HalfCar::time_s`].
    pub fn state(&self) -> [f64; 8] {
        self.state
    }

    /// Body bounce acceleration ÿ_C (m/s²) at the committed point.
    pub fn body_accel(&self) -> f64 {
        self.accel[0]
    }

    /// Accelerations [ÿ_C, φ̈, ÿ₁, ÿ₂] at the committed point.
    pub fn accelerations(&self) -> [f64; 4] {
        self.accel
    }

    /// Road [front, rear] at the committed point (the last `end` passed to `step`).
    pub fn road(&self) -> [RoadPoint; 2] {
        self.road
    }

    /// Actuator forces [f₁, f₂] of the last tick (N).
    pub fn forces(&self) -> [f64; 2] {
        self.forces
    }

    /// Ticks taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Simulation time of the state, steps·h (s).
    pub fn time_s(&self) -> f64 {
        self.steps as f64 * self.step_s
    }

    /// The step h (s).
    pub fn step_s(&self) -> f64 {
        self.step_s
    }

    /// The parameters.
    pub fn params(&self) -> &HalfCarParams {
        &self.params
    }

    /// Bytes held by the model and its operators (heap included).
    pub fn memory_bytes(&self) -> usize {
        core::mem::size_of::<Self>() + self.tyres.iter().map(StagedOperator::memory_bytes).sum::<usize>()
    }
}

/// Names of the state components, used in errors.
const STATE_FIELDS: [&str; 8] = ["y_c", "phi", "y1", "y2", "dy_c", "dphi", "dy1", "dy2"];

impl Model for HalfCar {
    type Params = HalfCarParams;
    const NAME: &'static str = OWNER;
    const HAS_ROAD: bool = true;
    const INPUTS: usize = 2;
    const OUTPUTS: &'static [&'static str] =
        &["y_c", "phi", "y1", "y2", "dy_c", "dphi", "dy1", "dy2", "ddy_c", "u1", "u2", "f1", "f2"];
    const STATE_LEN: usize = 8;

    fn validate(params: &HalfCarParams, _step_s: f64) -> Result<(), ParamError> {
        params.validate()
    }

    fn build(params: &HalfCarParams, ctx: &BuildContext) -> Result<Self, ParamError> {
        Self::new(*params, ctx.step_s, |p| ctx.operator(p))
    }

    fn step(&mut self, inputs: &TickInputs) -> Result<(), ParamError> {
        HalfCar::step(self, inputs.road_start, inputs.road_end, inputs.forces);
        Ok(())
    }

    fn outputs(&self, out: &mut [f64]) {
        let [front, rear] = self.road;
        out[..8].copy_from_slice(&self.state);
        out[8..13].copy_from_slice(&[self.accel[0], front.u, rear.u, self.forces[0], self.forces[1]]);
    }

    fn memory(params: &HalfCarParams, ctx: &BuildContext) -> FractionalMemory {
        operator_memory(params.alpha, ctx)
    }
}
