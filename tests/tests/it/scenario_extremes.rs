//! Every numeric field of every model's scenario, set to the values a user (or a typo) will
//! one day give — NaN, ±∞, ±1e308, ±1e300, ±1e-300, the smallest subnormal, 0, −1, i64::MAX —
//! through `--set` as run.sh passes it: loading either refuses it with the field named, or the
//! scenario is valid and every node's `--check` (run here in process, as the binaries run it)
//! either accepts or refuses it. Nothing panics, and NaN or ±∞ is never accepted in a field the run uses.
//! Stricter for the far-out values ±1e300 and 1e-300 ([`FAR_OUT`]) of the float fields: a
//! refusal, at load or by any node, is about the field set (`[section] field = value: …`), and
//! ±1e300 is never accepted in a field the run uses (but for [`may_accept_huge`]'s).

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;

use fracsim_scenario::{NodeKind, Scenario};
use fracsim_tests::graph::repo_root;
use toml::Value;

/// One scenario per model (and per controller law), so every section is present somewhere.
pub(crate) const SCENARIOS: [&str; 7] = [
    "half-car",
    "quarter-car-active",
    "msd-state-feedback",
    "msd-pid",
    "vdp",
    "third-order",
    "bagley-torvik",
];
/// The float values tried in every float field (TOML syntax): NaN, ±∞, ±1e308 (near the
/// largest double), ±1e300 (huge but with headroom, so products overflow later), ±1e-300 (tiny
/// but normal, so quotients overflow), the smallest subnormal, 0 and −1.
const FLOATS: [&str; 12] = [
    "nan", "inf", "-inf", "1e308", "-1e308", "1e300", "-1e300", "1e-300", "-1e-300", "5e-324", "0.0", "-1.0",
];
/// The integer values tried in every integer field.
const INTEGERS: [&str; 3] = ["0", "-1", "9223372036854775807"];

/// `(path, literal, extreme)` for every override to try: each numeric leaf with each extreme;
/// inside an array, the array with one element replaced by the extreme.
fn overrides(prefix: &str, value: &Value, out: &mut Vec<(String, String, &'static str)>) {
    let extremes = |v: &Value| -> &'static [&'static str] {
        match v {
            Value::Float(_) => &FLOATS,
            Value::Integer(_) => &INTEGERS,
            _ => &[],
        }
    };
    match value {
        Value::Table(t) => {
            for (k, v) in t {
                let path = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
                overrides(&path, v, out);
            }
        }
        Value::Array(items) => {
            for (i, item) in items.iter().enumerate() {
                for x in extremes(item) {
                    let parts: Vec<String> = items
                        .iter()
                        .enumerate()
                        .map(|(j, v)| if j == i { x.to_string() } else { v.to_string() })
                        .collect();
                    out.push((prefix.to_string(), format!("[{}]", parts.join(", ")), *x));
                }
            }
        }
        v => out.extend(extremes(v).iter().map(|x| (prefix.to_string(), x.to_string(), *x))),
    }
}

/// Model sections of `[sim]`, with the fields beside them that belong to one model.
/// The model owning a `[sim.<section>]`: each model's own section, and the VdP's DAC.
fn model_of_section(section: &str) -> Option<&'static str> {
    if section == "dac" {
        return Some("vdp");
    }
    fracsim_scenario::ModelKind::ALL.iter().map(|m| m.name()).find(|name| *name == section)
}

/// Whether the run of the scenario `tree` uses `field` (sections of other models, road
/// profiles, controller laws or reference kinds are carried with their defaults but unused,
/// and so not validated).
pub(crate) fn in_use(tree: &Value, field: &str) -> bool {
    let at = |path: &[&str]| {
        path.iter().try_fold(tree, |v, k| v.get(*k)).and_then(Value::as_str).unwrap_or("").to_string()
    };
    let parts: Vec<&str> = field.split('.').collect();
    match parts.as_slice() {
        ["sim", section, _, ..] | ["sim", section] => {
            let owner = model_of_section(section);
            owner.is_none_or(|m| m == at(&["sim", "model"]))
        }
        ["road", rest @ ..] => {
            let vehicle = ["half_car", "quarter_car"].contains(&at(&["sim", "model"]).as_str());
            let profile = at(&["road", "profile"]);
            vehicle && (rest.len() < 2 || rest[0] == profile)
        }
        ["controller", "pid", ..] => at(&["controller", "mode"]) == "pid",
        // Faults act on an input the graph has (the state: one a controller reads).
        ["faults", input, ..] => match *input {
            "road" => ["half_car", "quarter_car"].contains(&at(&["sim", "model"]).as_str()),
            "command" | "state" => !["", "none"].contains(&at(&["controller", "mode"]).as_str()),
            _ => true,
        },
        ["controller", "reference", "period_s"] => at(&["controller", "reference", "kind"]) == "square",
        _ => true,
    }
}

/// Every node's `--check` of `scenario`, or the first refusal.
pub(crate) fn check_every_node(scenario: &Scenario) -> Result<(), String> {
    for node in scenario.nodes() {
        let refused = match node {
            NodeKind::Sim => fracsim_sim::check(scenario).err().map(|e| e.to_string()),
            NodeKind::Road => fracsim_road::check(scenario).err().map(|e| e.to_string()),
            NodeKind::Controller => fracsim_controller::check(scenario).err().map(|e| e.to_string()),
            NodeKind::Recorder => fracsim_recorder::check(scenario).err().map(|e| e.to_string()),
            NodeKind::Foxglove => fracsim_foxglove::check(scenario).err().map(|e| e.to_string()),
        };
        if let Some(why) = refused {
            return Err(format!("{}: {why}", node.name()));
        }
    }
    Ok(())
}

/// The values a float field must refuse naming itself, if it refuses them at all: far too large
/// either way, and far too small (a typo's exponent). Every physical parameter and design input
/// has a documented range (`fracsim_dynamics::ranges`) that refuses ±1e300, and 1e-300 unless 0
/// is in it (a stiffness, a damping, a forcing frequency, a Q weight: 1e-300 is as good as 0 and
/// may be accepted), so the error a user reads names the field they set, not a design step
/// downstream of it (an LQR on a plant of 1e300 kg fails "not stabilisable"). Integer fields
/// (seeds, counts, sizes, timeouts) get [`INTEGERS`] instead and only the rule for all values.
const FAR_OUT: [&str; 3] = ["1e300", "-1e300", "1e-300"];

/// Why `field` (in use) may accept ±1e300, or `None` if it must refuse it. Every other float
/// field a run uses is a physical quantity, a design input, a time or a rate with a bounded
/// range.
fn may_accept_huge(field: &str) -> Option<&'static str> {
    match field {
        // The divergence guard's threshold, not a physical quantity: 1e300 is a user's way of
        // saying "never stop", and the guard still stops on NaN and ±inf.
        "sim.state_bound" => Some("a guard threshold; huge means off"),
        _ => None,
    }
}

#[test]
fn extreme_values_in_every_numeric_field_are_refused_or_run_and_never_panic() {
    let out_dir = std::env::temp_dir().join(format!("fracsim-extremes-{}", std::process::id()));
    let out = format!("recorder.out={:?}", out_dir.join("x.mcap").display().to_string());
    let (mut tried, mut refused_at_load, mut refused_by_a_node, mut accepted) = (0, 0, 0, 0);
    let mut panics = Vec::new();
    let mut non_finite_accepted = Vec::new();
    let mut non_finite_in_use = 0;
    // Far-out values refused with another field's name, and ±1e300 accepted in a field in use.
    let (mut far_out_refused, mut wrong_field, mut huge_accepted) = (0, Vec::new(), Vec::new());
    for name in SCENARIOS {
        let path: PathBuf = repo_root().join("launch-scripts/scenarios").join(format!("{name}.toml"));
        let base = Scenario::load(&path, std::slice::from_ref(&out)).unwrap();
        let tree = Value::try_from(&base).unwrap();
        let mut cases = Vec::new();
        overrides("", &tree, &mut cases);
        assert!(cases.len() > 100, "{name}: only {} overrides", cases.len());
        for (field, literal, extreme) in cases {
            tried += 1;
            let non_finite = ["nan", "inf"].iter().any(|x| literal.contains(x));
            let used = in_use(&tree, &field);
            if non_finite && used {
                non_finite_in_use += 1;
            }
            let set = format!("{field}={literal}");
            let outcome = catch_unwind(AssertUnwindSafe(|| {
                Scenario::load(&path, &[out.clone(), set.clone()]).map(|s| check_every_node(&s))
            }));
            let leaf = field.rsplit('.').next().unwrap_or(&field);
            let far_out = FAR_OUT.contains(&extreme);
            let refusal = match outcome {
                Err(_) => {
                    panics.push(format!("{name}: --set {set}"));
                    None
                }
                Ok(Err(e)) => {
                    refused_at_load += 1;
                    let text = e.to_string();
                    assert!(
                        text.contains(leaf),
                        "{name}: --set {set}: the error does not name {leaf}: {text}"
                    );
                    Some(text)
                }
                Ok(Ok(Err(why))) => {
                    refused_by_a_node += 1;
                    Some(why)
                }
                Ok(Ok(Ok(()))) => {
                    accepted += 1;
                    if non_finite && used {
                        non_finite_accepted.push(format!("{name}: --set {set}"));
                    }
                    if far_out && extreme != "1e-300" && used && may_accept_huge(&field).is_none() {
                        huge_accepted.push(format!("{name}: --set {set}"));
                    }
                    None
                }
            };
            // Named as the refusal's subject, `[section] leaf = value: why`: not merely
            // mentioned (a design failure listing the plant's parameters mentions them all).
            if let Some(text) = refusal.filter(|_| far_out) {
                far_out_refused += 1;
                if !text.contains(&format!("{leaf} = ")) {
                    wrong_field.push(format!("{name}: --set {set}: is not about {leaf}: {text}"));
                }
            }
        }
    }
    let _ = std::fs::remove_dir_all(&out_dir);
    eprintln!(
        "{tried} overrides: {refused_at_load} refused at load, {refused_by_a_node} by a node's check, {accepted} \
         accepted; {non_finite_in_use} NaN/±inf in fields the run uses; {far_out_refused} of ±1e300/1e-300 \
         refused, {} naming another field",
        wrong_field.len()
    );
    // The fields in use are found (the model, road profile and law names are read right).
    assert!(non_finite_in_use > 300, "only {non_finite_in_use} NaN/±inf overrides in fields in use");
    assert!(panics.is_empty(), "panicked on {} of {tried}:\n{}", panics.len(), panics.join("\n"));
    assert!(
        non_finite_accepted.is_empty(),
        "NaN or ±inf accepted in a field the run uses:\n{}",
        non_finite_accepted.join("\n")
    );
    assert!(
        wrong_field.is_empty() && huge_accepted.is_empty(),
        "{} far-out values refused naming another field:\n{}\n\
         {} values of ±1e300 accepted in a field the run uses (give it a range):\n{}",
        wrong_field.len(),
        wrong_field.join("\n"),
        huge_accepted.len(),
        huge_accepted.join("\n")
    );
    // Each scenario carries every model's section; most fields are another model's.
    assert!(refused_at_load > tried / 5, "too few refused: {refused_at_load} of {tried}");
}
