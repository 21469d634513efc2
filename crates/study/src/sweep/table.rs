//! The rows of a sweep as a table: every journal cell of each point and circuit, with the plan
//! (what [`super::output`] writes and [`super::breakdown`] and the plots read).

use super::exec::{STATUS_COLUMN, Status};
use super::journal::Records;
use super::spec::Plan;
use softswitch_core::circuit::Architecture;

/// One output row.
#[derive(Clone, Debug)]
pub struct Row {
    /// Global point index.
    pub point: usize,
    /// Index of the sweep in `plan.sweeps`.
    pub sweep: usize,
    /// Local point index within its sweep.
    pub local: usize,
    /// Circuit.
    pub circuit: Architecture,
    /// Its `status` cell: ok, invalid (a validity check failed) or failed.
    pub status: Status,
    /// Cells in `plan.columns` order.
    pub cells: Vec<String>,
}

impl Row {
    /// Whether the row is a trusted result (status `ok`): the only rows best points,
    /// crossovers and plot lines are made of.
    pub fn trusted(&self) -> bool {
        self.status == Status::Ok
    }

    /// Whether the row has figures (ok or invalid, not failed).
    pub fn has_figures(&self) -> bool {
        self.status != Status::Failed
    }
}

/// Every row of a sweep with its plan, in point order then circuit order.
pub struct Table<'a> {
    /// The plan.
    pub plan: &'a Plan,
    /// Rows.
    pub rows: Vec<Row>,
}

impl<'a> Table<'a> {
    /// Build the table from finished points.
    pub fn new(plan: &'a Plan, records: &Records) -> Self {
        let status = plan.columns.iter().position(|c| c == STATUS_COLUMN);
        let mut rows = Vec::new();
        for (&point, prow) in records {
            let Some((s, local)) = plan.locate(point) else { continue };
            let si = plan.sweeps.iter().position(|x| x.name == s.name).unwrap_or(0);
            for (cells, &circuit) in prow.iter().zip(&s.circuits) {
                let status = Status::parse(status.and_then(|i| cells.get(i)).map(String::as_str).unwrap_or(""));
                rows.push(Row { point, sweep: si, local, circuit, status, cells: cells.clone() });
            }
        }
        Table { plan, rows }
    }

    /// Index of a column.
    pub fn col(&self, name: &str) -> Option<usize> {
        self.plan.columns.iter().position(|c| c == name)
    }

    /// A cell as a number (None if empty, not a number, or the column does not exist).
    pub fn num(&self, row: &Row, col: &str) -> Option<f64> {
        self.col(col).and_then(|i| row.cells.get(i)).and_then(|c| c.parse::<f64>().ok())
    }

    /// A cell as text.
    pub fn text<'r>(&self, row: &'r Row, col: &str) -> &'r str {
        self.col(col).and_then(|i| row.cells.get(i)).map(String::as_str).unwrap_or("")
    }

    /// Rows of one sweep and circuit, in point order.
    pub fn series(&self, sweep: usize, circuit: Architecture) -> Vec<&Row> {
        self.rows.iter().filter(|r| r.sweep == sweep && r.circuit == circuit).collect()
    }
}
