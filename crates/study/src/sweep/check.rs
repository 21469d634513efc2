//! `softswitch sweep --check-reference`: every simulated row of a sweep, run with the sweep's
//! solver, against the converged reference of issue 6's accuracy bar: the thesis Euler solver
//! at 1e-7 s ([`softswitch_core::solver::reference::euler_fine`]).
//!
//! A row outside the bar gets a second reference run at half that step: if the two references
//! differ by more than a third of the bar, Euler at 1e-7 s is not converged there (Euler's error
//! is erratic where events such as stop impacts and check-valve closings come and go with the
//! step) and the row is `unresolved`, not a failure of the solver under test. Writes
//! `reference-check.csv` (a row per point and simulated circuit, appended as each finishes and
//! sorted at the end) and `reference-check.md`; exit code 3 when a row is `outside` (the bar
//! missed against a converged reference) or failed. Each row also carries the validity of the
//! solver under test's report (`valid`, `warnings`), for information: it does not change the
//! row's `check` or the exit code.

use super::exec::{point_case, with_circuit};
use super::flat::{flatten, fmt_f64};
use super::spec::Plan;
use super::{Args, build_plan, progress, usage};
use crate::StudyError;
use rayon::prelude::*;
use softswitch_core::Case;
use softswitch_core::simulate::simulate;
use softswitch_core::solver::reference::{
    BAR_PEAK_PCT, BAR_PP, BAR_TIMES_MS, Deviation, Figures, REFERENCE_TIME_STEP, euler_fine,
};
use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Columns of `reference-check.csv` after the identity and axis columns.
const FIGURE_COLUMNS: [&str; 17] = [
    "efficiency",
    "efficiency_reference",
    "d_efficiency_pp",
    "d_flow_duty_pp",
    "d_control_valve_duty_pp",
    "d_peak_pct",
    "d_times_ms",
    "verdict",
    "verdict_reference",
    "within_bar",
    "check",
    "reference_converged",
    "d_efficiency_pp_half_step",
    "rhs_evals_per_period",
    "valid",
    "warnings",
    "error",
];

/// Some rows were outside the accuracy bar against a converged reference (or failed). Exit
/// code 3.
#[derive(Debug)]
pub struct OutsideBar {
    /// Rows outside the bar or failed.
    pub outside: usize,
    /// All rows checked.
    pub rows: usize,
    /// The CSV with the details.
    pub csv: PathBuf,
}

impl fmt::Display for OutsideBar {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} of {} rows outside the accuracy bar or failed; see the `check` and `error` columns of {}",
            self.outside,
            self.rows,
            self.csv.display()
        )
    }
}

impl std::error::Error for OutsideBar {}

/// The outcome of one row.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Outcome {
    /// Inside the bar against Euler at 1e-7 s.
    Inside,
    /// Outside the bar, and the reference is converged (a solver failure).
    Outside,
    /// Outside the bar against Euler at 1e-7 s, but that reference is itself not converged.
    Unresolved,
    /// A run failed.
    Failed,
}

impl Outcome {
    fn name(self) -> &'static str {
        match self {
            Outcome::Inside => "inside",
            Outcome::Outside => "outside",
            Outcome::Unresolved => "unresolved",
            Outcome::Failed => "failed",
        }
    }
}

/// One checked row: its sort key and its cells.
struct Row {
    key: (usize, usize),
    cells: Vec<String>,
    outcome: Outcome,
    deviation: Option<Deviation>,
    /// Whether the solver under test's report passed the validity checks (None: the row failed).
    valid: Option<bool>,
}

/// The `warnings` cell of a report, as in `points.csv`.
fn warnings_cell(report: &softswitch_core::RunReport) -> String {
    flatten(&report.warnings).ok().and_then(|f| f.into_iter().next()).map(|(_, v)| v).unwrap_or_default()
}

fn check_row(plan: &Plan, base: &Case, point: usize, circuit_index: usize) -> Row {
    let mut cells = Vec::new();
    let mut outcome = Outcome::Failed;
    let mut deviation = None;
    let mut valid = None;
    let Some((sweep, local)) = plan.locate(point) else {
        return Row { key: (point, circuit_index), cells, outcome, deviation, valid };
    };
    let kind = sweep.circuits[circuit_index];
    cells.extend([sweep.name.clone(), point.to_string(), kind.name().to_string()]);
    let case = point_case(base, sweep, local).map(|c| with_circuit(&c, base, kind));
    for key in plan.axis_keys() {
        let v = match (&case, softswitch_core::keys::spec(&key)) {
            (Ok(c), Some(s)) => fmt_f64(super::spec::tidy((s.get)(c) / s.scale)),
            _ => String::new(),
        };
        cells.push(v);
    }
    let result = case.and_then(|c| {
        let out = simulate(&c).map_err(|e| e.to_string())?;
        let reference = euler_fine(&c, REFERENCE_TIME_STEP).map_err(|e| format!("reference: {e}"))?;
        let f = Figures::of(&out.report.period);
        let d = Deviation::of(&f, &reference);
        // outside the bar: is the reference itself converged?
        let second = if d.within_bar() {
            None
        } else {
            Some(euler_fine(&c, 0.5 * REFERENCE_TIME_STEP).map_err(|e| format!("reference at half step: {e}"))?)
        };
        Ok((out, f, d, reference, second))
    });
    match result {
        Ok((out, f, d, reference, second)) => {
            let converged = second.map(|s| Deviation::of(&reference, &s).within(1.0 / 3.0));
            outcome = match (d.within_bar(), converged) {
                (true, _) => Outcome::Inside,
                (false, Some(false)) => Outcome::Unresolved,
                _ => Outcome::Outside,
            };
            cells.extend([
                fmt_f64(f.efficiency),
                fmt_f64(reference.efficiency),
                fmt_f64(d.efficiency_pp),
                fmt_f64(d.flow_duty_pp),
                fmt_f64(d.control_valve_duty_pp),
                fmt_f64(d.peak_pct),
                fmt_f64(d.times_ms),
                f.verdict.name().to_string(),
                reference.verdict.name().to_string(),
                d.within_bar().to_string(),
                outcome.name().to_string(),
                converged.map(|c| c.to_string()).unwrap_or_default(),
                second.map(|s| fmt_f64(Deviation::of(&f, &s).efficiency_pp)).unwrap_or_default(),
                fmt_f64((out.stats.rhs_evals as f64 / out.report.periods_simulated as f64).round()),
                out.report.valid.to_string(),
                warnings_cell(&out.report),
                String::new(),
            ]);
            deviation = Some(d);
            valid = Some(out.report.valid);
        }
        Err(e) => {
            cells.extend(std::iter::repeat_n(String::new(), FIGURE_COLUMNS.len() - 1));
            if let Some(last) = cells.last_mut() {
                *last = e.replace(['\n', '\r'], " ");
            }
        }
    }
    Row { key: (point, circuit_index), cells, outcome, deviation, valid }
}

fn header(plan: &Plan) -> Vec<String> {
    let mut h: Vec<String> = ["sweep", "point", "circuit"].iter().map(|s| s.to_string()).collect();
    h.extend(plan.axis_keys());
    h.extend(FIGURE_COLUMNS.iter().map(|s| s.to_string()));
    h
}

/// A CSV writer with the sweep outputs' dialect (`\n` line ends, fields quoted where needed).
fn csv_writer(path: &Path) -> anyhow::Result<csv::Writer<std::fs::File>> {
    csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .from_path(path)
        .map_err(|e| anyhow::anyhow!("cannot create {}: {e}", path.display()))
}

/// Four significant digits for the summary table.
fn short(v: f64) -> String {
    format!("{v:.4}")
}

fn summary(plan: &Plan, rows: &[Row], path: &Path) -> anyhow::Result<String> {
    let count = |o: Outcome| rows.iter().filter(|r| r.outcome == o).count();
    let max = |f: fn(&Deviation) -> f64| rows.iter().filter_map(|r| r.deviation.as_ref()).map(f).fold(0.0, f64::max);
    let mut s = String::new();
    s.push_str(&format!("# Reference check of sweep `{}` ({})\n\n", plan.preset, plan.source));
    s.push_str(&format!(
        "Solver under test: {}. Reference: the thesis Euler solver at {} s.\n\n",
        plan.solver,
        fmt_f64(REFERENCE_TIME_STEP)
    ));
    s.push_str(&format!(
        "Bar: efficiency, flow duty and control valve duty within {BAR_PP} percentage point, peak pressures \
         within {BAR_PEAK_PCT} %, unlock and reseat within {BAR_TIMES_MS} ms, the same verdict.\n\n"
    ));
    s.push_str(&format!(
        "{} rows checked: {} inside the bar, {} outside it against a converged reference, {} failed; {} \
         unresolved (outside the bar against Euler at 1e-7 s, which differs from Euler at 5e-8 s by more \
         than a third of the bar there).\n\n",
        rows.len(),
        count(Outcome::Inside),
        count(Outcome::Outside),
        count(Outcome::Failed),
        count(Outcome::Unresolved)
    ));
    let not_valid = rows.iter().filter(|r| r.valid == Some(false)).count();
    s.push_str(&format!(
        "Validity of the solver under test's reports: {} valid, {not_valid} not valid (a validity check failed: \
         `valid` and `warnings` columns; the bar is checked on them all the same).\n\n",
        rows.iter().filter(|r| r.valid == Some(true)).count()
    ));
    s.push_str("| largest deviation | value | bar |\n|---|---|---|\n");
    s.push_str(&format!("| efficiency | {} pp | {BAR_PP} pp |\n", short(max(|d| d.efficiency_pp))));
    s.push_str(&format!("| flow duty | {} pp | {BAR_PP} pp |\n", short(max(|d| d.flow_duty_pp))));
    s.push_str(&format!("| control valve duty | {} pp | {BAR_PP} pp |\n", short(max(|d| d.control_valve_duty_pp))));
    s.push_str(&format!("| peak pressures | {} % | {BAR_PEAK_PCT} % |\n", short(max(|d| d.peak_pct))));
    s.push_str(&format!("| unlock and reseat | {} ms | {BAR_TIMES_MS} ms |\n", short(max(|d| d.times_ms))));
    let verdicts = rows.iter().filter(|r| r.deviation.as_ref().is_some_and(|d| !d.same_verdict)).count();
    s.push_str(&format!("| verdicts that differ | {verdicts} | 0 |\n"));
    std::fs::write(path, &s).map_err(|e| anyhow::anyhow!("cannot write {}: {e}", path.display()))?;
    Ok(s)
}

/// Run `sweep --check-reference`.
pub fn run(args: &Args, front: &dyn crate::Front) -> Result<(), StudyError> {
    if args.target_flow_duty.is_some() || args.shard.is_some() || args.resume {
        return Err(usage("--check-reference runs alone: without --target-flow-duty, --shard or --resume").into());
    }
    let (plan, base) = build_plan(args)?;
    let out = args.out.clone().unwrap_or_else(|| PathBuf::from(format!("out/check-{}", plan.preset)));
    std::fs::create_dir_all(&out).map_err(|e| anyhow::anyhow!("cannot create {}: {e}", out.display()))?;
    let _lock = super::lock::Lock::acquire(&out, "sweep")?;
    let mut work: Vec<(usize, usize)> = Vec::new();
    for s in &plan.sweeps {
        for p in s.first_point..s.first_point + s.points {
            for (i, k) in s.circuits.iter().enumerate() {
                if k.simulated() {
                    work.push((p, i));
                }
            }
        }
    }
    if !args.quiet {
        eprintln!(
            "reference check of {}: {} rows ({}) against Euler at {} s",
            plan.preset,
            work.len(),
            plan.solver,
            fmt_f64(REFERENCE_TIME_STEP)
        );
    }
    let csv = out.join("reference-check.csv");
    let mut file = csv_writer(&csv)?;
    file.write_record(header(&plan))?;
    file.flush()?;
    let file = Mutex::new(file);
    let progress = progress::Progress::new(work.len() as u64, args.quiet, front);
    let pool = crate::runner::pool(args.threads.unwrap_or(0))?;
    let mut rows: Vec<Row> = pool.install(|| {
        work.par_iter()
            .map(|&(p, i)| {
                let row = check_row(&plan, &base, p, i);
                // finished rows reach the disk at once: an interrupted check keeps them
                if let Ok(mut f) = file.lock() {
                    let _ = f.write_record(&row.cells);
                    let _ = f.flush();
                }
                progress.inc();
                row
            })
            .collect()
    });
    progress.finish();
    rows.sort_by_key(|r| r.key);
    drop(file);
    let mut sorted = csv_writer(&csv)?;
    sorted.write_record(header(&plan))?;
    for r in &rows {
        sorted.write_record(&r.cells)?;
    }
    sorted.flush()?;
    let md = summary(&plan, &rows, &out.join("reference-check.md"))?;
    if !args.quiet {
        eprint!("{md}");
        eprintln!("wrote {} and reference-check.md", csv.display());
    }
    let outside = rows.iter().filter(|r| matches!(r.outcome, Outcome::Outside | Outcome::Failed)).count();
    if outside > 0 {
        return Err(anyhow::Error::new(OutsideBar { outside, rows: rows.len(), csv }).into());
    }
    Ok(())
}
