//! The second pass's reduced signals give the metric functions exactly what the whole series
//! gives them.

use std::f64::consts::PI;

use byteorder::LittleEndian;
use fracsim_msgs::{HalfCarState, Message, MsdState, Reference, Time, VdpState};

use super::MetricsPass;
use crate::metrics::{
    first_step_response, oscillation_growth, period_from_crossings, tail_amplitude, whole_periods_window,
};
use crate::recording::CDR_LE_HEADER;
use crate::scan::{Scan, ScanResult};
use crate::series::{msd_reference, Signal};

fn cdr<M: Message>(m: &M) -> Vec<u8> {
    let mut data = CDR_LE_HEADER.to_vec();
    cdr_encoding::to_writer::<_, LittleEndian, _>(&mut data, m).unwrap();
    data
}

fn stamp(k: u64) -> Time {
    Time::from_nanos(k * 1_000_000)
}

/// Both passes over `messages` (topic, encoded), with every row kept for the comparison.
fn passes(messages: &[(&str, Vec<u8>)]) -> ScanResult {
    let mut scan = Scan::new(true);
    for (i, (topic, data)) in messages.iter().enumerate() {
        scan.add(topic, "", i as u32, data).unwrap();
    }
    scan.finish()
}

fn second_pass<'a>(
    scan: &'a ScanResult,
    messages: &[(&str, Vec<u8>)],
    period_s: Option<f64>,
) -> MetricsPass<'a> {
    let mut pass = MetricsPass::new(scan, period_s);
    assert!(pass.needed());
    for (i, (topic, data)) in messages.iter().enumerate() {
        pass.add(topic, i as u32, data).unwrap();
    }
    pass
}

/// A noisy, drifting oscillation, so that the extremes fall anywhere in a window.
fn wobble(k: u64, f_hz: f64) -> f64 {
    let t = k as f64 * 1e-3;
    let noise = ((k * 2_654_435_761) % 1000) as f64 * 1e-6;
    (1.0 + 0.1 * t) * (2.0 * PI * f_hz * t).sin() + noise
}

/// Falling with small wiggles: its largest value in a window is the window's first sample, so a
/// window edge moved by one sample changes the amplitude.
fn falling(k: u64) -> f64 {
    0.01 * wobble(k, 3.0) - 1e-3 * k as f64
}

#[test]
fn half_car_windows_give_the_whole_series_amplitudes() {
    for ticks in [2500u64, 3456, 10_001] {
        let messages: Vec<_> = (0..ticks)
            .map(|k| {
                let s = HalfCarState {
                    stamp: stamp(k),
                    seq: k,
                    y_c: wobble(k, 1.1),
                    phi: falling(k),
                    u1: (2.0 * PI * 1.1 * k as f64 * 1e-3).sin(),
                    ..HalfCarState::default()
                };
                (HalfCarState::TOPIC, cdr(&s))
            })
            .collect();
        let scan = passes(&messages);
        let whole_u1 = scan.states.signal("u1", 2);
        let period = period_from_crossings(&whole_u1);
        assert_eq!(scan.shape.crossings.period_s(), period, "{ticks} ticks: streamed crossings");
        let pass = second_pass(&scan, &messages, period);
        for column in [0, 1] {
            let whole = scan.states.signal("s", column);
            let reduced = pass.signal("s", column);
            assert!(reduced.t_s.len() <= 10, "{} samples kept", reduced.t_s.len());
            let duration = whole.t_s.last().unwrap() - whole.t_s[0];
            let (_, window) = whole_periods_window(duration, period.unwrap()).unwrap();
            let (a, b) = (tail_amplitude(&whole, window), tail_amplitude(&reduced, window));
            assert!(a.is_some() && a == b, "{ticks} ticks, column {column}: {a:?} whole, {b:?} reduced");
        }
    }
}

#[test]
fn oscillation_quarters_give_the_whole_series_growth() {
    for (ticks, x) in
        [(400u64, wobble as fn(u64, f64) -> f64), (999, wobble), (7777, wobble), (7777, |k, _| falling(k))]
    {
        let messages: Vec<_> = (0..ticks)
            .map(|k| {
                let s = VdpState { stamp: stamp(k), seq: k, x: x(k, 2.3), ..VdpState::default() };
                (VdpState::TOPIC, cdr(&s))
            })
            .collect();
        let scan = passes(&messages);
        let pass = second_pass(&scan, &messages, None);
        let whole: Signal = scan.states.signal("x", 0);
        let (a, b) = (oscillation_growth(&whole), oscillation_growth(&pass.signal("x", 0)));
        assert!(a.is_some() && a == b, "{ticks} ticks: {a:?} whole, {b:?} reduced");
    }
}

#[test]
fn the_msd_step_segment_gives_the_whole_series_response() {
    // A reference stepping at tick 300 and again at 2300, from the reference topic and from the
    // state's r.
    let r = |k: u64| {
        if k < 300 {
            0.0
        } else if k < 2300 {
            1.0
        } else {
            -1.0
        }
    };
    let y = |k: u64| {
        let t = k.saturating_sub(300) as f64 * 1e-3;
        if k < 300 {
            0.0
        } else {
            1.0 - (1.0 + t / 0.2) * (-t / 0.2).exp()
        }
    };
    for with_reference_topic in [false, true] {
        let mut messages = Vec::new();
        for k in 0..3000u64 {
            let s = MsdState { stamp: stamp(k), seq: k, y: y(k), r: r(k), ..MsdState::default() };
            messages.push((MsdState::TOPIC, cdr(&s)));
            if with_reference_topic {
                messages.push((Reference::TOPIC, cdr(&Reference { stamp: stamp(k), seq: k, r: r(k) })));
            }
        }
        let scan = passes(&messages);
        let pass = second_pass(&scan, &messages, None);
        let whole =
            first_step_response(&scan.states.signal("y", 0), &msd_reference(&scan.references, &scan.states));
        let streamed = pass.step();
        assert!(whole.is_some() && whole == streamed, "{whole:?} whole, {streamed:?} streamed");
        assert!((whole.unwrap().start_s - 0.299).abs() < 1e-12, "{whole:?}");
    }
}
