//! Reading a scenario: TOML text → table → `--set` overrides → typed [`Scenario`] → validation.

use std::path::Path;

use serde::Deserialize;
use toml::{Table, Value};

use fracsim_transport_config::{
    Delivery, IoxDelivery, TransportConfig, DEFAULT_MAX_PACE_ROS2_QUEUE, DEFAULT_SUBSCRIBER_BUFFER,
};

use crate::sim::Mode;
use crate::{Scenario, ScenarioError};

/// How long the iceoryx2 subscriber queues hold at the run's tick rate unless
/// `transport.iceoryx2.subscriber_buffer` is set (s): the default 64 samples at 1 kHz.
pub const SUBSCRIBER_BUFFER_S: f64 = 0.064;
/// The most samples that scaling gives a queue (64 ms at 64 kHz).
pub const MAX_SCALED_SUBSCRIBER_BUFFER: usize = 4096;

pub(crate) fn load(path: &Path, overrides: &[String]) -> Result<Scenario, ScenarioError> {
    let text = std::fs::read_to_string(path)
        .map_err(|source| ScenarioError::Read { path: path.to_path_buf(), source })?;
    from_str(&text, path, overrides)
}

pub(crate) fn from_str(text: &str, path: &Path, overrides: &[String]) -> Result<Scenario, ScenarioError> {
    let in_file = |e: ScenarioError| ScenarioError::InFile { path: path.to_path_buf(), source: Box::new(e) };
    let mut table: Table = text.parse().map_err(|e: toml::de::Error| ScenarioError::Parse {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    // Whether the file or an override sets these (before overrides seed sections).
    let vdp_step_given = given(&table, overrides, "sim.vdp.h");
    let ros2_queue_given = given(&table, overrides, "transport.ros2.queue");
    let iox_buffer_given = given(&table, overrides, "transport.iceoryx2.subscriber_buffer");
    let defaults = section_defaults();
    for spec in overrides {
        apply_override(&mut table, &defaults, spec).map_err(in_file)?;
    }
    let mut scenario = Scenario::deserialize(Value::Table(table)).map_err(|e| ScenarioError::Parse {
        path: path.to_path_buf(),
        message: e.to_string().trim_end().to_string(),
    })?;
    if !vdp_step_given && scenario.sim.rate_hz > 0.0 {
        // The VdP solver's step is the tick unless the file pins it (then it must agree).
        scenario.sim.vdp.h = scenario.step_s();
    }
    if !ros2_queue_given && scenario.runs_at_max_pace() {
        // A DDS thread that falls behind a pace-max stream for a moment must not drop it.
        scenario.transport.ros2.queue = DEFAULT_MAX_PACE_ROS2_QUEUE;
    }
    if !iox_buffer_given && scenario.sim.rate_hz > 0.0 {
        // The same time of buffering at any rate: 64 samples is 64 ms at 1 kHz; at 10 kHz a
        // real-time recorder that the CPU left for 6.4 ms lost its oldest states (11 670 of
        // 200 001 in one run), none with 640.
        let ticks = (scenario.sim.rate_hz * SUBSCRIBER_BUFFER_S).ceil() as usize;
        scenario.transport.iceoryx2.subscriber_buffer =
            ticks.clamp(DEFAULT_SUBSCRIBER_BUFFER, MAX_SCALED_SUBSCRIBER_BUFFER);
    }
    if scenario.transport.iceoryx2.delivery.is_none() {
        // Lockstep is lossless (no publisher at pace max may outrun the recorder); real time
        // never lets a slow subscriber hold the tick up.
        scenario.transport.iceoryx2.delivery = Some(match scenario.sim.mode {
            Mode::Lockstep => IoxDelivery::Backpressure,
            Mode::Realtime => IoxDelivery::OverwriteOldest,
        });
    }
    scenario.transport.ros2.mirror_every_ticks =
        crate::decimation_ticks(scenario.sim.rate_hz, scenario.transport.ros2.mirror_rate_hz);
    if scenario.transport.ros2.stream_delivery.is_none() {
        // The same over ROS 2: reliable streams in lockstep, where a lost state, road sample
        // or status would stall the graph (DESIGN §6's best-effort in real time).
        scenario.transport.ros2.stream_delivery = Some(match scenario.sim.mode {
            Mode::Lockstep => Delivery::Reliable,
            Mode::Realtime => Delivery::BestEffort,
        });
    }
    scenario.validate().map_err(in_file)?;
    Ok(scenario)
}

/// Whether the dotted `key` is in the file's table or set by one of `overrides`.
fn given(table: &Table, overrides: &[String], key: &str) -> bool {
    lookup(table, key).is_some()
        || overrides.iter().any(|o| o.split_once('=').is_some_and(|(k, _)| k.trim() == key))
}

/// The value at the dotted `key` of `table`, if there is one.
fn lookup<'a>(table: &'a Table, key: &str) -> Option<&'a Value> {
    let mut keys = key.split('.');
    let first = table.get(keys.next()?)?;
    keys.try_fold(first, |value, k| value.as_table()?.get(k))
}

/// The sections' defaults as TOML, where an override finds the rest of a section the file does
/// not have (`--set sim.dac.x.divisor=2` needs `sim.dac.x.offset_v` too).
fn section_defaults() -> Table {
    let mut t = Table::new();
    let mut put = |name: &str, value: Result<Value, toml::ser::Error>| {
        if let Ok(v) = value {
            t.insert(name.to_string(), v);
        }
    };
    put("sim", Value::try_from(crate::SimSection::default()));
    put("road", Value::try_from(crate::RoadSection::default()));
    put("controller", Value::try_from(crate::ControllerSection::default()));
    put("recorder", Value::try_from(crate::RecorderSection::default()));
    put("faults", Value::try_from(crate::FaultsSection::default()));
    put("transport", Value::try_from(TransportConfig::default()));
    t
}

/// Applies `section.key=value` to the table, creating intermediate tables. The value is read as
/// a TOML value (`60`, `"wall"`, `[1, 2]`, `true`); anything that does not parse is a string.
/// A table the file lacks is started from its default in `defaults` (sections, and tables inside
/// them such as `sim.dac.x`, whose fields have no default of their own).
fn apply_override(table: &mut Table, defaults: &Table, spec: &str) -> Result<(), ScenarioError> {
    let bad = |reason: &str| ScenarioError::Override { spec: spec.to_string(), reason: reason.to_string() };
    let (path, raw) = spec.split_once('=').ok_or_else(|| bad("expected section.key=value"))?;
    let keys: Vec<&str> = path.trim().split('.').collect();
    if keys.iter().any(|k| k.is_empty()) {
        return Err(bad("empty key in the dotted path"));
    }
    let raw = raw.trim();
    let value = match format!("v = {raw}").parse::<Table>() {
        Ok(mut t) => t.remove("v").unwrap_or_else(|| Value::String(raw.to_string())),
        Err(_) => Value::String(raw.to_string()),
    };
    let (last, parents) = keys.split_last().ok_or_else(|| bad("expected section.key=value"))?;
    let mut node = table;
    let mut default = Some(defaults);
    for key in parents {
        let default_here = default.and_then(|d| d.get(*key)).and_then(Value::as_table);
        let seed = || Value::Table(default_here.cloned().unwrap_or_default());
        let entry = node.entry(key.to_string()).or_insert_with(seed);
        node = entry.as_table_mut().ok_or_else(|| bad(&format!("`{key}` is a value, not a section")))?;
        default = default_here;
    }
    node.insert(last.to_string(), value);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overrides_parse_toml_values_and_fall_back_to_strings() {
        let mut t: Table = "[road]\nspeed_kmh = 25.0\n".parse().unwrap();
        let none = Table::new();
        apply_override(&mut t, &none, "road.speed_kmh=60").unwrap();
        apply_override(&mut t, &none, "sim.mode=realtime").unwrap();
        apply_override(&mut t, &none, "sim.half_car.alpha = 0.7").unwrap();
        assert_eq!(t["road"]["speed_kmh"].as_integer(), Some(60));
        assert_eq!(t["sim"]["mode"].as_str(), Some("realtime"));
        assert_eq!(t["sim"]["half_car"]["alpha"].as_float(), Some(0.7));
        assert!(apply_override(&mut t, &none, "no_equals").is_err());
        assert!(apply_override(&mut t, &none, "road..x=1").is_err());
        assert!(apply_override(&mut t, &none, "road.speed_kmh.x=1").is_err());
    }

    #[test]
    fn an_override_into_a_section_the_file_lacks_keeps_the_rest_of_its_defaults() {
        let text = "[scenario]\nname = \"t\"\nduration_s = 1.0\n[sim]\nmodel = \"vdp\"\n";
        let s = from_str(text, Path::new("t.toml"), &["sim.dac.y.divisor=12".into()]).unwrap();
        let defaults = fracsim_dynamics::models::dac::DacParams::default();
        assert_eq!(s.sim.dac.y.divisor, 12.0);
        assert_eq!(s.sim.dac.y.offset_v, defaults.y.offset_v);
        assert_eq!(s.sim.dac.x, defaults.x);
        // A seeded section does not pin the VdP step: it stays the tick.
        let s =
            from_str(text, Path::new("t.toml"), &["sim.vdp.mu=2".into(), "sim.rate_hz=500".into()]).unwrap();
        assert_eq!(s.sim.vdp.h, 1.0 / 500.0);
    }

    #[test]
    fn a_run_at_pace_max_gets_the_deeper_ros2_queue_unless_it_sets_one() {
        use fracsim_transport_config::DEFAULT_ROS2_QUEUE;
        let text = |extra: &str| {
            format!("[scenario]\nname = \"t\"\nduration_s = 1.0\n[sim]\nmodel = \"msd\"\n{extra}")
        };
        let queue = |extra: &str, overrides: &[&str]| {
            let overrides: Vec<String> = overrides.iter().map(|o| o.to_string()).collect();
            from_str(&text(extra), Path::new("t.toml"), &overrides).unwrap().transport.ros2.queue
        };
        assert_eq!(queue("", &[]), DEFAULT_MAX_PACE_ROS2_QUEUE, "lockstep at pace max by default");
        assert_eq!(queue("pace = \"wall\"\n", &[]), DEFAULT_ROS2_QUEUE);
        assert_eq!(queue("mode = \"realtime\"\n", &[]), DEFAULT_ROS2_QUEUE);
        assert_eq!(queue("[transport.ros2]\nqueue = 100\n", &[]), 100, "set in the file");
        assert_eq!(queue("", &["transport.ros2.queue=100"]), 100, "set by --set");
        assert_eq!(queue("", &["sim.pace=\"wall\""]), DEFAULT_ROS2_QUEUE);
    }
}
