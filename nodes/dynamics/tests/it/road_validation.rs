//! Road parameter validation: every bad field is rejected with owner `road` and its name.

use fracsim_dynamics::road::iso8608::MAX_HARMONICS;
use fracsim_dynamics::road::{
    BumpParams, BumpRoad, Iso8608Params, Iso8608Road, RoadClass, StepParams, StepRoad,
};

const NON_FINITE: [f64; 3] = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY];

#[test]
fn iso8608_rejects_bad_fields_by_name() {
    let ok = Iso8608Params::default();
    assert!(ok.validate().is_ok());
    assert!(Iso8608Params { wheelbase_m: 0.0, fade_in_m: 0.0, harmonics: 1, ..ok }.validate().is_ok());
    assert!(Iso8608Params { seed: u64::MAX, ..ok }.validate().is_ok(), "every seed is valid");
    let mut cases = vec![
        (Iso8608Params { speed_m_s: 0.0, ..ok }, "speed_m_s"),
        (Iso8608Params { speed_m_s: -1.0, ..ok }, "speed_m_s"),
        (Iso8608Params { wheelbase_m: -0.1, ..ok }, "wheelbase_m"),
        (Iso8608Params { harmonics: 0, ..ok }, "harmonics"),
        (Iso8608Params { harmonics: MAX_HARMONICS + 1, ..ok }, "harmonics"),
        (Iso8608Params { n_min_cycles_m: 0.0, ..ok }, "n_min_cycles_m"),
        (Iso8608Params { n_max_cycles_m: -1.0, ..ok }, "n_max_cycles_m"),
        (Iso8608Params { n_max_cycles_m: ok.n_min_cycles_m, ..ok }, "n_max_cycles_m"),
        (Iso8608Params { n_min_cycles_m: 3.0, n_max_cycles_m: 2.0, ..ok }, "n_max_cycles_m"),
        (Iso8608Params { waviness: 0.0, ..ok }, "waviness"),
        (Iso8608Params { fade_in_m: -1.0, ..ok }, "fade_in_m"),
    ];
    for x in NON_FINITE {
        cases.push((Iso8608Params { speed_m_s: x, ..ok }, "speed_m_s"));
        cases.push((Iso8608Params { wheelbase_m: x, ..ok }, "wheelbase_m"));
        cases.push((Iso8608Params { n_min_cycles_m: x, ..ok }, "n_min_cycles_m"));
        cases.push((Iso8608Params { n_max_cycles_m: x, ..ok }, "n_max_cycles_m"));
        cases.push((Iso8608Params { waviness: x, ..ok }, "waviness"));
        cases.push((Iso8608Params { fade_in_m: x, ..ok }, "fade_in_m"));
    }
    for (p, field) in cases {
        let err = p.validate().unwrap_err();
        assert_eq!((err.owner, err.field), ("road", field), "{err}");
        let built = Iso8608Road::new(p).unwrap_err();
        assert_eq!((built.owner, built.field, built.reason), (err.owner, err.field, err.reason));
    }
    let err = RoadClass::from_index(8).unwrap_err();
    assert_eq!((err.owner, err.field, err.value), ("road", "class", 8.0));
}

#[test]
fn bump_rejects_bad_fields_by_name() {
    let ok = BumpParams::default();
    assert!(ok.validate().is_ok());
    assert!(BumpParams { height_m: -0.03, start_m: 0.0, wheelbase_m: 0.0, ..ok }.validate().is_ok());
    let mut cases = vec![
        (BumpParams { length_m: 0.0, ..ok }, "length_m"),
        (BumpParams { start_m: -1.0, ..ok }, "start_m"),
        (BumpParams { speed_m_s: 0.0, ..ok }, "speed_m_s"),
        (BumpParams { wheelbase_m: -1.0, ..ok }, "wheelbase_m"),
    ];
    for x in NON_FINITE {
        cases.push((BumpParams { height_m: x, ..ok }, "height_m"));
        cases.push((BumpParams { length_m: x, ..ok }, "length_m"));
        cases.push((BumpParams { start_m: x, ..ok }, "start_m"));
        cases.push((BumpParams { speed_m_s: x, ..ok }, "speed_m_s"));
        cases.push((BumpParams { wheelbase_m: x, ..ok }, "wheelbase_m"));
    }
    for (p, field) in cases {
        let err = p.validate().unwrap_err();
        assert_eq!((err.owner, err.field), ("road", field), "{err}");
        let built = BumpRoad::new(p).unwrap_err();
        assert_eq!((built.owner, built.field, built.reason), (err.owner, err.field, err.reason));
    }
    for (args, field) in [
        ((0.05, 0.0, 0.1, 10.0), "duration_s"),
        ((0.05, 0.1, -0.1, 10.0), "start_s"),
        ((0.05, 0.1, 0.1, 0.0), "speed_m_s"),
        ((f64::NAN, 0.1, 0.1, 10.0), "height_m"),
    ] {
        let err = BumpParams::from_timing(args.0, args.1, args.2, args.3, 2.0).unwrap_err();
        assert_eq!((err.owner, err.field), ("road", field), "{err}");
    }
}

#[test]
fn step_rejects_bad_fields_by_name() {
    let ok = StepParams::default();
    assert!(ok.validate().is_ok());
    assert!(StepParams { height_m: -0.02, start_s: 0.0, rise_s: 0.0, ..ok }.validate().is_ok());
    let mut cases = vec![
        (StepParams { start_s: -0.1, ..ok }, "start_s"),
        (StepParams { rise_s: -0.1, ..ok }, "rise_s"),
        (StepParams { speed_m_s: 0.0, ..ok }, "speed_m_s"),
        (StepParams { wheelbase_m: -1.0, ..ok }, "wheelbase_m"),
    ];
    for x in NON_FINITE {
        cases.push((StepParams { height_m: x, ..ok }, "height_m"));
        cases.push((StepParams { start_s: x, ..ok }, "start_s"));
        cases.push((StepParams { rise_s: x, ..ok }, "rise_s"));
        cases.push((StepParams { speed_m_s: x, ..ok }, "speed_m_s"));
        cases.push((StepParams { wheelbase_m: x, ..ok }, "wheelbase_m"));
    }
    for (p, field) in cases {
        let err = p.validate().unwrap_err();
        assert_eq!((err.owner, err.field), ("road", field), "{err}");
        let built = StepRoad::new(p).unwrap_err();
        assert_eq!((built.owner, built.field, built.reason), (err.owner, err.field, err.reason));
    }
}
