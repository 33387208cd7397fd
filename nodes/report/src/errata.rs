//! The errata of DESIGN.md §5 and what the report's numbers show about each, plus what this
//! report found in the papers besides.

use fracsim_dynamics::fractional::soe::SoeConfig;
use fracsim_dynamics::fractional::{build_operator, OperatorKind, OperatorParams, Sample};
use fracsim_dynamics::models::{HalfCarParams, ThirdOrderParams};
use fracsim_dynamics::special::gamma;
use fracsim_sweep::analytic::roots_at;

use crate::graph::GraphCase;
use crate::table::{markdown, Comparison};
use crate::{seed000, Context, ReportError, Section};

/// Graph runs this section makes (the half-car with seed 000's corrected trapezoid and with the
/// default operator).
pub const GRAPH_RUNS: usize = 2;
/// Tyre damping where the operator's error shows (as in the graph test of strong damping).
const STRONG_TYRE_DAMPING: f64 = 3.0e4;

/// y_C at 60 km/h with strong tyre damping and `operator`, and its exact response.
fn half_car_with(
    ctx: &mut Context<'_>,
    id: &str,
    operator: &str,
    duration: f64,
) -> Result<(f64, f64), ReportError> {
    let case = GraphCase::new(
        id,
        &format!("errata: half-car, c₂ = 3·10⁴, operator {operator}"),
        "half-car",
        duration,
    )
    .set(format!("sim.half_car.c2={STRONG_TYRE_DAMPING}"))
    .set(format!("sim.half_car.c4={STRONG_TYRE_DAMPING}"))
    .set(format!("sim.operator={operator}"));
    let path = ctx.runner.run(&case, ctx.progress)?;
    let (ours, _) = seed000::recorded_amplitudes(&path, duration, 60.0)?;
    let exact = seed000::response(&HalfCarParams::default(), 0.5, STRONG_TYRE_DAMPING, 60.0)?;
    Ok((ours.y_c, exact.y_c))
}

/// Seed 000's trapezoid (`kind`) on f = t², α = 0.5, h = 1 ms, at t = 1, and the exact
/// D^α t² = 2t^(2−α)/Γ(3−α).
fn trapezoid_on_t_squared(kind: OperatorKind) -> Result<(f64, f64), ReportError> {
    let (alpha, h, n) = (0.5, 1e-3, 1000);
    let mut op = build_operator(kind, OperatorParams::new("errata", alpha, h)?, &SoeConfig::default())?;
    let mut last = Sample::value(0.0);
    for j in 0..=n {
        let t = j as f64 * h;
        last = Sample { value: t * t, rate: 2.0 * t, accel: 2.0 };
        op.push(last);
    }
    Ok((op.evaluate(0.0, last), 2.0 / gamma(3.0 - alpha)))
}

/// Builds the section from its own runs and the rows of the seed sections before it.
pub fn section(ctx: &mut Context<'_>, before: &[Section]) -> Result<Section, ReportError> {
    let (on_t2, exact_t2) = trapezoid_on_t_squared(OperatorKind::Trapezoid)?;
    let (on_t2_printed, _) = trapezoid_on_t_squared(OperatorKind::TrapezoidPrinted)?;
    let duration = ctx.pick(20.0, 12.0);
    let (corrected, exact) = half_car_with(ctx, "errata-trapezoid", "trapezoid", duration)?;
    let (with_fast_operator, _) = half_car_with(ctx, "errata-fast", "fast", duration)?;
    let find = |needle: &str| {
        before.iter().flat_map(|s| &s.rows).find(|r| r.quantity.contains(needle)).map(|r| r.ours)
    };
    let slowest = find("slowest period ratio").unwrap_or(f64::NAN);
    let fastest = find("fastest period ratio").unwrap_or(f64::NAN);
    let stated = ThirdOrderParams::default();
    let as_printed = ThirdOrderParams { h2: 0.001, ..stated };
    let root = |p: &ThirdOrderParams| {
        roots_at(&ThirdOrderParams { eta: 1.0, ..*p }, 1.0)
            .map(|r| r.stable.last().copied().unwrap_or(f64::NAN))
    };
    let (a_stated, a_printed) = (root(&stated)?, root(&as_printed)?);

    let rows = vec![
        Comparison::new("erratum 1: D^0.5 t² at t = 1, trapezoid with f̈ (corrected)", on_t2).exact(exact_t2),
        Comparison::new("erratum 1: the same with ḟ as printed", on_t2_printed)
            .exact(exact_t2)
            .reason("the printed sum is dimensionally wrong"),
        Comparison::new("found: half-car y_C at 60 km/h, c₂ = 3·10⁴, corrected trapezoid (m)", corrected)
            .exact(exact)
            .reason(format!("after {duration:.0} s; the difference grows with the run's length (see below)")),
        Comparison::new("found: the same with the default fast L1 operator (m)", with_fast_operator)
            .exact(exact),
        Comparison::new("erratum 2: printed m3, m6, period ratio (slowest case)", slowest).exact(4.0),
        Comparison::new("erratum 2: printed m3, m6, period ratio (fastest case)", fastest).exact(4.0),
        Comparison::new("erratum 3: eq. 39 amplitude at η = 1 with h₂ = 0.001 as eq. 51 prints", a_printed)
            .exact(a_stated),
    ];
    let mut md = String::from(
        "\"exact\" here is what the erratum's correct reading gives.\n\n\
         1. **Seed 000, eq. 7**: the sum must hold f̈(t_j), not ḟ(t_j). On f = t² the corrected sum gives the exact \
         derivative and the printed one does not (rows 1–2).\n\
         2. **Seed 002, eq. 9**: m3 = 8 − 8γ + 7T + 7Tγ and m6 = 8 + 8γ + 7T − 7Tγ; the printed ones (T for 7T) \
         are a Tustin transform at T/4 and run the oscillator 4× slow (rows 5–6, from the seed 002 runs).\n\
         3. **Seed 003, eq. 51** prints 0.001·x′² sign x′ while h₂ = 0.01; we use the stated h₂. With 0.001 the \
         amplitude at η = 1 would be row 7's, not the 0.60 of the paper's figures.\n\n",
    );
    md.push_str(&markdown(&rows));
    md.push_str(
        "\n**Found by this report besides**\n\n\
         - Seed 000's corrected trapezoid, coupled into the half-car with the tyre damping raised to 3·10⁴ N·s^α/m \
         (so that D^α matters), drifts away from the exact response as the run goes on (rows 3–4: the default \
         operator is exact to 10⁻⁵). Its f̈ form integrates the model's own accelerations against a kernel \
         (t − τ)^(1−α) that grows with t, so any inconsistency between the sampled f̈ and ḟ accumulates. At the \
         paper's c₂ the drift is invisible. Use the default `fast` or `l1` operator.\n\
         - Seed 000: at the paper's c₂ = c₄ = 10 N·s^α/m the fractional tyre damping changes the amplitudes by \
         ~2·10⁻⁵; the paper's figures cannot show the effect of α it sets out to study.\n\
         - Seed 001: Table 1's open-loop settling time 6.83 s matches no settling band of y = 1 − (1+t)e^(−t) \
         (2 %: 5.834 s, 1 %: 6.638 s).\n\
         - Seed 002: the paper's GL scheme at h = 5 ms is first order; its limit cycles are up to 0.8 % off an \
         accurate solver (μ = 3).\n\
         - Seed 003: eq. 53's translation is in η², not η.\n",
    );
    Ok(Section { title: "Errata".into(), markdown: md, rows, figures: Vec::new() })
}
