//! The outputs of `optimize`, written from the journal's entries (so they are the same bytes
//! whatever the thread count and after `--resume`): `history.csv`, `convergence.png/svg`,
//! `best.toml`, `window-start-<window>.png/svg`, `window-best-<window>.png/svg`, `summary.md`.

use super::eval::{PointScore, Score, WindowRows, run_many, run_windows, score};
use super::figures::{RowFigures, ledger_value};
use super::spec::Objective;
use super::spec::design_case;
use super::{Entry, Header, Problem};
use crate::StudyError;
use crate::runner::{Interrupted, Stop, StopWhen};
use crate::sweep::exec::point_case;
use crate::sweep::flat::fmt_f64;
use anyhow::{Result, anyhow};
use rayon::prelude::*;
use softswitch_core::Case;
use softswitch_core::solver::reference::{REFERENCE_TIME_STEP, euler_fine_with};
use std::fmt::Write as _;
use std::path::Path;

/// Index of the best entry: lowest objective, the earliest on ties.
pub fn best_index(entries: &[Entry]) -> usize {
    let mut b = 0;
    for (i, e) in entries.iter().enumerate() {
        if e.score.objective < entries[b].score.objective {
            b = i;
        }
    }
    b
}

fn pct(v: f64) -> String {
    format!("{:.2}", 100.0 * v)
}

/// `history.csv`: one row per evaluation with its figures, the best so far and the variables.
fn history(p: &Problem, entries: &[Entry]) -> Result<Vec<u8>> {
    let mut w = csv::WriterBuilder::new().terminator(csv::Terminator::Any(b'\n')).from_writer(Vec::new());
    let mut head: Vec<String> =
        ["eval", "objective", "coverage", "covered", "points"].iter().map(|s| s.to_string()).collect();
    head.extend(p.spec.windows.iter().map(|w| format!("covered_{}", w.name)));
    head.extend(
        [
            "margin",
            "efficiency_mean",
            "efficiency_worst",
            "efficiency_covered",
            "failed",
            "invalid",
            "violations",
            "simulations",
            "best_eval",
            "best_objective",
            "best_coverage",
        ]
        .iter()
        .map(|s| s.to_string()),
    );
    head.extend(p.spec.variables.iter().map(|v| v.key.clone()));
    w.write_record(&head)?;
    let mut best = 0usize;
    for (i, e) in entries.iter().enumerate() {
        if e.score.objective < entries[best].score.objective {
            best = i;
        }
        let s = &e.score;
        let mut r = vec![
            e.eval.to_string(),
            fmt_f64(s.objective),
            fmt_f64(s.coverage),
            s.covered.to_string(),
            s.points.to_string(),
        ];
        r.extend(s.covered_per_window.iter().map(|c| c.to_string()));
        r.extend([
            fmt_f64(s.margin),
            fmt_f64(s.efficiency_mean),
            fmt_f64(s.efficiency_worst),
            fmt_f64(s.efficiency_covered),
            s.failed.to_string(),
            s.invalid.to_string(),
            s.violations.to_string(),
            s.simulations.to_string(),
            best.to_string(),
            fmt_f64(entries[best].score.objective),
            fmt_f64(entries[best].score.coverage),
        ]);
        r.extend(e.x.iter().map(|&x| fmt_f64(x)));
        w.write_record(&r)?;
    }
    w.into_inner().map_err(|e| anyhow!("csv: {e}"))
}

/// How a window's results are shown, by its shape.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MapKind {
    /// Two axes: the sweep's heatmap, `<stem>-<window>.png/svg`.
    Heatmap,
    /// One axis: the sweep's line plot, `<stem>-<window>.png/svg`.
    Line,
    /// A single point: a table in `summary.md`, no plot.
    Table,
    /// Three or more axes: no plot (the sweep draws none); the coverage tables say it all.
    None,
}

/// How window `w`'s results are shown.
pub fn map_kind(w: &crate::window::Window) -> MapKind {
    match (w.plan.total_points, w.plan.sweeps.first().map_or(0, |s| s.axes.len())) {
        (1, _) => MapKind::Table,
        (_, 1) => MapKind::Line,
        (_, 2) => MapKind::Heatmap,
        _ => MapKind::None,
    }
}

/// The `summary.md` section that says where each window's results are shown, with the table
/// of a single-point window (start and best design side by side).
fn window_results(s: &mut String, p: &Problem, start: &WindowRows, best: &WindowRows) {
    let spec = &p.spec;
    let _ = writeln!(s, "\n## Window plots\n");
    for (w, win) in spec.windows.iter().enumerate() {
        let n = &win.name;
        match map_kind(win) {
            MapKind::Heatmap => {
                let _ = writeln!(s, "- `{n}`: maps `window-start-{n}.png/svg`, `window-best-{n}.png/svg`");
            }
            MapKind::Line => {
                let _ = writeln!(s, "- `{n}`: line plots `window-start-{n}.png/svg`, `window-best-{n}.png/svg`");
            }
            MapKind::None => {
                let _ = writeln!(s, "- `{n}`: no plot (more than two axes); its coverage is in the table above");
            }
            MapKind::Table => {
                let _ = writeln!(s, "- `{n}`: a single point, no plot:\n");
                let _ = writeln!(s, "  | | start | best |\n  |---|---|---|");
                for (label, col) in [
                    ("status", "status"),
                    ("verdict", "verdict"),
                    ("efficiency", "efficiency"),
                    ("flow duty", "flow_duty"),
                    ("command duty", "duty"),
                    ("peak switched pressure (Pa, absolute)", "peak_switch_pressure_pa"),
                ] {
                    let get = |rows: &WindowRows| rows[w].first().map_or("", |r| r.cell(&win.plan, col)).to_string();
                    let _ = writeln!(s, "  | {label} | {} | {} |", get(start), get(best));
                }
            }
        }
    }
}

/// One point of the reference recheck.
struct Recheck {
    window: usize,
    point: usize,
    efficiency_pp: f64,
    flow_duty_pp: f64,
    verdict: String,
    verdict_reference: String,
    error: Option<String>,
}

fn recheck(p: &Problem, design: &Case, rows: &WindowRows, stop: Stop) -> Vec<Recheck> {
    let jobs: Vec<(usize, usize)> =
        rows.iter().enumerate().flat_map(|(w, r)| (0..r.len()).map(move |i| (w, i))).collect();
    jobs.par_iter()
        .map(|&(w, i)| {
            let row = &rows[w][i].figures;
            let plan = &p.spec.windows[w].plan;
            let verdict = row.verdict_name().to_string();
            let mut r = Recheck {
                window: w,
                point: i,
                efficiency_pp: f64::NAN,
                flow_duty_pp: f64::NAN,
                verdict,
                verdict_reference: String::new(),
                error: None,
            };
            if !row.ran() {
                r.error = Some("the point's run failed".into());
                return r;
            }
            let Some(mut case) = plan.locate(i).and_then(|(s, local)| point_case(design, s, local).ok()) else {
                r.error = Some("no case".into());
                return r;
            };
            if let Some(d) = row.duty {
                case.params.duty = d;
            }
            if stop() {
                r.error = Some("interrupted".into());
                return r;
            }
            match euler_fine_with(&case, REFERENCE_TIME_STEP, &mut StopWhen(stop)) {
                Ok(f) => {
                    r.efficiency_pp = 100.0 * (row.efficiency.unwrap_or(f64::NAN) - f.efficiency);
                    r.flow_duty_pp = 100.0 * (row.flow_duty.unwrap_or(f64::NAN) - f.flow_duty);
                    r.verdict_reference = f.verdict.name().to_string();
                }
                Err(e) => r.error = Some(e.to_string()),
            }
            r
        })
        .collect()
}

fn on_bound(v: &super::spec::Variable, x: f64) -> &'static str {
    let tol = 1e-3 * (v.hi - v.lo);
    if x <= v.lo + tol {
        "lower"
    } else if x >= v.hi - tol {
        "upper"
    } else {
        "no"
    }
}

fn point_label(p: &Problem, w: usize, i: usize) -> String {
    let plan = &p.spec.windows[w].plan;
    let Some((s, local)) = plan.locate(i) else { return i.to_string() };
    let idx = s.indices(local);
    let parts: Vec<String> =
        s.axes.iter().zip(idx).map(|(a, j)| format!("{} = {}", a.key, fmt_f64(a.values[j]))).collect();
    format!("{}: {}", p.spec.windows[w].name, parts.join(", "))
}

fn problems(p: &Problem, rows: &WindowRows, pts: &[Vec<PointScore>]) -> Vec<String> {
    let mut v = Vec::new();
    for (w, wp) in pts.iter().enumerate() {
        for (i, ps) in wp.iter().enumerate() {
            let what = if !ps.ok {
                format!("failed: {}", rows[w][i].figures.error)
            } else if !ps.valid {
                format!("not valid (verdict {})", rows[w][i].figures.verdict_name())
            } else if ps.violation > 0.0 {
                "breaks a constraint".to_string()
            } else {
                continue;
            };
            v.push(format!("- {}: {what}", point_label(p, w, i)));
        }
    }
    v
}

/// Write every output; the recheck stops once `until()` is true (the Python package's Ctrl-C),
/// with an [`Interrupted`] error before the summary is written.
#[allow(clippy::too_many_arguments)]
pub fn write_all_until(
    p: &Problem,
    header: &Header,
    entries: &[Entry],
    stop: &str,
    with_recheck: bool,
    out: &Path,
    quiet: bool,
    until: Stop,
    front: &dyn crate::Front,
) -> Result<Outcome, StudyError> {
    if entries.is_empty() {
        return Err(anyhow!("no evaluation finished").into());
    }
    let spec = &p.spec;
    let bi = best_index(entries);
    let best = &entries[bi];
    std::fs::write(out.join("history.csv"), history(p, entries)?)?;

    let start_design = design_case(&p.base, &spec.variables, &entries[0].x).map_err(|e| anyhow!(e))?;
    let best_design = design_case(&p.base, &spec.variables, &best.x).map_err(|e| anyhow!(e))?;
    if !quiet {
        eprintln!("optimize: rerunning the start and best designs for the window maps");
    }
    let start_rows = run_windows(spec, &start_design, &[]);
    // a nominal best design's searches start where its evaluation's did (its journaled memory;
    // a robust objective's memory is its builds', not the nominal design's)
    let best_rows = if bi == 0 {
        start_rows.clone()
    } else {
        let nominal = spec.objective == Objective::Nominal;
        run_windows(spec, &best_design, &if nominal { super::memory_of(spec, entries, bi) } else { Vec::new() })
    };
    let (start_score, start_pts) = score(spec, &start_design, &start_rows);
    let (best_score, best_pts) = score(spec, &best_design, &best_rows);
    // a nominal run's reruns are its evaluations; a robust objective's evaluations ran the
    // builds or scenarios, and the reruns give the nominal figures beside them
    let robust = spec.objective != Objective::Nominal;
    if !robust && (start_score != entries[0].score || best_score != best.score) {
        return Err(anyhow!("internal error: a rerun design does not give its journaled score").into());
    }
    // the best design's wear curve: its nominal values with the wear key at each value
    let wear: Vec<(f64, Score)> = match &spec.wear {
        None => Vec::new(),
        Some(w) => {
            if !quiet {
                eprintln!("optimize: the best design's wear curve ({} values of {})", w.values.len(), w.key);
            }
            let nominal =
                softswitch_core::keys::spec(&w.key).map(|s| crate::sweep::spec::tidy((s.get)(&best_design) / s.scale));
            let cases: Vec<Case> = w
                .values
                .iter()
                .map(|&x| {
                    let mut c = best_design;
                    crate::robust::sample::with_value(&mut c, &w.key, nominal, x);
                    c
                })
                .collect();
            // each wear value's searches start at the duties found for the best design itself
            let memory: Vec<Option<super::eval::Memory>> = if spec.duty_memory {
                cases.iter().flat_map(|_| best_score.duties.iter().copied()).collect()
            } else {
                Vec::new()
            };
            let rows = run_many(spec, &cases, &memory);
            w.values.iter().zip(cases.iter().zip(&rows)).map(|(v, (c, r))| (*v, score(spec, c, r).0)).collect()
        }
    };
    let rerun_sims = start_score.simulations
        + if bi == 0 { 0 } else { best_score.simulations }
        + wear.iter().map(|(_, s)| s.simulations).sum::<u64>();

    let command = format!(
        "softswitch optimize {} --method {} --seed {} --budget {}",
        header.preset,
        match header.method {
            super::Method::Cmaes => "cmaes",
            super::Method::Compass => "compass",
        },
        header.seed,
        entries.len()
    );
    let preset_best = design_case(&p.preset_case, &spec.variables, &best.x).map_err(|e| anyhow!(e))?;
    let figure = match &spec.objective {
        Objective::Nominal => format!("coverage {}/{} of the window", best.score.covered, best.score.points),
        Objective::Quantile { q, draws, .. } => format!(
            "coverage {} % at the {} quantile over {draws} builds ({}/{} at nominal values)",
            pct(best.score.coverage),
            fmt_f64(*q),
            best_score.covered,
            best_score.points
        ),
        Objective::Worst { scenarios } => format!(
            "coverage {} % in the worst of {} scenarios ({}/{} at nominal values)",
            pct(best.score.coverage),
            scenarios.len(),
            best_score.covered,
            best_score.points
        ),
    };
    let toml_header = format!(
        "Best design of `{command}` (evaluation {} of {}): {figure}.\n\
         Written by softswitch optimize: every key, thesis units; the variables: {}",
        bi,
        entries.len(),
        spec.variables.iter().map(|v| v.key.as_str()).collect::<Vec<_>>().join(", ")
    );
    std::fs::write(
        out.join("best.toml"),
        softswitch_core::preset::to_toml_choosing(&preset_best, &toml_header, p.solver_chosen),
    )?;

    let checks = if with_recheck {
        if !quiet {
            eprintln!("optimize: rechecking the best design on every window point against Euler at 1e-7 s");
        }
        Some(recheck(p, &best_design, &best_rows, until))
    } else {
        None
    };
    if until() {
        let n = entries.len();
        return Err(Interrupted { out: out.to_path_buf(), finished: n, total: n, what: "evaluations" }.into());
    }
    let s = summary(
        p,
        entries,
        bi,
        stop,
        &command,
        (&start_score, &start_rows, &start_pts),
        (&best_score, &best_rows, &best_pts),
        checks.as_deref(),
        &Extra { wear: &wear, rerun_sims, seed: super::build_seed(header.seed) },
    );
    std::fs::write(out.join("summary.md"), s)?;
    // the plots last: every other output is written whatever happens to them
    front.optimize_plots(&PlotData { problem: p, entries, start_rows: &start_rows, best_rows: &best_rows }, out)?;
    Ok(Outcome {
        evaluations: entries.len(),
        best_eval: bi,
        x: best.x.clone(),
        breakdown: loss_breakdown(&best_rows),
        robust: robust.then(|| best.score.clone()),
        nominal: best_score,
        wear,
        simulations: entries.iter().map(|e| e.score.simulations).sum::<u64>() + rerun_sims,
    })
}

/// What the plots of a search are drawn from ([`crate::Front::optimize_plots`]): the
/// convergence of its evaluations and the window maps of its start and best designs.
pub struct PlotData<'a> {
    /// The search.
    pub problem: &'a Problem,
    /// Its evaluations, in order.
    pub entries: &'a [Entry],
    /// The rows of the start design, per window.
    pub start_rows: &'a WindowRows,
    /// The rows of the best design, per window.
    pub best_rows: &'a WindowRows,
}

/// What one search found, for a comparison of circuits ([`write_comparison`]).
#[derive(Clone, Debug)]
pub struct Outcome {
    /// Evaluations run.
    pub evaluations: usize,
    /// The best evaluation.
    pub best_eval: usize,
    /// Its variables, key units.
    pub x: Vec<f64>,
    /// The best design at its nominal values.
    pub nominal: Score,
    /// Its journaled score over the builds or scenarios (robust objectives only).
    pub robust: Option<Score>,
    /// Its loss breakdown at nominal values: (part label, % of the window's pump energy).
    pub breakdown: Vec<(&'static str, f64)>,
    /// Its wear curve at nominal values (empty without `[wear]`).
    pub wear: Vec<(f64, Score)>,
    /// Simulations of the search and of the reruns for its summary.
    pub simulations: u64,
}

/// Where the best design's pump energy goes over the window, by the sweep breakdown's parts
/// ([`crate::sweep::breakdown::PARTS`]): each part summed over the points that ran and are
/// valid, in % of their summed pump energy (so a point weighs by its energy), then the closure;
/// from the rows' typed ledgers ([`super::figures::RowFigures::ledger`]).
pub fn loss_breakdown(rows: &WindowRows) -> Vec<(&'static str, f64)> {
    use crate::sweep::breakdown::{CLOSURE, PARTS};
    let parts: Vec<&crate::sweep::breakdown::Part> = PARTS.iter().chain(std::iter::once(&CLOSURE)).collect();
    let mut sums = vec![0.0; parts.len()];
    let mut pump = 0.0;
    for row in rows.iter().flatten().map(|r| &r.figures) {
        if !row.ran() || !row.valid {
            continue;
        }
        let Some(ledger) = &row.ledger else { continue };
        pump += ledger.pump_j;
        for (k, part) in parts.iter().enumerate() {
            sums[k] += part.columns.iter().filter_map(|c| ledger_value(ledger, c)).sum::<f64>();
        }
    }
    parts
        .iter()
        .zip(sums)
        .map(|(part, v)| (part.label, if pump != 0.0 { 100.0 * v / pump } else { f64::NAN }))
        .collect()
}

/// `<out>/architectures.md` and `architectures.csv`: each circuit of a comparison file at its
/// own best, side by side (nominal and robust figures, loss breakdown), from the outcomes of
/// its searches (each in `<out>/<circuit>/`).
pub fn write_comparison(problems: &[Problem], outcomes: &[Outcome], file: &str, out: &Path) -> Result<(), StudyError> {
    let Some(first) = problems.first() else { return Ok(()) };
    let spec = &first.spec;
    let q_label = match &spec.objective {
        Objective::Quantile { q, draws, .. } => Some(format!("p{} over {draws} builds", fmt_f64(100.0 * q))),
        Objective::Worst { scenarios } => Some(format!("worst of {} scenarios", scenarios.len())),
        Objective::Nominal => None,
    };
    let mut md = String::new();
    let title = spec.title.rsplit_once(": circuit").map_or(spec.title.as_str(), |(t, _)| t);
    let _ = writeln!(
        md,
        "# Architectures at their own best: {title}
"
    );
    let _ = writeln!(
        md,
        "Command: `softswitch optimize {file}`; each circuit's search and summary in `<circuit>/`.
"
    );
    let _ = writeln!(
        md,
        "Each circuit is searched over its own keys on the same windows ({} points), constraints and tolerances. \
         With a moving locking soft switch (`soft-switch`, `dual`) the objective is led by coverage (points whose \
         soft switch operates properly, thesis section 4.1); without one, by the operable efficiency: the window's \
         mean efficiency with every point that fails, is not valid or breaks a constraint at 0. Efficiencies are \
         over every point that ran; the operable efficiency is the objective's figure.\n",
        spec.windows.iter().map(|w| w.plan.total_points).sum::<usize>()
    );
    let mut head = vec![
        "circuit".to_string(),
        "variables".into(),
        "evaluations".into(),
        "simulations".into(),
        "covered at nominal (%)".into(),
        "mean efficiency at nominal (%)".into(),
        "operable efficiency at nominal (%)".into(),
    ];
    if let Some(l) = &q_label {
        head.push(format!("covered, {l} (%)"));
        head.push(format!("operable efficiency, {l} (%)"));
    }
    let wear_head = spec.wear.as_ref().map(|w| {
        let at = |x: Option<&f64>| format!("covered, {} = {} (%)", w.key, x.copied().map(fmt_f64).unwrap_or_default());
        (at(w.values.first()), at(w.values.last()))
    });
    if let Some((a, b)) = &wear_head {
        head.push(a.clone());
        head.push(b.clone());
    }
    let _ = writeln!(md, "| {} |\n|{}", head.join(" | "), "---|".repeat(head.len()));
    let mut csv_w = csv::WriterBuilder::new().terminator(csv::Terminator::Any(b'\n')).from_writer(Vec::new());
    let mut csv_head: Vec<String> = head.clone();
    if let Some(o) = outcomes.first() {
        csv_head.extend(o.breakdown.iter().map(|(l, _)| format!("{l} (% of pump energy)")));
    }
    csv_w.write_record(&csv_head)?;
    for (p, o) in problems.iter().zip(outcomes) {
        let judged = if p.spec.judges_unlock { "" } else { " (operable: no unlock to judge)" };
        let vars = if p.spec.variables.is_empty() {
            "none (the preset's values)".to_string()
        } else {
            p.spec.variables.iter().map(|v| v.key.as_str()).collect::<Vec<_>>().join(", ")
        };
        let mut cells = vec![
            format!("`{}`{judged}", p.base.circuit.name()),
            vars,
            o.evaluations.to_string(),
            o.simulations.to_string(),
            pct(o.nominal.coverage),
            pct(o.nominal.efficiency_mean),
            pct(o.nominal.efficiency_operable),
        ];
        if q_label.is_some() {
            let r = o.robust.as_ref();
            cells.push(r.map_or("-".into(), |r| pct(r.coverage)));
            cells.push(r.map_or("-".into(), |r| pct(r.efficiency_operable)));
        }
        if wear_head.is_some() {
            cells.push(o.wear.first().map_or("-".into(), |(_, s)| pct(s.coverage)));
            cells.push(o.wear.last().map_or("-".into(), |(_, s)| pct(s.coverage)));
        }
        let _ = writeln!(md, "| {} |", cells.join(" | "));
        let mut row = cells.clone();
        row[0] = p.base.circuit.name().to_string();
        row.extend(o.breakdown.iter().map(|(_, v)| format!("{v:.2}")));
        csv_w.write_record(&row)?;
    }
    let _ =
        writeln!(md, "\n## Where the pump energy goes (best design, nominal values, % of the window's pump energy)\n");
    if let Some(o) = outcomes.first() {
        let labels: Vec<&str> = o.breakdown.iter().map(|(l, _)| *l).collect();
        let _ = writeln!(md, "| circuit | {} |\n|---|{}", labels.join(" | "), "---|".repeat(labels.len()));
    }
    for (p, o) in problems.iter().zip(outcomes) {
        let v: Vec<String> = o.breakdown.iter().map(|(_, v)| format!("{v:.2}")).collect();
        let _ = writeln!(md, "| `{}` | {} |", p.base.circuit.name(), v.join(" | "));
    }
    let _ = writeln!(
        md,
        "\nEach part is summed over the valid points of the best design's window and divided by their summed pump \
         energy (sweep breakdown parts, docs/sweep.md); invalid points are left out, not trusted.\n\nThe best designs:\n"
    );
    for (p, o) in problems.iter().zip(outcomes) {
        let xs: Vec<String> =
            p.spec.variables.iter().zip(&o.x).map(|(v, x)| format!("{} = {} {}", v.key, fmt_f64(*x), v.unit)).collect();
        let _ = writeln!(
            md,
            "- `{}`: evaluation {} of {}{}",
            p.base.circuit.name(),
            o.best_eval,
            o.evaluations,
            if xs.is_empty() { String::new() } else { format!(": {}", xs.join(", ")) }
        );
    }
    std::fs::write(out.join("architectures.md"), md)?;
    let bytes = csv_w.into_inner().map_err(|e| anyhow!("csv: {e}"))?;
    std::fs::write(out.join("architectures.csv"), bytes)?;
    Ok(())
}

type Side<'a> = (&'a Score, &'a WindowRows, &'a [Vec<PointScore>]);

/// What the report ran besides the evaluations: the best design's wear curve and the
/// simulations of the reruns (start, best, wear), for the summary's total.
struct Extra<'a> {
    wear: &'a [(f64, Score)],
    rerun_sims: u64,
    /// The builds' Sobol seed ([`super::build_seed`]).
    seed: u32,
}

/// The summary's section on a robust objective: how each design was scored, and the start's and
/// best's figures (nominal from the reruns, the rest from their journaled scores).
fn robust_section(s: &mut String, p: &Problem, entries: &[Entry], bi: usize, seed: u32, start: &Score, best: &Score) {
    let spec = &p.spec;
    let (a, b) = (&entries[0].score, &entries[bi].score);
    let row = |s: &mut String, name: &str, x: String, y: String| {
        let _ = writeln!(s, "| {name} | {x} | {y} |");
    };
    let nominal = |x: &Score| format!("{}/{} ({} %)", x.covered, x.points, pct(x.coverage));
    match &spec.objective {
        Objective::Nominal => {}
        Objective::Quantile { q, draws, tolerances } => {
            let _ = writeln!(
                s,
                "## Objective: the {} quantile over {draws} builds\n\nEach design is scored over the same {draws} \
                 builds: Owen-scrambled Sobol points (seed {}, the low 32 bits of the search's seed) drawn once and \
                 mapped around the design's own values (a relative width follows the searched value; a band that \
                 leaves the key's range is clipped to it). Its coverage is the {} quantile of the builds' coverage \
                 (linear between the sorted builds, Hyndman-Fan type 7, as `softswitch robust`); the margin, the \
                 efficiency term and the constraint penalty of the objective are their means over the builds.\n",
                fmt_f64(*q),
                seed,
                fmt_f64(*q)
            );
            let _ = writeln!(s, "| key | spread (around the design's value) |\n|---|---|");
            for t in tolerances {
                let _ = writeln!(s, "| {} | {} |", t.key, t.written);
            }
            let mean = |x: &Score| x.per_run.iter().sum::<f64>() / x.per_run.len().max(1) as f64;
            let min = |x: &Score| x.per_run.iter().copied().fold(f64::INFINITY, f64::min);
            let _ = writeln!(s, "\n| | start | best |\n|---|---|---|");
            row(s, "coverage at nominal values", nominal(start), nominal(best));
            row(s, "mean coverage over the builds (%)", pct(mean(a)), pct(mean(b)));
            row(
                s,
                &format!("{} quantile of the builds' coverage (%, the objective's)", fmt_f64(*q)),
                pct(a.coverage),
                pct(b.coverage),
            );
            row(s, "lowest build coverage (%)", pct(min(a)), pct(min(b)));
            let mean_e =
                |x: &Score| x.per_run_efficiency.iter().sum::<f64>() / x.per_run_efficiency.len().max(1) as f64;
            row(s, "mean operable efficiency over the builds (%)", pct(mean_e(a)), pct(mean_e(b)));
            row(
                s,
                &format!(
                    "{} quantile of the builds' operable efficiency (%{})",
                    fmt_f64(*q),
                    if spec.judges_unlock { "" } else { ", the objective's" }
                ),
                pct(a.efficiency_operable),
                pct(b.efficiency_operable),
            );
            row(s, "objective", format!("{:.5}", a.objective), format!("{:.5}", b.objective));
        }
        Objective::Worst { scenarios } => {
            let _ = writeln!(
                s,
                "## Objective: the worst of {} scenarios\n\nEach design is run with each scenario's keys set on it; its \
                 coverage is the lowest over the scenarios; the margin, the efficiency term and the constraint penalty \
                 of the objective are their means over the scenarios.\n",
                scenarios.len()
            );
            let _ = writeln!(s, "| | start | best |\n|---|---|---|");
            row(s, "coverage at nominal values", nominal(start), nominal(best));
            for (i, sc) in scenarios.iter().enumerate() {
                let c = |x: &Score| x.per_run.get(i).map_or("-".to_string(), |c| format!("{} %", pct(*c)));
                row(s, &format!("coverage, scenario {} ({})", i + 1, sc.label), c(a), c(b));
            }
            row(s, "worst scenario's coverage (%, the objective's)", pct(a.coverage), pct(b.coverage));
            row(s, "objective", format!("{:.5}", a.objective), format!("{:.5}", b.objective));
        }
    }
    let _ = writeln!(s);
}

#[allow(clippy::too_many_arguments)]
fn summary(
    p: &Problem,
    entries: &[Entry],
    bi: usize,
    stop: &str,
    command: &str,
    start: Side,
    best: Side,
    checks: Option<&[Recheck]>,
    extra: &Extra,
) -> String {
    let spec = &p.spec;
    let robust = spec.objective != Objective::Nominal;
    let mut s = String::new();
    let _ = writeln!(s, "# {}\n", spec.title);
    let _ = writeln!(s, "Command: `{command}`\n");
    let sims: u64 = entries.iter().map(|e| e.score.simulations).sum();
    let _ = writeln!(
        s,
        "{} evaluations ({stop}); {sims} simulations (each a run to cyclic steady state; the target-flow-duty search \
         runs several per point). Best: evaluation {bi}. Circuit: `{}`. Solver: {}.\n",
        entries.len(),
        p.base.circuit.name(),
        spec.windows.first().map(|w| w.plan.solver.clone()).unwrap_or_default()
    );
    // the search's work over every point of every evaluation (builds included)
    let work = crate::work::Work::sum(entries.iter().map(|e| e.score.work));
    let _ = writeln!(s, "{}\n", work.sentence(entries.iter().map(|e| e.score.points).sum()));
    let _ = writeln!(s, "## Windows\n");
    for w in &spec.windows {
        let sw = &w.plan.sweeps[0];
        let axes: Vec<String> = sw
            .axes
            .iter()
            .map(|a| {
                format!(
                    "{} {}..{} ({} values)",
                    a.key,
                    fmt_f64(a.values.iter().copied().fold(f64::INFINITY, f64::min)),
                    fmt_f64(a.values.iter().copied().fold(f64::NEG_INFINITY, f64::max)),
                    a.values.len()
                )
            })
            .collect();
        let at = match &w.plan.target {
            Some(t) => format!("target flow duty {} (tolerance {})", fmt_f64(t.flow_duty), fmt_f64(t.tolerance)),
            None => "fixed command duty".into(),
        };
        let _ = writeln!(s, "- `{}`: {}; {at}; {} points", w.name, axes.join(" x "), w.plan.total_points);
    }
    let mut cons = Vec::new();
    if let Some(l) = spec.max_peak_switch_pressure_mpa {
        cons.push(format!("peak switched pressure <= {} MPa (gauge)", fmt_f64(l)));
    }
    if let Some(l) = spec.max_piston_travel_mm {
        cons.push(format!("piston travel <= {} mm", fmt_f64(l)));
    }
    let passive = p.base.circuit.components().passive_piston.is_free();
    let cons_text =
        if cons.is_empty() { String::new() } else { format!(", and it meets the constraints: {}", cons.join(", ")) };
    if spec.judges_unlock {
        let _ = writeln!(
            s,
            "\nA point is covered when its run succeeded, its report is valid, its verdict is `proper` (thesis section 4.1){}{cons_text}.\n",
            if passive {
                ": the locking soft switch's unlock timing, stop and reseat; the passive chamber does not enter it"
            } else {
                ""
            },
        );
    } else {
        let _ = writeln!(
            s,
            "\nCircuit `{}` has no moving locking soft switch, so there is no unlock timing to judge: a point is covered \
             (operable) when its run succeeded and its report is valid{cons_text}. The objective is the operable \
             efficiency, the window's mean efficiency with a point that is not operable at 0 (plus the constraint \
             penalty).\n",
            p.base.circuit.name()
        );
    }
    if robust {
        robust_section(&mut s, p, entries, bi, extra.seed, start.0, best.0);
    }
    let _ = writeln!(s, "## Start against best{}\n", if robust { " at nominal values" } else { "" });
    let _ = writeln!(s, "| | start | best |\n|---|---|---|");
    let (a, b) = (start.0, best.0);
    let row = |s: &mut String, name: &str, x: String, y: String| {
        let _ = writeln!(s, "| {name} | {x} | {y} |");
    };
    row(
        &mut s,
        "coverage",
        format!("{}/{} ({} %)", a.covered, a.points, pct(a.coverage)),
        format!("{}/{} ({} %)", b.covered, b.points, pct(b.coverage)),
    );
    for (w, win) in spec.windows.iter().enumerate() {
        let n = win.plan.total_points;
        row(
            &mut s,
            &format!("coverage, {}", win.name),
            format!("{}/{n}", a.covered_per_window[w]),
            format!("{}/{n}", b.covered_per_window[w]),
        );
    }
    row(&mut s, "mean margin (capped at 0.5)", format!("{:.4}", a.margin), format!("{:.4}", b.margin));
    row(&mut s, "mean efficiency, all points (%)", pct(a.efficiency_mean), pct(b.efficiency_mean));
    row(&mut s, "worst efficiency (%)", pct(a.efficiency_worst), pct(b.efficiency_worst));
    row(&mut s, "mean efficiency, covered points (%)", pct(a.efficiency_covered), pct(b.efficiency_covered));
    row(
        &mut s,
        "operable efficiency (%, points not covered at 0)",
        pct(a.efficiency_operable),
        pct(b.efficiency_operable),
    );
    row(
        &mut s,
        "failed / not valid / breaking a constraint",
        format!("{} / {} / {}", a.failed, a.invalid, a.violations),
        format!("{} / {} / {}", b.failed, b.invalid, b.violations),
    );
    if passive {
        // informative: a chamber at its stroke stops absorbing flow
        let at_stroke = |rows: &WindowRows| -> usize {
            rows.iter().flatten().filter(|row| row.figures.ran() && row.figures.passive_hits_stop).count()
        };
        row(
            &mut s,
            "passive chamber reaching its stroke (points)",
            at_stroke(start.1).to_string(),
            at_stroke(best.1).to_string(),
        );
    }
    let objective = if robust { "objective of the nominal values alone" } else { "objective" };
    row(&mut s, objective, format!("{:.5}", a.objective), format!("{:.5}", b.objective));
    let _ = writeln!(s, "\n## Variables\n");
    let _ = writeln!(s, "| key | unit | bounds | start | best | on a bound |\n|---|---|---|---|---|---|");
    for (i, v) in spec.variables.iter().enumerate() {
        let x = entries[bi].x[i];
        let _ = writeln!(
            s,
            "| {} | {} | {} .. {} | {} | {} | {} |",
            v.key,
            v.unit,
            fmt_f64(v.lo),
            fmt_f64(v.hi),
            fmt_f64(entries[0].x[i]),
            fmt_f64(x),
            on_bound(v, x)
        );
    }
    // verdict counts
    let _ = writeln!(s, "\n## Verdicts over the window\n");
    let _ = writeln!(s, "| verdict | start | best |\n|---|---|---|");
    let mut names: Vec<String> = Vec::new();
    let count = |rows: &WindowRows, name: &str| -> usize {
        rows.iter().flatten().filter(|row| verdict_of(&row.figures) == name).count()
    };
    for rows in [start.1, best.1] {
        for r in rows {
            for row in r {
                let v = verdict_of(&row.figures);
                if !names.contains(&v) {
                    names.push(v);
                }
            }
        }
    }
    names.sort();
    for n in &names {
        let _ = writeln!(s, "| {n} | {} | {} |", count(start.1, n), count(best.1, n));
    }
    for (label, side) in [("start", &start), ("best", &best)] {
        let pr = problems(p, side.1, side.2);
        if !pr.is_empty() {
            let _ = writeln!(s, "\nPoints of the {label} design not counted for a reason other than the verdict:\n");
            for l in pr {
                let _ = writeln!(s, "{l}");
            }
        }
    }
    if let Some(w) = &spec.wear {
        let points: Vec<(f64, &Score)> = extra.wear.iter().map(|(v, sc)| (*v, sc)).collect();
        crate::robust::report::wear_section(&mut s, w, "The best design at its nominal values", &points);
    }
    if robust || spec.wear.is_some() {
        let searched: u64 = entries.iter().map(|e| e.score.simulations).sum();
        let _ = writeln!(
            s,
            "\nSimulations in total: {} ({searched} in the {} evaluations, {} in the reruns for this summary: the start \
             and best designs at nominal values{}){}.",
            searched + extra.rerun_sims,
            entries.len(),
            extra.rerun_sims,
            if spec.wear.is_some() { ", the wear curve" } else { "" },
            match checks {
                Some(c) => format!(", and {} reference runs of the recheck", c.len()),
                None => String::new(),
            }
        );
    }
    let _ = writeln!(s, "\n## Best design against the converged reference\n");
    match checks {
        None => {
            let _ = writeln!(s, "Not run (`--no-recheck`).");
        }
        Some(c) => {
            let ran: Vec<&Recheck> = c.iter().filter(|r| r.error.is_none()).collect();
            let max = |f: &dyn Fn(&Recheck) -> f64| ran.iter().map(|r| f(r).abs()).fold(0.0, f64::max);
            let differ: Vec<&&Recheck> = ran.iter().filter(|r| r.verdict != r.verdict_reference).collect();
            let proper_ref = ran.iter().filter(|r| r.verdict_reference == "proper").count();
            let _ = writeln!(
                s,
                "Every window point of the best design rerun with the thesis Euler solver at {} s (the converged \
                 reference) at the duty found: {} points, {} could not be run. Largest deviations: efficiency {:.3} pp, \
                 flow duty {:.3} pp; {} verdicts differ; `proper` by the reference: {}/{}.",
                fmt_f64(REFERENCE_TIME_STEP),
                c.len(),
                c.len() - ran.len(),
                max(&|r| r.efficiency_pp),
                max(&|r| r.flow_duty_pp),
                differ.len(),
                proper_ref,
                c.len()
            );
            for r in differ {
                let _ = writeln!(
                    s,
                    "- {}: {} here, {} by the reference",
                    point_label(p, r.window, r.point),
                    r.verdict,
                    r.verdict_reference
                );
            }
            for r in c.iter().filter(|r| r.error.is_some()) {
                let _ = writeln!(s, "- {}: {}", point_label(p, r.window, r.point), r.error.clone().unwrap_or_default());
            }
        }
    }
    window_results(&mut s, p, start.1, best.1);
    let _ = writeln!(
        s,
        "\nFiles: `best.toml` (the best design as a complete preset), `history.csv`, `convergence.png/svg`, \
         `window-start-<window>.png/svg`, `window-best-<window>.png/svg` (windows of one or two axes), \
         `journal.jsonl`."
    );
    s
}

fn verdict_of(row: &RowFigures) -> String {
    if !row.ran() {
        return "(run failed)".into();
    }
    row.verdict_name().to_string()
}
