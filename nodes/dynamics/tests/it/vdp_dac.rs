//! Seed 002's DUE output stage: shift, attenuate, clamp, quantise, count clipping.

use fracsim_dynamics::models::dac::{Dac, DacParams};

/// One code step of a 12-bit DAC over 3.3 V.
const LSB_V: f64 = 3.3 / 4095.0;

#[test]
fn known_values_map_to_codes_and_volts() {
    let mut dac = Dac::new(DacParams::default()).unwrap();
    assert_eq!(dac.max_code(), 4095);
    // x = 0 → (0 + 2)/4 = 0.5 V → 0.5/3.3·4095 = 620.45 → 620; y = 0 → 0.5 V → 620.
    let f = dac.convert(0.0, 0.0);
    assert_eq!((f.code_x, f.code_y), (620, 620));
    // Quantised volts are within half an LSB of the ideal voltage.
    assert!((f.volts_x - 0.5).abs() <= 0.5 * LSB_V && (f.volts_x - 620.0 * LSB_V).abs() < 1e-12);
    // x = 2 → 1 V → 1240.9 → 1241; y = −3 → 0 V → 0; y = 3 → 1 V → 1241.
    let f = dac.convert(2.0, -3.0);
    assert_eq!((f.code_x, f.code_y), (1241, 0));
    assert!(!f.clipped_x && !f.clipped_y);
    // Near the top: x = 11.19 → 3.2975 V → 4091.9 → 4092, not clipped.
    let f = dac.convert(11.19, 3.0);
    assert_eq!((f.code_x, f.code_y), (4092, 1241));
    assert!(!f.clipped_x);
    assert_eq!(dac.clipped_samples(), 0);
}

#[test]
fn clipping_is_clamped_and_counted() {
    let mut dac = Dac::new(DacParams::default()).unwrap();
    // y = −3.6 → −0.1 V: clamps to code 0; x = 12 → 3.5 V: clamps to 4095.
    let f = dac.convert(12.0, -3.6);
    assert_eq!((f.code_x, f.code_y), (4095, 0));
    assert!(f.clipped_x && f.clipped_y);
    assert!((f.volts_x - 3.3).abs() < 1e-12 && f.volts_y == 0.0);
    dac.convert(0.0, 20.0); // y → 3.83 V: clipped
    dac.convert(0.0, 0.0); // fine
    dac.convert(f64::NAN, 0.0); // non-finite: code 0, clipped
    assert_eq!(dac.clipped_samples(), 3);
    assert_eq!((dac.clipped_x(), dac.clipped_y()), (2, 2));
}

#[test]
fn large_amplitude_y_scaling() {
    let mut dac = Dac::new(DacParams::large_y()).unwrap();
    // y = 5 → (5 + 5)/10 = 1 V → 1241; y = −5 → 0 V → 0.
    assert_eq!(dac.convert(0.0, 5.0).code_y, 1241);
    assert_eq!(dac.convert(0.0, -5.0).code_y, 0);
    // The μ = 3 limit cycle reaches |y| ≈ 5: (4.95 + 3)/6 = 1.325 V still fits the default too,
    // but y = −4.95 clips there (−0.325 V) and not with the large scaling.
    assert!(!dac.convert(0.0, -4.95).clipped_y);
    let mut small = Dac::new(DacParams::default()).unwrap();
    assert!(small.convert(0.0, -4.95).clipped_y);
}
