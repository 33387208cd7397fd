//! Line charts for the report: several series over shared axes (linear or logarithmic x),
//! shaded x-bands, solid, dashed or marker styles, several charts side by side in one PNG.

use std::path::Path;

use plotters::coord::ranged1d::ValueFormatter;
use plotters::coord::types::RangedCoordf64;
use plotters::element::DashedPathElement;
use plotters::prelude::*;

/// Font family for all text (resolved through fontconfig).
const FONT: &str = "sans-serif";
/// Width and height of one chart (pixels).
const CHART_PX: (u32, u32) = (760, 520);
/// Series colours, in order.
const COLOURS: [RGBColor; 7] = [
    RGBColor(20, 80, 220),
    RGBColor(220, 60, 20),
    RGBColor(0, 140, 0),
    RGBColor(150, 40, 170),
    RGBColor(230, 150, 0),
    RGBColor(0, 150, 160),
    RGBColor(90, 90, 90),
];

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Style {
    /// A solid line.
    Solid,
    /// A dashed line.
    Dashed,
    /// A circle at every point.
    Markers,
}

/// One series of (x, y) points.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text (empty: not in the legend).
    pub label: String,
    /// The points, in drawing order.
    pub points: Vec<(f64, f64)>,
    /// Line or markers.
    pub style: Style,
    /// Index into the colour cycle.
    pub colour: usize,
}

impl Series {
    /// A series in `style` and colour `colour`.
    pub fn new(label: impl Into<String>, points: Vec<(f64, f64)>, style: Style, colour: usize) -> Self {
        Self { label: label.into(), points, style, colour }
    }
}

/// One chart.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Chart {
    /// Caption.
    pub title: String,
    /// x axis label with unit.
    pub x_label: String,
    /// y axis label with unit.
    pub y_label: String,
    /// Logarithmic x axis (every x must be > 0).
    pub log_x: bool,
    /// The series.
    pub series: Vec<Series>,
    /// Shaded x-intervals (lo, hi) with a legend text, drawn under the series.
    pub bands: Vec<(f64, f64, String)>,
}

/// A failure while drawing or encoding an image.
#[derive(Debug, thiserror::Error)]
#[error("drawing {path}: {message}")]
pub struct ChartError {
    /// The PNG being written.
    pub path: String,
    /// What went wrong.
    pub message: String,
}

fn padded(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = if hi > lo { 0.05 * (hi - lo) } else { lo.abs().max(1e-9) * 0.1 };
    (lo - pad, hi + pad)
}

/// Draws `charts` in a grid of `columns` columns into `path`.
pub fn write_charts(charts: &[Chart], columns: usize, path: &Path) -> Result<(), ChartError> {
    let err = |message: String| ChartError { path: path.display().to_string(), message };
    if charts.is_empty() || columns == 0 {
        return Err(err("nothing to draw".into()));
    }
    let columns = columns.min(charts.len());
    let rows = charts.len().div_ceil(columns);
    let size = (CHART_PX.0 * columns as u32, CHART_PX.1 * rows as u32);
    let root = BitMapBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    for (chart, area) in charts.iter().zip(root.split_evenly((rows, columns)).iter()) {
        draw(chart, area).map_err(err)?;
    }
    root.present().map_err(|e| err(e.to_string()))
}

fn draw(chart: &Chart, area: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>) -> Result<(), String> {
    let xs = chart.series.iter().flat_map(|s| s.points.iter().map(|p| p.0));
    let (x_lo, x_hi) = if chart.log_x {
        let (lo, hi) =
            xs.filter(|x| *x > 0.0).fold((f64::INFINITY, 0.0f64), |(l, h), x| (l.min(x), h.max(x)));
        if lo.is_finite() && hi > lo {
            (lo, hi)
        } else {
            (1.0, 10.0)
        }
    } else {
        padded(xs)
    };
    let (y_lo, y_hi) = padded(chart.series.iter().flat_map(|s| s.points.iter().map(|p| p.1)));
    let mut builder = ChartBuilder::on(area);
    builder.caption(&chart.title, (FONT, 20)).margin(12).x_label_area_size(45).y_label_area_size(75);
    if chart.log_x {
        let mut c =
            builder.build_cartesian_2d((x_lo..x_hi).log_scale(), y_lo..y_hi).map_err(|e| e.to_string())?;
        draw_mesh_and_content(&mut c, chart, (y_lo, y_hi))
    } else {
        let mut c = builder.build_cartesian_2d(x_lo..x_hi, y_lo..y_hi).map_err(|e| e.to_string())?;
        draw_mesh_and_content(&mut c, chart, (y_lo, y_hi))
    }
}

fn draw_mesh_and_content<'a, X>(
    c: &mut ChartContext<'a, BitMapBackend<'a>, Cartesian2d<X, RangedCoordf64>>,
    chart: &Chart,
    y_range: (f64, f64),
) -> Result<(), String>
where
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    c.configure_mesh()
        .x_desc(chart.x_label.as_str())
        .y_desc(chart.y_label.as_str())
        .axis_desc_style((FONT, 16))
        .label_style((FONT, 13))
        .draw()
        .map_err(|e| e.to_string())?;
    draw_content(c, chart, y_range)
}

fn draw_content<'a, X>(
    c: &mut ChartContext<'a, BitMapBackend<'a>, Cartesian2d<X, RangedCoordf64>>,
    chart: &Chart,
    (y_lo, y_hi): (f64, f64),
) -> Result<(), String>
where
    X: Ranged<ValueType = f64>,
{
    let band_colour = RGBColor(255, 215, 215);
    for (lo, hi, label) in &chart.bands {
        let s = c
            .draw_series(std::iter::once(Rectangle::new([(*lo, y_lo), (*hi, y_hi)], band_colour.filled())))
            .map_err(|e| e.to_string())?;
        if !label.is_empty() {
            s.label(label.as_str())
                .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 20, y + 6)], band_colour.filled()));
        }
    }
    let mut labelled = false;
    for s in &chart.series {
        let colour = COLOURS[s.colour % COLOURS.len()];
        let points = s.points.iter().copied();
        let drawn = match s.style {
            Style::Solid => c.draw_series(LineSeries::new(points, colour.stroke_width(2))),
            Style::Dashed => c.draw_series(DashedLineSeries::new(points, 7, 5, colour.stroke_width(2))),
            Style::Markers => c.draw_series(points.map(|p| Circle::new(p, 3, colour.stroke_width(1)))),
        }
        .map_err(|e| e.to_string())?;
        if !s.label.is_empty() {
            labelled = true;
            let style = s.style;
            drawn.label(s.label.as_str()).legend(move |(x, y)| match style {
                Style::Markers => Circle::new((x + 10, y), 3, colour.stroke_width(1)).into_dyn(),
                Style::Dashed => {
                    DashedPathElement::new([(x, y), (x + 20, y)], 4, 3, colour.stroke_width(2)).into_dyn()
                }
                Style::Solid => PathElement::new([(x, y), (x + 20, y)], colour.stroke_width(2)).into_dyn(),
            });
        }
    }
    if labelled || chart.bands.iter().any(|b| !b.2.is_empty()) {
        c.configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .label_font((FONT, 13))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}
