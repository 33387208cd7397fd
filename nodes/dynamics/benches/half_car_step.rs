//! Cost of one half-car tick (RK4, two fractional tyres) with the fast kernel — the sim node's
//! per-tick model work — against the same tick with seed 002's O(1) CFE filter as the control
//! measured in the same run (same RK4 and road interpolation, cheapest possible D^α).
//!
//! Run: `cargo bench -p fracsim-dynamics --bench half_car_step` (~15 s). Target (issue 3):
//! ≤ 1 µs per step with the fast kernel on this 2-core machine, release build.
#![forbid(unsafe_code)]

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use fracsim_dynamics::fractional::soe::SoeConfig;
use fracsim_dynamics::fractional::{build_operator, OperatorKind};
use fracsim_dynamics::models::{HalfCar, HalfCarParams, HarmonicRoad};
use std::time::Duration;

/// 1 kHz, the sim node's default rate.
const STEP_S: f64 = 1e-3;
/// Ticks run before measuring, so the history and the response are not trivial (10 s).
const WARM_TICKS: usize = 10_000;

fn warm_car(kind: OperatorKind) -> (HalfCar, HarmonicRoad, usize) {
    let params = HalfCarParams::default();
    let road = HarmonicRoad::new(60.0, params.wheelbase_m()).expect("road");
    let soe = SoeConfig::default();
    let mut car = HalfCar::new(params, STEP_S, |p| build_operator(kind, p, &soe)).expect("half-car");
    for i in 0..WARM_TICKS {
        let t = i as f64 * STEP_S;
        car.step(road.sample(t), road.sample(t + STEP_S), [0.0, 0.0]);
    }
    (car, road, WARM_TICKS)
}

fn half_car_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("half_car_step");
    group.sample_size(30).measurement_time(Duration::from_secs(3)).warm_up_time(Duration::from_secs(1));
    for (name, kind) in [("fast_l1", OperatorKind::Fast), ("control_cfe", OperatorKind::CfeAlAlaoui)] {
        let (mut car, road, mut i) = warm_car(kind);
        // The road is sampled outside the timed region's model work as the sim node does (it
        // receives road samples); here it is evaluated once per tick and included, the same for
        // both rows.
        group.bench_function(name, |b| {
            b.iter(|| {
                let t = i as f64 * STEP_S;
                car.step(road.sample(t), road.sample(t + STEP_S), [0.0, 0.0]);
                i += 1;
                black_box(car.state()[0])
            })
        });
    }
    group.finish();
}

criterion_group!(benches, half_car_step);
criterion_main!(benches);
