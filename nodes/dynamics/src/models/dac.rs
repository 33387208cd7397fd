//! Seed 002's hardware output stage: the Arduino DUE's two 12-bit DACs (Sec. 3). The board
//! cannot output below 0 V or above 3.3 V, so each state is first shifted by an offset and then
//! attenuated ("x_v 2 V ötelenmekte ve 4 kat zayıflatılmakta": shifted by 2 V, attenuated 4×):
//!
//! v_x = (x + 2)/4,  v_y = (y + 3)/6  (or (y + 5)/10 for large amplitudes),
//!
//! which maps x ∈ [−2, 2] and y ∈ [−3, 3] (or [−5, 5]) onto [0, 1] V. Scaling first and shifting
//! after (y/6 + 3) would put y = 2 at 3.33 V, beyond the range, so shift-then-scale is the
//! reading that fits the paper's amplitudes. Voltages are clamped to [0, full scale] and
//! quantised to code = round(v/full_scale·(2^bits − 1)); out-of-range and non-finite samples
//! are counted as clipped (non-finite ones output code 0).
//! (The real DUE DAC spans ~0.55–2.75 V; DESIGN models the nominal 0–3.3 V.)

use crate::error::ParamError;
use crate::ranges;

/// Owner name of the DAC parameters in errors and configuration.
pub const DAC_OWNER: &str = "dac";
/// The DUE's DAC full-scale voltage (V).
pub const DUE_FULL_SCALE_V: f64 = 3.3;
/// The DUE's DAC resolution (bits).
pub const DUE_DAC_BITS: u32 = 12;

/// Offset-then-attenuate scaling of one channel: v = (value + offset_v)/divisor.
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct ChannelScaling {
    /// Offset added before attenuation (V).
    pub offset_v: f64,
    /// Attenuation divisor (> 0).
    pub divisor: f64,
}

impl ChannelScaling {
    /// The paper's x scaling: +2 V, ÷4.
    pub const X: Self = Self { offset_v: 2.0, divisor: 4.0 };
    /// The paper's y scaling for moderate amplitudes: +3 V, ÷6.
    pub const Y_SMALL: Self = Self { offset_v: 3.0, divisor: 6.0 };
    /// The paper's y scaling for large amplitudes: +5 V, ÷10.
    pub const Y_LARGE: Self = Self { offset_v: 5.0, divisor: 10.0 };

    /// The unclamped output voltage for `value`.
    pub fn volts(&self, value: f64) -> f64 {
        (value + self.offset_v) / self.divisor
    }
}

/// DAC parameters: full scale, resolution and the two channels' scaling.
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct DacParams {
    /// Full-scale voltage (V).
    pub full_scale_v: f64,
    /// Resolution in bits (1..=16).
    pub bits: u32,
    /// Scaling of x.
    pub x: ChannelScaling,
    /// Scaling of y.
    pub y: ChannelScaling,
}

impl Default for DacParams {
    fn default() -> Self {
        Self {
            full_scale_v: DUE_FULL_SCALE_V,
            bits: DUE_DAC_BITS,
            x: ChannelScaling::X,
            y: ChannelScaling::Y_SMALL,
        }
    }
}

impl DacParams {
    /// The defaults with y on the large-amplitude scaling (+5 V, ÷10).
    pub fn large_y() -> Self {
        Self { y: ChannelScaling::Y_LARGE, ..Self::default() }
    }

    /// Checks full scale in [1e-3, 1e3] V, 1 ≤ bits ≤ 16, offsets in [−1e3, 1e3] V and
    /// divisors in [1e-6, 1e6] ([`crate::ranges`]).
    pub fn validate(&self) -> Result<(), ParamError> {
        ranges::DAC_FULL_SCALE_V.check(DAC_OWNER, "full_scale_v", self.full_scale_v)?;
        if !(1..=16).contains(&self.bits) {
            return Err(ParamError::new(DAC_OWNER, "bits", f64::from(self.bits), "must be in 1..=16"));
        }
        ranges::DAC_OFFSET_V.check(DAC_OWNER, "x.offset_v", self.x.offset_v)?;
        ranges::DAC_DIVISOR.check(DAC_OWNER, "x.divisor", self.x.divisor)?;
        ranges::DAC_OFFSET_V.check(DAC_OWNER, "y.offset_v", self.y.offset_v)?;
        ranges::DAC_DIVISOR.check(DAC_OWNER, "y.divisor", self.y.divisor)?;
        Ok(())
    }
}

/// One converted sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DacFrame {
    /// Code of x (0..=2^bits − 1).
    pub code_x: u16,
    /// Code of y.
    pub code_y: u16,
    /// Output voltage of x, quantised (V).
    pub volts_x: f64,
    /// Output voltage of y, quantised (V).
    pub volts_y: f64,
    /// Whether x was clipped in this sample.
    pub clipped_x: bool,
    /// Whether y was clipped in this sample.
    pub clipped_y: bool,
}

/// The two-channel DAC with clipping counters.
#[derive(Debug, Clone)]
pub struct Dac {
    params: DacParams,
    max_code: u16,
    clipped_samples: u32,
    clipped_x: u32,
    clipped_y: u32,
}

impl Dac {
    /// Validates `params` and builds the DAC with zeroed counters.
    pub fn new(params: DacParams) -> Result<Self, ParamError> {
        params.validate()?;
        let max_code = ((1u32 << params.bits) - 1) as u16;
        Ok(Self { params, max_code, clipped_samples: 0, clipped_x: 0, clipped_y: 0 })
    }

    fn channel(&self, scaling: &ChannelScaling, value: f64) -> (u16, f64, bool) {
        let volts = scaling.volts(value);
        if !volts.is_finite() {
            return (0, 0.0, true);
        }
        let fs = self.params.full_scale_v;
        let clipped = !(0.0..=fs).contains(&volts);
        let code = (volts.clamp(0.0, fs) / fs * f64::from(self.max_code)).round() as u16;
        (code, f64::from(code) * fs / f64::from(self.max_code), clipped)
    }

    /// Converts one (x, y) sample and updates the clipping counters.
    pub fn convert(&mut self, x: f64, y: f64) -> DacFrame {
        let (code_x, volts_x, clipped_x) = self.channel(&self.params.x, x);
        let (code_y, volts_y, clipped_y) = self.channel(&self.params.y, y);
        self.clipped_x = self.clipped_x.saturating_add(u32::from(clipped_x));
        self.clipped_y = self.clipped_y.saturating_add(u32::from(clipped_y));
        self.clipped_samples = self.clipped_samples.saturating_add(u32::from(clipped_x || clipped_y));
        DacFrame { code_x, code_y, volts_x, volts_y, clipped_x, clipped_y }
    }

    /// Samples in which at least one channel clipped (DacOutput.clipped).
    pub fn clipped_samples(&self) -> u32 {
        self.clipped_samples
    }

    /// Samples in which x clipped.
    pub fn clipped_x(&self) -> u32 {
        self.clipped_x
    }

    /// Samples in which y clipped.
    pub fn clipped_y(&self) -> u32 {
        self.clipped_y
    }

    /// The largest code, 2^bits − 1.
    pub fn max_code(&self) -> u16 {
        self.max_code
    }

    /// The parameters.
    pub fn params(&self) -> &DacParams {
        &self.params
    }
}
