//! VdP and DAC parameter validation: every bad field is rejected by name.

use fracsim_dynamics::models::dac::{Dac, DacParams};
use fracsim_dynamics::models::vdp::{Vdp, VdpParams};

fn rejected_field(p: VdpParams) -> &'static str {
    let err = p.validate().unwrap_err();
    assert_eq!(err.owner, "vdp");
    assert!(Vdp::new(p).is_err());
    err.field
}

#[test]
fn vdp_rejections_name_the_field() {
    let ok = VdpParams::default();
    assert!(ok.validate().is_ok());
    for gamma in [0.0, 1.0, -0.5, f64::NAN, f64::INFINITY] {
        assert_eq!(rejected_field(VdpParams { gamma, ..ok }), "gamma");
    }
    for h in [0.0, -0.01, f64::NAN, f64::INFINITY] {
        assert_eq!(rejected_field(VdpParams { h, ..ok }), "h");
    }
    for mu in [-1.0, f64::NAN, f64::NEG_INFINITY] {
        assert_eq!(rejected_field(VdpParams { mu, ..ok }), "mu");
    }
    assert_eq!(rejected_field(VdpParams { x0: f64::NAN, ..ok }), "x0");
    assert_eq!(rejected_field(VdpParams { y0: f64::INFINITY, ..ok }), "y0");
}

#[test]
fn dac_rejections_name_the_field() {
    let ok = DacParams::default();
    let field = |p: DacParams| {
        let e = p.validate().unwrap_err();
        assert_eq!(e.owner, "dac");
        assert!(Dac::new(p).is_err());
        e.field
    };
    assert_eq!(field(DacParams { full_scale_v: 0.0, ..ok }), "full_scale_v");
    assert_eq!(field(DacParams { bits: 0, ..ok }), "bits");
    assert_eq!(field(DacParams { bits: 17, ..ok }), "bits");
    let mut p = ok;
    p.y.divisor = f64::NAN;
    assert_eq!(field(p), "y.divisor");
    let mut p = ok;
    p.x.offset_v = f64::INFINITY;
    assert_eq!(field(p), "x.offset_v");
}
