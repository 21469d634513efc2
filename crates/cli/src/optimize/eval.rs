//! Evaluating one design over the operating windows: every window point run by the sweep's own
//! point code ([`crate::sweep::exec::compute_point`]: the target-flow-duty root finder or the
//! fixed command duty), in parallel, then reduced in point order (bytes independent of threads).

use super::spec::{Spec, Variable};
use crate::sweep::exec::{Status, compute_point, point_case};
use crate::sweep::flat::fmt_f64;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use softswitch_core::metrics::unlock_relative;
use softswitch_core::params::spec;
use softswitch_core::{Case, Model};

/// The rows (cells) of every window point of one design: `rows[window][point]`.
pub type WindowRows = Vec<Vec<Vec<String>>>;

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
}

/// Cap on a point's margin in the objective: beyond it, deeper inside earns nothing more.
pub const MARGIN_CAP: f64 = 0.5;

/// A design: the base case with the variables at `x` (key units).
pub fn design_case(base: &Case, vars: &[Variable], x: &[f64]) -> Result<Case, String> {
    let mut c = *base;
    for (v, &xv) in vars.iter().zip(x) {
        let s = spec(&v.key).ok_or_else(|| format!("unknown key `{}`", v.key))?;
        (s.set)(&mut c, xv * s.scale);
    }
    Ok(c)
}

/// Run every window point of a design on the current rayon pool.
pub fn run_windows(spec: &Spec, design: &Case) -> WindowRows {
    let jobs: Vec<(usize, usize)> =
        spec.windows.iter().enumerate().flat_map(|(w, win)| (0..win.plan.total_points).map(move |p| (w, p))).collect();
    let flat: Vec<Vec<String>> = jobs
        .par_iter()
        .map(|&(w, p)| compute_point(&spec.windows[w].plan, design, p).into_iter().next().unwrap_or_default())
        .collect();
    let mut out: WindowRows = spec.windows.iter().map(|_| Vec::new()).collect();
    for ((w, _), row) in jobs.into_iter().zip(flat) {
        out[w].push(row);
    }
    out
}

/// The cell of column `col` of a row of window `w`.
pub fn cell<'a>(spec: &Spec, w: usize, row: &'a [String], col: &str) -> &'a str {
    spec.windows[w]
        .plan
        .columns
        .iter()
        .position(|c| c == col)
        .and_then(|i| row.get(i))
        .map(String::as_str)
        .unwrap_or("")
}

/// Whether the point of window `w` ran: its status is `ok` or `invalid` (simulated, a report
/// with figures), not `failed` (the run errored: no figures).
pub fn ran(spec: &Spec, w: usize, row: &[String]) -> bool {
    Status::parse(cell(spec, w, row, "status")) != Status::Failed
}

fn num(spec: &Spec, w: usize, row: &[String], col: &str) -> Option<f64> {
    cell(spec, w, row, col).parse::<f64>().ok()
}

/// Score one point of window `w` of a design.
pub fn score_point(spec: &Spec, design: &Case, w: usize, p: usize, row: &[String]) -> PointScore {
    let plan = &spec.windows[w].plan;
    let ok = ran(spec, w, row);
    let simulations = match num(spec, w, row, "target_evaluations") {
        Some(n) => n as u64,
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
        };
    }
    let valid = Status::parse(cell(spec, w, row, "status")) == Status::Ok && cell(spec, w, row, "valid") == "true";
    let proper = cell(spec, w, row, "verdict") == "proper";
    let efficiency = num(spec, w, row, "efficiency");
    // the point's case, at the duty found
    let mut case = plan.locate(p).and_then(|(s, local)| point_case(design, s, local).ok()).unwrap_or(*design);
    if let Some(d) = num(spec, w, row, "duty") {
        case.params.duty = d;
    }
    let mut margin = -2.0;
    if let Ok(model) = Model::new(&case) {
        let sched = model.c.schedule;
        // late limit: the tank port opening, after the spool starts toward tank
        let late = num(spec, w, row, "valve_events.tank_open_s")
            .map(|t| unlock_relative(&sched, t))
            .filter(|l| *l > 0.0)
            .unwrap_or(case.params.tank_transition);
        margin = match num(spec, w, row, "unlock_relative_s") {
            Some(u) => (u.min(late - u) / (0.5 * late)).clamp(-1.0, 1.0),
            None => {
                let xmax = num(spec, w, row, "max_piston_displacement_m").unwrap_or(0.0);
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
    if let (Some(limit), Some(peak)) = (spec.max_peak_switch_pressure_mpa, num(spec, w, row, "peak_switch_pressure_pa"))
    {
        let gauge = (peak - case.params.tank_pressure) * 1e-6;
        violation += (gauge / limit - 1.0).max(0.0);
    }
    if let (Some(limit), Some(x)) = (spec.max_piston_travel_mm, num(spec, w, row, "max_piston_displacement_m")) {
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
    }
}

/// Reduce the points of a design (in window and point order) to its score.
pub fn score(spec: &Spec, design: &Case, rows: &WindowRows) -> (Score, Vec<Vec<PointScore>>) {
    let pts: Vec<Vec<PointScore>> = rows
        .iter()
        .enumerate()
        .map(|(w, r)| r.iter().enumerate().map(|(p, row)| score_point(spec, design, w, p, row)).collect())
        .collect();
    let all: Vec<&PointScore> = pts.iter().flatten().collect();
    let n = all.len().max(1) as f64;
    let covered = all.iter().filter(|p| p.covered).count();
    let effs: Vec<f64> = all.iter().filter_map(|p| p.efficiency).collect();
    let mean = |v: &[f64]| if v.is_empty() { 0.0 } else { v.iter().sum::<f64>() / v.len() as f64 };
    let cov_effs: Vec<f64> = all.iter().filter(|p| p.covered).filter_map(|p| p.efficiency).collect();
    let margin = all.iter().map(|p| p.margin.min(MARGIN_CAP)).sum::<f64>() / n;
    let eff_all = all.iter().map(|p| p.efficiency.unwrap_or(0.0)).sum::<f64>() / n;
    let penalty = 10.0 * all.iter().map(|p| p.violation).sum::<f64>() / n;
    let coverage = covered as f64 / n;
    let objective = -(coverage + spec.margin_weight * margin + spec.efficiency_weight * eff_all) + penalty;
    let s = Score {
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
    };
    (s, pts)
}

/// A short description of a score.
pub fn describe(s: &Score) -> String {
    format!(
        "coverage {}/{} ({:.1} %), margin {}, mean efficiency {:.2} %",
        s.covered,
        s.points,
        100.0 * s.coverage,
        fmt_f64((s.margin * 1e4).round() / 1e4),
        100.0 * s.efficiency_mean
    )
}
