//! The outputs of `robust`, written from the runs' rows in run order (so the same bytes whatever
//! the thread count and after `--resume`; no timings): `summary.md`, `draws.csv`, `points.csv`,
//! `sensitivity.csv`, `wear.csv` and the plots `coverage-histogram`, `sensitivity-tornado`,
//! `wear-curve`, `share-<window>` (PNG and SVG).

use super::sample::quantile;
use super::{RunKind, Study};
use crate::StudyError;
use crate::optimize::eval::{PointScore, Score, WindowRows, score};
use crate::sweep::flat::fmt_f64;
use anyhow::Result;
use std::fmt::Write as _;
use std::path::Path;

/// z of a two-sided 95 % normal interval (Φ⁻¹(0.975), to 3 digits).
const Z95: f64 = 1.96;

fn pct(v: f64) -> String {
    format!("{:.1} %", 100.0 * v)
}

fn csv_num(v: f64) -> String {
    if v.is_finite() { fmt_f64(v) } else { String::new() }
}

/// Ranks from 1, ties given their mean rank.
fn ranks(v: &[f64]) -> Vec<f64> {
    let mut idx: Vec<usize> = (0..v.len()).collect();
    idx.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
    let mut r = vec![0.0; v.len()];
    let mut i = 0;
    while i < idx.len() {
        let mut j = i;
        while j + 1 < idx.len() && v[idx[j + 1]] == v[idx[i]] {
            j += 1;
        }
        let mean = (i + j) as f64 / 2.0 + 1.0;
        for k in i..=j {
            r[idx[k]] = mean;
        }
        i = j + 1;
    }
    r
}

/// Spearman's rank correlation (Pearson's on the ranks, ties at mean rank); `None` when either
/// side does not vary.
pub fn spearman(x: &[f64], y: &[f64]) -> Option<f64> {
    let (rx, ry) = (ranks(x), ranks(y));
    let n = rx.len() as f64;
    if rx.len() < 2 {
        return None;
    }
    let (mx, my) = (rx.iter().sum::<f64>() / n, ry.iter().sum::<f64>() / n);
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (a, b) in rx.iter().zip(&ry) {
        sxy += (a - mx) * (b - my);
        sxx += (a - mx) * (a - mx);
        syy += (b - my) * (b - my);
    }
    (sxx > 0.0 && syy > 0.0).then(|| sxy / (sxx * syy).sqrt())
}

/// Scores of every run.
pub struct Scored {
    /// The score of each run, in run order.
    pub scores: Vec<Score>,
    /// Per run, window and point, how the point scored.
    pub points: Vec<Vec<Vec<PointScore>>>,
}

/// What the plots of a robustness study are drawn from ([`crate::Front::robust_plots`]).
pub struct PlotData<'a> {
    /// The study.
    pub study: &'a Study,
    /// The scores of its runs.
    pub scored: &'a Scored,
    /// The coverage of each build, in build order.
    pub coverage: &'a [f64],
    /// Per tolerance: its key index, the rank correlation of its draws with the coverage, and
    /// its edge runs (label, value, run index).
    pub sensitivity: &'a [Sens],
    /// The wear runs: (wear value, run index).
    pub wear: &'a [(f64, usize)],
}

fn score_all(study: &Study, rows: &[WindowRows]) -> Scored {
    let (scores, points) = study.runs.iter().zip(rows).map(|(r, rw)| score(&study.eval, &r.case, rw)).unzip();
    Scored { scores, points }
}

/// The build runs: (build index, run index).
pub fn builds(study: &Study) -> impl Iterator<Item = (usize, usize)> + '_ {
    study.runs.iter().enumerate().filter_map(|(i, r)| match r.kind {
        RunKind::Build(b) => Some((b, i)),
        _ => None,
    })
}

/// The union of the windows' axis keys, in window order.
fn axis_keys(study: &Study) -> Vec<String> {
    let mut keys: Vec<String> = Vec::new();
    for w in &study.eval.windows {
        for k in w.plan.axis_keys() {
            if !keys.contains(&k) {
                keys.push(k);
            }
        }
    }
    keys
}

/// Write a CSV file: a header row, then the rows (shared by robust's and calibrate's tables).
pub(crate) fn write_csv(path: &Path, header: &[String], rows: &[Vec<String>]) -> Result<()> {
    let mut w = csv::Writer::from_path(path)?;
    w.write_record(header)?;
    for r in rows {
        w.write_record(r)?;
    }
    w.flush()?;
    Ok(())
}

/// The mean efficiency over the covered points as a CSV cell: empty when none is covered.
fn covered_eff(s: &Score) -> String {
    if s.covered > 0 { fmt_f64(s.efficiency_covered) } else { String::new() }
}

/// Write every output; returns the simulations the runs used (for stderr).
pub fn write_all(study: &Study, rows: &[WindowRows], out: &Path, front: &dyn crate::Front) -> Result<u64, StudyError> {
    let sc = score_all(study, rows);
    let keys: Vec<&str> = study.spec.tolerances.iter().map(|t| t.key.as_str()).collect();

    // draws.csv
    let mut header: Vec<String> = vec!["build".into()];
    header.extend(keys.iter().map(|k| k.to_string()));
    header.extend(["coverage", "covered", "points", "efficiency_covered"].map(String::from));
    let mut lines = Vec::new();
    for (b, i) in builds(study) {
        let s = &sc.scores[i];
        let mut r = vec![b.to_string()];
        r.extend(study.draws[b].iter().map(|x| fmt_f64(*x)));
        r.extend([fmt_f64(s.coverage), s.covered.to_string(), s.points.to_string(), covered_eff(s)]);
        lines.push(r);
    }
    write_csv(&out.join("draws.csv"), &header, &lines)?;

    // points.csv
    let axes = axis_keys(study);
    let mut header: Vec<String> = ["build", "window", "point"].map(String::from).to_vec();
    header.extend(axes.iter().cloned());
    header.extend(["duty", "status", "verdict", "valid", "covered", "efficiency", "flow_duty"].map(String::from));
    let mut lines = Vec::new();
    for (b, i) in builds(study) {
        for (w, win) in study.eval.windows.iter().enumerate() {
            let wk = win.plan.axis_keys();
            for (p, row) in rows[i].get(w).map(|v| v.as_slice()).unwrap_or_default().iter().enumerate() {
                let c = |col: &str| row.cell(&win.plan, col).to_string();
                let mut r = vec![b.to_string(), win.name.clone(), p.to_string()];
                r.extend(axes.iter().map(|k| if wk.contains(k) { c(k) } else { String::new() }));
                let covered = sc.points[i].get(w).and_then(|v| v.get(p)).is_some_and(|ps| ps.covered);
                r.extend([
                    c("duty"),
                    c("status"),
                    c("verdict"),
                    c("valid"),
                    covered.to_string(),
                    c("efficiency"),
                    c("flow_duty"),
                ]);
                lines.push(r);
            }
        }
    }
    write_csv(&out.join("points.csv"), &header, &lines)?;

    // sensitivity
    let cov: Vec<f64> = builds(study).map(|(_, i)| sc.scores[i].coverage).collect();
    let mut sens = Vec::new(); // (key index, spearman, [(label, value, score index)])
    for (k, t) in study.spec.tolerances.iter().enumerate() {
        let x: Vec<f64> = study.draws.iter().map(|d| d[k]).collect();
        let rho = spearman(&x, &cov);
        let edges: Vec<(String, f64, usize)> = study
            .runs
            .iter()
            .enumerate()
            .filter_map(|(i, r)| match r.kind {
                RunKind::Edge { key, case } if key == k => t.edges().get(case).map(|(l, v)| (l.clone(), *v, i)),
                _ => None,
            })
            .collect();
        sens.push((k, rho, edges));
    }
    let header: Vec<String> =
        ["key", "spearman_coverage", "case", "value", "coverage", "covered", "points"].map(String::from).to_vec();
    let mut lines = Vec::new();
    for (k, rho, edges) in &sens {
        for (l, v, i) in edges {
            let s = &sc.scores[*i];
            lines.push(vec![
                keys[*k].to_string(),
                rho.map_or(String::new(), csv_num),
                l.clone(),
                fmt_f64(*v),
                fmt_f64(s.coverage),
                s.covered.to_string(),
                s.points.to_string(),
            ]);
        }
    }
    write_csv(&out.join("sensitivity.csv"), &header, &lines)?;

    // wear.csv
    let wear: Vec<(f64, usize)> = study
        .runs
        .iter()
        .enumerate()
        .filter_map(|(i, r)| match (r.kind.clone(), &study.spec.wear) {
            (RunKind::Wear(j), Some(w)) => w.values.get(j).map(|v| (*v, i)),
            _ => None,
        })
        .collect();
    if let Some(w) = &study.spec.wear {
        let header: Vec<String> = vec![
            w.key.clone(),
            "coverage".into(),
            "covered".into(),
            "points".into(),
            "efficiency_covered".into(),
            "efficiency_mean".into(),
        ];
        let lines: Vec<Vec<String>> = wear
            .iter()
            .map(|(v, i)| {
                let s = &sc.scores[*i];
                vec![
                    fmt_f64(*v),
                    fmt_f64(s.coverage),
                    s.covered.to_string(),
                    s.points.to_string(),
                    covered_eff(s),
                    fmt_f64(s.efficiency_mean),
                ]
            })
            .collect();
        write_csv(&out.join("wear.csv"), &header, &lines)?;
    }

    std::fs::write(out.join("summary.md"), summary(study, rows, &sc, &cov, &sens, &wear))?;
    front.robust_plots(&PlotData { study, scored: &sc, coverage: &cov, sensitivity: &sens, wear: &wear }, out)?;
    Ok(sc.scores.iter().map(|s| s.simulations).sum())
}

/// A tolerance's sensitivity: key index, rank correlation, edge runs (label, value, run index).
pub type Sens = (usize, Option<f64>, Vec<(String, f64, usize)>);

fn summary(
    study: &Study,
    rows: &[WindowRows],
    sc: &Scored,
    cov: &[f64],
    sens: &[Sens],
    wear: &[(f64, usize)],
) -> String {
    let mut s = String::new();
    let nominal = &sc.scores[0];
    let n = cov.len();
    let _ = writeln!(s, "# Robustness of `{}`\n", study.name);
    let _ = writeln!(
        s,
        "{} builds (Owen-scrambled Sobol points, seed {}), {} window(s), {} points per build; a point is covered when \
         its run succeeded, its report is valid, its verdict is `proper` and the constraints hold (as `optimize` \
         scores it).\n",
        n,
        study.seed,
        study.eval.windows.len(),
        nominal.points
    );
    let _ = writeln!(s, "## Windows\n");
    for w in &study.eval.windows {
        let axes = w.plan.axis_keys().join(" x ");
        let target = w
            .plan
            .target
            .map_or("the fixed command duty".to_string(), |t| format!("flow duty {}", fmt_f64(t.flow_duty)));
        let _ = writeln!(s, "- `{}`: {axes}, {} points, at {target}", w.name, w.plan.total_points);
    }
    if let Some(m) = study.spec.max_peak_switch_pressure_mpa {
        let _ = writeln!(s, "- constraint: peak switched pressure at most {} MPa (gauge)", fmt_f64(m));
    }
    if let Some(m) = study.spec.max_piston_travel_mm {
        let _ = writeln!(s, "- constraint: piston travel at most {} mm", fmt_f64(m));
    }
    let _ = writeln!(s, "\n## Tolerances\n\n| key | nominal | spread |\n|---|---|---|");
    for t in &study.spec.tolerances {
        let _ = writeln!(s, "| {} | {} {} | {} |", t.key, fmt_f64(t.nominal), t.unit, t.written);
    }

    let mut sorted = cov.to_vec();
    sorted.sort_by(f64::total_cmp);
    let mean = cov.iter().sum::<f64>() / n.max(1) as f64;
    let sd =
        if n > 1 { (cov.iter().map(|c| (c - mean) * (c - mean)).sum::<f64>() / (n - 1) as f64).sqrt() } else { 0.0 };
    let half = Z95 * sd / (n.max(1) as f64).sqrt();
    let builds: Vec<usize> = super::report::builds(study).map(|(_, i)| i).collect();
    let covered_effs: Vec<f64> = builds
        .iter()
        .flat_map(|&i| sc.points[i].iter().flatten().filter(|p| p.covered).filter_map(|p| p.efficiency))
        .collect();
    let eff =
        if covered_effs.is_empty() { f64::NAN } else { covered_effs.iter().sum::<f64>() / covered_effs.len() as f64 };
    let _ = writeln!(s, "\n## Coverage\n\n| | coverage |\n|---|---|");
    let _ = writeln!(s, "| nominal design | {}/{} ({}) |", nominal.covered, nominal.points, pct(nominal.coverage));
    let _ = writeln!(
        s,
        "| mean over the builds | {} (95 % interval {} .. {}, normal approximation: mean ± 1.96 s/√n) |",
        pct(mean),
        pct(mean - half),
        pct(mean + half)
    );
    let _ = writeln!(s, "| 5th percentile | {} |", pct(quantile(&sorted, 0.05)));
    let _ = writeln!(s, "| 10th percentile | {} |", pct(quantile(&sorted, 0.10)));
    let _ = writeln!(s, "| minimum | {} |", pct(sorted.first().copied().unwrap_or(f64::NAN)));
    let _ = writeln!(
        s,
        "\nPercentiles interpolate linearly between the sorted builds (Hyndman-Fan type 7). Mean efficiency over the \
         covered points of every build: {} (nominal design: {}).",
        if eff.is_finite() { format!("{:.2} %", 100.0 * eff) } else { "none covered".into() },
        if nominal.covered > 0 {
            format!("{:.2} %", 100.0 * nominal.efficiency_covered)
        } else {
            "none covered".into()
        }
    );

    // verdicts over every build x point
    let mut failed = 0;
    let mut invalid = 0;
    let mut over = 0;
    let mut verdicts: Vec<(String, usize)> = Vec::new();
    for &i in &builds {
        for (w, r) in rows[i].iter().enumerate() {
            for (p, row) in r.iter().enumerate() {
                let Some(ps) = sc.points[i].get(w).and_then(|v| v.get(p)) else { continue };
                if !ps.ok {
                    failed += 1;
                } else if !ps.valid {
                    invalid += 1;
                } else {
                    let v = row.figures.verdict_name().to_string();
                    if ps.proper && !ps.covered {
                        over += 1;
                    }
                    match verdicts.iter_mut().find(|(x, _)| *x == v) {
                        Some(e) => e.1 += 1,
                        None => verdicts.push((v, 1)),
                    }
                }
            }
        }
    }
    let order = ["proper", "early-unlock", "late-unlock", "hits-stop", "no-reseat"];
    verdicts.sort_by_key(|(v, _)| (order.iter().position(|o| o == v).unwrap_or(order.len()), v.clone()));
    let total: usize = builds.iter().map(|&i| sc.scores[i].points).sum();
    let _ = writeln!(s, "\n## Verdicts over every build x point ({total} cases)\n\n| verdict | runs |\n|---|---|");
    for (v, c) in &verdicts {
        let _ = writeln!(s, "| {v} (valid) | {c} |");
    }
    if over > 0 {
        let _ = writeln!(s, "| of the proper: over a constraint | {over} |");
    }
    let _ = writeln!(s, "| not valid | {invalid} |\n| failed | {failed} |");

    let _ = writeln!(
        s,
        "\n## Sensitivity\n\nSpearman's rank correlation of each key's drawn value with the build's coverage, and \
         the nominal design with one key at a time at the edges of its band (normal: ±2 sigma, clipped to the key's \
         range; values: each value).\n\n| key | Spearman | case | value | coverage |\n|---|---|---|---|---|"
    );
    for (k, rho, edges) in sens {
        let t = &study.spec.tolerances[*k];
        let r = rho.map_or("n/a".to_string(), |r| format!("{r:.3}"));
        for (j, (l, v, i)) in edges.iter().enumerate() {
            let sc = &sc.scores[*i];
            let (key, rr) = if j == 0 { (t.key.as_str(), r.as_str()) } else { ("", "") };
            let _ = writeln!(
                s,
                "| {key} | {rr} | {l} | {} {} | {}/{} ({}) |",
                // 12 significant digits in the summary (35.196, not 35.196000000000005); the CSV is exact
                fmt_f64(crate::sweep::spec::tidy(*v)),
                t.unit,
                sc.covered,
                sc.points,
                pct(sc.coverage)
            );
        }
    }
    if let Some(w) = &study.spec.wear {
        let points: Vec<(f64, &Score)> = wear.iter().map(|(v, i)| (*v, &sc.scores[*i])).collect();
        wear_section(&mut s, w, "The nominal design", &points);
    }
    // the work behind the figures: every run's window points, each with its flow-duty search
    let sims: u64 = sc.scores.iter().map(|x| x.simulations).sum();
    let points: usize = sc.scores.iter().map(|x| x.points).sum();
    let _ = writeln!(
        s,
        "\nSimulations: {sims} over {} runs x {} points ({} per point; each a run to cyclic steady state, \
         the target-flow-duty search runs several per point).",
        sc.scores.len(),
        sc.scores.first().map_or(0, |x| x.points),
        fmt_f64((sims as f64 / points.max(1) as f64 * 100.0).round() / 100.0)
    );
    let work = crate::work::Work::sum(sc.scores.iter().map(|x| x.work));
    let _ = writeln!(s, "{}", work.sentence(points));
    let _ = writeln!(
        s,
        "\nFiles: `draws.csv` (each build's values and coverage), `points.csv` (each build x point), \
         `sensitivity.csv`, `wear.csv`, `coverage-histogram.png/svg`, `sensitivity-tornado.png/svg`, \
         `wear-curve.png/svg`, `share-<window>.png/svg` (the share of builds covered at each point of a window \
         of one or two axes), `journal.jsonl`."
    );
    s
}

/// The `## Wear` section of a summary: `design` (e.g. "The nominal design") with the wear key
/// at each value, its coverage and mean efficiency over the covered points. Shared by `robust`
/// and `optimize` (the best design's wear curve).
pub(crate) fn wear_section(s: &mut String, w: &super::spec::Wear, design: &str, points: &[(f64, &Score)]) {
    let _ = writeln!(
        s,
        "\n## Wear\n\n{design} with `{}` at each value.\n\n| {} ({}) | coverage | mean efficiency, covered |\n|---|---|---|",
        w.key, w.key, w.unit
    );
    for (v, sc) in points {
        let e = if sc.covered > 0 { format!("{:.2} %", 100.0 * sc.efficiency_covered) } else { "-".into() };
        let _ = writeln!(s, "| {} | {}/{} ({}) | {e} |", fmt_f64(*v), sc.covered, sc.points, pct(sc.coverage));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_and_rank_correlation() {
        let v = [1.0, 2.0, 3.0, 4.0, 5.0];
        assert_eq!(quantile(&v, 0.0), 1.0);
        assert_eq!(quantile(&v, 0.5), 3.0);
        assert!((quantile(&v, 0.05) - 1.2).abs() < 1e-12);
        assert_eq!(spearman(&v, &[10.0, 20.0, 30.0, 40.0, 50.0]), Some(1.0));
        assert_eq!(spearman(&v, &[5.0, 4.0, 3.0, 2.0, 1.0]), Some(-1.0));
        assert_eq!(spearman(&v, &[1.0; 5]), None);
        assert_eq!(ranks(&[3.0, 1.0, 3.0]), vec![2.5, 1.0, 2.5]);
    }
}
