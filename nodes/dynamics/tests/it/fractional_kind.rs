//! Operator selection from configuration, and parameter validation.

use fracsim_dynamics::fractional::soe::SoeConfig;
use fracsim_dynamics::fractional::{build_operator, Definition, OperatorKind, OperatorParams, Sample};
use serde::de::value::{Error as ValueError, StrDeserializer};
use serde::de::IntoDeserializer;
use serde::Deserialize;

/// Parses a configuration string the way a TOML/JSON loader hands it to serde.
fn parse(name: &str) -> Result<OperatorKind, ValueError> {
    let de: StrDeserializer<'_, ValueError> = name.into_deserializer();
    OperatorKind::deserialize(de)
}

#[test]
fn operator_kinds_deserialise_from_snake_case_names() {
    assert_eq!(parse("trapezoid").unwrap(), OperatorKind::Trapezoid);
    assert_eq!(parse("trapezoid_printed").unwrap(), OperatorKind::TrapezoidPrinted);
    assert_eq!(parse("grunwald_letnikov").unwrap(), OperatorKind::GrunwaldLetnikov);
    assert_eq!(parse("l1").unwrap(), OperatorKind::L1);
    assert_eq!(parse("cfe_al_alaoui").unwrap(), OperatorKind::CfeAlAlaoui);
    assert_eq!(parse("cfe_al_alaoui_printed").unwrap(), OperatorKind::CfeAlAlaouiPrinted);
    let err = parse("GrunwaldLetnikov").unwrap_err().to_string();
    assert!(err.contains("unknown variant"), "{err}");
}

/// Each kind builds an empty operator with the requested α and h and the stated definition.
#[test]
fn build_operator_honours_kind_and_params() {
    let params = OperatorParams::new("tyre", 0.45, 1e-3).unwrap();
    for (kind, definition) in [
        (OperatorKind::Trapezoid, Definition::RiemannLiouville),
        (OperatorKind::TrapezoidPrinted, Definition::RiemannLiouville),
        (OperatorKind::GrunwaldLetnikov, Definition::RiemannLiouville),
        (OperatorKind::L1, Definition::Caputo),
        (OperatorKind::CfeAlAlaoui, Definition::Caputo),
        (OperatorKind::CfeAlAlaouiPrinted, Definition::Caputo),
    ] {
        let mut op = build_operator(kind, params, &SoeConfig::default()).unwrap();
        assert_eq!((op.order(), op.step_size(), op.definition()), (0.45, 1e-3, definition), "{kind:?}");
        assert!(op.is_empty());
        assert_eq!(op.evaluate(0.5, Sample::value(1.0)), 0.0, "{kind:?}: empty history gives 0");
        for i in 0..10 {
            op.push(Sample { value: i as f64, rate: 1.0, accel: 0.0 });
        }
        assert_eq!(op.len(), 10);
        let bytes = op.memory_bytes();
        assert!(bytes > 0, "{kind:?}: reports its memory");
        op.reset();
        assert!(op.is_empty(), "{kind:?} reset");
    }
}

/// α must be finite and in (0, 1), h finite and > 0; the error names section and field.
#[test]
fn params_reject_bad_values_naming_the_field() {
    for alpha in [0.0, 1.0, -0.2, 1.5, f64::NAN, f64::INFINITY] {
        let err = OperatorParams::new("tyre", alpha, 1e-3).unwrap_err();
        assert_eq!((err.owner, err.field), ("tyre", "alpha"), "alpha = {alpha}");
        assert!(err.to_string().contains("tyre.alpha"), "{err}");
    }
    for h in [0.0, -1e-3, f64::NAN, f64::INFINITY] {
        let err = OperatorParams::new("tyre", 0.5, h).unwrap_err();
        assert_eq!((err.owner, err.field), ("tyre", "h"), "h = {h}");
        assert!(err.to_string().contains("tyre.h"), "{err}");
    }
    let ok = OperatorParams::new("tyre", 0.5, 1e-3).unwrap();
    assert_eq!((ok.alpha, ok.h), (0.5, 1e-3));
}
