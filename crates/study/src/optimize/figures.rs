//! The typed figures of one window point's row that scoring and the reports' decisions read
//! ([`RowFigures`]), built from a fresh [`PointResult`] without text, or from a journal's text
//! row by [`RowFigures::from_cells`], the one place a row's cells are parsed. Every number in a
//! cell is written by [`fmt_f64`](crate::sweep::flat::fmt_f64), which round-trips an `f64`
//! exactly, so both give the same bits and a resumed run scores exactly as the run that
//! journaled it.

use crate::sweep::exec::{ERROR_COLUMN, Figures, PointResult, SLOPE_COLUMN, STATUS_COLUMN, Status, param_value};
use crate::sweep::spec::Plan;
use crate::work::Work;
use softswitch_core::circuit::throttling_efficiency;
use softswitch_core::ledger::Line;
use softswitch_core::{Ledger, Verdict};

/// The figures of one row (one circuit of a window point) that scoring reads: each the value its
/// cell holds (`None` or empty where the cell is empty).
#[derive(Clone, Debug, PartialEq)]
pub struct RowFigures {
    /// The `status` cell: ok, invalid or failed.
    pub status: Status,
    /// The `error` cell (empty unless the row failed), line breaks as spaces.
    pub error: String,
    /// The `valid` cell is `true` (a simulated report that passed every validity check).
    pub valid: bool,
    /// The `verdict` cell (`None` when empty: a throttling or failed row).
    pub verdict: Option<Verdict>,
    /// `efficiency`.
    pub efficiency: Option<f64>,
    /// `flow_duty`.
    pub flow_duty: Option<f64>,
    /// The `duty` cell (with a target, the duty found).
    pub duty: Option<f64>,
    /// The `target_slope` cell: the slope of flow duty over duty where the search ended.
    pub slope: Option<f64>,
    /// `target_evaluations`: the runs of the duty search.
    pub target_evaluations: Option<u64>,
    /// `valve_events.tank_open_s`.
    pub tank_open_s: Option<f64>,
    /// `unlock_relative_s`.
    pub unlock_relative_s: Option<f64>,
    /// `max_piston_displacement_m`.
    pub max_piston_displacement_m: Option<f64>,
    /// `peak_switch_pressure_pa`.
    pub peak_switch_pressure_pa: Option<f64>,
    /// The `passive_hits_stop` cell is `true`.
    pub passive_hits_stop: bool,
    /// The `ledger.*` cells (`None` without `ledger.pump_j`: a throttling or failed row).
    pub ledger: Option<Ledger>,
    /// The `work_*` cells (0 where empty).
    pub work: Work,
}

/// The value of ledger column `ledger.<name>` (a [`Line`] or one of the run's own terms).
pub fn ledger_value(l: &Ledger, col: &str) -> Option<f64> {
    l.get(col.strip_prefix("ledger.")?)
}

/// The verdict a `verdict` cell names (`None` for an empty or unknown cell).
fn verdict_named(cell: &str) -> Option<Verdict> {
    [
        Verdict::Proper,
        Verdict::EarlyUnlock,
        Verdict::LateUnlock,
        Verdict::HitsStop,
        Verdict::NoReseat,
        Verdict::NotApplicable,
    ]
    .into_iter()
    .find(|v| v.name() == cell)
}

/// Set ledger column `ledger.<name>` of `l` to `v` (other columns are ignored).
fn set_ledger(l: &mut Ledger, col: &str, v: f64) {
    if let Some(f) = col.strip_prefix("ledger.").and_then(|name| l.field_mut(name)) {
        *f = v;
    }
}

impl RowFigures {
    /// The figures of a fresh result, no text involved: each the number its cell would show
    /// (columns the plan does not have are `None`, as their empty cells).
    pub fn of_result(plan: &Plan, r: &PointResult) -> RowFigures {
        let has = |col: &str| plan.columns.iter().any(|c| c == col);
        let mut f = RowFigures {
            status: r.status,
            error: r.error.as_deref().unwrap_or("").replace(['\n', '\r'], " "),
            valid: false,
            verdict: None,
            efficiency: None,
            flow_duty: None,
            duty: if has("duty") { param_value(plan, r, "duty") } else { None },
            slope: None,
            target_evaluations: None,
            tank_open_s: None,
            unlock_relative_s: None,
            max_piston_displacement_m: None,
            peak_switch_pressure_pa: None,
            passive_hits_stop: false,
            ledger: None,
            work: r.work.unwrap_or_default(),
        };
        match (&r.figures, &r.case) {
            (Some(Figures::Report(report)), _) => {
                let p = &report.period;
                f.valid = report.valid;
                f.verdict = Some(p.verdict);
                f.efficiency = Some(p.efficiency);
                f.flow_duty = Some(p.flow_duty);
                f.tank_open_s = p.valve_events.tank_open_s;
                f.unlock_relative_s = p.unlock_relative_s;
                f.max_piston_displacement_m = Some(p.max_piston_displacement_m);
                f.peak_switch_pressure_pa = Some(p.peak_switch_pressure_pa);
                f.passive_hits_stop = p.passive_hits_stop;
                // a line the JSON leaves out when zero reads back as 0 (not -0)
                let mut l = p.ledger;
                for &line in &Line::ALL {
                    if Ledger::OMITTED_WHEN_ZERO.contains(&line.name()) && *l.line_mut(line) == 0.0 {
                        *l.line_mut(line) = 0.0;
                    }
                }
                f.ledger = Some(l);
            }
            (Some(Figures::Throttling(x)), Some(_)) => {
                f.efficiency = Some(throttling_efficiency(*x));
                f.flow_duty = Some(*x);
            }
            _ => {}
        }
        if let Some(t) = &r.target {
            f.target_evaluations = t.evaluations.map(u64::from);
            if r.circuit.simulated() {
                f.slope = t.slope;
            }
        }
        f
    }

    /// The figures of a text row of `plan` (a journal's): the one reader of a row's cells.
    pub fn from_cells(plan: &Plan, row: &[String]) -> RowFigures {
        let cell = |col: &str| -> &str {
            plan.columns.iter().position(|c| c == col).and_then(|i| row.get(i)).map(String::as_str).unwrap_or("")
        };
        let num = |col: &str| cell(col).parse::<f64>().ok();
        let ledger = num("ledger.pump_j").map(|_| {
            let mut l = Ledger::default();
            for (col, text) in plan.columns.iter().zip(row) {
                if let Ok(v) = text.parse::<f64>() {
                    set_ledger(&mut l, col, v);
                }
            }
            l
        });
        RowFigures {
            status: Status::parse(cell(STATUS_COLUMN)),
            error: cell(ERROR_COLUMN).to_string(),
            valid: cell("valid") == "true",
            verdict: verdict_named(cell("verdict")),
            efficiency: num("efficiency"),
            flow_duty: num("flow_duty"),
            duty: num("duty"),
            slope: num(SLOPE_COLUMN),
            target_evaluations: num("target_evaluations").map(|n| n as u64),
            tank_open_s: num("valve_events.tank_open_s"),
            unlock_relative_s: num("unlock_relative_s"),
            max_piston_displacement_m: num("max_piston_displacement_m"),
            peak_switch_pressure_pa: num("peak_switch_pressure_pa"),
            passive_hits_stop: cell("passive_hits_stop") == "true",
            ledger,
            work: Work::from_cells(|c| Some(cell(c))),
        }
    }

    /// The `verdict` cell's text: the verdict's name, empty without one.
    pub fn verdict_name(&self) -> &'static str {
        self.verdict.map_or("", |v| v.name())
    }

    /// The row ran: its status is `ok` or `invalid` (simulated, a report with figures), not
    /// `failed` (the run errored: no figures).
    pub fn ran(&self) -> bool {
        self.status != Status::Failed
    }
}

/// One window point's row: its typed figures (what scores and decisions read) and its cells
/// (what the writers print: the robust journal, `points.csv`, the window tables and maps).
#[derive(Clone, Debug, PartialEq)]
pub struct PointRow {
    /// The typed figures.
    pub figures: RowFigures,
    /// The row's cells, in the window plan's column order.
    pub cells: Vec<String>,
}

impl PointRow {
    /// The row of a fresh result: figures from the result, cells by the sweep's one writer.
    pub fn of_result(plan: &Plan, r: &PointResult) -> PointRow {
        PointRow { figures: RowFigures::of_result(plan, r), cells: crate::sweep::exec::row_cells(plan, r) }
    }

    /// The row of a journal's cells, its figures read by [`RowFigures::from_cells`].
    pub fn from_cells(plan: &Plan, cells: Vec<String>) -> PointRow {
        PointRow { figures: RowFigures::from_cells(plan, &cells), cells }
    }

    /// The cell of column `col` (empty when the plan has no such column).
    pub fn cell<'a>(&'a self, plan: &Plan, col: &str) -> &'a str {
        plan.columns.iter().position(|c| c == col).and_then(|i| self.cells.get(i)).map(String::as_str).unwrap_or("")
    }
}
