//! The sweep's PNG: the numeric steady amplitudes over eq. 39's curve (stable solid, unstable
//! dashed), with the band where the trivial solution is unstable shaded (analytic) and
//! underlined (numeric).

use std::path::Path;

use plotters::element::DashedPathElement;
use plotters::prelude::*;

use crate::analytic::{amplitude_frequency_curve, CurvePiece};
use crate::sweep::SweepResult;

/// Image size (pixels).
const SIZE_PX: (u32, u32) = (1100, 750);
/// Amplitudes traced for the analytic curve (a ∈ [0, a_max]).
const CURVE_SAMPLES: usize = 4000;
/// Largest amplitude the analytic curve is traced to.
const CURVE_A_MAX: f64 = 5.0;
/// Font family for all text (resolved through fontconfig).
const FONT: &str = "sans-serif";

/// A failure while drawing or encoding the image.
#[derive(Debug, thiserror::Error)]
#[error("plotting {path}: {message}")]
pub struct PlotError {
    /// The PNG being written.
    pub path: String,
    /// What went wrong (from plotters or from the curve tracing).
    pub message: String,
}

/// Keeps the parts of `points` with η inside [lo, hi]; a path leaving the range is cut there.
fn clip_to_range(points: &[(f64, f64)], lo: f64, hi: f64) -> Vec<Vec<(f64, f64)>> {
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut current = Vec::new();
    for &pt in points {
        if pt.0 >= lo && pt.0 <= hi {
            current.push(pt);
        } else if current.len() > 1 {
            out.push(std::mem::take(&mut current));
        } else {
            current.clear();
        }
    }
    if current.len() > 1 {
        out.push(current);
    }
    out
}

/// Draws the figure for `result` into `path` (PNG).
pub fn write_png(result: &SweepResult, path: &Path) -> Result<(), PlotError> {
    let err = |message: String| PlotError { path: path.display().to_string(), message };
    let cfg = &result.config;
    let pieces =
        amplitude_frequency_curve(&cfg.params, CURVE_A_MAX, CURVE_SAMPLES).map_err(|e| err(e.to_string()))?;
    let (x_lo, x_hi) =
        if cfg.points > 1 { (cfg.eta_min, cfg.eta_max) } else { (cfg.eta_min - 0.01, cfg.eta_min + 0.01) };
    let clipped: Vec<(bool, Vec<(f64, f64)>)> = pieces
        .iter()
        .flat_map(|CurvePiece { stable, points }| {
            clip_to_range(points, x_lo, x_hi).into_iter().map(move |p| (*stable, p))
        })
        .collect();
    let a_top = clipped
        .iter()
        .flat_map(|(_, p)| p.iter().map(|&(_, a)| a))
        .chain(result.points.iter().flat_map(|p| [p.small.amplitude, p.large.amplitude]))
        .filter(|a| a.is_finite())
        .fold(0.0_f64, f64::max);
    let y_hi = (1.15 * a_top).max(0.1);

    let root = BitMapBackend::new(path, SIZE_PX).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let mut chart = ChartBuilder::on(&root)
        .caption("Seed 003: amplitude-frequency curve (eq. 39) and numerical steady states", (FONT, 24))
        .margin(20)
        .x_label_area_size(55)
        .y_label_area_size(70)
        .build_cartesian_2d(x_lo..x_hi, 0.0..y_hi)
        .map_err(|e| err(e.to_string()))?;
    chart
        .configure_mesh()
        .x_desc("η = Ω/(2ω)")
        .y_desc("amplitude a")
        .axis_desc_style((FONT, 22))
        .label_style((FONT, 16))
        .draw()
        .map_err(|e| err(e.to_string()))?;

    let band_colour = RGBColor(255, 215, 215);
    if let Some((lo, hi)) = result.analytic_band {
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(lo.max(x_lo), 0.0), (hi.min(x_hi), y_hi)],
                band_colour.filled(),
            )))
            .map_err(|e| err(e.to_string()))?
            .label(format!("trivial solution unstable (eq. 39, a→0): η ∈ ({lo:.5}, {hi:.5})"))
            .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 20, y + 6)], band_colour.filled()));
    }
    let bar_h = 0.012 * y_hi;
    let half_step =
        if cfg.points > 1 { 0.5 * (cfg.eta_max - cfg.eta_min) / (cfg.points - 1) as f64 } else { 0.0 };
    let numeric_colour = RGBColor(0, 140, 0);
    let bands = result.numeric_bands();
    for (i, (lo, hi)) in bands.iter().enumerate() {
        let series = chart
            .draw_series(std::iter::once(Rectangle::new(
                [((lo - half_step).max(x_lo), 0.0), ((hi + half_step).min(x_hi), bar_h)],
                numeric_colour.filled(),
            )))
            .map_err(|e| err(e.to_string()))?;
        if i == 0 {
            series
                .label("numeric band: small IC grew (grid points ± half a step)")
                .legend(move |(x, y)| Rectangle::new([(x, y - 3), (x + 20, y + 3)], numeric_colour.filled()));
        }
    }

    let (mut stable_labelled, mut unstable_labelled) = (false, false);
    for (stable, pts) in &clipped {
        if *stable {
            let s = chart
                .draw_series(LineSeries::new(pts.iter().copied(), BLACK.stroke_width(2)))
                .map_err(|e| err(e.to_string()))?;
            if !stable_labelled {
                s.label("eq. 39, stable")
                    .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLACK.stroke_width(2)));
                stable_labelled = true;
            }
        } else {
            let s = chart
                .draw_series(DashedLineSeries::new(pts.iter().copied(), 7, 5, BLACK.stroke_width(2)))
                .map_err(|e| err(e.to_string()))?;
            if !unstable_labelled {
                s.label("eq. 39, unstable").legend(|(x, y)| {
                    DashedPathElement::new([(x, y), (x + 20, y)], 4, 3, BLACK.stroke_width(2))
                });
                unstable_labelled = true;
            }
        }
    }

    let small_colour = RGBColor(20, 80, 220);
    let large_colour = RGBColor(220, 60, 20);
    let small = chart
        .draw_series(result.points.iter().map(|p| {
            let style = if p.small.settled { small_colour.filled() } else { small_colour.stroke_width(1) };
            Circle::new((p.eta, p.small.amplitude), 5, style)
        }))
        .map_err(|e| err(e.to_string()))?;
    small
        .label(format!("numeric from x = {} sin ωt (hollow: not settled)", cfg.small_ic))
        .legend(move |(x, y)| Circle::new((x + 10, y), 5, small_colour.filled()));
    // plotters fills TriangleMarker whatever the style, so unsettled ones are drawn as outlines.
    let large = chart
        .draw_series(
            result
                .points
                .iter()
                .filter(|p| p.large.settled)
                .map(|p| TriangleMarker::new((p.eta, p.large.amplitude), 7, large_colour.filled())),
        )
        .map_err(|e| err(e.to_string()))?;
    large
        .label(format!("numeric from x = {} sin ωt (hollow: not settled)", cfg.large_ic))
        .legend(move |(x, y)| TriangleMarker::new((x + 10, y), 7, large_colour.filled()));
    chart
        .draw_series(result.points.iter().filter(|p| !p.large.settled).map(|p| {
            EmptyElement::at((p.eta, p.large.amplitude))
                + PathElement::new(vec![(0, -7), (6, 4), (-6, 4), (0, -7)], large_colour.stroke_width(1))
        }))
        .map_err(|e| err(e.to_string()))?;

    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font((FONT, 15))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(|e| err(e.to_string()))?;
    root.present().map_err(|e| err(e.to_string()))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clipping_cuts_paths_at_the_range() {
        let pts = [(0.0, 1.0), (1.0, 1.0), (2.0, 1.0), (3.0, 1.0), (1.5, 2.0), (1.2, 2.0)];
        let parts = clip_to_range(&pts, 0.5, 2.5);
        assert_eq!(parts, vec![vec![(1.0, 1.0), (2.0, 1.0)], vec![(1.5, 2.0), (1.2, 2.0)]]);
        assert!(clip_to_range(&pts, 10.0, 11.0).is_empty());
    }
}
