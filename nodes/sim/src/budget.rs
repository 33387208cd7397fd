//! The run's budget of missed deadlines and held inputs (`sim.overload`, `sim.max_*`): a run
//! that missed more deadlines, or ran on held inputs for more ticks, than its budget allows did
//! not do what was asked. Under `fail` it stops at the tick that broke the budget (final status
//! FAILED with OVERLOADED or INPUT_STARVED); under `count` it runs on with the flag set on every
//! status from then on. Checking allocates nothing until the budget breaks.

use std::time::Duration;

use fracsim_msgs::{STATUS_FLAG_INPUT_STARVED, STATUS_FLAG_OVERLOADED};
use fracsim_scenario::{Mode, OverloadPolicy, Scenario};

/// Why a run broke its budget.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Breach {
    /// Too many ticks overran their deadline.
    #[error(
        "overloaded at tick {tick}: {overruns} ticks overran their deadline, more than \
         sim.max_overrun_fraction = {fraction} of the run's {ticks} ticks allows ({budget})"
    )]
    Overruns {
        /// The tick that broke the budget.
        tick: u64,
        /// Overruns so far.
        overruns: u64,
        /// `sim.max_overrun_fraction`.
        fraction: f64,
        /// The run's ticks.
        ticks: u64,
        /// Overruns allowed.
        budget: u64,
    },
    /// A tick started too long after its deadline.
    #[error(
        "overloaded at tick {tick}: it started {late_ms:.3} ms after its deadline, more than \
         sim.max_lateness_ms = {max_ms}"
    )]
    Lateness {
        /// The late tick.
        tick: u64,
        /// How late it started (ms).
        late_ms: f64,
        /// `sim.max_lateness_ms`.
        max_ms: f64,
    },
    /// An input's own sample was missing at too many ticks.
    #[error(
        "input starved at tick {tick}: {topic}'s own sample was missing at {missing} ticks, more \
         than sim.max_held_fraction = {fraction} of the run's {ticks} ticks allows ({budget}); \
         is the node that publishes it running, in this run's namespace?"
    )]
    Starved {
        /// The tick that broke the budget.
        tick: u64,
        /// The input.
        topic: &'static str,
        /// Ticks it was missing at.
        missing: u64,
        /// `sim.max_held_fraction`.
        fraction: f64,
        /// The run's ticks.
        ticks: u64,
        /// Missing ticks allowed.
        budget: u64,
    },
}

impl Breach {
    /// The status flag that says it.
    pub fn flag(&self) -> u32 {
        match self {
            Self::Overruns { .. } | Self::Lateness { .. } => STATUS_FLAG_OVERLOADED,
            Self::Starved { .. } => STATUS_FLAG_INPUT_STARVED,
        }
    }
}

/// The budget of one run and what broke it so far.
#[derive(Debug, Clone, PartialEq)]
pub struct Budget {
    policy: OverloadPolicy,
    ticks: u64,
    overrun_fraction: f64,
    max_overruns: u64,
    max_lateness: Duration,
    held_fraction: f64,
    max_missing: u64,
    /// The flags of what broke the budget (under `count`, the run went on after it).
    flags: u32,
    /// The first breach.
    first: Option<Breach>,
}

/// `fraction` of `ticks`, rounded down: the count a budget allows.
fn allowed(fraction: f64, ticks: u64) -> u64 {
    (fraction * ticks as f64).floor() as u64
}

impl Budget {
    /// The budget of `scenario`'s run. Held inputs count in real time only (lockstep waits for
    /// every sample).
    pub fn of(scenario: &Scenario) -> Self {
        let sim = &scenario.sim;
        let ticks = scenario.ticks();
        let realtime = sim.mode == Mode::Realtime;
        Self {
            policy: sim.overload,
            ticks,
            overrun_fraction: sim.max_overrun_fraction,
            max_overruns: allowed(sim.max_overrun_fraction, ticks),
            max_lateness: Duration::from_secs_f64(sim.max_lateness_ms * 1e-3),
            held_fraction: sim.max_held_fraction,
            max_missing: if realtime { allowed(sim.max_held_fraction, ticks) } else { u64::MAX },
            flags: 0,
            first: None,
        }
    }

    /// After the paced start of `tick`: `overruns` so far, this tick `lateness` late.
    pub fn check_pace(&mut self, tick: u64, overruns: u64, lateness: Duration) -> Result<(), Breach> {
        if self.flags & STATUS_FLAG_OVERLOADED != 0 {
            return Ok(());
        }
        if overruns > self.max_overruns {
            self.breach(|b| Breach::Overruns {
                tick,
                overruns,
                fraction: b.overrun_fraction,
                ticks: b.ticks,
                budget: b.max_overruns,
            })?;
        }
        if lateness > self.max_lateness {
            self.breach(|b| Breach::Lateness {
                tick,
                late_ms: lateness.as_secs_f64() * 1e3,
                max_ms: b.max_lateness.as_secs_f64() * 1e3,
            })?;
        }
        Ok(())
    }

    /// After the inputs of `tick`: the input missing at the most ticks, `missing` of them.
    pub fn check_inputs(&mut self, tick: u64, topic: &'static str, missing: u64) -> Result<(), Breach> {
        if missing > self.max_missing && self.flags & STATUS_FLAG_INPUT_STARVED == 0 {
            self.breach(|b| Breach::Starved {
                tick,
                topic,
                missing,
                fraction: b.held_fraction,
                ticks: b.ticks,
                budget: b.max_missing,
            })?;
        }
        Ok(())
    }

    /// Records a breach (its flag, for the statuses to come, and the first breach); `Err`
    /// under `fail`.
    fn breach(&mut self, what: impl FnOnce(&Self) -> Breach) -> Result<(), Breach> {
        let breach = what(self);
        if self.policy == OverloadPolicy::Fail {
            return Err(breach);
        }
        self.flags |= breach.flag();
        self.first.get_or_insert(breach);
        Ok(())
    }

    /// The flags of what broke the budget so far (under `count`).
    pub fn flags(&self) -> u32 {
        self.flags
    }

    /// The first breach, if the run went on after it (`count`).
    pub fn first_breach(&self) -> Option<&Breach> {
        self.first.as_ref()
    }
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use super::*;

    fn budget(extra: &str) -> Budget {
        let text = format!(
            "[scenario]\nname = \"b\"\nduration_s = 1.0\n[sim]\nmodel = \"msd\"\nmode = \"realtime\"\n{extra}"
        );
        Budget::of(&Scenario::from_toml_str(&text, Path::new("b.toml"), &[]).unwrap())
    }

    const ON_TIME: Duration = Duration::ZERO;

    #[test]
    fn one_percent_of_the_ticks_may_overrun_and_one_more_fails_the_run() {
        let mut b = budget("");
        // 1 000 ticks at 1 kHz: 10 overruns allowed.
        assert_eq!(b.check_pace(500, 10, ON_TIME), Ok(()));
        let e = b.check_pace(501, 11, ON_TIME).unwrap_err();
        assert_eq!(e, Breach::Overruns { tick: 501, overruns: 11, fraction: 0.01, ticks: 1000, budget: 10 });
        assert_eq!(e.flag(), STATUS_FLAG_OVERLOADED);
        assert!(e.to_string().contains("sim.max_overrun_fraction = 0.01"), "{e}");
    }

    #[test]
    fn a_tick_later_than_max_lateness_fails_the_run_at_once() {
        let mut b = budget("max_lateness_ms = 2.5\n");
        assert_eq!(b.check_pace(3, 1, Duration::from_micros(2500)), Ok(()));
        let e = b.check_pace(4, 1, Duration::from_micros(2501)).unwrap_err();
        assert!(matches!(e, Breach::Lateness { tick: 4, .. }), "{e:?}");
        assert!(e.to_string().contains("2.501 ms after its deadline"), "{e}");
    }

    #[test]
    fn an_input_missing_at_over_half_the_ticks_starves_the_run() {
        let mut b = budget("");
        assert_eq!(b.check_inputs(900, "/fracsim/road", 500), Ok(()));
        let e = b.check_inputs(901, "/fracsim/road", 501).unwrap_err();
        assert_eq!(e.flag(), STATUS_FLAG_INPUT_STARVED);
        assert!(e.to_string().contains("/fracsim/road's own sample was missing at 501 ticks"), "{e}");
    }

    #[test]
    fn under_count_the_run_goes_on_flagged_and_keeps_the_first_breach() {
        let mut b = budget("overload = \"count\"\n");
        assert_eq!(b.flags(), 0);
        assert_eq!(b.check_pace(600, 20, ON_TIME), Ok(()));
        assert_eq!(b.check_pace(700, 30, ON_TIME), Ok(()));
        assert_eq!(b.flags(), STATUS_FLAG_OVERLOADED);
        assert_eq!(b.check_inputs(800, "/fracsim/command", 600), Ok(()));
        assert_eq!(b.flags(), STATUS_FLAG_OVERLOADED | STATUS_FLAG_INPUT_STARVED);
        assert!(matches!(b.first_breach(), Some(Breach::Overruns { tick: 600, overruns: 20, .. })));
    }

    #[test]
    fn lockstep_never_counts_held_inputs() {
        let text = "[scenario]\nname = \"b\"\nduration_s = 1.0\n[sim]\nmodel = \"msd\"\n";
        let mut b = Budget::of(&Scenario::from_toml_str(text, Path::new("b.toml"), &[]).unwrap());
        assert_eq!(b.check_inputs(999, "/fracsim/command", 1000), Ok(()));
    }
}
