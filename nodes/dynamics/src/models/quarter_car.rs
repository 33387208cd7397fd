//! Quarter-car, 2 DOF (DESIGN §4.2): one corner of seed 000's half-car — sprung mass m_s on the
//! suspension (k_s, c_s) over the unsprung mass m_u on a tyre with stiffness k_t and fractional
//! damping c_t·D^α, road u, optional actuator force f between the masses.

use nalgebra::{Matrix4, Matrix4x2, Vector4};

use super::half_car::HalfCarParams;
use super::model::{operator_memory, BuildContext, FractionalMemory, Model, TickInputs};
use super::road::{hermite, hermite_accel_at_end, RoadPoint};
use super::staged_operator::StagedOperator;
use crate::error::ParamError;
use crate::fractional::{FractionalOperator, L1Caputo, OperatorParams, Sample};
use crate::integrators::rk4_step;
use crate::ranges;

/// Configuration section name used in parameter errors.
const OWNER: &str = "quarter_car";

/// Quarter-car parameters; `Default` is the front corner of seed 000's Table 1.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct QuarterCarParams {
    /// Sprung mass m_s (kg), in [`ranges::MASS_KG`].
    pub m_s: f64,
    /// Unsprung mass m_u (kg), in [`ranges::MASS_KG`].
    pub m_u: f64,
    /// Suspension stiffness k_s (N/m), in [`ranges::STIFFNESS_N_PER_M`].
    pub k_s: f64,
    /// Suspension damping c_s (N·s/m), in [`ranges::DAMPING_N_S_PER_M`].
    pub c_s: f64,
    /// Tyre stiffness k_t (N/m), in [`ranges::TYRE_STIFFNESS_N_PER_M`].
    pub k_t: f64,
    /// Tyre fractional damping c_t (N·s^α/m), in [`ranges::FRACTIONAL_DAMPING`].
    pub c_t: f64,
    /// Fractional order α of the tyre damping, in [`ranges::FRACTIONAL_ORDER`] ⊂ (0, 1).
    pub alpha: f64,
}

impl Default for QuarterCarParams {
    /// m_s = m·a₂/(a₁+a₂) ≈ 620 kg (the front share of the body), m_u = m₁, k_s = k₁, c_s = c₁,
    /// k_t = k₂, c_t = c₂, α = 0.5.
    fn default() -> Self {
        Self::front_corner_of(&HalfCarParams::default())
    }
}

impl QuarterCarParams {
    /// The front corner of a half-car: m_s = m·a₂/(a₁+a₂) over (k₁, c₁), m₁, (k₂, c₂), α.
    pub fn front_corner_of(hc: &HalfCarParams) -> Self {
        Self {
            m_s: hc.m * hc.a2 / (hc.a1 + hc.a2),
            m_u: hc.m1,
            k_s: hc.k1,
            c_s: hc.c1,
            k_t: hc.k2,
            c_t: hc.c2,
            alpha: hc.alpha,
        }
    }

    /// Every field in its range ([`crate::ranges`]; NaN and ±∞ never): masses in
    /// [1e-9, 1e9] kg, k_s in [0, 1e12] N/m, k_t in [1e3, 1e12] N/m, dampings in [0, 1e12] N·s/m (N·s^α/m for
    /// the tyre), α in [1e-6, 0.999999]. The error names the first offending field.
    pub fn validate(&self) -> Result<(), ParamError> {
        ranges::MASS_KG.check(OWNER, "m_s", self.m_s)?;
        ranges::MASS_KG.check(OWNER, "m_u", self.m_u)?;
        ranges::STIFFNESS_N_PER_M.check(OWNER, "k_s", self.k_s)?;
        ranges::DAMPING_N_S_PER_M.check(OWNER, "c_s", self.c_s)?;
        ranges::TYRE_STIFFNESS_N_PER_M.check(OWNER, "k_t", self.k_t)?;
        ranges::FRACTIONAL_DAMPING.check(OWNER, "c_t", self.c_t)?;
        ranges::FRACTIONAL_ORDER.check(OWNER, "alpha", self.alpha)?;
        Ok(())
    }

    /// Accelerations [z̈_s, z̈_u] for state x = [z_s, z_u, ż_s, ż_u], tyre term d = D^α(z_u − u),
    /// road u and actuator force f (N; positive pushes the sprung mass up, the wheel down).
    pub fn accelerations(&self, x: &[f64; 4], d: f64, u: f64, f: f64) -> [f64; 2] {
        let [z_s, z_u, dz_s, dz_u] = *x;
        let suspension = self.k_s * (z_s - z_u) + self.c_s * (dz_s - dz_u);
        let tyre = self.k_t * (z_u - u) + self.c_t * d;
        [(-suspension + f) / self.m_s, (suspension - tyre - f) / self.m_u]
    }

    /// The integer-order (α → 1, viscous tyre c_t·(ż_u − u̇)) state space
    /// ẋ = A x + b_f f + B_r [u, u̇]ᵀ, x = [z_s, z_u, ż_s, ż_u]:
    /// A = [[0, 0, 1, 0], [0, 0, 0, 1], [−k_s/m_s, k_s/m_s, −c_s/m_s, c_s/m_s],
    ///      [k_s/m_u, −(k_s+k_t)/m_u, c_s/m_u, −(c_s+c_t)/m_u]],
    /// b_f = [0, 0, 1/m_s, −1/m_u]ᵀ, B_r = [[0, 0], [0, 0], [0, 0], [k_t/m_u, c_t/m_u]].
    /// For the fractional model the c_t column is replaced by c_t·D^α; use this for LQR design.
    pub fn viscous_state_space(&self) -> QuarterCarStateSpace {
        let (ms, mu) = (self.m_s, self.m_u);
        let (ks, cs, kt, ct) = (self.k_s, self.c_s, self.k_t, self.c_t);
        QuarterCarStateSpace {
            a: Matrix4::new(
                0.0,
                0.0,
                1.0,
                0.0,
                0.0,
                0.0,
                0.0,
                1.0,
                -ks / ms,
                ks / ms,
                -cs / ms,
                cs / ms,
                ks / mu,
                -(ks + kt) / mu,
                cs / mu,
                -(cs + ct) / mu,
            ),
            b_force: Vector4::new(0.0, 0.0, 1.0 / ms, -1.0 / mu),
            b_road: Matrix4x2::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, kt / mu, ct / mu),
        }
    }
}

/// Integer-order state-space matrices of the quarter-car (see
/// [`QuarterCarParams::viscous_state_space`]).
#[derive(Debug, Clone, PartialEq)]
pub struct QuarterCarStateSpace {
    /// System matrix A.
    pub a: Matrix4<f64>,
    /// Actuator input vector b_f (force f, N).
    pub b_force: Vector4<f64>,
    /// Road input matrix B_r, inputs [u, u̇] (m, m/s).
    pub b_road: Matrix4x2<f64>,
}

/// The quarter-car stepped one tick at a time with RK4 and a caller-chosen tyre operator.
#[derive(Debug)]
pub struct QuarterCar {
    params: QuarterCarParams,
    step_s: f64,
    steps: u64,
    /// [z_s, z_u, ż_s, ż_u].
    state: [f64; 4],
    /// [z̈_s, z̈_u] at the committed point.
    accel: [f64; 2],
    tyre: StagedOperator,
    road: RoadPoint,
    force: f64,
}

impl QuarterCar {
    /// A quarter-car at rest with step `h` (s); `operator` is the tyre's D^α (its step must be
    /// h; its order is not checked so a reference operator may be substituted).
    pub fn new(
        params: QuarterCarParams,
        h: f64,
        make_operator: impl FnOnce(OperatorParams) -> Result<Box<dyn FractionalOperator>, ParamError>,
    ) -> Result<Self, ParamError> {
        params.validate()?;
        let op_params = OperatorParams::new(OWNER, params.alpha, h)?;
        let tyre = StagedOperator::new(make_operator(op_params)?, h, OWNER, "operator")?;
        Ok(Self {
            params,
            step_s: h,
            steps: 0,
            state: [0.0; 4],
            accel: [0.0; 2],
            tyre,
            road: RoadPoint::default(),
            force: 0.0,
        })
    }

    /// As [`QuarterCar::new`] with the full-memory [`L1Caputo`] operator.
    pub fn with_l1(params: QuarterCarParams, h: f64) -> Result<Self, ParamError> {
        Self::new(params, h, |p| Ok(Box::new(L1Caputo::new(p)) as Box<dyn FractionalOperator>))
    }

    /// Advances one tick: road at t_i (`start`) and t_{i+1} (`end`), Hermite-interpolated
    /// between; actuator force `force` (N) held over the tick.
    pub fn step(&mut self, start: RoadPoint, end: RoadPoint, force: f64) {
        let h = self.step_s;
        let p = self.params;
        if !self.tyre.started() {
            let x = self.state;
            let acc = p.accelerations(&x, 0.0, start.u, force);
            self.tyre.start(Sample { value: x[1] - start.u, rate: x[3] - start.du, accel: acc[1] });
            self.accel = p.accelerations(&x, self.tyre.current(), start.u, force);
        }
        let tyre = &self.tyre;
        let x1 = rk4_step(h, &self.state, |theta, x| {
            let road = hermite(start, end, h, theta);
            let d = tyre.stage(theta, x[1] - road.u, x[3] - road.du);
            let acc = p.accelerations(x, d, road.u, force);
            [x[2], x[3], acc[0], acc[1]]
        });
        let (w, dw) = (x1[1] - end.u, x1[3] - end.du);
        let d = self.tyre.at_end(w, dw);
        let acc = p.accelerations(&x1, d, end.u, force);
        let ddu = hermite_accel_at_end(start, end, h);
        self.tyre.commit(Sample { value: w, rate: dw, accel: acc[1] - ddu }, d);
        self.state = x1;
        self.accel = acc;
        self.road = end;
        self.force = force;
        self.steps += 1;
    }

    /// State [z_s, z_u, ż_s, ż_u] (m, m/s).
    pub fn state(&self) -> [f64; 4] {
        self.state
    }

    /// Sprung-mass acceleration z̈_s (m/s²) at the committed point.
    pub fn sprung_accel(&self) -> f64 {
        self.accel[0]
    }

    /// Road at the committed point.
    pub fn road(&self) -> RoadPoint {
        self.road
    }

    /// Actuator force of the last tick (N).
    pub fn force(&self) -> f64 {
        self.force
    }

    /// Simulation time of the state, steps·h (s).
    pub fn time_s(&self) -> f64 {
        self.steps as f64 * self.step_s
    }

    /// The parameters.
    pub fn params(&self) -> &QuarterCarParams {
        &self.params
    }

    /// Bytes held by the model and its operator (heap included).
    pub fn memory_bytes(&self) -> usize {
        core::mem::size_of::<Self>() + self.tyre.memory_bytes()
    }
}

impl Model for QuarterCar {
    type Params = QuarterCarParams;
    const NAME: &'static str = OWNER;
    const HAS_ROAD: bool = true;
    const INPUTS: usize = 1;
    const OUTPUTS: &'static [&'static str] = &["z_s", "z_u", "dz_s", "dz_u", "ddz_s", "u", "f"];
    const STATE_LEN: usize = 4;

    fn validate(params: &QuarterCarParams, _step_s: f64) -> Result<(), ParamError> {
        params.validate()
    }

    fn build(params: &QuarterCarParams, ctx: &BuildContext) -> Result<Self, ParamError> {
        Self::new(*params, ctx.step_s, |p| ctx.operator(p))
    }

    fn step(&mut self, inputs: &TickInputs) -> Result<(), ParamError> {
        QuarterCar::step(self, inputs.road_start[0], inputs.road_end[0], inputs.forces[0]);
        Ok(())
    }

    fn outputs(&self, out: &mut [f64]) {
        out[..4].copy_from_slice(&self.state);
        out[4..7].copy_from_slice(&[self.accel[0], self.road.u, self.force]);
    }

    fn memory(params: &QuarterCarParams, ctx: &BuildContext) -> FractionalMemory {
        operator_memory(params.alpha, ctx)
    }
}
