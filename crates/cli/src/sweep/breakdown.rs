//! Energy-loss breakdown of a single-point sweep: where each simulated architecture's pump energy
//! goes, by mechanism of the energy ledger (thesis section 4.2's loss accounting, compared across
//! the architectures of chapter 1 and section 4.3).
//!
//! A sweep of exactly one point gets, instead of a one-point line chart, `<sweep>.png/.svg`
//! (stacked bars, one per simulated circuit, in % of pump energy), `<sweep>.csv` (each part in J
//! per period and in % of pump energy) and a table in `summary.md`. Every part comes from the
//! row's `ledger.*` cells of `points.csv`; the parts and the closure error add up to the pump
//! energy. Rows with status `invalid` are kept but marked (status column, red outline and `!`);
//! failed rows have no figures.

use super::exec::{Status, WARNINGS_COLUMN};
use super::flat::fmt_f64;
use super::output::{Row, Table};
use crate::plot::palette;
use anyhow::{Result, anyhow};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::fmt::Write as _;
use std::path::Path;

/// One part of the pump energy: its name (CSV column stem), legend label and ledger columns.
pub struct Part {
    /// Column stem in the breakdown CSV (`<name>_j`, `<name>_pct`).
    pub name: &'static str,
    /// Legend label and summary column heading.
    pub label: &'static str,
    /// The `points.csv` columns summed into it, J per period.
    pub columns: &'static [&'static str],
}

/// The parts, in stacking order: what reaches the load, then each loss mechanism, then the
/// change of stored energy and the cavitation clamp's loss. The closure error is apart
/// ([`CLOSURE`]).
pub const PARTS: [Part; 10] = [
    Part { name: "load", label: "delivered through the valve (efficiency)", columns: &["ledger.load_j"] },
    Part { name: "back_to_load", label: "delivered from the back volume", columns: &["ledger.load_via_back_cv_j"] },
    Part { name: "valve_load_path", label: "valve load path", columns: &["ledger.valve_load_path_j"] },
    Part { name: "valve_tank_port", label: "valve tank port", columns: &["ledger.valve_tank_port_j"] },
    Part { name: "lock_port", label: "lock port", columns: &["ledger.lock_port_j"] },
    Part { name: "relief_valve", label: "relief valve", columns: &["ledger.relief_valve_j"] },
    Part { name: "piston_leakage", label: "piston leakage", columns: &["ledger.piston_leakage_j"] },
    Part { name: "back_check_valves", label: "back check valves", columns: &["ledger.back_check_valves_j"] },
    Part {
        name: "friction_stops",
        label: "friction + stops",
        columns: &["ledger.viscous_friction_j", "ledger.piston_stops_j"],
    },
    Part {
        name: "other",
        label: "other (stored change, cavitation)",
        columns: &["ledger.stored_change_j", "ledger.cavitation_j"],
    },
];

/// The ledger's closure error: pump energy minus every part, J per period.
pub const CLOSURE: Part = Part { name: "closure_error", label: "closure error", columns: &["ledger.closure_error_j"] };

/// Whether a sweep is drawn as a breakdown: a single point.
pub fn is_breakdown(points: usize) -> bool {
    points == 1
}

/// The CSV file of a breakdown sweep: `<sweep>.csv`, or `<sweep>-breakdown.csv` for a sweep
/// named like another output (points, reference-check).
pub fn csv_name(sweep: &str) -> String {
    if matches!(sweep, "points" | "reference-check") {
        format!("{sweep}-breakdown.csv")
    } else {
        format!("{sweep}.csv")
    }
}

/// One bar: a simulated row, its pump energy and each part in J per period (None: failed, or a
/// ledger cell missing).
struct Bar<'a> {
    row: &'a Row,
    pump_j: Option<f64>,
    parts: Option<Vec<f64>>,
    closure_j: Option<f64>,
}

fn part_j(t: &Table, r: &Row, p: &Part) -> Option<f64> {
    p.columns.iter().map(|c| t.num(r, c)).sum()
}

fn bars<'a>(t: &'a Table, si: usize) -> Vec<Bar<'a>> {
    let s = &t.plan.sweeps[si];
    s.circuits
        .iter()
        .filter(|c| c.simulated())
        .flat_map(|&c| t.series(si, c))
        .map(|r| {
            let ok = r.has_figures();
            let parts = PARTS.iter().map(|p| part_j(t, r, p)).collect::<Option<Vec<f64>>>().filter(|_| ok);
            Bar {
                row: r,
                pump_j: t.num(r, "ledger.pump_j").filter(|_| ok),
                parts,
                closure_j: part_j(t, r, &CLOSURE).filter(|_| ok),
            }
        })
        .collect()
}

fn pct(v: f64, pump: f64) -> f64 {
    if pump != 0.0 { 100.0 * v / pump } else { f64::NAN }
}

/// Write `<sweep>.csv` of a breakdown sweep: per simulated row the pump energy, efficiency, flow
/// duty, and each part and the closure error in J per period and in % of pump energy.
pub fn write_csv(t: &Table, si: usize, path: &Path) -> Result<()> {
    let s = &t.plan.sweeps[si];
    let mut head: Vec<String> = ["sweep", "point", "circuit", "status"].iter().map(|c| c.to_string()).collect();
    head.extend(s.axes.iter().map(|a| a.key.clone()));
    head.extend(["pump_j", "efficiency_pct", "flow_duty_pct"].iter().map(|c| c.to_string()));
    for p in PARTS.iter().chain(std::iter::once(&CLOSURE)) {
        head.push(format!("{}_j", p.name));
        head.push(format!("{}_pct", p.name));
    }
    head.push(WARNINGS_COLUMN.into());
    let mut w = csv::WriterBuilder::new().terminator(csv::Terminator::Any(b'\n')).from_writer(Vec::new());
    w.write_record(&head)?;
    for b in bars(t, si) {
        let r = b.row;
        let mut cells: Vec<String> =
            vec![t.text(r, "sweep").into(), r.point.to_string(), r.circuit.name().into(), r.status.name().into()];
        cells.extend(s.axes.iter().map(|a| t.text(r, &a.key).to_string()));
        let num = |v: Option<f64>| v.map(fmt_f64).unwrap_or_default();
        cells.push(num(b.pump_j));
        cells.push(num(t.num(r, "efficiency").filter(|_| r.has_figures()).map(|v| 100.0 * v)));
        cells.push(num(t.num(r, "flow_duty").filter(|_| r.has_figures()).map(|v| 100.0 * v)));
        let values: Vec<Option<f64>> = match &b.parts {
            Some(v) => v.iter().map(|&x| Some(x)).chain(std::iter::once(b.closure_j)).collect(),
            None => vec![None; PARTS.len() + 1],
        };
        for v in values {
            cells.push(num(v));
            cells.push(num(v.zip(b.pump_j).map(|(v, p)| pct(v, p))));
        }
        cells.push(t.text(r, WARNINGS_COLUMN).to_string());
        w.write_record(&cells)?;
    }
    let bytes = w.into_inner().map_err(|e| anyhow!("csv: {e}"))?;
    std::fs::write(path, bytes).map_err(|e| anyhow!("cannot write {}: {e}", path.display()))
}

/// The summary table of a breakdown sweep: per simulated row its status, efficiency, flow duty
/// and each loss in % of pump energy.
pub fn summary_table(t: &Table, si: usize) -> String {
    let mut s = String::new();
    let _ =
        writeln!(s, "\nEnergy breakdown, % of pump energy per period (ledger; invalid rows marked, not trusted):\n");
    let losses = &PARTS[1..];
    let mut head = "| architecture | status | efficiency % | flow duty % | pump J |".to_string();
    let mut rule = "|---|---|---|---|---|".to_string();
    for p in losses.iter().chain(std::iter::once(&CLOSURE)) {
        let _ = write!(head, " {} |", p.label);
        rule.push_str("---|");
    }
    let _ = writeln!(s, "{head}\n{rule}");
    for b in bars(t, si) {
        let r = b.row;
        let f2 = |v: Option<f64>| v.filter(|v| v.is_finite()).map(|v| format!("{v:.2}")).unwrap_or_else(|| "-".into());
        let status = match r.status {
            Status::Ok => "ok".to_string(),
            Status::Invalid => "**invalid** (see warnings)".to_string(),
            Status::Failed => "failed".to_string(),
        };
        let _ = write!(
            s,
            "| {} | {status} | {} | {} | {} |",
            r.circuit.name(),
            f2(t.num(r, "efficiency").filter(|_| r.has_figures()).map(|v| 100.0 * v)),
            f2(t.num(r, "flow_duty").filter(|_| r.has_figures()).map(|v| 100.0 * v)),
            b.pump_j.map(|v| format!("{v:.3}")).unwrap_or_else(|| "-".into()),
        );
        let values: Vec<Option<f64>> = match &b.parts {
            Some(v) => v[1..].iter().map(|&x| Some(x)).chain(std::iter::once(b.closure_j)).collect(),
            None => vec![None; losses.len() + 1],
        };
        for v in values {
            let _ = write!(s, " {} |", f2(v.zip(b.pump_j).map(|(v, p)| pct(v, p))));
        }
        s.push('\n');
    }
    s
}

/// Fill colour of each part, in [`PARTS`] order.
fn part_color(i: usize) -> RGBColor {
    const C: [RGBColor; 10] = [
        RGBColor(90, 90, 90),
        RGBColor(165, 165, 165),
        RGBColor(0, 114, 178),
        RGBColor(213, 94, 0),
        RGBColor(0, 158, 115),
        RGBColor(240, 228, 66),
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
