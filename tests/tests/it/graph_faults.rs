//! Fault injection through the whole graph (`[faults]`, lockstep): what reaches the plant — the
//! force and road in the recorded states — obeys the injected actuator limits, a 5-tick
//! command delay leaves the LQR quarter-car stable but measurably less comfortable, a road
//! dropout shows as held ticks in the status, and equal seeds give equal runs.

use fracsim_msgs::{
    Command, FaultStatus, HalfCarState, QuarterCarState, RoadInput, SimStatus, STATUS_FLAGS_FINAL,
    STATUS_FLAG_FINISHED, STATUS_FLAG_INPUT_HELD,
};
use fracsim_plot::recording::Recording;
use fracsim_plot::series::by_tick;
use fracsim_tests::graph::GraphRun;

/// The LQR quarter-car (road, controller, sim, recorder) for `duration_s`, with `sets`.
fn quarter_car(tag: &str, duration_s: f64, sets: &[&str]) -> Recording {
    let mut run = GraphRun::new(tag, "quarter-car-active").unwrap().duration(duration_s);
    for s in sets {
        run = run.set(s);
    }
    run.run().unwrap();
    Recording::open(&run.recording).unwrap()
}

fn last_status(rec: &Recording) -> SimStatus {
    *by_tick::<SimStatus>(rec).unwrap().last().unwrap()
}

/// The last fault counts of the recording (the one beside the final status).
fn last_faults(rec: &Recording) -> FaultStatus {
    let last = *by_tick::<FaultStatus>(rec).unwrap().last().expect("a /fracsim/faults topic");
    assert_eq!(last.seq, last_status(rec).seq, "the counts of the final status's tick");
    last
}

fn rms(values: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v * v, n + 1));
    (sum / n as f64).sqrt()
}

#[test]
fn saturation_and_rate_limit_hold_in_the_force_the_plant_gets() {
    // Without limits the LQR asks for up to ~X N (measured below); limit it to 40 % of that
    // and to a slew the unlimited command exceeds.
    let free = quarter_car("fltfree", 2.0, &[]);
    let commands = by_tick::<Command>(&free).unwrap();
    let peak = commands.iter().map(|c| c.u1.abs()).fold(0.0, f64::max);
    let slew = commands.windows(2).map(|w| (w[1].u1 - w[0].u1).abs()).fold(0.0, f64::max) / 1e-3;
    let (limit, rate) = (0.4 * peak, 0.25 * slew);
    let rec = quarter_car(
        "fltlim",
        2.0,
        &[
            &format!("faults.command.saturation_n={limit}"),
            &format!("faults.command.rate_limit_n_per_s={rate}"),
        ],
    );
    let states = by_tick::<QuarterCarState>(&rec).unwrap();
    let asked = by_tick::<Command>(&rec).unwrap().iter().map(|c| c.u1.abs()).fold(0.0, f64::max);
    let applied = states.iter().map(|s| s.f.abs()).fold(0.0, f64::max);
    let steepest = states.windows(2).map(|w| (w[1].f - w[0].f).abs()).fold(0.0, f64::max) / 1e-3;
    eprintln!(
        "LQR unlimited: peak {peak:.1} N, slew {slew:.0} N/s; limited to {limit:.1} N and {rate:.0} N/s: \
         asked up to {asked:.1} N, applied up to {applied:.1} N, steepest {steepest:.0} N/s"
    );
    // The controller still asks for more than the actuator gives: the limits did act.
    assert!(asked > limit * 1.01, "the command never exceeded the saturation");
    // Clamped exactly (the state carries the applied force); the slew within rounding of h.
    assert!(applied <= limit, "applied {applied} N > saturation {limit} N");
    assert!(steepest <= rate * (1.0 + 1e-9), "slew {steepest} N/s > rate limit {rate} N/s");
    let last = last_status(&rec);
    assert_eq!(last.flags & STATUS_FLAGS_FINAL, STATUS_FLAG_FINISHED, "{last:?}");
    // What was injected is recorded beside the status: the ticks each limit acted on.
    let injected = last_faults(&rec);
    let clamped = states.iter().filter(|s| (s.f.abs() - limit).abs() < 1e-9).count() as u64;
    eprintln!("recorded /fracsim/faults: {injected:?}");
    assert!(injected.command_saturated >= clamped && injected.command_rate_limited > 0, "{injected:?}");
    assert_eq!((injected.command_dropped, injected.command_delayed), (0, 0));
}

#[test]
fn a_5_tick_command_delay_keeps_the_lqr_quarter_car_stable_but_less_comfortable() {
    // The ISO 8608 road: broadband, so the loop's bandwidth matters (on the 1.1 Hz harmonic
    // road a 5 ms delay is a 2° phase lag and changes nothing measurable).
    let iso = "road.profile=\"iso8608\"";
    let nominal = quarter_car("fltd0", 5.0, &[iso]);
    let delayed = quarter_car("fltd5", 5.0, &[iso, "faults.command.delay_ticks=5"]);
    // After the start-up transient (the first second).
    let tail = |rec: &Recording| -> Vec<QuarterCarState> {
        by_tick::<QuarterCarState>(rec).unwrap().into_iter().filter(|s| s.seq >= 1000).collect()
    };
    let (a, b) = (tail(&nominal), tail(&delayed));
    let (rms_a, rms_b) = (rms(a.iter().map(|s| s.ddz_s)), rms(b.iter().map(|s| s.ddz_s)));
    let peak = |v: &[QuarterCarState]| v.iter().map(|s| s.z_s.abs()).fold(0.0, f64::max);
    let (peak_a, peak_b) = (peak(&a), peak(&b));
    let last = last_status(&delayed);
    eprintln!(
        "LQR quarter-car on the ISO 8608 road: RMS body acceleration {rms_a:.4} → {rms_b:.4} m/s² with a \
         5-tick command delay (+{:.2} %), peak body displacement {peak_a:.5} → {peak_b:.5} m; command age \
         p50/max {}/{}",
        100.0 * (rms_b / rms_a - 1.0),
        last.command_age_p50,
        last.command_age_max
    );
    // Stable: the run finished (an unstable loop grows until the divergence guard stops it)
    // and the body moves about as much as without the delay.
    assert_eq!(last.flags & STATUS_FLAGS_FINAL, STATUS_FLAG_FINISHED, "{last:?}");
    assert!(peak_b < 1.5 * peak_a, "peak body displacement {peak_a} → {peak_b}");
    // The delay is the age the status gives the applied commands.
    assert_eq!((last.command_age_p50, last.command_age_max), (5, 5), "{last:?}");
    // Every step after the first applied an earlier command (the first 5 hold command 0).
    assert_eq!(last_faults(&delayed).command_delayed, 4999);
    // Less comfortable: measured +1.4 %. Lockstep is exact (the same run gives the same RMS to
    // the last bit), so half of that is far beyond any noise, and a delay that did nothing fails.
    assert!(rms_b > 1.007 * rms_a, "RMS {rms_a} → {rms_b}");
}

#[test]
fn a_10_percent_road_dropout_shows_as_held_inputs_and_repeats_with_its_seed() {
    let run = |tag: &str| {
        let r = GraphRun::new(tag, "half-car").unwrap().duration(2.0).set("faults.road.dropout=0.1");
        r.run().unwrap();
        Recording::open(&r.recording).unwrap()
    };
    let (rec, again) = (run("fltdrop"), run("fltdrop2"));
    let last = last_status(&rec);
    let ticks = 2000.0;
    eprintln!(
        "road dropout 10 %: {} of 2000 ticks held the road (age p99 {}, max {}), flags {:#x}",
        last.road_held, last.road_age_p99, last.road_age_max, last.flags
    );
    // Binomial(2000, 0.1): σ ≈ 13.4 ticks; 5σ.
    assert!((last.road_held as f64 - 0.1 * ticks).abs() < 67.0, "{} held", last.road_held);
    assert_ne!(last.flags & STATUS_FLAG_INPUT_HELD, 0, "{last:?}");
    assert_eq!(last.stale_inputs, last.road_held, "every held tick is counted as such");
    assert_eq!(last_faults(&rec).road_dropped, last.road_held, "the recorded fault counts say why");
    // A held tick applies the previous tick's road (the state's u1), not its own sample.
    let roads: std::collections::BTreeMap<u64, f64> =
        by_tick::<RoadInput>(&rec).unwrap().iter().map(|r| (r.seq, r.u1)).collect();
    let states = by_tick::<HalfCarState>(&rec).unwrap();
    let held = states.windows(2).filter(|w| w[1].u1 != roads[&w[1].seq] && w[1].u1 == w[0].u1).count();
    let own = states.iter().filter(|s| s.u1 == roads[&s.seq]).count();
    assert_eq!(held + own, states.len(), "every state applied its own sample or held the previous");
    // The same seed drops the same samples: identical states.
    assert_eq!(states, by_tick::<HalfCarState>(&again).unwrap(), "the faults are seeded");
}
