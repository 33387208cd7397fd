//! PNG plot of a recording: the model's panels (e.g. y_C and φ for the half-car) stacked over a
//! shared time axis.

use std::path::Path;

use plotters::prelude::*;

use crate::series::Panel;

/// Width of the image (pixels).
pub const WIDTH_PX: u32 = 1200;
/// Height of one panel (pixels).
const PANEL_HEIGHT_PX: u32 = 380;
/// Font family for all text (resolved through fontconfig).
const FONT: &str = "sans-serif";
/// Series colours, in order.
const COLOURS: [RGBColor; 4] =
    [RGBColor(20, 80, 220), RGBColor(220, 60, 20), RGBColor(0, 140, 0), RGBColor(90, 90, 90)];

/// A failure while drawing or encoding the image.
#[derive(Debug, thiserror::Error)]
#[error("plotting {path}: {message}")]
pub struct PngError {
    /// The PNG being written.
    pub path: String,
    /// What went wrong.
    pub message: String,
}

fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = if hi > lo { 0.05 * (hi - lo) } else { lo.abs().max(1e-6) * 0.1 };
    (lo - pad, hi + pad)
}

/// Draws `panels` (each over simulation time) into `path`, titled `title`.
pub fn write_png(panels: &[Panel], title: &str, path: &Path) -> Result<(), PngError> {
    let err = |message: String| PngError { path: path.display().to_string(), message };
    if panels.is_empty() {
        return Err(err("nothing to plot".to_string()));
    }
    let height = PANEL_HEIGHT_PX * panels.len() as u32 + 40;
    let root = BitMapBackend::new(path, (WIDTH_PX, height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let root = root.titled(title, (FONT, 24)).map_err(|e| err(e.to_string()))?;
    let areas = root.split_evenly((panels.len(), 1));
    let t_range = range(panels.iter().flat_map(|p| p.signals.iter().flat_map(|s| s.t_s.iter().copied())));
    for (panel, area) in panels.iter().zip(areas.iter()) {
        let y_range = range(panel.signals.iter().flat_map(|s| s.values.iter().copied()));
        let mut chart = ChartBuilder::on(area)
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(80)
            .build_cartesian_2d(t_range.0..t_range.1, y_range.0..y_range.1)
            .map_err(|e| err(e.to_string()))?;
        chart
            .configure_mesh()
            .x_desc("simulation time t (s)")
            .y_desc(panel.y_desc.as_str())
            .axis_desc_style((FONT, 18))
            .label_style((FONT, 14))
            .draw()
            .map_err(|e| err(e.to_string()))?;
        for (i, s) in panel.signals.iter().enumerate() {
            let colour = COLOURS[i % COLOURS.len()];
            // A dense (decimated) series zigzags within each pixel column: a wide stroke's
            // mitred joins at those sharp turns would spike across the picture.
            let width = if s.t_s.len() > WIDTH_PX as usize { 1 } else { 2 };
            chart
                .draw_series(LineSeries::new(
                    s.t_s.iter().copied().zip(s.values.iter().copied()),
                    colour.stroke_width(width),
                ))
                .map_err(|e| err(e.to_string()))?
                .label(s.name.as_str())
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], colour.stroke_width(2)));
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .label_font((FONT, 15))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(|e| err(e.to_string()))?;
    }
    root.present().map_err(|e| err(e.to_string()))?;
    Ok(())
}
