//! The plots of `robust`, PNG and SVG: `coverage-histogram`, `sensitivity-tornado`,
//! `wear-curve` and `share-<window>` (the study writes the tables and the summary,
//! [`softswitch_study::robust::report`]).

use anyhow::Result;
use plotters::coord::Shift;
use plotters::prelude::*;
use softswitch_study::optimize::eval::Score;
use softswitch_study::robust::Study;
use softswitch_study::robust::report::{PlotData, Scored, Sens, builds};
use std::path::Path;

/// Draw every plot of a robustness study into `out`.
pub fn write_all(d: &PlotData, out: &Path) -> Result<()> {
    plots(d.study, d.scored, d.coverage, d.sensitivity, d.wear, out)
}

fn plot_err<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow::anyhow!("plot: {e:?}")
}

/// Histogram of the builds' coverage, with the nominal design's marked.
fn histogram<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, cov: &[f64], nominal: f64, points: usize) -> Result<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(plot_err)?;
    // one bin per covered count up to 40 points, else 20 bins
    let bins = if points <= 40 { points + 1 } else { 20 };
    let width = if points <= 40 { 1.0 / points.max(1) as f64 } else { 1.0 / 20.0 };
    let mut counts = vec![0usize; bins];
    for c in cov {
        let b = if points <= 40 { (c * points as f64).round() as usize } else { ((c / width) as usize).min(bins - 1) };
        counts[b.min(bins - 1)] += 1;
    }
    let top = counts.iter().copied().max().unwrap_or(1).max(1) as f64 * 1.1;
    let x0 = if points <= 40 { -0.5 * width } else { 0.0 };
    let x1 = if points <= 40 { 1.0 + 0.5 * width } else { 1.0 };
    let mut chart = ChartBuilder::on(root)
        .caption("coverage of the builds", ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(100.0 * x0..100.0 * x1, 0.0..top)
        .map_err(plot_err)?;
    chart
        .configure_mesh()
        .x_desc("coverage of the window (%)")
        .y_desc("builds")
        .x_label_formatter(&|v| format!("{v:.0}"))
        .y_label_formatter(&|v| if v.fract() == 0.0 { format!("{v:.0}") } else { String::new() })
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(plot_err)?;
    let color = crate::palette(0);
    chart
        .draw_series(counts.iter().enumerate().map(|(b, &c)| {
            let lo = if points <= 40 { b as f64 * width - 0.45 * width } else { b as f64 * width };
            let hi = if points <= 40 { b as f64 * width + 0.45 * width } else { (b + 1) as f64 * width };
            Rectangle::new([(100.0 * lo, 0.0), (100.0 * hi, c as f64)], color.filled())
        }))
        .map_err(plot_err)?;
    chart
        .draw_series(std::iter::once(PathElement::new(
            vec![(100.0 * nominal, 0.0), (100.0 * nominal, top)],
            crate::palette(1).stroke_width(2),
        )))
        .map_err(plot_err)?
        .label("nominal design")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], crate::palette(1).stroke_width(2)));
    crate::draw_legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
    root.present().map_err(plot_err)?;
    Ok(())
}

/// Tornado of the one-at-a-time sensitivities: per key (top to bottom in the order of the
/// summary), one bar per edge from the nominal coverage to the coverage there (a thin tick when
/// equal), the key's name at the left.
fn tornado<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, study: &Study, sc: &Scored, sens: &[Sens]) -> Result<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(plot_err)?;
    let nominal = 100.0 * sc.scores[0].coverage;
    let n = sens.len().max(1);
    let label_area = 20;
    let mut chart = ChartBuilder::on(root)
        .caption("one key at a time: coverage at the band's edges", ("sans-serif", 20))
        .margin(12)
        .margin_left(170)
        .x_label_area_size(40)
        .y_label_area_size(label_area)
        .build_cartesian_2d(0.0..100.0, 0.0..n as f64)
        .map_err(plot_err)?;
    chart
        .configure_mesh()
        .disable_y_mesh()
        .y_labels(0)
        .x_desc("coverage of the window (%)")
        .x_label_formatter(&|v| format!("{v:.0}"))
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(plot_err)?;
    for (row, (k, _, edges)) in sens.iter().enumerate() {
        let y = (n - 1 - row) as f64;
        let m = edges.len().max(1) as f64;
        for (j, (l, _, i)) in edges.iter().enumerate() {
            let c = 100.0 * sc.scores[*i].coverage;
            let (a, b) = (y + 0.1 + 0.8 * j as f64 / m, y + 0.1 + 0.8 * (j + 1) as f64 / m);
            let (lo, hi) = if c < nominal { (c, nominal) } else { (nominal, c) };
            let (lo, hi) = if hi - lo < 0.4 { (lo - 0.2, hi + 0.2) } else { (lo, hi) };
            let color = crate::palette(j);
            chart.draw_series(std::iter::once(Rectangle::new([(lo, a), (hi, b)], color.filled()))).map_err(plot_err)?;
            chart
                .draw_series(std::iter::once(Text::new(
                    format!("{l}: {c:.0} %"),
                    (hi + 1.0, 0.5 * (a + b) + 0.05 / m),
                    ("sans-serif", 11),
                )))
                .map_err(plot_err)?;
        }
        // the key's name, left of the plot area
        let (px, py) = chart.backend_coord(&(0.0, y + 0.5));
        root.draw(&Text::new(
            study.spec.tolerances[*k].key.clone(),
            (px - 160, py - 7),
            ("sans-serif", 13).into_font(),
        ))
        .map_err(plot_err)?;
    }
    chart
        .draw_series(std::iter::once(PathElement::new(
            vec![(nominal, 0.0), (nominal, n as f64)],
            BLACK.stroke_width(2),
        )))
        .map_err(plot_err)?
        .label(format!("nominal design: {nominal:.0} %"))
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2)));
    crate::draw_legend(&mut chart, SeriesLabelPosition::LowerLeft)?;
    root.present().map_err(plot_err)?;
    Ok(())
}

/// Per window point, the share of builds whose point is covered: `share[window][point]`.
fn shares(study: &Study, sc: &Scored) -> Vec<Vec<f64>> {
    let idx: Vec<usize> = builds(study).map(|(_, i)| i).collect();
    let n = idx.len().max(1) as f64;
    study
        .eval
        .windows
        .iter()
        .enumerate()
        .map(|(w, win)| {
            (0..win.plan.total_points)
                .map(|p| {
                    let c = idx
                        .iter()
                        .filter(|&&i| sc.points[i].get(w).and_then(|v| v.get(p)).is_some_and(|ps| ps.covered))
                        .count();
                    c as f64 / n
                })
                .collect()
        })
        .collect()
}

/// A grid of a two-axis window: each cell coloured (viridis) and labelled with the share of builds
/// covered there, the first axis across.
fn share_grid<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    win: &softswitch_study::window::Window,
    share: &[f64],
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(plot_err)?;
    let Some(s) = win.plan.sweeps.first() else { return Ok(()) };
    let (ax, ay) = (&s.axes[0], &s.axes[1]);
    let (nx, ny) = (ax.values.len(), ay.values.len());
    let unit = |k: &str| softswitch_core::keys::spec(k).map_or(String::new(), |p| format!(" ({})", p.unit));
    let mut chart = ChartBuilder::on(root)
        .caption(format!("window {}: share of builds covered", win.name), ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..nx as f64, 0.0..ny as f64)
        .map_err(plot_err)?;
    let label = |vals: &[f64], v: f64| {
        let i = (v - 0.5).round();
        if (v - 0.5 - i).abs() < 1e-9 && i >= 0.0 {
            vals.get(i as usize).map_or(String::new(), |x| crate::tick_label(*x))
        } else {
            String::new()
        }
    };
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(format!("{}{}", ax.key, unit(&ax.key)))
        .y_desc(format!("{}{}", ay.key, unit(&ay.key)))
        .x_labels(2 * nx + 1)
        .y_labels(2 * ny + 1)
        .x_label_formatter(&|v| label(&ax.values, *v))
        .y_label_formatter(&|v| label(&ay.values, *v))
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(plot_err)?;
    for (p, f) in share.iter().enumerate() {
        let idx = s.indices(p);
        let (x, y) = (idx[0] as f64, idx[1] as f64);
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(x, y), (x + 1.0, y + 1.0)],
                crate::sweep::viridis(*f).filled(),
            )))
            .map_err(plot_err)?;
        let color = if *f > 0.6 { BLACK } else { WHITE };
        chart
            .draw_series(std::iter::once(Text::new(
                format!("{:.0}", 100.0 * f),
                (x + 0.35, y + 0.6),
                ("sans-serif", 12).into_font().color(&color),
            )))
            .map_err(plot_err)?;
    }
    root.present().map_err(plot_err)?;
    Ok(())
}

/// Per window, the share of builds covered at each point: a grid for two axes, a line for one.
fn share_maps(study: &Study, sc: &Scored, out: &Path) -> Result<()> {
    for (win, share) in study.eval.windows.iter().zip(shares(study, sc)) {
        let Some(s) = win.plan.sweeps.first() else { continue };
        let stem = out.join(format!("share-{}", win.name));
        match s.axes.len() {
            2 if win.plan.total_points > 1 => {
                let size = (800, 600);
                share_grid(&BitMapBackend::new(&stem.with_extension("png"), size).into_drawing_area(), win, &share)?;
                share_grid(&SVGBackend::new(&stem.with_extension("svg"), size).into_drawing_area(), win, &share)?;
            }
            1 if win.plan.total_points > 1 => {
                use crate::{Panel, Series};
                let a = &s.axes[0];
                let unit = softswitch_core::keys::spec(&a.key).map_or("", |p| p.unit);
                let panel = Panel {
                    title: format!("window {}", win.name),
                    x_label: format!("{} ({unit})", a.key),
                    y_label: "builds covered (%)".into(),
                    series: vec![Series {
                        label: "share of builds covered".into(),
                        points: (0..share.len()).map(|p| (a.values[s.indices(p)[0]], 100.0 * share[p])).collect(),
                        color: 0,
                    }],
                    markers: Vec::new(),
                    y_range: Some((0.0, 100.0)),
                };
                crate::save_panels(
                    &stem,
                    &format!("window {}: share of builds covered", win.name),
                    &[panel],
                    800,
                    360,
                )?;
            }
            _ => {}
        }
    }
    Ok(())
}

fn plots(study: &Study, sc: &Scored, cov: &[f64], sens: &[Sens], wear: &[(f64, usize)], out: &Path) -> Result<()> {
    crate::init_fonts();
    share_maps(study, sc, out)?;
    let size = (800, 500);
    let nominal = sc.scores[0].coverage;
    let points = sc.scores[0].points;
    let png = out.join("coverage-histogram.png");
    histogram(&BitMapBackend::new(&png, size).into_drawing_area(), cov, nominal, points)?;
    let svg = out.join("coverage-histogram.svg");
    histogram(&SVGBackend::new(&svg, size).into_drawing_area(), cov, nominal, points)?;
    let h = (120 + 60 * sens.len() as u32).max(300);
    let png = out.join("sensitivity-tornado.png");
    tornado(&BitMapBackend::new(&png, (800, h)).into_drawing_area(), study, sc, sens)?;
    let svg = out.join("sensitivity-tornado.svg");
    tornado(&SVGBackend::new(&svg, (800, h)).into_drawing_area(), study, sc, sens)?;
    if let Some(w) = &study.spec.wear {
        use crate::{Panel, Series};
        let line = |f: &dyn Fn(&Score) -> f64| wear.iter().map(|(v, i)| (*v, 100.0 * f(&sc.scores[*i]))).collect();
        let mut panels = vec![
            Panel {
                title: "coverage".into(),
                x_label: format!("{} ({})", w.key, w.unit),
                y_label: "coverage (%)".into(),
                series: vec![Series { label: "nominal design".into(), points: line(&|s| s.coverage), color: 0 }],
                markers: Vec::new(),
                y_range: Some((0.0, 100.0)),
            },
            Panel {
                title: "mean efficiency over the covered points".into(),
                x_label: format!("{} ({})", w.key, w.unit),
                y_label: "efficiency (%)".into(),
                series: vec![Series {
                    label: "nominal design".into(),
                    points: wear
                        .iter()
                        .filter(|(_, i)| sc.scores[*i].covered > 0)
                        .map(|(v, i)| (*v, 100.0 * sc.scores[*i].efficiency_covered))
                        .collect(),
                    color: 1,
                }],
                markers: Vec::new(),
                y_range: None,
            },
        ];
        // an efficiency line needs two wear values with covered points
        if panels[1].series[0].points.len() < 2 {
            panels.truncate(1);
        }
        crate::save_panels(&out.join("wear-curve"), &format!("wear: {}", w.key), &panels, 800, 320)?;
    }
    Ok(())
}
