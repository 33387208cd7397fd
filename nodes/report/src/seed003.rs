//! Seed 003: the third-order parametric oscillator with dynamic friction and fractional damping —
//! the amplitude–frequency families of Figs. 1–3 (numeric points over eq. 39, stable solid,
//! unstable dashed), the instability regions of Figs. 4–6 and Fig. 7's numeric-against-analytic
//! comparison from the sweep tool, and the paper's case through the graph.

use fracsim_dynamics::analysis::amplitude_frequency::trivial_instability_band;
use fracsim_dynamics::analysis::steady_state_amplitude;
use fracsim_dynamics::models::ThirdOrderParams;
use fracsim_msgs::ThirdOrderState;
use fracsim_sweep::analytic::{amplitude_frequency_curve, roots_at};
use fracsim_sweep::numeric::OperatorChoice;
use fracsim_sweep::settle::SettleConfig;
use fracsim_sweep::sweep::{run_sweep, SweepConfig, SweepResult};

use crate::chart::{write_charts, Chart, Series, Style};
use crate::graph::GraphCase;
use crate::signals::states;
use crate::table::{markdown, Comparison};
use crate::{Context, ReportError, Section};

/// Graph runs this section makes.
pub const GRAPH_RUNS: usize = 1;
/// η range of the family figures (the resonance of every family member lies inside).
const ETA_RANGE: (f64, f64) = (0.985, 1.03);
/// Sweep step (s) and initial amplitudes, as `fracsim-sweep third-order` uses.
const STEP_S: f64 = 0.01;
const SMALL_IC: f64 = 0.01;
const LARGE_IC: f64 = 0.8;
/// Highest amplitude drawn for eq. 39.
const CURVE_A_MAX: f64 = 1.2;

/// One family: the figure, the parameter varied and its values.
struct Family {
    figure: &'static str,
    name: &'static str,
    values: &'static [f64],
    apply: fn(f64) -> ThirdOrderParams,
}

const FAMILIES: [Family; 3] = [
    Family {
        figure: "Fig. 1",
        name: "δ_p",
        values: &[0.0, 0.01, 0.05],
        apply: |v| ThirdOrderParams { delta_p: v, ..ThirdOrderParams::default() },
    },
    Family {
        figure: "Fig. 2",
        name: "p",
        values: &[0.1, 0.5, 0.9],
        apply: |v| ThirdOrderParams { p: v, ..ThirdOrderParams::default() },
    },
    Family {
        figure: "Fig. 3",
        name: "h₂",
        values: &[0.005, 0.01, 0.05, 0.1],
        apply: |v| ThirdOrderParams { h2: v, ..ThirdOrderParams::default() },
    },
];

fn sweep(
    ctx: &mut Context<'_>,
    params: ThirdOrderParams,
    points: usize,
    label: &str,
) -> Result<SweepResult, ReportError> {
    let config = SweepConfig {
        params,
        eta_min: ETA_RANGE.0,
        eta_max: ETA_RANGE.1,
        points,
        h: STEP_S,
        small_ic: SMALL_IC,
        large_ic: LARGE_IC,
        operator: OperatorChoice::Fast,
        settle: SettleConfig::default(),
    };
    let start = std::time::Instant::now();
    let _ = write!(ctx.progress, "seed 003 sweep: {label} ({points} η × 2 runs) … ");
    let _ = ctx.progress.flush();
    let result = run_sweep(&config)?;
    let _ = writeln!(ctx.progress, "{:.1} s", start.elapsed().as_secs_f64());
    Ok(result)
}

/// Eq. 39's curve for `params` inside the η range, as solid (stable) and dashed (unstable) series.
fn curve_series(params: &ThirdOrderParams, label: &str, colour: usize) -> Result<Vec<Series>, ReportError> {
    let mut out = Vec::new();
    for piece in amplitude_frequency_curve(params, CURVE_A_MAX, 1200)? {
        let mut run: Vec<(f64, f64)> = Vec::new();
        let flush = |run: &mut Vec<(f64, f64)>, out: &mut Vec<Series>| {
            if run.len() > 1 {
                let style = if piece.stable { Style::Solid } else { Style::Dashed };
                let first_of_colour = !out.iter().any(|s: &Series| s.colour == colour && !s.label.is_empty());
                let l = if first_of_colour && piece.stable { label.to_string() } else { String::new() };
                out.push(Series::new(l, std::mem::take(run), style, colour));
            }
            run.clear();
        };
        for &(eta, a) in &piece.points {
            if (ETA_RANGE.0..=ETA_RANGE.1).contains(&eta) {
                run.push((eta, a));
            } else {
                flush(&mut run, &mut out);
            }
        }
        flush(&mut run, &mut out);
    }
    Ok(out)
}

/// The numeric steady states of a sweep as markers (large-IC runs, and small-IC runs that grew).
fn numeric_series(result: &SweepResult, colour: usize) -> Series {
    let mut pts: Vec<(f64, f64)> =
        result.points.iter().filter(|p| p.large.settled).map(|p| (p.eta, p.large.amplitude)).collect();
    pts.extend(
        result
            .points
            .iter()
            .filter(|p| p.small.settled && p.small_ic_grew(SMALL_IC))
            .map(|p| (p.eta, p.small.amplitude)),
    );
    Series::new("", pts, Style::Markers, colour)
}

/// One parameter–η plane: the parameter, its range, the family of [`FAMILIES`] that sweeps it.
struct Plane {
    name: &'static str,
    range: (f64, f64),
    family: Option<usize>,
    apply: fn(f64) -> ThirdOrderParams,
}

/// The region where x = 0 is unstable in the plane of η and one parameter (δ_p, p, the
/// excitation c): its edges from eq. 39 at a → 0, crossed inside, and the grid points of the
/// family sweeps where the simulated small start grew.
fn parameter_eta_charts(grew: &[(usize, f64, f64)]) -> Result<Vec<Chart>, ReportError> {
    let planes = [
        Plane {
            name: "δ_p",
            range: (0.0, 0.05),
            family: Some(0),
            apply: |v| ThirdOrderParams { delta_p: v, ..ThirdOrderParams::default() },
        },
        Plane {
            name: "p",
            range: (0.05, 0.95),
            family: Some(1),
            apply: |v| ThirdOrderParams { p: v, ..ThirdOrderParams::default() },
        },
        Plane {
            name: "c",
            range: (0.005, 0.1),
            family: None,
            apply: |v| ThirdOrderParams { c: v, ..ThirdOrderParams::default() },
        },
    ];
    let mut charts = Vec::new();
    for Plane { name, range: (lo, hi), family, apply } in planes {
        let (mut lower, mut upper, mut crossed) = (Vec::new(), Vec::new(), Vec::new());
        for i in 0..=40 {
            let v = lo + (hi - lo) * i as f64 / 40.0;
            if let Some((a, b)) = trivial_instability_band(&apply(v))? {
                lower.push((a, v));
                upper.push((b, v));
                if i % 4 == 0 {
                    crossed.extend((1..8).map(|k| (a + (b - a) * k as f64 / 8.0, v)));
                }
            }
        }
        let mut series = vec![
            Series::new("edge (eq. 39, a → 0)", lower, Style::Solid, 0),
            Series::new("", upper, Style::Solid, 0),
            Series::new("x = 0 unstable", crossed, Style::Markers, 6),
        ];
        if let Some(f) = family {
            let pts: Vec<(f64, f64)> = grew.iter().filter(|g| g.0 == f).map(|g| (g.2, g.1)).collect();
            series.push(Series::new("simulation: the small start grew", pts, Style::Markers, 1));
        }
        charts.push(Chart {
            title: format!("seed 003: where x = 0 is unstable, η and {name}"),
            x_label: "η = Ω/(2ω)".into(),
            y_label: name.into(),
            series,
            ..Chart::default()
        });
    }
    Ok(charts)
}

/// Builds the section.
pub fn section(ctx: &mut Context<'_>) -> Result<Section, ReportError> {
    // Grids with η = 1 on them: steps of 0.0025 and 0.0075.
    let points = ctx.pick(19, 7);
    let mut rows = Vec::new();
    let mut charts = Vec::new();
    // (family index, parameter value, η where the small start grew), for the parameter–η figure.
    let mut grew: Vec<(usize, f64, f64)> = Vec::new();
    for (f, family) in FAMILIES.iter().enumerate() {
        let mut series = Vec::new();
        for (i, &v) in family.values.iter().enumerate() {
            let params = (family.apply)(v);
            let result = sweep(ctx, params, points, &format!("{} {} = {v}", family.figure, family.name))?;
            grew.extend(result.points.iter().filter(|p| p.small_ic_grew(SMALL_IC)).map(|p| (f, v, p.eta)));
            series.extend(curve_series(&params, &format!("{} = {v}", family.name), i)?);
            series.push(numeric_series(&result, i));
            let at_one = roots_at(&ThirdOrderParams { eta: 1.0, ..params }, 1.0)?;
            if let (Some(&root), Some(point)) =
                (at_one.stable.last(), result.points.iter().find(|p| (p.eta - 1.0).abs() < 1e-9))
            {
                rows.push(
                    Comparison::new(
                        format!("{} {} = {v}: amplitude at η = 1", family.figure, family.name),
                        point.large.amplitude,
                    )
                    .exact(root)
                    .reason("eq. 39 is a first approximation (ε = 1)"),
                );
            }
        }
        charts.push(Chart {
            title: format!("seed 003 {}: {} varies (points: simulation)", family.figure, family.name),
            x_label: "η = Ω/(2ω)".into(),
            y_label: "amplitude a".into(),
            series,
            ..Chart::default()
        });
    }
    let families_png = "seed003-families.png".to_string();
    write_charts(&charts, 3, &ctx.figure_path(&families_png))?;

    // Figs. 4–6: the curve with the band where x = 0 is unstable.
    let mut region_charts = Vec::new();
    let mut band_rows = Vec::new();
    for (figure, delta_p, h2) in [("Fig. 4", 0.0, 0.01), ("Fig. 5", 0.01, 0.01), ("Fig. 6", 0.01, 0.1)] {
        let params = ThirdOrderParams { delta_p, h2, ..ThirdOrderParams::default() };
        let band = trivial_instability_band(&params)?;
        let mut bands = Vec::new();
        if let Some((lo, hi)) = band {
            bands.push((lo, hi, "x = 0 unstable".to_string()));
            band_rows.push(format!("| {figure} | {delta_p} | {h2} | {lo:.5} | {hi:.5} |\n"));
        }
        region_charts.push(Chart {
            title: format!("seed 003 {figure}: δ_p = {delta_p}, p = 0.5, h₂ = {h2}"),
            x_label: "η = Ω/(2ω)".into(),
            y_label: "amplitude a".into(),
            series: curve_series(&params, "eq. 39", 0)?,
            bands,
            ..Chart::default()
        });
    }
    region_charts.extend(parameter_eta_charts(&grew)?);
    let regions_png = "seed003-instability-regions.png".to_string();
    write_charts(&region_charts, 3, &ctx.figure_path(&regions_png))?;

    // Fig. 7: h₂ = 0.005, numeric against analytic on a finer grid.
    let fig7_params = ThirdOrderParams { h2: 0.005, ..ThirdOrderParams::default() };
    let fig7 = sweep(ctx, fig7_params, ctx.pick(37, 10), "Fig. 7 h₂ = 0.005")?;
    let mut worst_fig7 = 0.0f64;
    for p in &fig7.points {
        if let (true, Some(&root)) = (p.large.settled, p.analytic.stable.last()) {
            worst_fig7 = worst_fig7.max((p.large.amplitude / root - 1.0).abs());
        }
    }
    rows.push(
        Comparison::new("Fig. 7: worst |numeric/eq. 39 − 1| on the stable branch", worst_fig7).exact(0.0),
    );
    let mut fig7_series = curve_series(&fig7_params, "eq. 39", 0)?;
    fig7_series.push(Series::new("simulation", numeric_series(&fig7, 1).points, Style::Markers, 1));
    let fig7_png = "seed003-fig7.png".to_string();
    write_charts(
        &[Chart {
            title: "seed 003 Fig. 7: δ_p = 0.01, p = 0.5, h₂ = 0.005".into(),
            x_label: "η = Ω/(2ω)".into(),
            y_label: "amplitude a".into(),
            series: fig7_series,
            ..Chart::default()
        }],
        1,
        &ctx.figure_path(&fig7_png),
    )?;

    // The paper's case through the graph.
    let duration = ctx.pick(600.0, 300.0);
    let case = GraphCase::new("seed003-graph", "seed 003: third order at η = 1", "third-order", duration)
        .set("sim.third_order.x0=[0.0, 0.5, 0.0]");
    let path = ctx.runner.run(&case, ctx.progress)?;
    let s = states::<ThirdOrderState>(&path)?;
    let params = ThirdOrderParams::default();
    let x: Vec<f64> = s.iter().map(|m| m.x).collect();
    let window = (60.0 / params.response_period_s()).floor() * params.response_period_s();
    let amplitude = steady_state_amplitude(&x, 0.01, window).unwrap_or(f64::NAN);
    let root = roots_at(&params, params.eta)?.stable.last().copied().unwrap_or(f64::NAN);
    rows.push(
        Comparison::new("graph run at η = 1: amplitude", amplitude)
            .exact(root)
            .reason("eq. 39 is a first approximation (ε = 1)"),
    );

    let mut md = String::from(
        "Section 4 parameters (ω = α = ε = 1, δ_p = 0.01, p = 0.5, k = −0.1, h = 0.01, h₂ = 0.01, c = 0.05), \
         η = Ω/(2ω). Curves: eq. 39 (solid where eqs. 49–50 say stable, dashed where not); points: the steady \
         amplitude of the simulated oscillator (RK4, fast L1 D^p, h = 0.01 s) from a large and a small start, \
         by the sweep tool. The trends the paper states hold (asserted in `nodes/sweep/tests/it/third_order_trends.rs`): \
         the amplitude falls as p or h₂ rises, and δ_p moves the curve without raising it — by δ_p·cos(π/4) in η² \
         (eq. 53), which the paper calls a shift \"to the right\" by 0.005√2 (in η it is ≈ 0.0035).\n\n",
    );
    md.push_str(&markdown(&rows));
    md.push_str(&format!("\n![Figs. 1–3: families over δ_p, p and h₂]({families_png})\n\n"));
    md.push_str("**Figs. 4–6**: where the trivial solution x = 0 is unstable (eq. 39 at a → 0):\n\n| figure | δ_p | h₂ | η from | η to |\n|---|---:|---:|---:|---:|\n");
    for r in &band_rows {
        md.push_str(r);
    }
    md.push_str(&format!(
        "\nh₂ is a friction on x′² sign x′, which vanishes at a → 0, so it does not move the band; δ_p does (the \
         curve's shift). The paper's \"unstable area shifts from left to right as h changes from 0.01 to 0.1\" is \
         about the branch of the curve that eqs. 49–50 call unstable (dashed). The second row shows the region \
         where x = 0 is unstable in the plane of η and δ_p, p or the excitation c (crossed), with the grid points \
         of the sweeps above where the simulated small start grew. Red points outside the edges are where the \
         simulation and the first approximation disagree (at δ_p = 0.05 and p = 0.1 by a grid step or two in η).\n\n\
         ![Figs. 4–6]({regions_png})\n\n\
         ![Fig. 7]({fig7_png})\n"
    ));
    Ok(Section {
        title: "Seed 003: third-order parametric oscillator".into(),
        markdown: md,
        rows,
        figures: vec![families_png, regions_png, fig7_png],
    })
}
