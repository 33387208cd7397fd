//! The `[faults]` section: faults the sim injects for HIL tests of a controller (and of the
//! rig): a noisy or dropping road sensor, a slow, stuck, saturating or rate-limited actuator,
//! and a noisy, dropping, late or stuck state sensor.
//!
//! ```toml
//! [faults]
//! seed = 7
//! [faults.road]
//! dropout = 0.1          # a tenth of the road samples are discarded: the last one is held
//! [faults.command]
//! delay_ticks = 5        # command k reaches the plant at tick k + 5
//! saturation_n = 800.0   # |force| ≤ 800 N
//! rate_limit_n_per_s = 2e5
//! [faults.state]
//! noise_std = 1e-4       # the controller reads the state with this noise (its own topic)
//! ```
//!
//! Each input's samples go through, in tick order: the delay, the dropout (a discarded sample
//! holds the last applied one), stuck-at, the noise, then (commands) saturation and rate limit.
//! The state goes through the same four on its way to the controller: the sim publishes it as
//! the measured state beside the true one. Randomness comes from `seed`, drawn in tick order,
//! so a lockstep run with faults is as deterministic as one without. In real time the faults
//! act on the sample the transport delivered for the tick.

use fracsim_dynamics::error::number_text;
use serde::{Deserialize, Serialize};

use crate::{ScenarioError, MAX_TIME_S};

/// Largest `delay_ticks`: 10 s at 1 kHz (the sim keeps that many samples).
pub const MAX_FAULT_DELAY_TICKS: u64 = 10_000;
/// Largest `noise_std`, in the input's own units (m, m/s, N): far beyond any road or force here.
pub const MAX_NOISE_STD: f64 = 1e6;
/// Largest `saturation_n` (N).
pub const MAX_SATURATION_N: f64 = 1e9;
/// Largest `rate_limit_n_per_s` (N/s).
pub const MAX_RATE_LIMIT_N_PER_S: f64 = 1e12;

/// Faults on one input of the sim.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct InputFaults {
    /// Standard deviation of the Gaussian noise added to every field of each sample (the
    /// fields' own units); 0 for none.
    pub noise_std: f64,
    /// Probability that a sample is discarded (the last applied one is held instead), in [0, 1).
    pub dropout: f64,
    /// The sample of tick k is applied at tick k + `delay_ticks` (the first ticks hold sample 0).
    pub delay_ticks: u64,
    /// From this simulated time (s) on, the input keeps the value it had then (stuck sensor or
    /// actuator); unset for never.
    pub stuck_at_s: Option<f64>,
}

/// Faults on the commands the sim applies: those of any input, and the actuator's limits.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CommandFaults {
    /// See [`InputFaults::noise_std`] (N).
    pub noise_std: f64,
    /// See [`InputFaults::dropout`].
    pub dropout: f64,
    /// See [`InputFaults::delay_ticks`].
    pub delay_ticks: u64,
    /// See [`InputFaults::stuck_at_s`].
    pub stuck_at_s: Option<f64>,
    /// Each force is clamped to ±`saturation_n` (N); unset for none.
    pub saturation_n: Option<f64>,
    /// Each force changes by at most `rate_limit_n_per_s` · h per tick (N/s); unset for none.
    pub rate_limit_n_per_s: Option<f64>,
}

impl CommandFaults {
    /// The faults every input can have.
    pub fn input(&self) -> InputFaults {
        InputFaults {
            noise_std: self.noise_std,
            dropout: self.dropout,
            delay_ticks: self.delay_ticks,
            stuck_at_s: self.stuck_at_s,
        }
    }

    /// Whether any fault is set.
    pub fn any(&self) -> bool {
        self.first_set().is_some()
    }

    /// The first fault set, as (field, value), for errors.
    fn first_set(&self) -> Option<(&'static str, String)> {
        self.input().first_set().or_else(|| {
            [("saturation_n", self.saturation_n), ("rate_limit_n_per_s", self.rate_limit_n_per_s)]
                .into_iter()
                .find_map(|(field, v)| v.map(|v| (field, number_text(&v))))
        })
    }
}

impl InputFaults {
    /// Whether any fault is set.
    pub fn any(&self) -> bool {
        self.first_set().is_some()
    }

    /// The first fault set, as (field, value), for errors.
    fn first_set(&self) -> Option<(&'static str, String)> {
        [
            ("noise_std", (self.noise_std > 0.0).then(|| number_text(&self.noise_std))),
            ("dropout", (self.dropout > 0.0).then(|| number_text(&self.dropout))),
            ("delay_ticks", (self.delay_ticks > 0).then(|| self.delay_ticks.to_string())),
            ("stuck_at_s", self.stuck_at_s.map(|t| number_text(&t))),
        ]
        .into_iter()
        .find_map(|(field, value)| value.map(|v| (field, v)))
    }

    fn validate(&self, section: &str) -> Result<(), ScenarioError> {
        let bad = |field: &str, value: f64, range: &str| {
            Err(ScenarioError::invalid(section, field, number_text(&value), range.to_string()))
        };
        if !(self.noise_std.is_finite() && (0.0..=MAX_NOISE_STD).contains(&self.noise_std)) {
            return bad("noise_std", self.noise_std, &format!("must be in [0, {MAX_NOISE_STD}]"));
        }
        if !(self.dropout.is_finite() && (0.0..1.0).contains(&self.dropout)) {
            return bad("dropout", self.dropout, "must be a probability in [0, 1)");
        }
        if self.delay_ticks > MAX_FAULT_DELAY_TICKS {
            return Err(ScenarioError::invalid(
                section,
                "delay_ticks",
                self.delay_ticks,
                format!("must be in 0..={MAX_FAULT_DELAY_TICKS}"),
            ));
        }
        if let Some(t) = self.stuck_at_s {
            if !(t.is_finite() && (0.0..=MAX_TIME_S).contains(&t)) {
                return bad("stuck_at_s", t, &format!("must be in [0, {MAX_TIME_S}] s"));
            }
        }
        Ok(())
    }
}

/// The `[faults]` section.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FaultsSection {
    /// Seed of the injected randomness (noise, dropout): equal seeds, equal faults.
    pub seed: u64,
    /// Faults on the road samples (vehicle models).
    pub road: InputFaults,
    /// Faults on the commands (graphs with a controller).
    pub command: CommandFaults,
    /// Faults on the state the controller reads (graphs with a controller): the sim publishes
    /// it on the model's measured-state topic, the true state staying on the state topic.
    pub state: InputFaults,
}

impl FaultsSection {
    /// Whether any fault is set.
    pub fn any(&self) -> bool {
        self.road.any() || self.command.any() || self.state.any()
    }

    /// Checks every value; `has_road` / `has_controller` say whether the graph has a road node
    /// and a controller (faults on an input it lacks would do nothing, so they are refused).
    pub fn validate(&self, has_road: bool, has_controller: bool) -> Result<(), ScenarioError> {
        self.road.validate("faults.road")?;
        self.command.input().validate("faults.command")?;
        self.state.validate("faults.state")?;
        let positive = |field: &str, v: Option<f64>, max: f64| match v {
            Some(v) if !(v.is_finite() && v > 0.0 && v <= max) => Err(ScenarioError::invalid(
                "faults.command",
                field,
                number_text(&v),
                format!("must be in (0, {max}]"),
            )),
            _ => Ok(()),
        };
        positive("saturation_n", self.command.saturation_n, MAX_SATURATION_N)?;
        positive("rate_limit_n_per_s", self.command.rate_limit_n_per_s, MAX_RATE_LIMIT_N_PER_S)?;
        let set = [
            ("faults.road", self.road.first_set(), has_road, "a road node (vehicle models)"),
            ("faults.command", self.command.first_set(), has_controller, "a controller"),
            ("faults.state", self.state.first_set(), has_controller, "a controller to read the state"),
        ];
        for (section, first, present, what) in set {
            if let (Some((field, value)), false) = (first, present) {
                return Err(ScenarioError::invalid(
                    section,
                    field,
                    value,
                    format!("this graph has no such input: needs {what}"),
                ));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use crate::Scenario;

    fn load(extra: &str) -> Result<Scenario, String> {
        let text = format!(
            "[scenario]\nname = \"f\"\nduration_s = 1.0\n[sim]\nmodel = \"quarter_car\"\n\
             [controller]\nmode = \"passive\"\n{extra}"
        );
        Scenario::from_toml_str(&text, Path::new("faults.toml"), &[]).map_err(|e| e.to_string())
    }

    #[test]
    fn no_faults_by_default_and_values_are_checked_naming_section_and_field() {
        assert!(!load("").unwrap().faults.any());
        let sc = load("[faults.command]\ndelay_ticks = 5\nsaturation_n = 800.0\n").unwrap();
        assert_eq!((sc.faults.command.delay_ticks, sc.faults.command.saturation_n), (5, Some(800.0)));
        for (lines, want) in [
            ("[faults.road]\ndropout = 1.0", "[faults.road] dropout = 1"),
            ("[faults.road]\ndropout = -0.1", "[faults.road] dropout = -0.1"),
            ("[faults.road]\nnoise_std = nan", "[faults.road] noise_std = NaN"),
            ("[faults.command]\ndelay_ticks = 10001", "[faults.command] delay_ticks = 10001"),
            ("[faults.command]\nsaturation_n = 0.0", "[faults.command] saturation_n = 0"),
            ("[faults.command]\nrate_limit_n_per_s = 1e300", "[faults.command] rate_limit_n_per_s"),
            ("[faults.command]\nstuck_at_s = -1.0", "[faults.command] stuck_at_s = -1"),
            ("[faults.command]\nbogus = 1", "bogus"),
            ("[faults.state]\nnoise_std = -1.0", "[faults.state] noise_std = -1"),
            ("[faults.state]\nsaturation_n = 1.0", "saturation_n"),
        ] {
            let e = load(lines).unwrap_err();
            assert!(e.contains(want), "{lines}: {e}");
        }
    }

    #[test]
    fn faults_need_their_input() {
        let text = "[scenario]\nname = \"f\"\nduration_s = 1.0\n[sim]\nmodel = \"vdp\"\n[faults.road]\ndropout = 0.1\n";
        let e = Scenario::from_toml_str(text, Path::new("f.toml"), &[]).unwrap_err().to_string();
        assert!(e.contains("[faults.road] dropout = 0.1") && e.contains("needs a road node"), "{e}");
        let text = "[scenario]\nname = \"f\"\nduration_s = 1.0\n[sim]\nmodel = \"half_car\"\n[faults.state]\nnoise_std = 0.1\n";
        let e = Scenario::from_toml_str(text, Path::new("f.toml"), &[]).unwrap_err().to_string();
        assert!(e.contains("[faults.state] noise_std = 0.1") && e.contains("needs a controller"), "{e}");
        // Real time takes faults too.
        let text = "[scenario]\nname = \"f\"\nduration_s = 1.0\n[sim]\nmodel = \"quarter_car\"\n\
                    [controller]\nmode = \"passive\"\n[faults.state]\ndelay_ticks = 1\n";
        let sc = Scenario::from_toml_str(text, Path::new("f.toml"), &["sim.mode=realtime".into()]).unwrap();
        assert_eq!(sc.faults.state.delay_ticks, 1);
    }
}
