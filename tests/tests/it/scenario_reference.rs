//! docs/scenario-reference.md, generated from the code: every field a scenario file can set,
//! with its TOML type, its default (what a file that leaves it out gets), and the range in the
//! validator's own words — what loading and every node's `--check` answer when the field is set
//! far too large and far too small, on a scenario that uses it. The test regenerates the file
//! and fails when the committed one differs (`FRACSIM_UPDATE_REFERENCE=1` rewrites it), and
//! fails when a size, queue, timeout, duration, rate or tolerance accepts any value.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use fracsim_scenario::Scenario;
use fracsim_tests::graph::repo_root;
use toml::Value;

use crate::scenario_extremes::{check_every_node, in_use, SCENARIOS};

/// A scenario file that sets only what has no default.
const MINIMAL: &str = "[scenario]\nname = \"reference\"\nduration_s = 1.0\n";
/// The generated file.
const REFERENCE: &str = "docs/scenario-reference.md";

/// Leaf fields (scalars and arrays) of `value`, by dotted path.
fn leaves(prefix: &str, value: &Value, out: &mut Vec<(String, Value)>) {
    match value {
        Value::Table(t) => {
            for (k, v) in t {
                let path = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
                leaves(&path, v, out);
            }
        }
        v => out.push((prefix.to_string(), v.clone())),
    }
}

fn type_name(v: &Value) -> String {
    match v {
        Value::Float(_) => "float".into(),
        Value::Integer(_) => "integer".into(),
        Value::String(_) => "string".into(),
        Value::Boolean(_) => "boolean".into(),
        Value::Array(items) => match items.first() {
            Some(first) => format!("array of {}", type_name(first)),
            None => "array".into(),
        },
        _ => "table".into(),
    }
}

/// The value set for "far too large" and "far too small", as TOML literals.
fn probes(field: &str, default: &Value) -> Option<(String, String)> {
    let array = |items: &[Value], x: &str| {
        let rest: Vec<String> = items.iter().skip(1).map(Value::to_string).collect();
        format!("[{}]", [x.to_string()].into_iter().chain(rest).collect::<Vec<_>>().join(", "))
    };
    match default {
        Value::Float(_) => Some(("1e300".into(), "-1e300".into())),
        Value::Integer(_) => Some(("9223372036854775807".into(), "-1".into())),
        Value::Array(items) if matches!(items.first(), Some(Value::Float(_))) => {
            Some((array(items, "1e300"), array(items, "-1e300")))
        }
        Value::Array(items)
            if matches!(items.first(), Some(Value::Integer(_))) || field.ends_with("affinity") =>
        {
            Some((array(items, "9223372036854775807"), array(items, "-1")))
        }
        Value::Array(items)
            if items.is_empty() && !field.ends_with("topics") && !field.ends_with("transports") =>
        {
            Some(("[1e300]".into(), "[-1e300]".into()))
        }
        Value::String(_) => Some(("\"?\"".into(), String::new())),
        _ => None,
    }
}

/// Overrides beside the field that make a run use it (a road profile, a reference kind).
fn selectors(field: &str) -> Vec<String> {
    let parts: Vec<&str> = field.split('.').collect();
    match parts.as_slice() {
        ["road", profile, _] => vec![format!("road.profile=\"{profile}\"")],
        ["controller", "reference", "period_s"] => vec!["controller.reference.kind=\"square\"".into()],
        ["controller", "lqr_q" | "lqr_r"] => vec!["controller.design=\"lqr\"".into()],
        _ => Vec::new(),
    }
}

/// The first scenario (with the selectors applied) whose run uses `field`.
fn base_using(field: &str, out: &str) -> Option<(PathBuf, Vec<String>)> {
    let extra: Vec<String> = [out.to_string()].into_iter().chain(selectors(field)).collect();
    // A controller's fields on a scenario with a controller.
    let order: Vec<&str> = if field.starts_with("controller") {
        ["msd-state-feedback", "msd-pid"].into_iter().chain(SCENARIOS).collect()
    } else {
        SCENARIOS.to_vec()
    };
    order.into_iter().find_map(|name| {
        let path = repo_root().join("launch-scripts/scenarios").join(format!("{name}.toml"));
        let tree = Value::try_from(Scenario::load(&path, &extra).ok()?).ok()?;
        in_use(&tree, field).then(|| (path, extra.clone()))
    })
}

/// What loading and the nodes' checks say of `field = literal` (`None`: accepted).
fn verdict(path: &Path, extra: &[String], field: &str, literal: &str) -> Option<String> {
    let set = [extra, &[format!("{field}={literal}")]].concat();
    let text = match Scenario::load(path, &set) {
        Err(e) => e.to_string(),
        Ok(s) => check_every_node(&s).err()?,
    };
    // "…: [sim] rate_hz = 1e300: must be in (0, 100000]" → "must be in (0, 100000]".
    let reason = text.rsplit_once(": ").map_or(text.as_str(), |(_, r)| r).trim();
    Some(reason.replace('|', "\\|").replace('\n', " "))
}

/// Fields whose kind must be bounded above (sizes, queues, timeouts, durations, rates, the
/// kernel tolerance). Physical parameters are bounded too, by their ranges
/// (`fracsim_dynamics::ranges`); scenario_extremes checks that ±1e300 is refused there.
fn must_be_bounded(field: &str) -> bool {
    let leaf = field.rsplit('.').next().unwrap_or(field);
    let suffix = ["_ms", "_us", "_s", "_hz", "_bytes", "_ticks"].iter().any(|k| leaf.ends_with(k));
    let word =
        ["queue", "capacity", "harmonics", "buffers", "depth", "ports"].iter().any(|k| leaf.contains(k));
    suffix || word || field == "sim.soe.epsilon"
}

fn generate() -> (String, Vec<String>) {
    let out_dir = std::env::temp_dir().join(format!("fracsim-reference-{}", std::process::id()));
    let out = format!("recorder.out={:?}", out_dir.join("x.mcap").display().to_string());
    let minimal = Scenario::from_toml_str(MINIMAL, &PathBuf::from("minimal.toml"), &[]).unwrap();
    let mut fields = Vec::new();
    leaves("", &Value::try_from(&minimal).unwrap(), &mut fields);
    // One table per section: a section's own fields before its subsections'.
    fields.sort_by(|(a, _), (b, _)| {
        let split = |f: &str| {
            f.rsplit_once('.').map_or((String::new(), f.to_string()), |(p, l)| (p.into(), l.into()))
        };
        split(a).cmp(&split(b))
    });
    let mut doc = String::from(
        "# Scenario reference\n\n\
         Every field a scenario file (or `--set section.field=value`) can set. Generated from the code by\n\
         `tests/tests/it/scenario_reference.rs`; do not edit by hand: `FRACSIM_UPDATE_REFERENCE=1\n\
         ./launch-scripts/test.sh -E 'test(scenario_reference)'` rewrites it, and the test command fails\n\
         while it is out of date.\n\n\
         - **default**: what a file that leaves the field out gets.\n\
         - **far too large / far too small**: what loading and every node's `--check` answer (exit 2,\n  \
         before anything starts) for 1e300 / −1e300 (floats) or 2⁶³−1 / −1 (integers), tried on a\n  \
         scenario that uses the field: the range in the validator's own words. Every physical\n  \
         parameter and design input has a documented range (`fracsim_dynamics::ranges`);\n  \
         \"accepted\" is left for what is not one (a seed, the divergence guard's bound).\n\
         - Sections of a model, road profile or controller law the scenario does not use are carried\n  \
         with their defaults and not validated.\n",
    );
    let mut unbounded = Vec::new();
    let mut section = String::new();
    for (field, default) in &fields {
        let (parent, leaf) = field.rsplit_once('.').unwrap_or(("", field));
        if parent != section {
            section = parent.to_string();
            let _ = write!(
                doc,
                "\n## [{section}]\n\n| field | type | default | far too large (a string: an unknown name) | far too small |\n|---|---|---|---|---|\n"
            );
        }
        let (large, small) = match (probes(field, default), base_using(field, &out)) {
            (Some((hi, lo)), Some((path, extra))) => {
                let hi_verdict = verdict(&path, &extra, field, &hi);
                if hi_verdict.is_none() && must_be_bounded(field) && !matches!(default, Value::String(_)) {
                    unbounded.push(format!("{field} = {hi}"));
                }
                let show = |v: Option<String>| v.unwrap_or_else(|| "accepted".into());
                let lo_verdict =
                    if lo.is_empty() { String::new() } else { show(verdict(&path, &extra, field, &lo)) };
                (show(hi_verdict), lo_verdict)
            }
            (Some(_), None) => ("(not used by any example scenario)".into(), String::new()),
            (None, _) => (String::new(), String::new()),
        };
        let default_text = match default {
            Value::String(s) => format!("`\"{s}\"`"),
            v => format!("`{v}`"),
        };
        let _ = writeln!(doc, "| `{leaf}` | {} | {default_text} | {large} | {small} |", type_name(default));
    }
    let _ = std::fs::remove_dir_all(&out_dir);
    (doc, unbounded)
}

#[test]
fn the_scenario_reference_is_generated_from_the_code_and_every_size_and_time_is_bounded() {
    let (doc, unbounded) = generate();
    let path = repo_root().join(REFERENCE);
    if std::env::var_os("FRACSIM_UPDATE_REFERENCE").is_some() {
        std::fs::write(&path, &doc).unwrap();
    }
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        committed == doc,
        "{REFERENCE} is out of date: FRACSIM_UPDATE_REFERENCE=1 ./launch-scripts/test.sh -E 'test(scenario_reference)'"
    );
    assert!(unbounded.is_empty(), "sizes, times or rates without an upper bound: {unbounded:?}");
}
