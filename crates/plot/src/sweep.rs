//! Plots of a sweep, PNG and SVG: a line chart per one-axis sweep (Fig 4.13 for the duty sweep)
//! and an efficiency heatmap per two-axis sweep and simulated circuit, with the proper-operation
//! region outlined, the failing criteria marked per cell and the baseline point marked.
//!
//! Rows whose report failed a validity check (status `invalid`) are never drawn as trusted
//! results: in line charts they are red squares, not joined into their circuit's line; in
//! heatmaps their cells carry a `!` and a red outline, and the colour scale is set by the `ok`
//! cells. Legends and captions say so whenever such rows are present.

use crate::{init_fonts, palette};
use anyhow::{Result, anyhow};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use softswitch_core::circuit::Architecture;
use softswitch_study::sweep::XAxis;
use softswitch_study::sweep::exec::Status;
use softswitch_study::sweep::output::{Row, Table, axis_display, x_label, x_of};
use softswitch_study::sweep::spec::SweepDef;
use std::path::Path;

const FONT: &str = "sans-serif";

/// Write every plot of a sweep into `out`: `<sweep>.png/.svg` for one-axis sweeps,
/// `<sweep>-<circuit>.png/.svg` for two-axis sweeps (simulated circuits only), and for a
/// single-point sweep its energy breakdown, `<sweep>.png/.svg` ([`crate::breakdown`]; the
/// study writes its `<sweep>.csv`).
pub fn write_all(t: &Table, x_axis: XAxis, out: &Path) -> Result<()> {
    init_fonts();
    for (si, s) in t.plan.sweeps.iter().enumerate() {
        if softswitch_study::sweep::breakdown::is_breakdown(s.points) {
            crate::breakdown::write_plots(t, si, &out.join(&s.name))?;
            continue;
        }
        match s.axes.len() {
            1 => {
                let stem = out.join(&s.name);
                let size = (1100, 700);
                line_chart(&BitMapBackend::new(&stem.with_extension("png"), size).into_drawing_area(), t, si, x_axis)?;
                line_chart(&SVGBackend::new(&stem.with_extension("svg"), size).into_drawing_area(), t, si, x_axis)?;
            }
            2 => {
                for &c in s.circuits.iter().filter(|c| c.simulated()) {
                    let stem = out.join(format!("{}-{}", s.name, c.name()));
                    let size = (1150, 820);
                    heatmap(&BitMapBackend::new(&stem.with_extension("png"), size).into_drawing_area(), t, si, c)?;
                    heatmap(&SVGBackend::new(&stem.with_extension("svg"), size).into_drawing_area(), t, si, c)?;
                }
            }
            _ => {}
        }
    }
    Ok(())
}

/// How an architecture's line is drawn: colour, dash pattern (None: solid), width and point
/// marker, so that the nine curves of an architecture comparison (Fig 4.13 style) stay apart
/// in colour and, printed in grey, in pattern.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct LineStyle {
    /// Line and marker colour.
    pub color: RGBColor,
    /// Dash length and gap, px; None for a solid line.
    pub dash: Option<(u32, u32)>,
    /// Stroke width, px.
    pub width: u32,
    /// Marker drawn at every trusted point.
    pub marker: Marker,
}

/// A point marker of a line chart.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Marker {
    /// No marker.
    None,
    /// A filled square.
    Square,
    /// A hollow diamond.
    Diamond,
}

/// The line style of each architecture (the first four as before the architecture comparison).
pub(crate) fn line_style(c: Architecture) -> LineStyle {
    let (color, dash, width, marker) = match c {
        Architecture::SoftSwitch => (palette(0), None, 3, Marker::None),
        Architecture::None => (palette(1), None, 3, Marker::None),
        Architecture::Locked => (palette(3), None, 3, Marker::None),
        Architecture::Throttling => (palette(6), Some((10, 6)), 2, Marker::None),
        Architecture::Passive => (palette(2), Some((8, 4)), 3, Marker::None),
        Architecture::Dual => (palette(5), None, 3, Marker::Square),
        Architecture::CheckValve => (palette(4), Some((3, 4)), 3, Marker::None),
        Architecture::Relief => (RGBColor(120, 72, 24), None, 2, Marker::Diamond),
        Architecture::Twin => (palette(0), Some((2, 3)), 2, Marker::Diamond),
        Architecture::Accumulator => (RGBColor(60, 110, 60), Some((6, 3)), 2, Marker::Square),
    };
    LineStyle { color, dash, width, marker }
}

/// The three dashes of a 24 px legend line, (from, to) px: one full-length dash when solid.
fn legend_dashes(dash: Option<(u32, u32)>) -> [(i32, i32); 3] {
    let Some((d, g)) = dash else { return [(0, 24), (24, 24), (24, 24)] };
    let (d, g) = (d as i32, g as i32);
    let dash = |k: i32| {
        let a = (k * (d + g)).min(24);
        (a, (a + d).min(24))
    };
    [dash(0), dash(1), dash(2)]
}

fn circuit_color(c: Architecture) -> RGBColor {
    line_style(c).color
}

/// Failure criteria of a soft-switch row: (column, letter, description).
const CRITERIA: [(&str, &str, &str); 4] = [
    ("failures.early_unlock", "E", "early unlock"),
    ("failures.late_unlock", "L", "late or no unlock"),
    ("failures.hits_stop", "S", "hits the stop"),
    ("failures.no_reseat", "R", "no reseat"),
];

/// Colour of the marks of invalid rows.
const INVALID_RED: RGBColor = RGBColor(220, 0, 0);

fn letters(t: &Table, r: &Row) -> String {
    let criteria = || CRITERIA.iter().filter(|(col, _, _)| t.text(r, col) == "true").map(|(_, l, _)| *l);
    match r.status {
        Status::Ok => criteria().collect(),
        Status::Invalid => std::iter::once("!").chain(criteria()).collect(),
        Status::Failed => "\u{d7}".into(),
    }
}

/// Tick label without a useless ".0".
fn trim(v: f64) -> String {
    let s = format!("{v:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.to_string() }
}

fn nice_step(span: f64) -> f64 {
    let raw = span / 8.0;
    let mag = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 2.5, 5.0, 10.0].iter().map(|m| m * mag).find(|s| *s >= raw).unwrap_or(10.0 * mag)
}

/// A chart point: x, efficiency %, and its row.
type Point<'a> = (f64, f64, &'a Row);

fn line_chart<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, t: &Table, si: usize, x_axis: XAxis) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let e = |err: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("drawing failed: {err:?}");
    let s: &SweepDef = &t.plan.sweeps[si];
    root.fill(&WHITE).map_err(e)?;
    // per circuit: the trusted points (None, a gap in the line, for a failed or invalid row)
    // and the invalid rows' points, drawn apart
    let mut series: Vec<(Architecture, Vec<Option<Point>>)> = Vec::new();
    let mut invalid: Vec<(Architecture, Vec<Point>)> = Vec::new();
    for &c in &s.circuits {
        let point = |r: &'_ Row| -> Option<(f64, f64)> {
            let x = if c == Architecture::Throttling && s.axes[0].key == "duty" && x_axis != XAxis::CommandDuty {
                // the throttle is opened as long as the valve (or to the target flow duty):
                // on either duty axis it sits on the line efficiency = duty
                t.num(r, "flow_duty").map(|v| 100.0 * v)
            } else {
                x_of(t, s, r, x_axis)
            };
            Some((x?, 100.0 * t.num(r, "efficiency")?)).filter(|(x, y)| x.is_finite() && y.is_finite())
        };
        let rows = t.series(si, c);
        let pts = rows.iter().map(|r| if r.trusted() { point(r).map(|(x, y)| (x, y, *r)) } else { None }).collect();
        let bad: Vec<Point> = rows
            .iter()
            .filter(|r| r.status == Status::Invalid)
            .filter_map(|r| point(r).map(|(x, y)| (x, y, *r)))
            .collect();
        series.push((c, pts));
        if !bad.is_empty() {
            invalid.push((c, bad));
        }
    }
    let all = series.iter().flat_map(|(_, p)| p.iter().flatten()).chain(invalid.iter().flat_map(|(_, p)| p));
    let (mut x0, mut x1, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, 0.0f64);
    for &(x, y, _) in all {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y1 = y1.max(y);
    }
    if !x0.is_finite() {
        (x0, x1) = (0.0, 1.0);
    }
    if x1 <= x0 {
        x1 = x0 + 1.0;
    }
    let pad = 0.02 * (x1 - x0);
    let (x0, x1) = (x0 - pad, x1 + pad);
    let y1 = ((y1 + 5.0) / 10.0).ceil() * 10.0;
    let y1 = y1.clamp(10.0, 100.0);
    let n_invalid: usize = invalid.iter().map(|(_, p)| p.len()).sum();
    let subtitle = format!(
        "preset {}; efficiency Eq 4.1 (tank-referenced), {}, cyclic steady state{}",
        t.plan.preset,
        solver_caption(&t.plan.solver),
        match n_invalid {
            0 => String::new(),
            1 => "; red square: an invalid row (a validity check failed), not joined".to_string(),
            n => format!("; red squares: {n} invalid rows (a validity check failed), not joined"),
        }
    );
    let root = root.titled(&s.title, (FONT, 24)).map_err(e)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(subtitle, (FONT, 15))
        .margin(15)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, 0.0..y1)
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc(x_label(t.plan, s, x_axis))
        .y_desc("efficiency (%)")
        .x_label_formatter(&|v| trim(*v))
        .y_label_formatter(&|v| trim(*v))
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 17))
        .light_line_style(BLACK.mix(0.04))
        .bold_line_style(BLACK.mix(0.12))
        .draw()
        .map_err(e)?;
    // baseline: the row at the base case's value of the axis
    let key = &s.axes[0].key;
    if let Some(bv) = t.plan.base_value(key) {
        let is_base = |r: &Row| t.num(r, key).is_some_and(|v| (v - bv).abs() <= 1e-9 * bv.abs().max(1.0));
        let at = series.iter().find(|(c, _)| c.simulated()).and_then(|(c, pts)| {
            pts.iter()
                .flatten()
                .chain(invalid.iter().filter(|(k, _)| k == c).flat_map(|(_, p)| p))
                .find(|p| is_base(p.2))
        });
        if let Some(&(x, _, _)) = at {
            let style = BLACK.mix(0.55).stroke_width(1);
            chart.draw_series(DashedLineSeries::new(vec![(x, 0.0), (x, y1)], 6, 4, style)).map_err(e)?;
            let label = if key == "duty" {
                format!("preset {} (command duty {:.0} %)", t.plan.preset, 100.0 * bv)
            } else {
                format!("preset {} ({key} = {bv})", t.plan.preset)
            };
            chart
                .draw_series(std::iter::once(Text::new(
                    label,
                    (x, y1 * 0.985),
                    (FONT, 14).into_font().color(&BLACK.mix(0.75)).pos(Pos::new(HPos::Right, VPos::Top)),
                )))
                .map_err(e)?;
        }
    }
    for (c, pts) in &series {
        let ls = line_style(*c);
        let style = ls.color.stroke_width(ls.width);
        let mut segments: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
        for p in pts {
            match p {
                Some((x, y, _)) => segments.last_mut().map(|v| v.push((*x, *y))).unwrap_or(()),
                None => segments.push(Vec::new()),
            }
        }
        let (filled, ring) = (ls.color.filled(), ls.color.stroke_width(2));
        let square = move |p: (f64, f64)| EmptyElement::at(p) + Rectangle::new([(-3, -3), (3, 3)], filled);
        let diamond = move |p: (f64, f64)| {
            EmptyElement::at(p) + PathElement::new(vec![(0, -5), (5, 0), (0, 5), (-5, 0), (0, -5)], ring)
        };
        let mut first = true;
        for seg in segments.into_iter().filter(|v| !v.is_empty()) {
            let drawn = match ls.dash {
                Some((size, gap)) => {
                    chart.draw_series(DashedLineSeries::new(seg.clone(), size, gap, style)).map_err(e)?
                }
                None => chart.draw_series(LineSeries::new(seg.clone(), style)).map_err(e)?,
            };
            if first {
                let marker = ls.marker;
                let segs = legend_dashes(ls.dash);
                drawn.label(c.label()).legend(move |(x, y)| {
                    let seg = |i: usize| PathElement::new(vec![(segs[i].0, 0), (segs[i].1, 0)], style);
                    let hidden = TRANSPARENT.filled();
                    EmptyElement::at((x, y))
                        + seg(0)
                        + seg(1)
                        + seg(2)
                        + Rectangle::new([(9, -3), (15, 3)], if marker == Marker::Square { filled } else { hidden })
                        + PathElement::new(
                            vec![(12, -5), (17, 0), (12, 5), (7, 0), (12, -5)],
                            if marker == Marker::Diamond { ring } else { hidden },
                        )
                });
                first = false;
            }
            match ls.marker {
                Marker::Square => {
                    chart.draw_series(seg.iter().map(|&p| square(p))).map_err(e)?;
                }
                Marker::Diamond => {
                    chart.draw_series(seg.iter().map(|&p| diamond(p))).map_err(e)?;
                }
                Marker::None => {}
            }
        }
    }
    // soft switch verdict markers
    if let Some((_, pts)) = series.iter().find(|(c, _)| *c == Architecture::SoftSwitch) {
        let marks: [(&str, RGBColor); 4] = [
            ("failures.early_unlock", RGBColor(213, 94, 0)),
            ("failures.late_unlock", RGBColor(120, 120, 120)),
            ("failures.hits_stop", RGBColor(204, 0, 0)),
            ("failures.no_reseat", RGBColor(0, 158, 115)),
        ];
        for (i, (col, color)) in marks.iter().enumerate() {
            let hits: Vec<(f64, f64)> =
                pts.iter().flatten().filter(|(_, _, r)| t.text(r, col) == "true").map(|(x, y, _)| (*x, *y)).collect();
            if hits.is_empty() {
                continue;
            }
            let desc = format!("soft switch: {}", CRITERIA[i].2);
            let c = *color;
            let sz = [9, 6, 5, 4][i];
            let (filled, ring, thick) = (c.filled(), c.stroke_width(2), c.stroke_width(2));
            match i {
                0 => {
                    chart
                        .draw_series(hits.iter().map(|&p| TriangleMarker::new(p, sz, filled)))
                        .map_err(e)?
                        .label(desc)
                        .legend(move |(x, y)| TriangleMarker::new((x + 12, y), sz, filled));
                }
                1 => {
                    chart
                        .draw_series(hits.iter().map(|&p| Circle::new(p, sz, ring)))
                        .map_err(e)?
                        .label(desc)
                        .legend(move |(x, y)| Circle::new((x + 12, y), sz, ring));
                }
                2 => {
                    chart
                        .draw_series(hits.iter().map(|&p| Cross::new(p, sz, thick)))
                        .map_err(e)?
                        .label(desc)
                        .legend(move |(x, y)| Cross::new((x + 12, y), sz, thick));
                }
                _ => {
                    chart
                        .draw_series(hits.iter().map(|&p| Circle::new(p, sz, filled)))
                        .map_err(e)?
                        .label(desc)
                        .legend(move |(x, y)| Circle::new((x + 12, y), sz, filled));
                }
            }
        }
    }
    // invalid rows: hollow red squares with a dot of the circuit's colour, outside the lines
    for (c, pts) in &invalid {
        let dot = circuit_color(*c).filled();
        let ring = INVALID_RED.stroke_width(2);
        let mark = move |p: (f64, f64)| {
            EmptyElement::at(p) + Rectangle::new([(-6, -6), (6, 6)], ring) + Circle::new((0, 0), 3, dot)
        };
        let visible: Vec<(f64, f64)> =
            pts.iter().map(|(x, y, _)| (*x, *y)).filter(|(_, y)| (0.0..=y1).contains(y)).collect();
        chart
            .draw_series(visible.into_iter().map(mark))
            .map_err(e)?
            .label(format!("{}: invalid row (see warnings), not joined", c.label()))
            .legend(move |(x, y)| {
                EmptyElement::at((x + 12, y)) + Rectangle::new([(-6, -6), (6, 6)], ring) + Circle::new((0, 0), 3, dot)
            });
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK.mix(0.4))
        .label_font((FONT, 15))
        .margin(12)
        .draw()
        .map_err(e)?;
    root.present().map_err(e)?;
    Ok(())
}

/// Viridis, by linear interpolation between 9 stops.
pub fn viridis(f: f64) -> RGBColor {
    const S: [(u8, u8, u8); 9] = [
        (68, 1, 84),
        (71, 44, 122),
        (59, 81, 139),
        (44, 113, 142),
        (33, 144, 141),
        (39, 173, 129),
        (92, 200, 99),
        (170, 220, 50),
        (253, 231, 37),
    ];
    let f = if f.is_finite() { f.clamp(0.0, 1.0) } else { 0.0 };
    let x = f * (S.len() - 1) as f64;
    let i = (x.floor() as usize).min(S.len() - 2);
    let w = x - i as f64;
    let lerp = |a: u8, b: u8| (a as f64 + w * (b as f64 - a as f64)).round() as u8;
    RGBColor(lerp(S[i].0, S[i + 1].0), lerp(S[i].1, S[i + 1].1), lerp(S[i].2, S[i + 1].2))
}

/// A colour halfway to white: the fill of an invalid cell.
fn pale(c: RGBColor) -> RGBColor {
    let h = |v: u8| ((v as u16 + 255) / 2) as u8;
    RGBColor(h(c.0), h(c.1), h(c.2))
}

/// Cell edges of sorted distinct values: midpoints, ends extended by half a spacing.
fn edges(sorted: &[f64]) -> Vec<f64> {
    let n = sorted.len();
    if n == 1 {
        let h = if sorted[0] != 0.0 { 0.05 * sorted[0].abs() } else { 0.5 };
        return vec![sorted[0] - h, sorted[0] + h];
    }
    let mut e = Vec::with_capacity(n + 1);
    e.push(sorted[0] - 0.5 * (sorted[1] - sorted[0]));
    for w in sorted.windows(2) {
        e.push(0.5 * (w[0] + w[1]));
    }
    e.push(sorted[n - 1] + 0.5 * (sorted[n - 1] - sorted[n - 2]));
    e
}

fn heatmap<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, t: &Table, si: usize, circuit: Architecture) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let e = |err: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("drawing failed: {err:?}");
    let s = &t.plan.sweeps[si];
    let (ax, ay) = (&s.axes[0], &s.axes[1]);
    let (xl, fx) = axis_display(t.plan, &ax.key);
    let (yl, fy) = axis_display(t.plan, &ay.key);
    // display values, sorted order per axis
    let xs: Vec<f64> = ax.values.iter().map(|&v| fx(v)).collect();
    let ys: Vec<f64> = ay.values.iter().map(|&v| fy(v)).collect();
    let order = |v: &[f64]| {
        let mut idx: Vec<usize> = (0..v.len()).collect();
        idx.sort_by(|&a, &b| v[a].partial_cmp(&v[b]).unwrap_or(std::cmp::Ordering::Equal));
        idx
    };
    let (ox, oy) = (order(&xs), order(&ys));
    let rank = |o: &[usize], i: usize| o.iter().position(|&j| j == i).unwrap_or(0);
    let ex = edges(&ox.iter().map(|&i| xs[i]).collect::<Vec<_>>());
    let ey = edges(&oy.iter().map(|&i| ys[i]).collect::<Vec<_>>());
    let (nx, ny) = (xs.len(), ys.len());
    // grid of rows by (rank x, rank y)
    let mut grid: Vec<Option<&Row>> = vec![None; nx * ny];
    for r in t.series(si, circuit) {
        let idx = s.indices(r.local);
        grid[rank(&ox, idx[0]) * ny + rank(&oy, idx[1])] = Some(r);
    }
    let effs: Vec<f64> = grid
        .iter()
        .flatten()
        .filter(|r| r.trusted())
        .filter_map(|r| t.num(r, "efficiency"))
        .map(|v| 100.0 * v)
        .collect();
    let any_invalid = grid.iter().flatten().any(|r| r.status == Status::Invalid);
    let (mut vmin, mut vmax) = effs.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
    if !vmin.is_finite() {
        (vmin, vmax) = (0.0, 100.0);
    }
    vmin = (vmin / 5.0).floor() * 5.0;
    vmax = (vmax / 5.0).ceil() * 5.0;
    if vmax <= vmin {
        vmax = vmin + 5.0;
    }
    let norm = |v: f64| (v - vmin) / (vmax - vmin);

    root.fill(&WHITE).map_err(e)?;
    let title = format!("{}: efficiency, {}", s.title, circuit.label());
    let root = root.titled(&title, (FONT, 24)).map_err(e)?;
    let (w, h) = root.dim_in_pixel();
    // one more line of key under the map when it has invalid cells
    let (main, rest) = root.split_vertically(h - if any_invalid { 84 } else { 60 });
    let (plot_area, bar_area) = main.split_horizontally(w - 150);
    let mut chart = ChartBuilder::on(&plot_area)
        .caption(
            format!("preset {}; {}, cyclic steady state", t.plan.preset, solver_caption(&t.plan.solver)),
            (FONT, 15),
        )
        .margin(12)
        .x_label_area_size(55)
        .y_label_area_size(80)
        .build_cartesian_2d(ex[0]..ex[nx], ey[0]..ey[ny])
        .map_err(e)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(xl.as_str())
        .y_desc(yl.as_str())
        .x_label_formatter(&|v| trim(*v))
        .y_label_formatter(&|v| trim(*v))
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 17))
        .draw()
        .map_err(e)?;
    let font_px = {
        let (pw, ph) = plot_area.dim_in_pixel();
        let cw = (pw as f64 - 100.0) / nx as f64;
        let chh = (ph as f64 - 100.0) / ny as f64;
        (cw.min(chh) * 0.42).clamp(8.0, 18.0) as u32
    };
    for gx in 0..nx {
        for gy in 0..ny {
            let rect = [(ex[gx], ey[gy]), (ex[gx + 1], ey[gy + 1])];
            let cell = grid[gx * ny + gy];
            let (fill, mark) = match cell {
                Some(r) if r.has_figures() => match t.num(r, "efficiency").filter(|v| v.is_finite()) {
                    // an invalid cell keeps its colour, paled, behind its `!` and red outline
                    Some(v) if r.status == Status::Invalid => (pale(viridis(norm(100.0 * v))), letters(t, r)),
                    Some(v) => (viridis(norm(100.0 * v)), letters(t, r)),
                    None => (RGBColor(200, 200, 200), format!("{}?", letters(t, r))),
                },
                Some(r) => (RGBColor(200, 200, 200), letters(t, r)),
                None => (RGBColor(255, 255, 255), String::new()),
            };
            chart.draw_series(std::iter::once(Rectangle::new(rect, fill.filled()))).map_err(e)?;
            if cell.is_some_and(|r| r.status == Status::Invalid) {
                let (ix, iy) = (0.08 * (ex[gx + 1] - ex[gx]), 0.08 * (ey[gy + 1] - ey[gy]));
                let inset = [(ex[gx] + ix, ey[gy] + iy), (ex[gx + 1] - ix, ey[gy + 1] - iy)];
                chart.draw_series(std::iter::once(Rectangle::new(inset, INVALID_RED.stroke_width(3)))).map_err(e)?;
            }
            if !mark.is_empty() {
                let lum = 0.299 * fill.0 as f64 + 0.587 * fill.1 as f64 + 0.114 * fill.2 as f64;
                let tc = if lum > 140.0 { BLACK } else { WHITE };
                let c = (0.5 * (ex[gx] + ex[gx + 1]), 0.5 * (ey[gy] + ey[gy + 1]));
                chart
                    .draw_series(std::iter::once(Text::new(
                        mark,
                        c,
                        (FONT, font_px).into_font().color(&tc).pos(Pos::new(HPos::Center, VPos::Center)),
                    )))
                    .map_err(e)?;
            }
        }
    }
    // proper-operation outline
    if circuit == Architecture::SoftSwitch {
        let proper =
            |gx: usize, gy: usize| grid[gx * ny + gy].is_some_and(|r| r.trusted() && t.text(r, "verdict") == "proper");
        let style = WHITE.stroke_width(4);
        let inner = BLACK.stroke_width(2);
        let mut segs: Vec<[(f64, f64); 2]> = Vec::new();
        for gx in 0..nx {
            for gy in 0..ny {
                if !proper(gx, gy) {
                    continue;
                }
                if gx == 0 || !proper(gx - 1, gy) {
                    segs.push([(ex[gx], ey[gy]), (ex[gx], ey[gy + 1])]);
                }
                if gx + 1 == nx || !proper(gx + 1, gy) {
                    segs.push([(ex[gx + 1], ey[gy]), (ex[gx + 1], ey[gy + 1])]);
                }
                if gy == 0 || !proper(gx, gy - 1) {
                    segs.push([(ex[gx], ey[gy]), (ex[gx + 1], ey[gy])]);
                }
                if gy + 1 == ny || !proper(gx, gy + 1) {
                    segs.push([(ex[gx], ey[gy + 1]), (ex[gx + 1], ey[gy + 1])]);
                }
            }
        }
        for st in [style, inner] {
            chart.draw_series(segs.iter().map(|sg| PathElement::new(sg.to_vec(), st))).map_err(e)?;
        }
    }
    // baseline point
    if let (Some(bx), Some(by)) = (t.plan.base_value(&ax.key), t.plan.base_value(&ay.key)) {
        let p = (fx(bx), fy(by));
        if p.0 >= ex[0] && p.0 <= ex[nx] && p.1 >= ey[0] && p.1 <= ey[ny] {
            chart.draw_series(std::iter::once(Circle::new(p, 11, WHITE.stroke_width(5)))).map_err(e)?;
            chart.draw_series(std::iter::once(Circle::new(p, 11, RGBColor(220, 0, 0).stroke_width(3)))).map_err(e)?;
        }
    }
    // colour bar
    let mut bar = ChartBuilder::on(&bar_area)
        .margin_top(60)
        .margin_bottom(67)
        .margin_right(10)
        .y_label_area_size(0)
        .right_y_label_area_size(75)
        .build_cartesian_2d(0.0..1.0, vmin..vmax)
        .map_err(e)?;
    bar.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_labels(((vmax - vmin) / nice_step(vmax - vmin)).round() as usize + 1)
        .y_desc("efficiency (%)")
        .y_label_formatter(&|v| trim(*v))
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 17))
        .draw()
        .map_err(e)?;
    let steps = 100;
    bar.draw_series((0..steps).map(|i| {
        let a = vmin + (vmax - vmin) * i as f64 / steps as f64;
        let b = vmin + (vmax - vmin) * (i + 1) as f64 / steps as f64;
        Rectangle::new([(0.0, a), (1.0, b)], viridis(norm(0.5 * (a + b))).filled())
    }))
    .map_err(e)?;
    // key to the marks
    let ring = format!("red ring: base point of preset {}", t.plan.preset);
    let mut lines = match circuit {
        Architecture::SoftSwitch => vec![
            "cell letters: E early unlock, L late or no unlock, S hits the stop, R no reseat, \u{d7} run failed (grey)"
                .to_string(),
            format!("thick outline: proper operation (thesis section 4.1); {ring}"),
        ],
        _ => vec!["\u{d7} run failed (grey); piston held, so the section 4.1 criteria do not apply".to_string(), ring],
    };
    if any_invalid {
        let left_out = if circuit == Architecture::SoftSwitch { "colour scale and outline" } else { "colour scale" };
        lines.push(format!(
            "! and red outline, paled: invalid row (a validity check failed, see warnings in points.csv); \
             left out of the {left_out}"
        ));
    }
    for (i, line) in lines.into_iter().enumerate() {
        rest.draw(&Text::new(line, (20, 6 + 24 * i as i32), (FONT, 15).into_font())).map_err(e)?;
    }
    root.present().map_err(e)?;
    Ok(())
}

/// The solver part of a plot caption: the plan's solver label up to its first comma.
fn solver_caption(label: &str) -> &str {
    label.split(',').next().unwrap_or(label)
}
