//! Faults on the state the controller reads (`[faults.state]`) and faults in real time, through
//! the whole graph: the sim publishes the measured state beside the true one, the controller
//! feeds back the measured one, the recording keeps both, and `/fracsim/faults` counts what was
//! done; in real time the faults act on what the transport delivered.

use std::collections::BTreeMap;

use fracsim_msgs::{Command, FaultStatus, QuarterCarState, SimStatus, STATUS_FLAG_FINISHED};
use fracsim_plot::recording::Recording;
use fracsim_plot::series::{by_tick, by_tick_on};
use fracsim_tests::graph::GraphRun;

const MEASURED: &str = "/fracsim/quarter_car/measured_state";

/// The LQR quarter-car for `duration_s` with `sets`: its recording and what run.sh printed.
fn quarter_car_run(tag: &str, duration_s: f64, sets: &[&str]) -> (Recording, String) {
    let mut run = GraphRun::new(tag, "quarter-car-active").unwrap().duration(duration_s);
    for s in sets {
        run = run.set(s);
    }
    let out = run.run().unwrap();
    (Recording::open(&run.recording).unwrap(), String::from_utf8_lossy(&out.stdout).into_owned())
}

fn quarter_car(tag: &str, duration_s: f64, sets: &[&str]) -> Recording {
    quarter_car_run(tag, duration_s, sets).0
}

fn x(s: &QuarterCarState) -> [f64; 4] {
    [s.z_s, s.z_u, s.dz_s, s.dz_u]
}

fn last<M: fracsim_msgs::Message + serde::de::DeserializeOwned>(rec: &Recording) -> M {
    *by_tick::<M>(rec).unwrap().last().unwrap()
}

fn rms(values: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v * v, n + 1));
    (sum / n as f64).sqrt()
}

#[test]
fn a_late_then_stuck_sensor_is_what_the_controller_feeds_back_and_the_true_state_is_kept() {
    let (rec, printed) =
        quarter_car_run("sfstuck", 1.0, &["faults.state.delay_ticks=5", "faults.state.stuck_at_s=0.5"]);
    let truth = by_tick::<QuarterCarState>(&rec).unwrap();
    let measured = by_tick_on::<QuarterCarState>(&rec, MEASURED).unwrap();
    assert_eq!((truth.len(), measured.len()), (1001, 1001), "both topics at every tick 0..=1000");
    for (k, m) in measured.iter().enumerate() {
        let k = k as u64;
        assert_eq!(m.seq, k, "the measured state carries the tick it is read at");
        // Delayed by 5 ticks (the first ticks read state 0), stuck from t = 0.5 s (tick 500) at
        // what it read then: state 495.
        let source = k.min(500).saturating_sub(5) as usize;
        assert_eq!(x(m), x(&truth[source]), "tick {k} reads state {source}");
        // The fields the controller does not read are the true ones.
        let t = &truth[k as usize];
        assert_eq!((m.ddz_s, m.u, m.f, m.stamp), (t.ddz_s, t.u, t.f, t.stamp), "tick {k}");
    }
    // The controller fed back the stuck reading: one command from tick 500 on, while the body
    // keeps moving on the road.
    let commands = by_tick::<Command>(&rec).unwrap();
    assert!(commands[500..].iter().all(|c| c.u1 == commands[500].u1), "u1 frozen from tick 500");
    assert_ne!(commands[499].u1, commands[500].u1);
    let moved = truth[500..].iter().map(|s| (s.z_s - truth[500].z_s).abs()).fold(0.0, f64::max);
    assert!(moved > 1e-3, "the true body moved {moved} m while the sensor was stuck");
    let f = last::<FaultStatus>(&rec);
    eprintln!(
        "state faults (delay 5, stuck at 0.5 s): {f:?}; body moved {moved:.4} m under a frozen command"
    );
    assert_eq!((f.state_delayed, f.state_stuck, f.state_noisy), (1000, 501, 0));
    assert_eq!((f.command_delayed, f.road_dropped), (0, 0), "only the state was spoiled");
    let line = "faults injected (ticks, to tick 1000): measured state delayed 1000, stuck 501";
    assert!(printed.contains(line), "the run's summary says what was injected:\n{printed}");
    assert_eq!(last::<SimStatus>(&rec).flags & STATUS_FLAG_FINISHED, STATUS_FLAG_FINISHED);
}

#[test]
fn sensor_noise_has_its_standard_deviation_repeats_with_its_seed_and_costs_comfort() {
    const SIGMA: f64 = 1e-3;
    let noise = format!("faults.state.noise_std={SIGMA}");
    let clean = quarter_car("sfclean", 2.0, &[]);
    let noisy = quarter_car("sfnoise", 2.0, &[&noise]);
    let again = quarter_car("sfnoise2", 2.0, &[&noise]);
    let other = quarter_car("sfnoise3", 2.0, &[&noise, "faults.seed=8"]);
    let truth = by_tick::<QuarterCarState>(&noisy).unwrap();
    let measured = by_tick_on::<QuarterCarState>(&noisy, MEASURED).unwrap();
    let errors: Vec<f64> = truth
        .iter()
        .zip(&measured)
        .flat_map(|(t, m)| x(m).into_iter().zip(x(t)).map(|(a, b)| a - b))
        .collect();
    let n = errors.len() as f64;
    assert_eq!(errors.len(), 4 * 2001);
    let mean = errors.iter().sum::<f64>() / n;
    let std = (errors.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    // Standard errors for n = 8004: mean σ/√n ≈ 1.1e-5, standard deviation σ/√(2n) ≈ 7.9e-6; 5σ.
    assert!(mean.abs() < 5.6e-5, "mean {mean}");
    assert!((std - SIGMA).abs() < 4e-5, "std {std}");
    let measured_again = by_tick_on::<QuarterCarState>(&again, MEASURED).unwrap();
    assert_eq!(measured, measured_again, "the same seed reads the same noise");
    assert_ne!(
        measured,
        by_tick_on::<QuarterCarState>(&other, MEASURED).unwrap(),
        "another seed, other noise"
    );
    assert!(
        by_tick_on::<QuarterCarState>(&clean, MEASURED).unwrap().is_empty(),
        "no faults, no measured topic"
    );
    assert_eq!(last::<FaultStatus>(&noisy).state_noisy, 2001);
    // The controller feeds the noise back through K: the body shakes more.
    let accel =
        |rec: &Recording| rms(by_tick::<QuarterCarState>(rec).unwrap()[1000..].iter().map(|s| s.ddz_s));
    let force = |rec: &Recording| rms(by_tick::<QuarterCarState>(rec).unwrap()[1000..].iter().map(|s| s.f));
    let (a0, a1) = (accel(&clean), accel(&noisy));
    eprintln!(
        "sensor noise {SIGMA} on x: RMS body acceleration (last 1 s) {a0:.4} → {a1:.4} m/s², RMS force {:.1} → {:.1} N",
        force(&clean),
        force(&noisy)
    );
    // Measured +0.5 %. Lockstep is exact (a rerun gives the same RMS to the last bit), so half
    // of that is far beyond any noise of the measurement, and noise that did nothing fails.
    assert!(a1 > 1.0025 * a0, "RMS {a0} → {a1}");
}

#[test]
fn in_real_time_a_road_dropout_and_the_actuator_limits_act_and_are_counted() {
    const LIMIT_N: f64 = 300.0;
    let run = GraphRun::new("sfrt", "quarter-car-active")
        .unwrap()
        .duration(2.0)
        .set("sim.mode=\"realtime\"")
        .set("faults.road.dropout=0.1")
        .set(&format!("faults.command.saturation_n={LIMIT_N}"))
        .set("faults.state.noise_std=1e-4");
    run.run().unwrap();
    let rec = Recording::open(&run.recording).unwrap();
    let f = last::<FaultStatus>(&rec);
    let status = last::<SimStatus>(&rec);
    eprintln!("real time, 2 s: {f:?}; road held by the transport {}", status.road_held);
    assert_eq!(status.flags & STATUS_FLAG_FINISHED, STATUS_FLAG_FINISHED);
    // The road is applied at 2 001 points (road 0 and 1 at the first tick): binomial
    // (2001, 0.1), σ ≈ 13.4; 5σ.
    assert!((f.road_dropped as f64 - 200.1).abs() < 67.0, "{} road samples dropped", f.road_dropped);
    assert_eq!(f.state_noisy, 2001, "every tick's measured state");
    // The plant never got more than the actuator gives, and the controller asked for more.
    let states = by_tick::<QuarterCarState>(&rec).unwrap();
    let applied = states.iter().map(|s| s.f.abs()).fold(0.0, f64::max);
    let asked: BTreeMap<u64, f64> =
        by_tick::<Command>(&rec).unwrap().iter().map(|c| (c.seq, c.u1.abs())).collect();
    let asked_max = asked.values().copied().fold(0.0, f64::max);
    eprintln!(
        "asked up to {asked_max:.1} N, applied at most {applied:.1} N, {} ticks clamped",
        f.command_saturated
    );
    assert!(applied <= LIMIT_N && asked_max > 1.5 * LIMIT_N, "{applied} of {asked_max}");
    assert!(f.command_saturated > 100, "{}", f.command_saturated);
}
