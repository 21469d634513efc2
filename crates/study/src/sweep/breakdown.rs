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
use super::table::{Row, Table};
use crate::StudyError;
use anyhow::{Result, anyhow};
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
pub const PARTS: [Part; 12] = [
    Part { name: "load", label: "delivered through the valve (efficiency)", columns: &["ledger.load_j"] },
    Part { name: "back_to_load", label: "delivered from the back volume", columns: &["ledger.load_via_back_cv_j"] },
    Part { name: "valve_load_path", label: "valve load path", columns: &["ledger.valve_load_path_j"] },
    Part { name: "valve_tank_port", label: "valve tank port", columns: &["ledger.valve_tank_port_j"] },
    Part { name: "lock_port", label: "lock port", columns: &["ledger.lock_port_j"] },
    Part { name: "relief_valve", label: "relief valve", columns: &["ledger.relief_valve_j"] },
    Part { name: "accumulator_inlet", label: "accumulator inlet", columns: &["ledger.accumulator_inlet_j"] },
    Part { name: "pump_leakage", label: "pump leakage", columns: &["ledger.pump_leakage_j"] },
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
pub struct Bar<'a> {
    /// The row of the circuit.
    pub row: &'a Row,
    /// Pump energy per period, J.
    pub pump_j: Option<f64>,
    /// Each part of [`PARTS`], J.
    pub parts: Option<Vec<f64>>,
    /// The ledger's closure error, J.
    pub closure_j: Option<f64>,
}

fn part_j(t: &Table, r: &Row, p: &Part) -> Option<f64> {
    p.columns.iter().map(|c| t.num(r, c)).sum()
}

pub fn bars<'a>(t: &'a Table, si: usize) -> Vec<Bar<'a>> {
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

pub fn pct(v: f64, pump: f64) -> f64 {
    if pump != 0.0 { 100.0 * v / pump } else { f64::NAN }
}

/// Write `<sweep>.csv` of a breakdown sweep: per simulated row the pump energy, efficiency, flow
/// duty, and each part and the closure error in J per period and in % of pump energy.
pub fn write_csv(t: &Table, si: usize, path: &Path) -> Result<(), StudyError> {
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
    Ok(std::fs::write(path, bytes).map_err(|e| anyhow!("cannot write {}: {e}", path.display()))?)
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

/// Write `<sweep>.csv` for every single-point sweep of `t` into `out` ([`write_csv`]).
pub fn write_csvs(t: &Table, out: &Path) -> Result<(), StudyError> {
    for (si, s) in t.plan.sweeps.iter().enumerate() {
        if is_breakdown(s.points) {
            write_csv(t, si, &out.join(csv_name(&s.name)))?;
        }
    }
    Ok(())
}
