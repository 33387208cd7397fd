//! A fractional operator as the models use it inside RK4: D^α of one signal (a tyre deflection
//! w = y_wheel − u, or the third-order oscillator's x) evaluated at the stages without
//! committing, committed once per tick, with the value at the committed point cached.

use crate::error::ParamError;
use crate::fractional::{FractionalOperator, Sample};

/// One signal's fractional operator plus what the models cache between ticks.
#[derive(Debug)]
pub(crate) struct StagedOperator {
    /// The operator D^α applied to the signal.
    op: Box<dyn FractionalOperator>,
    /// D^α f at the last committed point (the θ = 1 value of the previous tick).
    at_committed: f64,
    /// f̈ at the last committed point; stages reuse it for `Sample::accel` (the trapezoid scheme
    /// gives the evaluation point's f̈ zero weight, so the stage value does not matter).
    last_accel: f64,
}

impl StagedOperator {
    /// Wraps `op`, which must run on the model's step `h`; `owner`/`field` name it in errors.
    pub(crate) fn new(
        op: Box<dyn FractionalOperator>,
        h: f64,
        owner: &'static str,
        field: &'static str,
    ) -> Result<Self, ParamError> {
        let step = op.step_size();
        if (step - h).abs() > 1e-12 * h {
            return Err(ParamError::new(owner, field, step, "operator step must equal the model step h"));
        }
        Ok(Self { op, at_committed: 0.0, last_accel: 0.0 })
    }

    /// True once the initial sample has been committed.
    pub(crate) fn started(&self) -> bool {
        !self.op.is_empty()
    }

    /// Commits the first sample (t = 0). D^α there is taken as 0 — the Caputo value for a
    /// smooth f (a Riemann–Liouville operator is singular at t = 0 unless f(0) = 0, and is not
    /// asked to evaluate there).
    pub(crate) fn start(&mut self, sample: Sample) {
        self.op.push(sample);
        self.last_accel = sample.accel;
        self.at_committed = 0.0;
    }

    /// D^α f at t_i + θh for the stage value `value` and rate `rate`.
    pub(crate) fn stage(&self, theta: f64, value: f64, rate: f64) -> f64 {
        self.stage_sample(theta, Sample { value, rate, accel: self.last_accel })
    }

    /// D^α f at t_i + θh for a full stage sample (when f̈ is known at the stage).
    pub(crate) fn stage_sample(&self, theta: f64, sample: Sample) -> f64 {
        if theta == 0.0 {
            self.at_committed
        } else {
            self.op.evaluate(theta, sample)
        }
    }

    /// D^α f at the end of the tick for the final value and rate (before committing).
    pub(crate) fn at_end(&self, value: f64, rate: f64) -> f64 {
        self.stage(1.0, value, rate)
    }

    /// Commits the end-of-tick sample and the D^α value computed for it.
    pub(crate) fn commit(&mut self, sample: Sample, d_alpha: f64) {
        self.op.push(sample);
        self.last_accel = sample.accel;
        self.at_committed = d_alpha;
    }

    /// D^α f at the last committed point.
    pub(crate) fn current(&self) -> f64 {
        self.at_committed
    }

    /// Bytes held by the boxed operator (its struct and heap); the wrapper itself is inline in
    /// the model.
    pub(crate) fn memory_bytes(&self) -> usize {
        self.op.memory_bytes()
    }
}
