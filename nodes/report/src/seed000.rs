//! Seed 000: the half-car with fractional tyre damping on the reconstructed harmonic road —
//! y_C, φ, y₁, y₂ at the paper's four speeds through the graph, against the exact frequency
//! response and the paper's amplitudes, and where the tyre's D^α starts to matter (α, c₂).

use std::path::Path;

use fracsim_dynamics::analysis::frequency_response::{half_car_response_with_order, HalfCarAmplitudes};
use fracsim_dynamics::models::HalfCarParams;
use fracsim_msgs::HalfCarState;
use fracsim_plot::metrics::{paper_half_car, tail_amplitude, whole_periods_window, RoadExcitation};

use crate::chart::{write_charts, Chart, Series, Style};
use crate::graph::GraphCase;
use crate::signals::{points, signal, states};
use crate::table::{markdown, Comparison};
use crate::{Context, ReportError, Section};

/// The paper's speeds (km/h).
pub const SPEEDS_KMH: [f64; 4] = [25.0, 35.0, 50.0, 60.0];
/// Graph runs this section makes.
pub const GRAPH_RUNS: usize = SPEEDS_KMH.len();
/// The reconstructed road (DESIGN §4.1): amplitude (m) and wavelength (m).
const ROAD_AMPLITUDE_M: f64 = 0.05;
const ROAD_WAVELENGTH_M: f64 = 15.0;
/// Tyre orders of the sensitivity figure.
const SENSITIVITY_ORDERS: [f64; 5] = [0.1, 0.3, 0.5, 0.7, 0.9];
/// c₂ range of the sensitivity figure (N·s^α/m).
const SENSITIVITY_C2: (f64, f64) = (10.0, 1.0e4);
/// A change of the amplitude counted as "starting to matter".
const MATTERS_REL: f64 = 0.01;
/// Above this our amplitude and the paper's are called different (the paper's numbers are read
/// off its figures to about two digits).
const PAPER_READING_REL: f64 = 0.05;

/// The four amplitudes of one recorded speed.
#[derive(Debug, Clone, Copy)]
struct Measured {
    speed_kmh: f64,
    ours: HalfCarAmplitudes,
    exact: HalfCarAmplitudes,
}

fn road(speed_kmh: f64) -> RoadExcitation {
    RoadExcitation { speed_kmh, amplitude_m: ROAD_AMPLITUDE_M, wavelength_m: ROAD_WAVELENGTH_M }
}

/// The exact response of `params` with tyre order `order` and tyre damping `c2` (front and rear)
/// on the reconstructed road at `speed_kmh`.
pub(crate) fn response(
    params: &HalfCarParams,
    order: f64,
    c2: f64,
    speed_kmh: f64,
) -> Result<HalfCarAmplitudes, ReportError> {
    let r = road(speed_kmh);
    let p = HalfCarParams { c2, c4: c2, ..*params };
    let delay = p.wheelbase_m() / (speed_kmh / 3.6);
    Ok(half_car_response_with_order(&p, order, r.omega_rad_s(), r.amplitude_m, delay)?)
}

/// The four amplitudes of the half-car recording at `path` (a run of `duration_s` at `speed_kmh`)
/// over the whole road periods of its second half, and its states.
pub(crate) fn recorded_amplitudes(
    path: &Path,
    duration_s: f64,
    speed_kmh: f64,
) -> Result<(HalfCarAmplitudes, Vec<HalfCarState>), ReportError> {
    let s = states::<HalfCarState>(path)?;
    let (_, window) = whole_periods_window(duration_s, road(speed_kmh).period_s()).ok_or_else(|| {
        ReportError::Recording { path: path.to_path_buf(), message: "shorter than one road period".into() }
    })?;
    let amp = |name: &str, f: fn(&HalfCarState) -> f64| {
        tail_amplitude(&signal(name, &s, |m| m.stamp.as_secs_f64(), f), window).unwrap_or(f64::NAN)
    };
    let ours = HalfCarAmplitudes {
        y_c: amp("y_C", |m| m.y_c),
        phi: amp("φ", |m| m.phi),
        y1: amp("y1", |m| m.y1),
        y2: amp("y2", |m| m.y2),
    };
    Ok((ours, s))
}

/// Builds the section: runs, table, time histories and the sensitivity figure.
pub fn section(ctx: &mut Context<'_>) -> Result<Section, ReportError> {
    let params = HalfCarParams::default();
    let duration = ctx.pick(20.0, 12.0);
    let mut measured = Vec::new();
    let mut histories: Vec<(f64, Vec<HalfCarState>)> = Vec::new();
    for v in SPEEDS_KMH {
        let case = GraphCase::new(
            &format!("seed000-{v:.0}kmh"),
            &format!("seed 000: half-car at {v:.0} km/h"),
            "half-car",
            duration,
        )
        .set(format!("road.speed_kmh={v}"));
        let path = ctx.runner.run(&case, ctx.progress)?;
        let (ours, s) = recorded_amplitudes(&path, duration, v)?;
        measured.push(Measured { speed_kmh: v, ours, exact: response(&params, params.alpha, params.c2, v)? });
        histories.push((v, s));
    }
    let rows = rows(&measured);
    let mut figures = vec![time_histories(ctx, &histories)?];
    let (sensitivity, thresholds) = sensitivity(ctx, &params)?;
    figures.push(sensitivity);

    let mut md = format!(
        "Half-car of Table 1 (α = {alpha}, c₂ = c₄ = {c2} N·s^α/m) on the road the paper describes but does not \
         print, reconstructed as u₁(t) = A sin(2πvt/L), u₂(t) = u₁(t − (a₁+a₂)/v), A = {A} m, L = {L} m \
         (DESIGN.md §4.1). Amplitude = half peak-to-peak over the whole road periods of the second half of \
         a {duration} s run; \"exact\" is the frequency response with |k₂ + c₂(iω)^α| tyres.\n\n",
        alpha = params.alpha,
        c2 = params.c2,
        A = ROAD_AMPLITUDE_M,
        L = ROAD_WAVELENGTH_M,
    );
    md.push_str(&markdown(&rows));
    md.push_str(&format!(
        "\n![y_C, φ, y₁, y₂ over time at the four speeds (the paper's Figs. 5–8)]({})\n\n",
        figures[0]
    ));
    md.push_str(
        "**When does the fractional tyre damping matter?** At the paper's c₂ = 10 N·s^α/m against \
         k₂ = 284 000 N/m it changes the amplitudes by about 2·10⁻⁵: the paper's results are those of a \
         tyre without damping. The figure shows the change of y_C at 60 km/h against c₂ = 0 for α from 0.1 \
         to 0.9; it reaches 1 % at\n\n| α | c₂ where y_C changes by 1 % (N·s^α/m) |\n|---:|---:|\n",
    );
    for (alpha, c2) in thresholds {
        md.push_str(&format!(
            "| {alpha} | {} |\n",
            c2.map(|c| format!("{c:.0}")).unwrap_or_else(|| "above 10⁴".into())
        ));
    }
    md.push_str(&format!("\n![change of the amplitudes against c₂ and α]({})\n", figures[1]));
    Ok(Section {
        title: "Seed 000: half-car with fractional tyre damping".into(),
        markdown: md,
        rows,
        figures,
    })
}

fn rows(measured: &[Measured]) -> Vec<Comparison> {
    let mut rows = Vec::new();
    for m in measured {
        let v = m.speed_kmh;
        let paper = paper_half_car(v);
        let reason = |ours: f64, paper: f64| {
            if ((ours - paper) / paper).abs() > PAPER_READING_REL {
                "the paper's road is not printed; ours is reconstructed (one A, L for all speeds)".to_string()
            } else {
                String::new()
            }
        };
        let mut y = Comparison::new(format!("y_C at {v:.0} km/h (m)"), m.ours.y_c).exact(m.exact.y_c);
        let mut phi = Comparison::new(format!("φ at {v:.0} km/h (rad)"), m.ours.phi).exact(m.exact.phi);
        if let Some((py, pphi)) = paper {
            y = y.paper(py).reason(reason(m.ours.y_c, py));
            phi = phi.paper(pphi).reason(reason(m.ours.phi, pphi));
        }
        rows.push(y);
        rows.push(phi);
        rows.push(
            Comparison::new(format!("y₁ at {v:.0} km/h (m)"), m.ours.y1)
                .exact(m.exact.y1)
                .reason("the paper plots y₁ (Fig. 7) without numbers"),
        );
        rows.push(
            Comparison::new(format!("y₂ at {v:.0} km/h (m)"), m.ours.y2)
                .exact(m.exact.y2)
                .reason("the paper plots y₂ (Fig. 8) without numbers"),
        );
    }
    rows
}

fn time_histories(ctx: &Context<'_>, histories: &[(f64, Vec<HalfCarState>)]) -> Result<String, ReportError> {
    type Field = fn(&HalfCarState) -> f64;
    let panels: [(&str, &str, Field); 4] = [
        ("Fig. 5: body bounce", "y_C (m)", |m| m.y_c),
        ("Fig. 6: pitch", "φ (rad)", |m| m.phi),
        ("Fig. 7: front wheel", "y₁ (m)", |m| m.y1),
        ("Fig. 8: rear wheel", "y₂ (m)", |m| m.y2),
    ];
    let charts: Vec<Chart> = panels
        .iter()
        .map(|(title, y_label, f)| Chart {
            title: format!("seed 000 {title}"),
            x_label: "t (s)".into(),
            y_label: (*y_label).into(),
            series: histories
                .iter()
                .enumerate()
                .map(|(i, (v, s))| {
                    Series::new(
                        format!("{v:.0} km/h"),
                        points(s, 5, |m| m.stamp.as_secs_f64(), f),
                        Style::Solid,
                        i,
                    )
                })
                .collect(),
            ..Chart::default()
        })
        .collect();
    let name = "seed000-time-histories.png".to_string();
    write_charts(&charts, 2, &ctx.figure_path(&name))?;
    Ok(name)
}

/// A tyre order and the c₂ (N·s^α/m) where y_C has changed by 1 % (None: not below 10⁴).
type Threshold = (f64, Option<f64>);

/// The relative change of y_C and y₁ at 60 km/h against c₂ = 0, over c₂ and α; and per α the
/// c₂ where y_C has changed by 1 % (bisection on the exact response).
fn sensitivity(ctx: &Context<'_>, params: &HalfCarParams) -> Result<(String, Vec<Threshold>), ReportError> {
    let v = 60.0;
    let none = response(params, 0.5, 0.0, v)?;
    let c2s: Vec<f64> = (0..=60)
        .map(|i| SENSITIVITY_C2.0 * (SENSITIVITY_C2.1 / SENSITIVITY_C2.0).powf(i as f64 / 60.0))
        .collect();
    let mut charts = Vec::new();
    type Pick = fn(&HalfCarAmplitudes) -> f64;
    for (title, pick) in [("y_C", (|a| a.y_c) as Pick), ("y₁", (|a| a.y1) as Pick)] {
        let mut series = Vec::new();
        for (i, alpha) in SENSITIVITY_ORDERS.iter().enumerate() {
            let mut pts = Vec::new();
            for &c2 in &c2s {
                let r = response(params, *alpha, c2, v)?;
                pts.push((c2, 100.0 * (pick(&r) / pick(&none) - 1.0)));
            }
            series.push(Series::new(format!("α = {alpha}"), pts, Style::Solid, i));
        }
        charts.push(Chart {
            title: format!("seed 000: {title} at 60 km/h against c₂ = 0"),
            x_label: "c₂ = c₄ (N·s^α/m)".into(),
            y_label: format!("change of the {title} amplitude (%)"),
            log_x: true,
            series,
            bands: Vec::new(),
        });
    }
    let mut thresholds = Vec::new();
    for alpha in SENSITIVITY_ORDERS {
        let change = |c2: f64| -> Result<f64, ReportError> {
            Ok((response(params, alpha, c2, v)?.y_c / none.y_c - 1.0).abs())
        };
        let (mut lo, mut hi) = SENSITIVITY_C2;
        if change(hi)? < MATTERS_REL {
            thresholds.push((alpha, None));
            continue;
        }
        while hi / lo > 1.001 {
            let mid = (lo * hi).sqrt();
            if change(mid)? < MATTERS_REL {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        thresholds.push((alpha, Some(hi)));
    }
    let name = "seed000-sensitivity.png".to_string();
    write_charts(&charts, 2, &ctx.figure_path(&name))?;
    Ok((name, thresholds))
}
