//! ROS 2 parameters of a node: the six `rcl_interfaces` parameter services of ros2-client
//! (`get_parameters`, `set_parameters`, `list_parameters`, …, under the node's name), so
//! `ros2 param list/get/set` and any DDS client change them while the node runs.
//!
//! The node declares its parameters with their start-up values, a `check` that accepts or
//! refuses a new value (its reason is the `SetParametersResult.reason` the client sees) and an
//! `apply` that hands an accepted value to the node's loop, which applies it at a tick boundary.
//! Both run on the spinner thread, never on the node's loop. Only doubles and double arrays are
//! offered: a value of another type (`ros2 param set … 40` is an integer; write `40.0`) is
//! refused by ros2-client before `check` sees it.

use std::sync::{Arc, Mutex, PoisonError};

use crossbeam_channel::{Receiver, Sender};
use ros2_client::ParameterValue;

/// Changes accepted but not yet taken by a node's loop, at most (a client faster than the ticks
/// is told to wait).
pub const PENDING_CHANGES: usize = 64;

/// A parameter value a fracsim node offers.
#[derive(Debug, Clone, PartialEq)]
pub enum ParamValue {
    /// A double (`rcl_interfaces/ParameterType` 3).
    Double(f64),
    /// A double array (`rcl_interfaces/ParameterType` 8).
    DoubleArray(Vec<f64>),
}

impl ParamValue {
    /// The value as numbers: one for a double.
    pub fn numbers(&self) -> Vec<f64> {
        match self {
            Self::Double(x) => vec![*x],
            Self::DoubleArray(v) => v.clone(),
        }
    }

    /// The value in TOML syntax (`40.0`, `[-1.0, -2.0]`), as `--set section.key=value` takes it.
    pub fn to_toml(&self) -> String {
        let number = |x: &f64| format!("{x:?}");
        match self {
            Self::Double(x) => number(x),
            Self::DoubleArray(v) => format!("[{}]", v.iter().map(number).collect::<Vec<_>>().join(", ")),
        }
    }

    pub(crate) fn to_ros(&self) -> ParameterValue {
        match self {
            Self::Double(x) => ParameterValue::Double(*x),
            Self::DoubleArray(v) => ParameterValue::DoubleArray(v.clone()),
        }
    }

    pub(crate) fn from_ros(value: &ParameterValue) -> Result<Self, String> {
        match value {
            ParameterValue::Double(x) => Ok(Self::Double(*x)),
            ParameterValue::DoubleArray(v) => Ok(Self::DoubleArray(v.clone())),
            ParameterValue::NotSet => Err("a fracsim parameter cannot be deleted".into()),
            other => Err(format!("must be a double or a double array, not {:?}", other.to_parameter_type())),
        }
    }
}

/// A check or an action on one parameter's new value: `Err(reason)` refuses it.
pub type ParamFn = dyn Fn(&str, &ParamValue) -> Result<(), String> + Send + Sync;

/// The parameters a node offers over ROS 2.
pub struct NodeParameters {
    /// Each parameter's name (as `ros2 param` shows it) and start-up value.
    pub declared: Vec<(String, ParamValue)>,
    /// Accepts or refuses a new value (no side effect).
    pub check: Box<ParamFn>,
    /// Takes an accepted value (hands it to the node's loop). Also called once per declared
    /// parameter with its start-up value when the node is created.
    pub apply: Box<ParamFn>,
}

impl std::fmt::Debug for NodeParameters {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("NodeParameters").field("declared", &self.declared).finish_non_exhaustive()
    }
}

impl NodeParameters {
    /// ros2-client's node options with the parameter services on and these parameters.
    pub(crate) fn into_options(self, options: ros2_client::NodeOptions) -> ros2_client::NodeOptions {
        let mut options = options.start_parameter_services(true);
        for (name, value) in &self.declared {
            options = options.declare_parameter(name, value.to_ros());
        }
        let (check, apply) = (self.check, self.apply);
        options
            .parameter_validator(Box::new(move |name, value| check(name, &ParamValue::from_ros(value)?)))
            .parameter_set_action(Box::new(move |name, value| apply(name, &ParamValue::from_ros(value)?)))
    }
}

/// An accepted change, with what the node built from it.
#[derive(Debug)]
pub struct Accepted<T> {
    /// The parameter.
    pub name: String,
    /// Its new value.
    pub value: ParamValue,
    /// What the node's loop takes (a designed law, a built road profile).
    pub built: T,
}

/// Parameters whose changes reach the node's loop through a bounded channel. `rebuild(current,
/// name, value)` returns the node's settings with the change and what the loop takes, or the
/// reason for a refusal; it checks a value (nothing kept) and applies it (the settings kept for
/// the next change, the result sent). A name not in `declared` is refused before `rebuild`.
/// The receiver first gets the start-up values.
pub fn parameters_with_changes<S, T, F>(
    declared: Vec<(String, ParamValue)>,
    settings: S,
    rebuild: F,
) -> (NodeParameters, Receiver<Accepted<T>>)
where
    S: Clone + Send + 'static,
    T: Send + 'static,
    F: Fn(&S, &str, &ParamValue) -> Result<(S, T), String> + Send + Sync + 'static,
{
    let (tx, rx): (Sender<Accepted<T>>, _) = crossbeam_channel::bounded(PENDING_CHANGES);
    let current = Arc::new(Mutex::new(settings));
    // Only a declared name is rebuilt (ros2-client refuses the others first; this holds for
    // direct callers too).
    let names: Vec<String> = declared.iter().map(|(n, _)| n.clone()).collect();
    let rebuild = Arc::new(move |now: &S, name: &str, value: &ParamValue| {
        if !names.iter().any(|n| n == name) {
            return Err(format!("no parameter {name}"));
        }
        rebuild(now, name, value)
    });
    let (for_check, rebuild_for_check) = (Arc::clone(&current), Arc::clone(&rebuild));
    let check = move |name: &str, value: &ParamValue| {
        let now = for_check.lock().unwrap_or_else(PoisonError::into_inner).clone();
        rebuild_for_check(&now, name, value).map(drop)
    };
    let apply = move |name: &str, value: &ParamValue| {
        let mut now = current.lock().unwrap_or_else(PoisonError::into_inner);
        let (changed, built) = rebuild(&now, name, value)?;
        tx.try_send(Accepted { name: name.to_string(), value: value.clone(), built })
            .map_err(|_| format!("{PENDING_CHANGES} changes are already waiting for the next tick"))?;
        *now = changed;
        Ok(())
    };
    (NodeParameters { declared, check: Box::new(check), apply: Box::new(apply) }, rx)
}
