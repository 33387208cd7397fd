//! Real-time knobs of a loop thread, as ros2_control's `cpu_affinity`, `thread_priority` and
//! `lock_memory` offer them: pin the calling thread to CPUs, run it under SCHED_FIFO, lock the
//! process's memory. All off by default.
//!
//! A CPU the process may not use is a configuration error (the user named it). A priority or a
//! memory lock the kernel refuses for lack of privilege is not: the loop runs on without it,
//! and the [`KnobReport`] says which capability or resource limit was missing, so the node can
//! warn before its first tick.

use nix::sched::{sched_getaffinity, sched_setaffinity, CpuSet};
use nix::sys::mman::{mlockall, MlockAllFlags};
use nix::sys::resource::{getrlimit, Resource, RLIM_INFINITY};
use nix::unistd::Pid;
use thread_priority::{
    set_thread_priority_and_policy, thread_native_id, RealtimeThreadSchedulePolicy, ThreadPriority,
    ThreadPriorityValue, ThreadSchedulePolicy,
};

/// What to apply (the `[sim]` fields of the same names).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct RealtimeKnobs {
    /// CPUs to pin the calling thread to (empty: leave it).
    pub cpu_affinity: Vec<usize>,
    /// SCHED_FIFO priority 1..=99 for the calling thread (0: leave it on SCHED_OTHER).
    pub priority: u8,
    /// mlockall(MCL_CURRENT | MCL_FUTURE) for the whole process.
    pub lock_memory: bool,
}

/// A knob that could not be applied because the user asked for something this machine lacks.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum KnobError {
    /// A CPU in `cpu_affinity` is not one this process may run on.
    #[error(
        "cpu_affinity = {requested:?}: CPU {cpu} is not available to this process (allowed: {allowed:?})"
    )]
    CpuUnavailable {
        /// The requested set.
        requested: Vec<usize>,
        /// The first CPU not allowed.
        cpu: usize,
        /// The CPUs this process may use.
        allowed: Vec<usize>,
    },
    /// The kernel refused the CPU set for another reason.
    #[error("cpu_affinity = {requested:?}: sched_setaffinity failed: {detail}")]
    Affinity {
        /// The requested set.
        requested: Vec<usize>,
        /// The OS error.
        detail: String,
    },
}

/// What applying the knobs did: one line per knob that was asked for.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct KnobReport {
    /// Knobs in effect, e.g. `SCHED_FIFO priority 80`.
    pub applied: Vec<String>,
    /// Knobs refused, with the missing capability or limit named.
    pub warnings: Vec<String>,
}

/// The CPUs the calling thread may run on now.
pub fn allowed_cpus() -> Vec<usize> {
    match sched_getaffinity(Pid::from_raw(0)) {
        Ok(set) => (0..CpuSet::count()).filter(|&c| set.is_set(c).unwrap_or(false)).collect(),
        Err(_) => Vec::new(),
    }
}

/// The CPUs of a closed loop's two polling threads at pace max: the first and the last this
/// thread may use, the sim on the first and the controller on the last; `None` with fewer
/// than 2 (then the scheduler places them).
pub fn loop_cpus() -> Option<(usize, usize)> {
    match allowed_cpus()[..] {
        [first, .., last] => Some((first, last)),
        _ => None,
    }
}

/// Checks what `knobs` ask of the machine without applying anything: every CPU of
/// `cpu_affinity` must be one this process may use.
pub fn check(knobs: &RealtimeKnobs) -> Result<(), KnobError> {
    if knobs.cpu_affinity.is_empty() {
        return Ok(());
    }
    let allowed = allowed_cpus();
    match knobs.cpu_affinity.iter().find(|c| !allowed.contains(c)) {
        Some(&cpu) => Err(KnobError::CpuUnavailable { requested: knobs.cpu_affinity.clone(), cpu, allowed }),
        None => Ok(()),
    }
}

/// Applies `knobs` to the calling thread (affinity, priority) and the process (memory lock).
pub fn apply(knobs: &RealtimeKnobs) -> Result<KnobReport, KnobError> {
    let mut report = KnobReport::default();
    if !knobs.cpu_affinity.is_empty() {
        pin(&knobs.cpu_affinity)?;
        report.applied.push(format!("tick thread pinned to CPUs {:?}", knobs.cpu_affinity));
    }
    if knobs.priority > 0 {
        match fifo(knobs.priority) {
            Ok(()) => report.applied.push(format!("tick thread on SCHED_FIFO priority {}", knobs.priority)),
            Err(why) => report.warnings.push(format!(
                "sim.priority = {}: SCHED_FIFO refused ({why}); it needs CAP_SYS_NICE or RLIMIT_RTPRIO >= {} \
                 (soft limit now {}; e.g. `ulimit -r {}` as a permitted user, or run with CAP_SYS_NICE): \
                 running on SCHED_OTHER",
                knobs.priority,
                knobs.priority,
                limit_text(Resource::RLIMIT_RTPRIO),
                knobs.priority
            )),
        }
    }
    if knobs.lock_memory {
        match mlockall(MlockAllFlags::MCL_CURRENT | MlockAllFlags::MCL_FUTURE) {
            Ok(()) => report.applied.push("memory locked (mlockall current + future)".to_string()),
            Err(e) => report.warnings.push(format!(
                "sim.lock_memory = true: mlockall refused ({e}); it needs CAP_IPC_LOCK or an RLIMIT_MEMLOCK \
                 above the process size (soft limit now {}; e.g. `ulimit -l unlimited` as a permitted user): \
                 memory not locked",
                limit_text(Resource::RLIMIT_MEMLOCK)
            )),
        }
    }
    Ok(report)
}

/// Pins the calling thread to `cpus` (each must be one this process may use).
pub fn pin(cpus: &[usize]) -> Result<(), KnobError> {
    check(&RealtimeKnobs { cpu_affinity: cpus.to_vec(), ..RealtimeKnobs::default() })?;
    let mut set = CpuSet::new();
    for &cpu in cpus {
        set.set(cpu).map_err(|e| KnobError::Affinity { requested: cpus.to_vec(), detail: e.to_string() })?;
    }
    sched_setaffinity(Pid::from_raw(0), &set)
        .map_err(|e| KnobError::Affinity { requested: cpus.to_vec(), detail: e.to_string() })
}

/// The timer slack of a real-time loop's thread (ns): how much later than asked the kernel
/// may end its sleeps. Linux's default is 50 µs, half a tick at 10 kHz; a loop that sleeps
/// until shortly before each deadline needs its sleeps to end on time.
pub const LOOP_TIMER_SLACK_NS: u64 = 1_000;

/// Sets the calling thread's timer slack to [`LOOP_TIMER_SLACK_NS`] (no privilege needed);
/// the error says why the kernel refused.
pub fn tight_timer_slack() -> Result<(), String> {
    nix::sys::prctl::set_timerslack(LOOP_TIMER_SLACK_NS).map_err(|e| format!("PR_SET_TIMERSLACK: {e}"))
}

/// Puts the calling thread on SCHED_FIFO at `priority` (1..=99) for the knob `field` (e.g.
/// `controller.priority`): what it applied, or a warning naming what it needs.
pub fn fifo_knob(field: &str, priority: u8) -> Result<String, String> {
    fifo(priority).map(|()| format!("{field} = {priority}: loop thread on SCHED_FIFO")).map_err(|why| {
        format!(
            "{field} = {priority}: SCHED_FIFO refused ({why}); it needs CAP_SYS_NICE or RLIMIT_RTPRIO >= \
             {priority} (soft limit now {}): running on SCHED_OTHER",
            limit_text(Resource::RLIMIT_RTPRIO)
        )
    })
}

fn fifo(priority: u8) -> Result<(), String> {
    let value = ThreadPriorityValue::try_from(priority).map_err(|e| e.to_string())?;
    set_thread_priority_and_policy(
        thread_native_id(),
        ThreadPriority::Crossplatform(value),
        ThreadSchedulePolicy::Realtime(RealtimeThreadSchedulePolicy::Fifo),
    )
    .map_err(|e| match e {
        thread_priority::Error::OS(code) => nix::errno::Errno::from_raw(code).to_string(),
        other => format!("{other:?}"),
    })
}

/// The soft limit of `resource`, as `ulimit` shows it.
fn limit_text(resource: Resource) -> String {
    match getrlimit(resource) {
        Ok((soft, _)) if soft == RLIM_INFINITY => "unlimited".to_string(),
        Ok((soft, _)) => soft.to_string(),
        Err(e) => format!("unknown: {e}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_closed_loop_gets_the_first_and_the_last_allowed_cpu_or_none_on_one() {
        std::thread::spawn(|| {
            let allowed = allowed_cpus();
            match loop_cpus() {
                Some((sim, controller)) => {
                    assert!(allowed.len() >= 2 && sim != controller, "{allowed:?}");
                    assert_eq!((Some(&sim), Some(&controller)), (allowed.first(), allowed.last()));
                    // A thread that may use one CPU only has no pair.
                    pin(&[controller]).unwrap();
                    assert_eq!(loop_cpus(), None);
                }
                None => assert!(allowed.len() < 2, "{allowed:?}"),
            }
        })
        .join()
        .unwrap();
    }

    #[test]
    fn nothing_asked_nothing_done() {
        assert_eq!(apply(&RealtimeKnobs::default()).unwrap(), KnobReport::default());
    }

    #[test]
    fn pins_a_thread_to_an_allowed_cpu_and_refuses_a_missing_one() {
        std::thread::spawn(|| {
            let allowed = allowed_cpus();
            assert!(!allowed.is_empty());
            let last = *allowed.last().unwrap();
            let report =
                apply(&RealtimeKnobs { cpu_affinity: vec![last], ..RealtimeKnobs::default() }).unwrap();
            assert_eq!(allowed_cpus(), vec![last], "{report:?}");
            let missing = CpuSet::count() - 1;
            let err = apply(&RealtimeKnobs { cpu_affinity: vec![missing], ..RealtimeKnobs::default() })
                .unwrap_err();
            assert!(matches!(err, KnobError::CpuUnavailable { cpu, .. } if cpu == missing), "{err}");
            assert!(err.to_string().contains(&format!("allowed: [{last}]")), "{err}");
        })
        .join()
        .unwrap();
    }
}
