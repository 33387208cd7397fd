//! Parameter validation errors shared by every model, operator and design routine.

/// A parameter that failed validation: which parameter set, which field, its value and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{owner}.{field} = {}: {reason}", number_text(.value))]
pub struct ParamError {
    /// The parameter set (model, operator or design) the field belongs to, e.g. `half_car`.
    pub owner: &'static str,
    /// The field name as it appears in configuration, e.g. `m1`.
    pub field: &'static str,
    /// The rejected value.
    pub value: f64,
    /// What the value must satisfy, e.g. `must be > 0` (built at run time where it names a
    /// value of its own, e.g. the tick a step must equal).
    pub reason: std::borrow::Cow<'static, str>,
}

/// `value` as a person would write it: plain for everyday magnitudes, in exponent form for tiny
/// or huge ones (`1e-310`, not three hundred digits).
pub fn number_text(value: &f64) -> String {
    let magnitude = value.abs();
    if magnitude != 0.0 && magnitude.is_finite() && !(1e-4..1e15).contains(&magnitude) {
        format!("{value:e}")
    } else {
        value.to_string()
    }
}

impl ParamError {
    /// Builds an error for `owner.field = value`.
    pub fn new(
        owner: &'static str,
        field: &'static str,
        value: f64,
        reason: impl Into<std::borrow::Cow<'static, str>>,
    ) -> Self {
        Self { owner, field, value, reason: reason.into() }
    }
}

/// Requires a finite value.
pub fn require_finite(owner: &'static str, field: &'static str, value: f64) -> Result<f64, ParamError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(ParamError::new(owner, field, value, "must be finite"))
    }
}

/// Requires a finite value `> 0`.
pub fn require_positive(owner: &'static str, field: &'static str, value: f64) -> Result<f64, ParamError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(ParamError::new(owner, field, value, "must be finite and > 0"))
    }
}

/// Requires a finite value `>= 0`.
pub fn require_non_negative(owner: &'static str, field: &'static str, value: f64) -> Result<f64, ParamError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(ParamError::new(owner, field, value, "must be finite and >= 0"))
    }
}

/// Requires a value strictly inside `(0, 1)` — the admissible fractional orders.
pub fn require_fractional_order(
    owner: &'static str,
    field: &'static str,
    value: f64,
) -> Result<f64, ParamError> {
    if value.is_finite() && value > 0.0 && value < 1.0 {
        Ok(value)
    } else {
        Err(ParamError::new(owner, field, value, "must be in (0, 1)"))
    }
}
