//! Fault injection (`[faults]`, see [`fracsim_scenario::FaultsSection`]): each input's samples,
//! in tick order, go through the delay, the dropout, stuck-at and the noise, and commands then
//! through the actuator's saturation and rate limit. What reaches the plant is what the state
//! messages show (the MSD's `u`, the vehicles' forces and road). The faults act on the sample
//! the transport delivered for the tick (in lockstep always the tick's own); each applied
//! sample's age — the tick minus the seq of the sample its values came from — goes to the
//! input's account ([`crate::inputs`]), so delays, dropouts and stuck inputs show in the status
//! as ages and held ticks in both modes. The state the controller reads goes through the same
//! four faults in [`crate::measured`].
//!
//! Randomness is one SplitMix64 stream per input, seeded from `faults.seed`, drawn once per tick
//! whether or not the fault fires: a lockstep run with faults is deterministic. Nothing here
//! allocates after construction.

use std::collections::VecDeque;

use fracsim_dynamics::road::SplitMix64;
use fracsim_msgs::{FaultStatus, Time};
use fracsim_scenario::{CommandFaults, InputFaults};

/// Stream constants mixed into `faults.seed`, one per input, so inputs draw independently.
const ROAD_STREAM: u64 = 0x726f_6164;
const COMMAND_STREAM: u64 = 0x636f_6d6d;

/// A sample as it reaches the plant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Applied<const N: usize> {
    /// Its fields after the faults.
    pub value: [f64; N],
    /// The tick it was applied at minus the seq of the sample it came from (0: its own).
    pub age: i64,
}

/// What the faults did to one input so far.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FaultCounts {
    /// Samples discarded by the dropout (an earlier one held instead).
    pub dropped: u64,
    /// Ticks applied from a sample of an earlier tick by the delay.
    pub delayed: u64,
    /// Ticks the input was stuck.
    pub stuck: u64,
    /// Samples with noise added.
    pub noisy: u64,
    /// Command ticks clamped by the saturation.
    pub saturated: u64,
    /// Command ticks slowed by the rate limit.
    pub rate_limited: u64,
}

/// One input's delay, dropout, stuck-at and noise.
#[derive(Debug, Clone)]
pub struct FaultedInput<const N: usize> {
    spec: InputFaults,
    stuck_from_tick: Option<u64>,
    rng: SplitMix64,
    /// The raw samples of the last `delay_ticks + 1` ticks, oldest first: (seq of the sample,
    /// if there was one, fields).
    window: VecDeque<(Option<u64>, [f64; N])>,
    /// The last sample applied before noise (what a dropout holds).
    last: Option<(Option<u64>, [f64; N])>,
    /// The value an input stuck at `stuck_from_tick` keeps.
    stuck: Option<(Option<u64>, [f64; N])>,
    counts: FaultCounts,
}

impl<const N: usize> FaultedInput<N> {
    /// The faults `spec` at tick length `step_s`, drawing from `seed`.
    pub fn new(spec: InputFaults, step_s: f64, seed: u64) -> Self {
        let window_len = usize::try_from(spec.delay_ticks).unwrap_or(usize::MAX).saturating_add(1);
        Self {
            spec,
            stuck_from_tick: spec.stuck_at_s.map(|t| (t / step_s).round() as u64),
            rng: SplitMix64::new(seed),
            window: VecDeque::with_capacity(window_len),
            last: None,
            stuck: None,
            counts: FaultCounts::default(),
        }
    }

    /// The sample the plant gets at `tick` when the transport delivered `raw` for it, the
    /// fields of the sample of seq `seq` (`None`: no sample has arrived yet, `raw` holds the
    /// input's defaults). Its age is `tick` − the seq its values came from (`tick` + 1 for no
    /// sample).
    pub fn apply(&mut self, tick: u64, seq: Option<u64>, raw: [f64; N]) -> Applied<N> {
        if !self.spec.any() {
            return Applied { value: raw, age: age_of(tick, seq) };
        }
        let depth = usize::try_from(self.spec.delay_ticks).unwrap_or(usize::MAX);
        if self.window.len() > depth {
            self.window.pop_front();
        }
        self.window.push_back((seq, raw));
        // The first `delay_ticks` ticks hold the first sample (the oldest there is).
        let mut sample = self.window.front().copied().unwrap_or((seq, raw));
        // Applied from an earlier tick's sample than this tick's: the delay acts.
        if self.window.len() > 1 {
            self.counts.delayed += 1;
        }
        let drop_draw = self.rng.next_f64();
        let noise_draws = [(); N].map(|()| gaussian(&mut self.rng));
        if drop_draw < self.spec.dropout {
            if let Some(held) = self.last {
                sample = held;
                self.counts.dropped += 1;
            }
        }
        if self.stuck_from_tick.is_some_and(|t| tick >= t) {
            sample = *self.stuck.get_or_insert(sample);
            self.counts.stuck += 1;
        }
        self.last = Some(sample);
        let (from, mut value) = sample;
        if self.spec.noise_std > 0.0 {
            for (v, z) in value.iter_mut().zip(noise_draws) {
                *v += self.spec.noise_std * z;
            }
            self.counts.noisy += 1;
        }
        Applied { value, age: age_of(tick, from) }
    }

    /// What the faults did so far.
    pub fn counts(&self) -> FaultCounts {
        self.counts
    }
}

/// The age of the values of the sample of seq `seq` applied at `tick`: `tick − seq`, and
/// `tick + 1` when there is no sample (its defaults are older than the run).
pub fn age_of(tick: u64, seq: Option<u64>) -> i64 {
    let tick = i64::try_from(tick).unwrap_or(i64::MAX);
    match seq {
        Some(s) => tick.saturating_sub(i64::try_from(s).unwrap_or(i64::MAX)),
        None => tick.saturating_add(1),
    }
}

/// A standard normal deviate from two uniforms (Box–Muller: √(−2 ln u₁)·cos 2πu₂, u₁ ∈ (0, 1]).
fn gaussian(rng: &mut SplitMix64) -> f64 {
    let u1 = 1.0 - rng.next_f64();
    let u2 = rng.next_f64();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// The actuator: a command input's faults, then saturation and rate limit, force by force.
#[derive(Debug, Clone)]
pub struct FaultedCommand {
    input: FaultedInput<2>,
    saturation_n: Option<f64>,
    /// Largest change per tick (N): rate limit × h.
    max_step_n: Option<f64>,
    /// The forces applied at the last tick (the actuator starts at rest).
    previous: [f64; 2],
    saturated: u64,
    rate_limited: u64,
}

impl FaultedCommand {
    /// The faults `spec` at tick length `step_s`, drawing from `seed`.
    pub fn new(spec: &CommandFaults, step_s: f64, seed: u64) -> Self {
        Self {
            input: FaultedInput::new(spec.input(), step_s, seed),
            saturation_n: spec.saturation_n,
            max_step_n: spec.rate_limit_n_per_s.map(|r| r * step_s),
            previous: [0.0; 2],
            saturated: 0,
            rate_limited: 0,
        }
    }

    /// The forces the plant gets at `tick` for the command `raw` the transport delivered for
    /// it, from the sample of seq `seq` ([`FaultedInput::apply`]).
    pub fn apply(&mut self, tick: u64, seq: Option<u64>, raw: [f64; 2]) -> Applied<2> {
        let mut a = self.input.apply(tick, seq, raw);
        if let Some(limit) = self.saturation_n {
            let clamped = a.value.map(|f| f.clamp(-limit, limit));
            self.saturated += u64::from(clamped != a.value);
            a.value = clamped;
        }
        if let Some(step) = self.max_step_n {
            let mut limited = a.value;
            for (f, prev) in limited.iter_mut().zip(self.previous) {
                *f = f.clamp(prev - step, prev + step);
            }
            self.rate_limited += u64::from(limited != a.value);
            a.value = limited;
        }
        self.previous = a.value;
        a
    }

    /// What the faults did so far.
    pub fn counts(&self) -> FaultCounts {
        FaultCounts { saturated: self.saturated, rate_limited: self.rate_limited, ..self.input.counts() }
    }
}

/// The faults of every input of the scenario (none set: samples pass unchanged, age 0).
#[derive(Debug, Clone)]
pub struct Faults {
    /// Road [u1, du1, u2, du2].
    pub road: FaultedInput<4>,
    /// Command forces [u1, u2].
    pub command: FaultedCommand,
}

impl Faults {
    /// The `[faults]` section of `scenario`.
    pub fn of(scenario: &fracsim_scenario::Scenario) -> Self {
        let (f, h) = (&scenario.faults, scenario.step_s());
        Self {
            road: FaultedInput::new(f.road, h, f.seed ^ ROAD_STREAM),
            command: FaultedCommand::new(&f.command, h, f.seed ^ COMMAND_STREAM),
        }
    }

    /// The road's and the command's counts, with the measured state's `state`.
    pub fn totals(&self, state: FaultCounts) -> FaultTotals {
        FaultTotals { road: self.road.counts(), command: self.command.counts(), state }
    }

    /// The counts so far, with the measured state's `state`, as published beside the status of
    /// tick `seq`.
    pub fn status(&self, seq: u64, stamp: Time, state: FaultCounts) -> FaultStatus {
        let FaultTotals { road, command, .. } = self.totals(state);
        FaultStatus {
            stamp,
            seq,
            road_dropped: road.dropped,
            road_delayed: road.delayed,
            road_stuck: road.stuck,
            road_noisy: road.noisy,
            command_dropped: command.dropped,
            command_delayed: command.delayed,
            command_stuck: command.stuck,
            command_noisy: command.noisy,
            command_saturated: command.saturated,
            command_rate_limited: command.rate_limited,
            state_dropped: state.dropped,
            state_delayed: state.delayed,
            state_stuck: state.stuck,
            state_noisy: state.noisy,
        }
    }
}

/// What the faults did to each input and to the measured state.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FaultTotals {
    /// The road.
    pub road: FaultCounts,
    /// The command (the actuator).
    pub command: FaultCounts,
    /// The state the controller reads.
    pub state: FaultCounts,
}

impl FaultTotals {
    /// Whether any fault fired.
    pub fn any(&self) -> bool {
        *self != Self::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const H: f64 = 1e-3;

    fn input(spec: InputFaults) -> FaultedInput<1> {
        FaultedInput::new(spec, H, 42)
    }

    #[test]
    fn delay_applies_sample_k_at_tick_k_plus_d_and_holds_sample_0_first() {
        let mut f = input(InputFaults { delay_ticks: 3, ..InputFaults::default() });
        let got: Vec<(f64, i64)> = (0..8)
            .map(|k| {
                let a = f.apply(k, Some(k), [k as f64]);
                (a.value[0], a.age)
            })
            .collect();
        assert_eq!(got, [(0.0, 0), (0.0, 1), (0.0, 2), (0.0, 3), (1.0, 3), (2.0, 3), (3.0, 3), (4.0, 3)]);
        assert_eq!(f.counts().delayed, 7);
    }

    #[test]
    fn dropout_holds_the_last_applied_sample_at_the_configured_rate() {
        let mut f = input(InputFaults { dropout: 0.1, ..InputFaults::default() });
        let n = 100_000u64;
        let mut held = 0;
        let mut last = 0.0;
        for k in 0..n {
            let a = f.apply(k, Some(k), [k as f64]);
            if a.age > 0 {
                held += 1;
                assert_eq!(a.value[0], last, "tick {k} holds the previous applied sample");
            }
            last = a.value[0];
        }
        assert_eq!(held, f.counts().dropped);
        // Binomial(n, 0.1): σ = √(n·0.09) ≈ 95; 5σ.
        assert!((held as f64 - 0.1 * n as f64).abs() < 475.0, "{held} of {n} dropped");
    }

    #[test]
    fn stuck_at_keeps_the_value_from_its_tick_on() {
        let mut f = input(InputFaults { stuck_at_s: Some(0.005), ..InputFaults::default() });
        let got: Vec<f64> = (0..9).map(|k| f.apply(k, Some(k), [k as f64]).value[0]).collect();
        assert_eq!(got, [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 5.0, 5.0, 5.0]);
        assert_eq!(f.counts().stuck, 4);
    }

    #[test]
    fn noise_has_the_configured_standard_deviation_and_is_seeded() {
        let spec = InputFaults { noise_std: 0.5, ..InputFaults::default() };
        let (mut a, mut b) = (input(spec), input(spec));
        let n = 200_000;
        let draws: Vec<f64> = (0..n).map(|k| a.apply(k, Some(k), [1.0]).value[0] - 1.0).collect();
        let again: Vec<f64> = (0..n).map(|k| b.apply(k, Some(k), [1.0]).value[0] - 1.0).collect();
        assert_eq!(draws, again, "the same seed draws the same noise");
        let mean = draws.iter().sum::<f64>() / n as f64;
        let var = draws.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        // Standard errors: mean 0.5/√n ≈ 1.1e-3, variance 0.25·√(2/n) ≈ 7.9e-4; 5σ each.
        assert!(mean.abs() < 5.6e-3, "mean {mean}");
        assert!((var - 0.25).abs() < 4e-3, "variance {var}");
    }

    #[test]
    fn the_actuator_saturates_and_rate_limits_from_rest() {
        let spec = CommandFaults {
            saturation_n: Some(100.0),
            rate_limit_n_per_s: Some(30_000.0),
            ..Default::default()
        };
        let mut f = FaultedCommand::new(&spec, H, 1);
        // A 500 N step: clamped to 100 N, reached at 30 N per tick (30 000 N/s · 1 ms).
        let got: Vec<f64> = (0..6).map(|k| f.apply(k, Some(k), [500.0, -500.0]).value[0]).collect();
        assert_eq!(got, [30.0, 60.0, 90.0, 100.0, 100.0, 100.0]);
        assert_eq!(f.apply(6, Some(6), [500.0, -500.0]).value[1], -100.0);
        let c = f.counts();
        assert_eq!((c.saturated, c.rate_limited), (7, 3));
    }

    #[test]
    fn without_faults_samples_pass_unchanged() {
        let mut f = Faults::of(
            &fracsim_scenario::Scenario::from_toml_str(
                "[scenario]\nname = \"n\"\nduration_s = 1.0\n",
                std::path::Path::new("n.toml"),
                &[],
            )
            .unwrap(),
        );
        assert_eq!(f.command.apply(3, Some(3), [1.5, -2.0]), Applied { value: [1.5, -2.0], age: 0 });
        assert_eq!(f.road.apply(3, Some(3), [1.0, 2.0, 3.0, 4.0]).value, [1.0, 2.0, 3.0, 4.0]);
        assert!(!f.totals(FaultCounts::default()).any());
    }
}
