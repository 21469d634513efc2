//! The plots of `optimize`, PNG and SVG: `convergence` and the window maps
//! `window-start-<window>`, `window-best-<window>` (the study writes the tables, `best.toml` and
//! the summary, [`softswitch_study::optimize::report`]).

use crate::palette;
use anyhow::{Result, anyhow};
use plotters::coord::Shift;
use plotters::prelude::*;
use softswitch_study::optimize::eval::WindowRows;
use softswitch_study::optimize::report::{MapKind, PlotData, map_kind};
use softswitch_study::optimize::{Entry, Problem};
use std::path::Path;

/// Draw every plot of a search into `out`.
pub fn write_all(d: &PlotData, out: &Path) -> Result<()> {
    crate::init_fonts();
    let size = (1000, 620);
    convergence(&BitMapBackend::new(&out.join("convergence.png"), size).into_drawing_area(), d.problem, d.entries)?;
    convergence(&SVGBackend::new(&out.join("convergence.svg"), size).into_drawing_area(), d.problem, d.entries)?;
    window_maps(d.problem, d.start_rows, "window-start", "start design", out)?;
    window_maps(d.problem, d.best_rows, "window-best", "best design", out)
}

fn convergence<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, p: &Problem, entries: &[Entry]) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let e = |err: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("drawing failed: {err:?}");
    root.fill(&WHITE).map_err(e)?;
    let n = entries.len().max(2) as f64;
    let root = root.titled(&format!("{}: convergence", p.spec.title), ("sans-serif", 22)).map_err(e)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "each evaluation's coverage (dots); coverage and mean efficiency of the best design so far (lines)",
            ("sans-serif", 14),
        )
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..n, 0.0..100.0)
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc("evaluation")
        .y_desc("%")
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 16))
        .light_line_style(BLACK.mix(0.04))
        .draw()
        .map_err(e)?;
    let grey = RGBColor(150, 150, 150);
    chart
        .draw_series(
            entries.iter().map(|en| Circle::new((en.eval as f64, 100.0 * en.score.coverage), 3, grey.filled())),
        )
        .map_err(e)?
        .label("coverage of the evaluation")
        .legend(move |(x, y)| Circle::new((x + 10, y), 3, grey.filled()));
    let mut best = 0usize;
    let mut cov = Vec::new();
    let mut eff = Vec::new();
    for (i, en) in entries.iter().enumerate() {
        if en.score.objective < entries[best].score.objective {
            best = i;
        }
        cov.push((i as f64, 100.0 * entries[best].score.coverage));
        eff.push((i as f64, 100.0 * entries[best].score.efficiency_mean));
    }
    let (c0, c1) = (palette(0), palette(1));
    chart
        .draw_series(LineSeries::new(cov, c0.stroke_width(3)))
        .map_err(e)?
        .label("best so far: coverage")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c0.stroke_width(3)));
    chart
        .draw_series(LineSeries::new(eff, c1.stroke_width(2)))
        .map_err(e)?
        .label("best so far: mean efficiency")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c1.stroke_width(2)));
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK.mix(0.4))
        .label_font(("sans-serif", 14))
        .draw()
        .map_err(e)?;
    root.present().map_err(e)?;
    Ok(())
}

/// Window plots of one design through the sweep's plots: `<stem>-<window>.png/svg` for the
/// windows of one or two axes ([`MapKind`]).
fn window_maps(p: &Problem, rows: &WindowRows, stem: &str, what: &str, out: &Path) -> Result<()> {
    for (w, win) in p.spec.windows.iter().enumerate() {
        let kind = map_kind(win);
        if !matches!(kind, MapKind::Heatmap | MapKind::Line) {
            continue;
        }
        let mut plan = win.plan.clone();
        let name = format!("{stem}-{}", win.name);
        if let Some(s) = plan.sweeps.first_mut() {
            s.name = name.clone();
            s.title = format!("{what}, window {}", s.title);
        }
        let records: softswitch_study::sweep::journal::Records =
            rows[w].iter().enumerate().map(|(i, r)| (i, vec![r.cells.clone()])).collect();
        let table = softswitch_study::sweep::output::Table::new(&plan, &records);
        crate::sweep::write_all(&table, softswitch_study::sweep::XAxis::ControlValveDuty, out)?;
        if kind == MapKind::Heatmap {
            // the sweep's heatmap is named after the window's one circuit
            let circuit = plan.sweeps.first().and_then(|s| s.circuits.first()).map_or("soft-switch", |c| c.name());
            for ext in ["png", "svg"] {
                let from = out.join(format!("{name}-{circuit}.{ext}"));
                std::fs::rename(&from, out.join(format!("{name}.{ext}")))
                    .map_err(|e| anyhow!("cannot rename {}: {e}", from.display()))?;
            }
        }
    }
    Ok(())
}
