//! Evaluating one design over the operating windows: every window point run by the sweep's own
//! point code ([`crate::sweep::exec::compute_point`]: the target-flow-duty root finder or the
//! fixed command duty), in parallel, then reduced in point order (bytes independent of threads).

use super::figures::{PointRow, RowFigures};
use super::spec::{Objective, Spec};
use crate::runner::{Stop, never};
use crate::sweep::exec::{DutyGuess, Status, compute_point_until, point_case};
use crate::sweep::flat::fmt_f64;
use crate::work::Work;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use softswitch_core::metrics::unlock_relative;
use softswitch_core::{Case, Model, Verdict};

/// The rows of every window point of one design, `rows[window][point]`: typed figures (what
/// scoring reads) beside the cells (what the writers print).
pub type WindowRows = Vec<Vec<PointRow>>;

/// What one window point contributed.
#[derive(Clone, Debug, PartialEq)]
pub struct PointScore {
    /// The run succeeded (status `ok` or `invalid`: a report with figures).
    pub ok: bool,
    /// Its report passed every validity check.
    pub valid: bool,
    /// Verdict `proper`.
    pub proper: bool,
    /// Counted as covered: ok, valid, proper, constraints met.
    pub covered: bool,
    /// Efficiency (None when the run failed).
    pub efficiency: Option<f64>,
    /// Smooth margin (positive inside the proper unlock timing window).
    pub margin: f64,
    /// Constraint violation (0 when met), relative.
    pub violation: f64,
    /// Simulations the point used.
    pub simulations: u64,
    /// The command duty found for the target flow duty and the slope there (None without a
    /// target, or when the run failed): where the next evaluation's search starts.
    pub duty: Option<Memory>,
    /// The work of the point's runs.
    pub work: Work,
}

/// The figures of one design over all windows.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Score {
    /// Window points.
    pub points: usize,
    /// Covered points (proper, valid, constraints met).
    pub covered: usize,
    /// Covered points per window.
    pub covered_per_window: Vec<usize>,
    /// Share of covered points.
    pub coverage: f64,
    /// Mean smooth margin (each point's capped at 0.5).
    pub margin: f64,
    /// Mean efficiency over the points that ran.
    pub efficiency_mean: f64,
    /// Lowest efficiency over the points that ran.
    pub efficiency_worst: f64,
    /// Mean efficiency over the covered points.
    pub efficiency_covered: f64,
    /// Points whose run failed.
    pub failed: usize,
    /// Points that ran but whose report is not valid.
    pub invalid: usize,
    /// Points that break a constraint.
    pub violations: usize,
    /// Simulations used.
    pub simulations: u64,
    /// Objective (lower is better).
    pub objective: f64,
    /// For the `quantile` and `worst` objectives, each build's (or scenario's) coverage, in
    /// build (scenario) order; empty (and absent from the journal) for the nominal objective.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub per_run: Vec<f64>,
    /// Efficiency over the window under the checks: the mean over every point of its efficiency
    /// when covered (ran, valid, proper where judged, constraints met), 0 otherwise; for a robust
    /// objective, its quantile (or lowest) over the runs. The objective of a circuit without a
    /// moving locking soft switch. Absent from journals written before it (read as 0).
    #[serde(default)]
    pub efficiency_operable: f64,
    /// For the robust objectives, each run's `efficiency_operable`, in run order.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub per_run_efficiency: Vec<f64>,
    /// The command duty found at each point, in run, window and point order (None where the
    /// point failed or its window has no target flow duty): the memory a later evaluation's
    /// duty search starts from ([`guesses`]). Empty when no window has a target.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub duties: Vec<Option<Memory>>,
    /// The work of every point's runs.
    #[serde(default)]
    pub work: Work,
}

/// What a point's duty search found, as the journal keeps it: the command duty and the slope of
/// flow duty over it (`None`: one run landed with no slope of its own), `[duty, slope]` in JSON.
pub type Memory = (f64, Option<f64>);

/// The guess a search starts from, from a memory.
fn guess_of(m: Memory) -> DutyGuess {
    DutyGuess { duty: m.0, slope: m.1 }
}

/// Cap on a point's margin in the objective: beyond it, deeper inside earns nothing more.
pub const MARGIN_CAP: f64 = 0.5;

/// Run every window point of a design on the current rayon pool, each point's duty search from
/// `guesses` (as [`run_many_until`]'s; empty: none).
pub fn run_windows(spec: &Spec, design: &Case, guesses: &[Option<Memory>]) -> WindowRows {
    run_many(spec, std::slice::from_ref(design), guesses).pop().unwrap_or_default()
}

/// [`run_windows`] that stops once `stop()` is true: `None` then (some points did not run).
pub fn run_windows_until(spec: &Spec, design: &Case, stop: Stop, guesses: &[Option<Memory>]) -> Option<WindowRows> {
    run_many_until(spec, std::slice::from_ref(design), stop, guesses).map(|mut r| r.pop().unwrap_or_default())
}

/// Run every window point of each design (the builds or scenarios of one evaluation) on the
/// current rayon pool, all design x point jobs at once, reduced in design, window and point
/// order (the same rows whatever the thread count).
/// `guesses` as [`run_many_until`]'s.
pub fn run_many(spec: &Spec, designs: &[Case], guesses: &[Option<Memory>]) -> Vec<WindowRows> {
    run_many_until(spec, designs, &never, guesses).unwrap_or_default()
}

/// [`run_many`] that starts no more points and stops those under way once `stop()` is true:
/// `None` then, since the designs' rows are incomplete. `guesses` (in design, window and point
/// order; shorter or empty: no guess) are where each point's duty search starts.
pub fn run_many_until(
    spec: &Spec,
    designs: &[Case],
    stop: Stop,
    guesses: &[Option<Memory>],
) -> Option<Vec<WindowRows>> {
    let jobs: Vec<(usize, usize, usize)> = (0..designs.len())
        .flat_map(|d| {
            spec.windows.iter().enumerate().flat_map(move |(w, win)| (0..win.plan.total_points).map(move |p| (d, w, p)))
        })
        .collect();
    let flat: Option<Vec<PointRow>> = jobs
        .par_iter()
        .enumerate()
        .map(|(j, &(d, w, p))| {
            if stop() {
                return None;
            }
            compute_point_until(
                &spec.windows[w].plan,
                &designs[d],
                p,
                stop,
                guesses.get(j).copied().flatten().map(guess_of),
            )
            .map(|r| {
                let plan = &spec.windows[w].plan;
                r.first().map_or_else(|| PointRow::from_cells(plan, Vec::new()), |x| PointRow::of_result(plan, x))
            })
        })
        .collect();
    let flat = flat?;
    let mut out: Vec<WindowRows> = designs.iter().map(|_| spec.windows.iter().map(|_| Vec::new()).collect()).collect();
    for ((d, w, _), row) in jobs.into_iter().zip(flat) {
        out[d][w].push(row);
    }
    Some(out)
}

/// The cases one evaluation of `design` runs: the design itself (nominal), each build (the
/// unit-cube points `units[build][tolerance]` mapped around the design's own values, so every
/// design sees the same builds: common random numbers), or each scenario applied to it.
pub fn runs_of(spec: &Spec, units: &[Vec<f64>], design: &Case) -> Vec<Case> {
    match &spec.objective {
        Objective::Nominal => vec![*design],
        Objective::Quantile { tolerances, .. } => units
            .iter()
            .map(|u| {
                let mut c = *design;
                for (t, &ui) in tolerances.iter().zip(u) {
                    let Some(ps) = softswitch_core::keys::spec(&t.key) else { continue };
                    let nominal = crate::sweep::spec::tidy((ps.get)(design) / ps.scale);
                    let x = crate::robust::sample::map(&t.around(nominal), ui);
                    crate::robust::sample::with_value(&mut c, &t.key, Some(nominal), x);
                }
                c
            })
            .collect(),
        Objective::Worst { scenarios } => scenarios
            .iter()
            .map(|sc| {
                let mut c = *design;
                for (k, x) in &sc.set {
                    crate::robust::sample::with_value(&mut c, k, None, *x);
                }
                c
            })
            .collect(),
    }
}

/// Score one design under the spec's objective: its runs ([`runs_of`]) over every window,
/// reduced by [`aggregate`] (or [`score`] for the nominal objective); `None` once `stop()` is
/// true (the design's runs are incomplete). Each point's duty search starts from `memory`
/// (an earlier evaluation's [`Score::duties`], see [`guesses`]; empty: the kinematic start).
pub fn evaluate_until(
    spec: &Spec,
    units: &[Vec<f64>],
    design: &Case,
    stop: Stop,
    memory: &[Option<Memory>],
) -> Option<Score> {
    let cases = runs_of(spec, units, design);
    let rows = run_many_until(spec, &cases, stop, memory)?;
    if spec.objective == Objective::Nominal {
        return Some(score(spec, design, &rows[0]).0);
    }
    let scored: Vec<(Score, Vec<Vec<PointScore>>)> = cases.iter().zip(&rows).map(|(c, r)| score(spec, c, r)).collect();
    Some(aggregate(spec, &scored))
}

/// Mean by the running update m += (x - m) / k: equal values give that value exactly, so a
/// robust objective over identical builds (zero-width tolerances) gives the nominal figures.
fn running_mean(v: impl Iterator<Item = f64>) -> f64 {
    let mut m = 0.0;
    for (k, x) in v.enumerate() {
        m += (x - m) / (k + 1) as f64;
    }
    m
}

/// The objective's terms of one run's points: (mean margin, mean efficiency with a failed point
/// at 0, constraint penalty).
fn terms(all: &[&PointScore]) -> (f64, f64, f64) {
    let n = all.len().max(1) as f64;
    let margin = all.iter().map(|p| p.margin.min(MARGIN_CAP)).sum::<f64>() / n;
    let eff_all = all.iter().map(|p| p.efficiency.unwrap_or(0.0)).sum::<f64>() / n;
    let penalty = 10.0 * all.iter().map(|p| p.violation).sum::<f64>() / n;
    (margin, eff_all, penalty)
}

/// The mean over `all` points of each one's efficiency when covered, 0 when not: the window's
/// efficiency under the validity checks and the constraints.
fn operable_efficiency(all: &[&PointScore]) -> f64 {
    let n = all.len().max(1) as f64;
    all.iter().map(|p| if p.covered { p.efficiency.unwrap_or(0.0) } else { 0.0 }).sum::<f64>() / n
}

/// The objective (lower is better): with a locking soft switch to judge, coverage leads, with
/// the margin and the efficiency as weighted tie-breakers; without one, the operable efficiency.
/// The constraint penalty is added to both.
fn objective_of(spec: &Spec, coverage: f64, margin: f64, eff_all: f64, eff_operable: f64, penalty: f64) -> f64 {
    if spec.judges_unlock {
        -(coverage + spec.margin_weight * margin + spec.efficiency_weight * eff_all) + penalty
    } else {
        -eff_operable + penalty
    }
}

/// Reduce the runs of one evaluation (builds or scenarios, each `score`d) to the design's score:
/// coverage is the objective's figure (the `q`-quantile of the runs' coverage, Hyndman-Fan type
/// 7 as robust's report, or the lowest over the scenarios); the margin, the efficiency term and
/// the constraint penalty of the objective are their means over the runs; the counts (points,
/// covered, failed, ...) and efficiencies are over every run x point; `per_run` keeps each run's
/// coverage.
pub fn aggregate(spec: &Spec, runs: &[(Score, Vec<Vec<PointScore>>)]) -> Score {
    let per_run: Vec<f64> = runs.iter().map(|(s, _)| s.coverage).collect();
    let per_run_efficiency: Vec<f64> = runs.iter().map(|(s, _)| s.efficiency_operable).collect();
    let figure = |v: &[f64]| match &spec.objective {
        Objective::Quantile { q, .. } => {
            let mut sorted = v.to_vec();
            sorted.sort_by(f64::total_cmp);
            crate::robust::sample::quantile(&sorted, *q)
        }
        _ => v.iter().copied().fold(f64::INFINITY, f64::min),
    };
    let coverage = figure(&per_run);
    let efficiency_operable = figure(&per_run_efficiency);
    let t: Vec<(f64, f64, f64)> =
        runs.iter().map(|(_, pts)| terms(&pts.iter().flatten().collect::<Vec<_>>())).collect();
    let margin = running_mean(t.iter().map(|x| x.0));
    let eff_all = running_mean(t.iter().map(|x| x.1));
    let penalty = running_mean(t.iter().map(|x| x.2));
    // every run x point, window by window
    let windows = spec.windows.len();
    let merged: Vec<Vec<PointScore>> = (0..windows)
        .map(|w| runs.iter().flat_map(|(_, pts)| pts.get(w).cloned().unwrap_or_default()).collect())
        .collect();
    let mut s = reduce(spec, &merged);
    s.coverage = coverage;
    s.margin = margin;
    s.efficiency_operable = efficiency_operable;
    s.objective = objective_of(spec, coverage, margin, eff_all, efficiency_operable, penalty);
    s.per_run = per_run;
    s.per_run_efficiency = per_run_efficiency;
    s.duties = duties_of(runs.iter().flat_map(|(_, pts)| pts.iter().flatten()));
    s
}

/// The found duties of points in order, or nothing when none has one (no target flow duty).
fn duties_of<'a>(pts: impl Iterator<Item = &'a PointScore>) -> Vec<Option<Memory>> {
    let v: Vec<Option<Memory>> = pts.map(|p| p.duty).collect();
    if v.iter().all(Option::is_none) { Vec::new() } else { v }
}

/// The memory the next evaluation's duty searches start from: the found duties of the earlier
/// evaluation (`(unit-box design, duties)`) nearest to `z` in the unit box, the latest of equals;
/// empty when none has duties. A function of the journal alone, so a resumed run and any thread
/// count start every search at the same duty.
pub fn guesses<'a>(z: &[f64], earlier: impl Iterator<Item = (Vec<f64>, &'a [Option<Memory>])>) -> Vec<Option<Memory>> {
    let mut best: Option<(f64, &[Option<Memory>])> = None;
    for (zi, duties) in earlier {
        if duties.is_empty() {
            continue;
        }
        let d2: f64 = zi.iter().zip(z).map(|(a, b)| (a - b) * (a - b)).sum();
        if best.is_none_or(|(b, _)| d2 <= b) {
            best = Some((d2, duties));
        }
    }
    best.map(|(_, d)| d.to_vec()).unwrap_or_default()
}
/// Score one point of window `w` of a design from its typed figures (no cell is read here).
pub fn score_point(spec: &Spec, design: &Case, w: usize, p: usize, row: &RowFigures) -> PointScore {
    let plan = &spec.windows[w].plan;
    let ok = row.ran();
    let work = row.work;
    // a failed row's runs count too (its `work_*` cells; older rows: the evaluations cell)
    let simulations = match row.target_evaluations {
        _ if work.simulations > 0 => work.simulations,
        Some(n) => n,
        None => u64::from(ok || plan.target.is_none()),
    };
    if !ok {
        return PointScore {
            ok,
            valid: false,
            proper: false,
            covered: false,
            efficiency: None,
            margin: -2.0,
            violation: 0.0,
            simulations,
            duty: None,
            work,
        };
    }
    let valid = row.status == Status::Ok && row.valid;
    // without a moving locking soft switch the verdict is `not-applicable`: nothing to judge
    let proper = !spec.judges_unlock || row.verdict == Some(Verdict::Proper);
    let efficiency = row.efficiency;
    // the point's case, at the duty found
    let mut case = plan.locate(p).and_then(|(s, local)| point_case(design, s, local).ok()).unwrap_or(*design);
    if let Some(d) = row.duty {
        case.params.duty = d;
    }
    // no unlock timing to judge: no margin term
    let mut margin = if spec.judges_unlock { -2.0 } else { 0.0 };
    if spec.judges_unlock
        && let Ok(model) = Model::new(&case)
    {
        let sched = model.c.schedule;
        // late limit: the tank port opening, after the spool starts toward tank
        let late = row
            .tank_open_s
            .map(|t| unlock_relative(&sched, t))
            .filter(|l| *l > 0.0)
            .unwrap_or(case.params.tank_transition);
        margin = match row.unlock_relative_s {
            Some(u) => (u.min(late - u) / (0.5 * late)).clamp(-1.0, 1.0),
            None => {
                let xmax = row.max_piston_displacement_m.unwrap_or(0.0);
                let xu = case.params.unlock_distance();
                -1.0 - (1.0 - if xu > 0.0 { (xmax / xu).min(1.0) } else { 1.0 })
            }
        };
        if proper {
            margin = margin.max(1e-3);
        } else if margin > 0.0 {
            // timing right but hits the stop or does not reseat
            margin = -0.1;
        }
    }
    let mut violation = 0.0;
    if let (Some(limit), Some(peak)) = (spec.max_peak_switch_pressure_mpa, row.peak_switch_pressure_pa) {
        let gauge = (peak - case.params.tank_pressure) * 1e-6;
        violation += (gauge / limit - 1.0).max(0.0);
    }
    if let (Some(limit), Some(x)) = (spec.max_piston_travel_mm, row.max_piston_displacement_m) {
        violation += (x * 1e3 / limit - 1.0).max(0.0);
    }
    PointScore {
        ok,
        valid,
        proper,
        covered: ok && valid && proper && violation == 0.0,
        efficiency,
        margin,
        violation,
        simulations,
        duty: plan.target.as_ref().and(row.duty).map(|d| (d, row.slope)),
        work,
    }
}

/// Reduce the points of a design (in window and point order) to its score.
pub fn score(spec: &Spec, design: &Case, rows: &WindowRows) -> (Score, Vec<Vec<PointScore>>) {
    let pts: Vec<Vec<PointScore>> = rows
        .iter()
        .enumerate()
        .map(|(w, r)| r.iter().enumerate().map(|(p, row)| score_point(spec, design, w, p, &row.figures)).collect())
        .collect();
    (reduce(spec, &pts), pts)
}

/// The score of scored points `pts[window][point]`.
fn reduce(spec: &Spec, pts: &[Vec<PointScore>]) -> Score {
    let all: Vec<&PointScore> = pts.iter().flatten().collect();
    let n = all.len().max(1) as f64;
    let covered = all.iter().filter(|p| p.covered).count();
    let effs: Vec<f64> = all.iter().filter_map(|p| p.efficiency).collect();
    let mean = |v: &[f64]| if v.is_empty() { 0.0 } else { v.iter().sum::<f64>() / v.len() as f64 };
    let cov_effs: Vec<f64> = all.iter().filter(|p| p.covered).filter_map(|p| p.efficiency).collect();
    let (margin, eff_all, penalty) = terms(&all);
    let coverage = covered as f64 / n;
    let efficiency_operable = operable_efficiency(&all);
    let objective = objective_of(spec, coverage, margin, eff_all, efficiency_operable, penalty);
    Score {
        points: all.len(),
        covered,
        covered_per_window: pts.iter().map(|w| w.iter().filter(|p| p.covered).count()).collect(),
        coverage,
        margin,
        efficiency_mean: mean(&effs),
        efficiency_worst: effs.iter().copied().fold(f64::INFINITY, f64::min).min(if effs.is_empty() {
            0.0
        } else {
            f64::INFINITY
        }),
        efficiency_covered: mean(&cov_effs),
        failed: all.iter().filter(|p| !p.ok).count(),
        invalid: all.iter().filter(|p| p.ok && !p.valid).count(),
        violations: all.iter().filter(|p| p.violation > 0.0).count(),
        simulations: all.iter().map(|p| p.simulations).sum(),
        objective,
        per_run: Vec::new(),
        efficiency_operable,
        per_run_efficiency: Vec::new(),
        duties: duties_of(all.iter().copied()),
        work: Work::sum(all.iter().map(|p| p.work)),
    }
}

/// A short description of a score (for a robust objective, its coverage figure and the covered
/// share of every run x point).
pub fn describe(s: &Score) -> String {
    if !s.per_run.is_empty() {
        return format!(
            "coverage {:.1} % (objective's; {}/{} points covered over its {} runs), margin {}, mean efficiency {:.2} %",
            100.0 * s.coverage,
            s.covered,
            s.points,
            s.per_run.len(),
            fmt_f64((s.margin * 1e4).round() / 1e4),
            100.0 * s.efficiency_mean
        );
    }
    format!(
        "coverage {}/{} ({:.1} %), margin {}, mean efficiency {:.2} %",
        s.covered,
        s.points,
        100.0 * s.coverage,
        fmt_f64((s.margin * 1e4).round() / 1e4),
        100.0 * s.efficiency_mean
    )
}
