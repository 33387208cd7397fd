//! The sweep's CSV: `eta,numeric_small_ic,numeric_large_ic,analytic_stable,analytic_unstable`.
//!
//! One row per grid η carries both numeric amplitudes and the smallest stable and smallest
//! unstable root of eq. 39 there (empty cells where there is none). When eq. 39 has several
//! stable or several unstable roots at one η, further rows with the same η follow, carrying the
//! next roots in ascending order and empty numeric cells — so no root is dropped and
//! the numeric values appear once per η. Numbers are written with 8 decimals.

use std::io::Write;

use crate::sweep::SweepResult;

/// The header line (without newline).
pub const CSV_HEADER: &str = "eta,numeric_small_ic,numeric_large_ic,analytic_stable,analytic_unstable";

/// Decimal places written (1e-8 resolution: far finer than the 1e-3 settling tolerance and
/// than any sensible η spacing).
const DECIMALS: usize = 8;

/// A cell: the value with [`DECIMALS`] decimals, or empty.
fn cell(value: Option<f64>) -> String {
    value.map(|v| format!("{v:.DECIMALS$}")).unwrap_or_default()
}

/// Writes `result` as CSV to `out`.
pub fn write_csv(result: &SweepResult, out: &mut impl Write) -> std::io::Result<()> {
    writeln!(out, "{CSV_HEADER}")?;
    for p in &result.points {
        let rows = p.analytic.stable.len().max(p.analytic.unstable.len()).max(1);
        for row in 0..rows {
            let (small, large) =
                if row == 0 { (Some(p.small.amplitude), Some(p.large.amplitude)) } else { (None, None) };
            writeln!(
                out,
                "{},{},{},{},{}",
                cell(Some(p.eta)),
                cell(small),
                cell(large),
                cell(p.analytic.stable.get(row).copied()),
                cell(p.analytic.unstable.get(row).copied()),
            )?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analytic::AnalyticRoots;
    use crate::numeric::OperatorChoice;
    use crate::settle::{SettleConfig, SettledAmplitude};
    use crate::sweep::{SweepConfig, SweepPoint};
    use fracsim_dynamics::models::ThirdOrderParams;

    fn point(eta: f64, stable: Vec<f64>, unstable: Vec<f64>) -> SweepPoint {
        let run = |a| SettledAmplitude { amplitude: a, settled: true, time_s: 1.0 };
        SweepPoint {
            eta,
            small: run(0.25),
            large: run(0.5),
            analytic: AnalyticRoots { stable, unstable },
            trivial_growth_per_s: 0.0,
        }
    }

    /// The row rule: one row per η, extra rows (same η, empty numeric cells) for second and
    /// further roots of a kind.
    #[test]
    fn extra_roots_get_extra_rows() {
        let config = SweepConfig {
            params: ThirdOrderParams::default(),
            eta_min: 0.9,
            eta_max: 1.1,
            points: 2,
            h: 0.01,
            small_ic: 0.01,
            large_ic: 1.0,
            operator: OperatorChoice::Fast,
            settle: SettleConfig::default(),
        };
        let result = SweepResult {
            config,
            points: vec![point(0.9, vec![], vec![]), point(1.1, vec![0.1, 0.3], vec![0.2])],
            analytic_band: None,
        };
        let mut buf = Vec::new();
        write_csv(&result, &mut buf).unwrap();
        let text = String::from_utf8(buf).unwrap();
        let expected = [
            CSV_HEADER,
            "0.90000000,0.25000000,0.50000000,,",
            "1.10000000,0.25000000,0.50000000,0.10000000,0.20000000",
            "1.10000000,,,0.30000000,",
        ];
        assert_eq!(text.lines().collect::<Vec<_>>(), expected);
    }
}
