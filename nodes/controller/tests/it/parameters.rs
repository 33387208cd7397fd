//! The controller's ROS 2 parameters, without ROS 2: which law offers which parameter, a change
//! checked and designed as the file's value would be, and a PID retuned without a jump.

use std::path::Path;

use fracsim_controller::parameters::{declared, parameters};
use fracsim_controller::ControlLaw;
use fracsim_scenario::Scenario;
use fracsim_transport::ros2::ParamValue;

fn scenario(body: &str) -> Scenario {
    let text = format!("[scenario]\nname = \"par\"\nduration_s = 1.0\n{body}");
    Scenario::from_toml_str(&text, Path::new("par.toml"), &[]).unwrap()
}

fn names(s: &Scenario) -> Vec<String> {
    declared(s).into_iter().map(|(n, _)| n).collect()
}

#[test]
fn each_law_offers_its_own_design_parameters() {
    let ackermann =
        scenario("[sim]\nmodel = \"msd\"\n[controller]\nmode = \"state_feedback\"\npoles = [-10.0, -10.0]\n");
    assert_eq!(names(&ackermann), ["poles", "poles_im"]);
    let lqr = scenario("[sim]\nmodel = \"quarter_car\"\n[controller]\nmode = \"state_feedback\"\n");
    assert_eq!(names(&lqr), ["lqr_q", "lqr_r"]);
    // Two actuators: poles given with the default design still mean LQR (Ackermann is single-input).
    let half = scenario("[sim]\nmodel = \"half_car\"\n[controller]\nmode = \"state_feedback\"\n");
    assert_eq!(names(&half), ["lqr_q", "lqr_r"]);
    let pid = scenario("[sim]\nmodel = \"msd\"\n[controller]\nmode = \"pid\"\n");
    assert_eq!(names(&pid), ["pid.kp", "pid.ki", "pid.kd"]);
    let open = scenario("[sim]\nmodel = \"msd\"\n[controller]\nmode = \"open_loop\"\n");
    assert!(names(&open).is_empty());
}

#[test]
fn a_change_is_checked_designed_and_handed_to_the_loop_and_a_refusal_changes_nothing() {
    let s =
        scenario("[sim]\nmodel = \"msd\"\n[controller]\nmode = \"state_feedback\"\npoles = [-10.0, -10.0]\n");
    let (params, changes) = parameters(&s);
    let poles = ParamValue::DoubleArray(vec![-4.0, -6.0]);
    (params.check)("poles", &poles).unwrap();
    assert!(changes.try_recv().is_err(), "a check hands nothing over");
    let why = (params.check)("poles", &ParamValue::DoubleArray(vec![-4.0])).unwrap_err();
    assert!(why.contains("poles"), "{why}");
    assert!((params.check)("lqr_q", &poles).unwrap_err().contains("no parameter lqr_q"));
    // Imaginary parts without conjugate partners: the message shows poles_im's own value.
    let lonely = (params.check)("poles_im", &ParamValue::DoubleArray(vec![1.0, 1.0])).unwrap_err();
    assert!(lonely.contains("poles_im = [1.0, 1.0]"), "{lonely}");
    (params.apply)("poles", &poles).unwrap();
    let change = changes.try_recv().unwrap();
    let k: Vec<f64> = change.built.gains().unwrap().k.iter().copied().collect();
    // m = 1, k = 1, d = 2: K = [m p1 p2 − k, −m (p1 + p2) − d].
    assert!((k[0] - 23.0).abs() < 1e-9 && (k[1] - 8.0).abs() < 1e-9, "{k:?}");
    // The next change starts from the last: poles −5, −5, then their imaginary parts ±1.
    (params.apply)("poles", &ParamValue::DoubleArray(vec![-5.0, -5.0])).unwrap();
    let _ = changes.try_recv().unwrap();
    (params.apply)("poles_im", &ParamValue::DoubleArray(vec![1.0, -1.0])).unwrap();
    let law = changes.try_recv().unwrap().built;
    let mut got: Vec<(f64, f64)> =
        law.gains().unwrap().closed_loop_poles.iter().map(|p| (p.re, p.im)).collect();
    got.sort_by(|a, b| a.1.total_cmp(&b.1));
    assert!(
        got.iter()
            .zip([(-5.0, -1.0), (-5.0, 1.0)])
            .all(|(g, w)| (g.0 - w.0).abs() < 1e-9 && (g.1 - w.1).abs() < 1e-9),
        "{got:?}"
    );
}

#[test]
fn a_pid_retuned_while_running_keeps_its_integral() {
    let s = scenario("[sim]\nmodel = \"msd\"\n[controller]\nmode = \"pid\"\n");
    let mut law = fracsim_controller::design(&s).unwrap();
    for _ in 0..100 {
        law.command(&[0.0, 0.0], 1.0).unwrap();
    }
    let integral = |law: &ControlLaw| match law {
        ControlLaw::Pid { pid, .. } => (pid.integral(), pid.params().ki),
        _ => panic!("not a PID"),
    };
    let (before, _) = integral(&law);
    assert!(before > 0.0);
    let retuned = fracsim_controller::design(&s.with_set("controller.pid.kp", "20.0").unwrap()).unwrap();
    law.adopt(retuned);
    let (after, _) = integral(&law);
    assert_eq!(after, before, "the integral carries over");
    let ControlLaw::Pid { pid, .. } = &law else { panic!() };
    assert_eq!(pid.params().kp, 20.0);
}
