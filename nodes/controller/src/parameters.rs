//! The controller's ROS 2 parameters: its gain design, changeable while it runs.
//!
//! | law | parameters (`ros2 param` names = `[controller]` fields) |
//! |---|---|
//! | state feedback, Ackermann | `poles`, `poles_im` (double arrays) |
//! | state feedback, LQR | `lqr_q`, `lqr_r` (double arrays) |
//! | PID | `pid.kp`, `pid.ki`, `pid.kd` (doubles) |
//!
//! A new value is checked as `--set controller.<name>=<value>` would be at start-up, and the
//! gains are designed again with it ([`design()`]): a refusal (poles that cannot be placed, a
//! negative weight) is the `SetParametersResult.reason` the client gets, and nothing changes.
//! An accepted design goes to the node's loop, which uses it from the next state it answers
//! on: the command of that tick is the first computed with it, and it publishes a
//! [`fracsim_msgs::ParameterChange`] with that tick (and, for state feedback, one named `gains`
//! with the new K, row by row). A PID keeps its integral ([`ControlLaw::adopt`]).

use crossbeam_channel::Receiver;
use fracsim_scenario::{ControllerMode, Scenario};
use fracsim_transport::ros2::{parameters_with_changes, Accepted, NodeParameters, ParamValue};

use crate::design::{design, ControlLaw};

/// An accepted parameter change and the law designed with it (and every change before it).
pub type LawChange = Accepted<ControlLaw>;

/// Whether state feedback is designed by Ackermann (else LQR): as [`design()`] decided.
fn uses_ackermann(scenario: &Scenario) -> bool {
    design(scenario).is_ok_and(|law| law.gains().is_some_and(|g| g.method == "ackermann"))
}

/// The parameters the scenario's law offers, with their configured values.
pub fn declared(scenario: &Scenario) -> Vec<(String, ParamValue)> {
    let c = &scenario.controller;
    let array = |name: &str, v: &[f64]| (name.to_string(), ParamValue::DoubleArray(v.to_vec()));
    let double = |name: &str, x: f64| (name.to_string(), ParamValue::Double(x));
    match c.mode {
        ControllerMode::StateFeedback if uses_ackermann(scenario) => {
            vec![array("poles", &c.poles), array("poles_im", &c.poles_im)]
        }
        ControllerMode::StateFeedback => vec![array("lqr_q", &c.lqr_q), array("lqr_r", &c.lqr_r)],
        ControllerMode::Pid => {
            vec![double("pid.kp", c.pid.kp), double("pid.ki", c.pid.ki), double("pid.kd", c.pid.kd)]
        }
        ControllerMode::None | ControllerMode::Passive | ControllerMode::OpenLoop => Vec::new(),
    }
}

/// `current` with `name` set to `value`, and the law designed from it; `Err` is the reason.
fn redesign(current: &Scenario, name: &str, value: &ParamValue) -> Result<(Scenario, ControlLaw), String> {
    let changed =
        current.with_set(&format!("controller.{name}"), &value.to_toml()).map_err(|e| e.to_string())?;
    let law = design(&changed).map_err(|e| e.to_string())?;
    Ok((changed, law))
}

/// The parameters for the ROS 2 node, and the receiver of the changes it accepts. The
/// receiver first gets the start-up values (the node creates its store with them).
pub fn parameters(scenario: &Scenario) -> (NodeParameters, Receiver<LawChange>) {
    parameters_with_changes(declared(scenario), scenario.clone(), redesign)
}
