//! The stacked bars of a single-point sweep's energy breakdown, `<sweep>.png/.svg`
//! (the parts and the CSV are the study's, [`softswitch_study::sweep::breakdown`]).

use crate::palette;
use anyhow::{Result, anyhow};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use softswitch_study::sweep::breakdown::{PARTS, bars, pct};
use softswitch_study::sweep::exec::Status;
use softswitch_study::sweep::output::Table;
use std::path::Path;

/// Fill colour of each part, in [`PARTS`] order.
fn part_color(i: usize) -> RGBColor {
    const C: [RGBColor; 12] = [
        RGBColor(90, 90, 90),
        RGBColor(165, 165, 165),
        RGBColor(0, 114, 178),
        RGBColor(213, 94, 0),
        RGBColor(0, 158, 115),
        RGBColor(240, 228, 66),
        RGBColor(60, 110, 60),
        // pump leakage (a rig option): brown, apart from the losses of the circuit itself
        RGBColor(140, 86, 75),
        RGBColor(204, 121, 167),
        RGBColor(86, 180, 233),
        RGBColor(230, 159, 0),
        RGBColor(225, 225, 225),
    ];
    C.get(i).copied().unwrap_or_else(|| palette(i))
}

/// Write `<stem>.png` and `<stem>.svg`: the stacked bars of a breakdown sweep.
pub fn write_plots(t: &Table, si: usize, stem: &Path) -> Result<()> {
    let size = (1200, 760);
    chart(&BitMapBackend::new(&stem.with_extension("png"), size).into_drawing_area(), t, si)?;
    chart(&SVGBackend::new(&stem.with_extension("svg"), size).into_drawing_area(), t, si)
}

fn chart<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, t: &Table, si: usize) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let e = |err: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("drawing failed: {err:?}");
    let s = &t.plan.sweeps[si];
    let bars = bars(t, si);
    let n = bars.len().max(1);
    // stacked shares, %: positive parts upward from 0, negative ones (a stored-energy decrease)
    // downward; the closure error joins `other` so that each bar spans the pump energy
    let shares: Vec<Option<Vec<f64>>> = bars
        .iter()
        .map(|b| {
            let (parts, pump) = (b.parts.as_ref()?, b.pump_j?);
            let mut v: Vec<f64> = parts.iter().map(|&x| pct(x, pump)).collect();
            if let Some(last) = v.last_mut() {
                *last += pct(b.closure_j.unwrap_or(0.0), pump);
            }
            v.iter().all(|x| x.is_finite()).then_some(v)
        })
        .collect();
    let lo = shares.iter().flatten().map(|v| v.iter().filter(|x| **x < 0.0).sum::<f64>()).fold(0.0, f64::min);
    let hi = shares.iter().flatten().map(|v| v.iter().filter(|x| **x > 0.0).sum::<f64>()).fold(100.0, f64::max);
    let (y0, y1) = ((lo / 5.0).floor() * 5.0, hi + 8.0);
    root.fill(&WHITE).map_err(e)?;
    let point = bars.first().map(|b| {
        s.axes.iter().map(|a| format!("{} = {}", a.key, t.text(b.row, &a.key))).collect::<Vec<_>>().join(", ")
    });
    let n_invalid = bars.iter().filter(|b| b.row.status == Status::Invalid).count();
    let caption = format!(
        "preset {}, {}; % of pump energy per period, cyclic steady state{}",
        t.plan.preset,
        point.unwrap_or_default(),
        if n_invalid > 0 { "; red outline and !: invalid row (a validity check failed), not trusted" } else { "" }
    );
    let root = root.titled(&s.title, ("sans-serif", 24)).map_err(e)?;
    let (plot_area, legend_area) = root.split_horizontally(root.dim_in_pixel().0 - 300);
    let names: Vec<String> = bars.iter().map(|b| b.row.circuit.name().to_string()).collect();
    let mut chart = ChartBuilder::on(&plot_area)
        .caption(caption, ("sans-serif", 14))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d((0..n - 1).into_segmented(), y0..y1)
        .map_err(e)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(n)
        .x_label_formatter(&|v| match v {
            SegmentValue::CenterOf(i) => names.get(*i).cloned().unwrap_or_default(),
            _ => String::new(),
        })
        .y_desc("share of pump energy (%)")
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .light_line_style(BLACK.mix(0.04))
        .bold_line_style(BLACK.mix(0.12))
        .draw()
        .map_err(e)?;
    let seg = |i: usize| (SegmentValue::Exact(i), SegmentValue::Exact(i + 1));
    for (i, (b, sh)) in bars.iter().zip(&shares).enumerate() {
        let (a, z) = seg(i);
        let Some(sh) = sh else {
            let label = if b.row.has_figures() { "? no ledger" } else { "\u{d7} failed" };
            chart
                .draw_series(std::iter::once(Text::new(
                    label,
                    (SegmentValue::CenterOf(i), 2.0),
                    ("sans-serif", 15).into_font().color(&BLACK).pos(Pos::new(HPos::Center, VPos::Bottom)),
                )))
                .map_err(e)?;
            continue;
        };
        let (mut up, mut down) = (0.0, 0.0);
        for (k, &v) in sh.iter().enumerate() {
            let (from, to) = if v >= 0.0 {
                up += v;
                (up - v, up)
            } else {
                down += v;
                (down - v, down)
            };
            let mut rect = Rectangle::new([(a.clone(), from), (z.clone(), to)], part_color(k).filled());
            rect.set_margin(0, 0, 18, 18);
            chart.draw_series(std::iter::once(rect)).map_err(e)?;
        }
        let invalid = b.row.status == Status::Invalid;
        if invalid {
            let mut outline = Rectangle::new([(a.clone(), down), (z.clone(), up)], RGBColor(220, 0, 0).stroke_width(3));
            outline.set_margin(0, 0, 16, 16);
            chart.draw_series(std::iter::once(outline)).map_err(e)?;
        }
        let label = format!("{}\u{3b7} {:.1} %", if invalid { "! " } else { "" }, sh[0]);
        chart
            .draw_series(std::iter::once(Text::new(
                label,
                (SegmentValue::CenterOf(i), up + 1.0),
                ("sans-serif", 15).into_font().color(&BLACK).pos(Pos::new(HPos::Center, VPos::Bottom)),
            )))
            .map_err(e)?;
    }
    // legend: a swatch per part, top down in stacking order reversed (as the bars read)
    for (row, k) in (0..PARTS.len()).rev().enumerate() {
        let y = 70 + 28 * row as i32;
        legend_area.draw(&Rectangle::new([(10, y), (30, y + 18)], part_color(k).filled())).map_err(e)?;
        legend_area.draw(&Rectangle::new([(10, y), (30, y + 18)], BLACK.mix(0.4).stroke_width(1))).map_err(e)?;
        let label = if k == PARTS.len() - 1 { "other (stored, cavitation, closure)" } else { PARTS[k].label };
        legend_area.draw(&Text::new(label, (38, y + 2), ("sans-serif", 14).into_font())).map_err(e)?;
    }
    root.present().map_err(e)?;
    Ok(())
}
