//! Choosing a fractional operator from configuration.

use serde::{Deserialize, Serialize};

use super::soe::SoeConfig;
use super::{
    CfeAlAlaoui, CfeCoefficientSet, Definition, FastL1, FractionalOperator, GrunwaldLetnikov, L1Caputo,
    OperatorParams, Seed000Trapezoid, TrapezoidVariant,
};
use crate::ParamError;

/// Which fractional derivative operator to build; the configuration spelling is snake_case
/// (`operator = "l1"`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OperatorKind {
    /// [`FastL1`]: the L1 scheme (Caputo) with its far history in a sum of exponentials —
    /// bounded cost and memory per step, within the kernel tolerance of [`L1Caputo`]. The
    /// default for real-time and lockstep runs.
    #[default]
    Fast,
    /// [`FastL1`] in its Riemann–Liouville flavour (adds f(0)t^(−α)/Γ(1−α)), the bounded-cost
    /// stand-in for seed 000's trapezoid.
    FastRiemannLiouville,
    /// [`Seed000Trapezoid`] with the corrected sum (f̈ in eq. 7), Riemann–Liouville, order 2 − α.
    Trapezoid,
    /// [`Seed000Trapezoid`] exactly as printed in seed 000 (ḟ in the sum). Wrong; for verbatim
    /// reproduction of the paper only.
    TrapezoidPrinted,
    /// [`GrunwaldLetnikov`], Riemann–Liouville, order 1.
    GrunwaldLetnikov,
    /// [`L1Caputo`], Caputo, order 2 − α.
    L1,
    /// [`CfeAlAlaoui`] with the consistent coefficients (DESIGN erratum 2): seed 002's O(1)
    /// first-order filter, Caputo, accurate only in a band around 1 rad/s.
    CfeAlAlaoui,
    /// [`CfeAlAlaoui`] with the coefficients as printed in seed 002 (a Tustin transform at T/4).
    CfeAlAlaouiPrinted,
}

/// Builds the operator `kind` of order `params.alpha` on step `params.h`, with empty history.
/// `soe` sets the kernel tolerance and horizon of the fast kinds (ignored by the others); an
/// invalid `soe` is reported for the fast kinds only.
pub fn build_operator(
    kind: OperatorKind,
    params: OperatorParams,
    soe: &SoeConfig,
) -> Result<Box<dyn FractionalOperator>, ParamError> {
    Ok(match kind {
        OperatorKind::Fast => Box::new(FastL1::new(params, Definition::Caputo, *soe)?),
        OperatorKind::FastRiemannLiouville => {
            Box::new(FastL1::new(params, Definition::RiemannLiouville, *soe)?)
        }
        OperatorKind::Trapezoid => Box::new(Seed000Trapezoid::new(params, TrapezoidVariant::Corrected)),
        OperatorKind::TrapezoidPrinted => {
            Box::new(Seed000Trapezoid::new(params, TrapezoidVariant::AsPrinted))
        }
        OperatorKind::GrunwaldLetnikov => Box::new(GrunwaldLetnikov::new(params)),
        OperatorKind::L1 => Box::new(L1Caputo::new(params)),
        OperatorKind::CfeAlAlaoui => Box::new(CfeAlAlaoui::new(params, CfeCoefficientSet::Consistent)),
        OperatorKind::CfeAlAlaouiPrinted => Box::new(CfeAlAlaoui::new(params, CfeCoefficientSet::Printed)),
    })
}
