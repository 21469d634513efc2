//! `points.csv`, `points.json` and `summary.md`, written from the journal's cells.

use super::XAxis;
use super::exec::{ERROR_COLUMN, Status, WARNINGS_COLUMN};
use super::flat::fmt_f64;
use super::spec::{Plan, SweepDef};
pub use super::table::{Row, Table};
use crate::StudyError;
use softswitch_core::circuit::Architecture;
use std::fmt::Write as _;
use std::path::Path;

/// Write `points.csv`.
pub fn write_csv(t: &Table, path: &Path) -> Result<(), StudyError> {
    let mut w = csv::WriterBuilder::new().terminator(csv::Terminator::Any(b'\n')).from_writer(Vec::new());
    w.write_record(&t.plan.columns)?;
    for r in &t.rows {
        w.write_record(&r.cells)?;
    }
    let bytes = w.into_inner().map_err(|e| anyhow::anyhow!("csv: {e}"))?;
    Ok(std::fs::write(path, bytes).map_err(|e| anyhow::anyhow!("cannot write {}: {e}", path.display()))?)
}

/// A cell of column `col` as a JSON value (text columns as strings, empty cells and non-finite
/// numbers as null, `true`/`false` as booleans, numbers as written).
pub fn json_cell(col: &str, cell: &str) -> String {
    let string = |s: &str| serde_json::to_string(s).unwrap_or_else(|_| "null".into());
    if matches!(col, "sweep" | "circuit" | "status" | "error" | "verdict") {
        return string(cell);
    }
    if cell.is_empty() {
        return "null".into();
    }
    if cell == "true" || cell == "false" {
        return cell.into();
    }
    match cell.parse::<f64>() {
        Ok(v) if v.is_finite() => cell.into(),
        Ok(_) => "null".into(),
        Err(_) => string(cell),
    }
}

/// The text of `points.json`: an array of flat objects, one per row, keys in column order.
pub fn json_text(t: &Table) -> String {
    let mut s = String::with_capacity(t.rows.len() * 2048);
    s.push('[');
    let keys: Vec<String> =
        t.plan.columns.iter().map(|c| serde_json::to_string(c).unwrap_or_else(|_| "\"?\"".into())).collect();
    for (i, r) in t.rows.iter().enumerate() {
        s.push_str(if i == 0 { "\n  {" } else { ",\n  {" });
        for (j, (k, cell)) in keys.iter().zip(&r.cells).enumerate() {
            if j > 0 {
                s.push_str(", ");
            }
            s.push_str(k);
            s.push_str(": ");
            s.push_str(&json_cell(&t.plan.columns[j], cell));
        }
        s.push('}');
    }
    s.push_str("\n]\n");
    s
}

/// Write `points.json` ([`json_text`]).
pub fn write_json(t: &Table, path: &Path) -> Result<(), StudyError> {
    Ok(std::fs::write(path, json_text(t)).map_err(|e| anyhow::anyhow!("cannot write {}: {e}", path.display()))?)
}

/// Display value and label of a sweep axis (duty in %, period in ms, shim as unlock distance).
pub fn axis_display(plan: &Plan, key: &str) -> (String, Box<dyn Fn(f64) -> f64>) {
    let lot = plan.base_value("lock_open_travel_mm").unwrap_or(0.0);
    match key {
        "duty" => ("command duty (%)".into(), Box::new(|v| 100.0 * v)),
        "period_s" => ("switching period T (ms)".into(), Box::new(|v| 1000.0 * v)),
        "sleeve_shim_mm" => {
            (format!("unlock distance = sleeve shim + {} mm (mm)", fmt_f64(lot)), Box::new(move |v| v + lot))
        }
        "preload_n" => ("spring preload F_s (N)".into(), Box::new(|v| v)),
        "load_pressure_mpa" => ("load pressure (MPa)".into(), Box::new(|v| v)),
        "pump_flow_lpm" => ("pump flow (L/min)".into(), Box::new(|v| v)),
        "gap_um" => ("piston radial clearance c_p (\u{b5}m)".into(), Box::new(|v| v)),
        "spring_rate_kn_m" => ("spring rate k_s (kN/m)".into(), Box::new(|v| v)),
        _ => {
            let unit = softswitch_core::keys::spec(key).map(|s| s.unit).unwrap_or("");
            (format!("{key} ({unit})"), Box::new(|v| v))
        }
    }
}

/// The x value of a row in a one-axis chart: the chosen duty measure for a duty sweep, the axis
/// value otherwise.
pub fn x_of(t: &Table, s: &SweepDef, r: &Row, x_axis: XAxis) -> Option<f64> {
    let key = &s.axes[0].key;
    if key == "duty" {
        match x_axis {
            XAxis::ControlValveDuty => t.num(r, "control_valve_duty").map(|v| 100.0 * v),
            XAxis::FlowDuty => t.num(r, "flow_duty").map(|v| 100.0 * v),
            XAxis::CommandDuty => t.num(r, "duty").map(|v| 100.0 * v),
        }
    } else {
        let (_, f) = axis_display(t.plan, key);
        t.num(r, key).map(f)
    }
}

/// Label of the x axis of a one-axis chart.
pub fn x_label(plan: &Plan, s: &SweepDef, x_axis: XAxis) -> String {
    if s.axes[0].key == "duty" {
        match x_axis {
            XAxis::ControlValveDuty => "control valve duty ratio (%)".into(),
            XAxis::FlowDuty => "flow duty ratio (%)".into(),
            XAxis::CommandDuty => "command duty ratio (%)".into(),
        }
    } else {
        axis_display(plan, &s.axes[0].key).0
    }
}

fn pct(v: Option<f64>) -> String {
    v.map(|v| format!("{:.2}", 100.0 * v)).unwrap_or_else(|| "-".into())
}

fn axis_text(t: &Table, s: &SweepDef, r: &Row) -> String {
    let mut parts: Vec<String> = s.axes.iter().map(|a| format!("{} = {}", a.key, t.text(r, &a.key))).collect();
    if s.axes.iter().any(|a| a.key == "sleeve_shim_mm") {
        parts.push(format!("unlock distance {} mm", t.text(r, super::exec::UNLOCK_COLUMN)));
    }
    parts.join(", ")
}

/// Crossings of two efficiency curves over a one-axis sweep: (x before, x after, x interpolated,
/// efficiency interpolated, which curve is higher after).
pub fn crossings(t: &Table, s: &SweepDef, si: usize, a: Architecture, b: Architecture, x_axis: XAxis) -> Vec<Crossing> {
    let ra = t.series(si, a);
    let rb = t.series(si, b);
    let mut out = Vec::new();
    let mut last: Option<(f64, f64, f64, usize)> = None; // x, diff, eff a, row index
    for (i, (p, q)) in ra.iter().zip(&rb).enumerate() {
        // only trusted rows: an invalid or failed row is a gap in either curve
        if !(p.trusted() && q.trusted()) {
            continue;
        }
        let (Some(ea), Some(eb), Some(x)) = (t.num(p, "efficiency"), t.num(q, "efficiency"), x_of(t, s, p, x_axis))
        else {
            continue;
        };
        let d = ea - eb;
        if d == 0.0 {
            continue;
        }
        if let Some((x0, d0, e0, i0)) = last {
            if d0.signum() != d.signum() {
                let w = d0 / (d0 - d);
                out.push(Crossing {
                    from: t.text(ra[i0], "duty").to_string(),
                    to: t.text(p, "duty").to_string(),
                    x: x0 + w * (x - x0),
                    efficiency: e0 + w * (ea - e0),
                    higher_after: if d > 0.0 { a } else { b },
                });
            }
        }
        last = Some((x, d, ea, i));
    }
    out
}

/// Where two curves cross.
#[derive(Clone, Debug)]
pub struct Crossing {
    /// Command duty (or axis value) of the last point before.
    pub from: String,
    /// Command duty (or axis value) of the first point after.
    pub to: String,
    /// Interpolated x (chart units).
    pub x: f64,
    /// Interpolated efficiency of the first curve.
    pub efficiency: f64,
    /// The curve that is higher after the crossing.
    pub higher_after: Architecture,
}

/// Most failed (and most invalid) rows `summary.md` lists by name.
const LISTED_ROWS: usize = 50;

/// A `warnings` cell (`check=not-steady value=27.8 limit=1; ...`) in words: each check with its
/// value, limit and [`softswitch_core::validity::Check::describe`] text.
pub fn warnings_text(cell: &str) -> String {
    let items: Vec<String> = cell
        .split("; ")
        .filter(|w| !w.is_empty())
        .map(|w| {
            let field = |k: &str| w.split(' ').find_map(|kv| kv.strip_prefix(k)?.strip_prefix('=')).unwrap_or("?");
            let name = field("check");
            let check: Option<softswitch_core::validity::Check> =
                serde_json::from_value(serde_json::Value::String(name.to_string())).ok();
            let text = check.map(|c| format!(": {}", c.describe())).unwrap_or_default();
            format!("`{name}` {} (limit {}){text}", field("value"), field("limit"))
        })
        .collect();
    if items.is_empty() { "(no warnings recorded)".into() } else { items.join("; ") }
}

/// Write `summary.md`: run settings, the counts of ok, invalid and failed rows, per sweep the best
/// points and (one-axis sweeps) the crossovers of the curves, both from `ok` rows only, then the
/// failed and the invalid rows (at most `LISTED_ROWS` of each).
pub fn write_summary(t: &Table, x_axis: XAxis, path: &Path) -> Result<(), StudyError> {
    let plan = t.plan;
    let mut s = String::new();
    let failed: Vec<&Row> = t.rows.iter().filter(|r| r.status == Status::Failed).collect();
    let invalid: Vec<&Row> = t.rows.iter().filter(|r| r.status == Status::Invalid).collect();
    let unsteady = t.rows.iter().filter(|r| r.has_figures() && t.text(r, "steady_state_reached") == "false").count();
    let _ = writeln!(s, "# Sweep of preset `{}` ({})\n", plan.preset, plan.source);
    let _ = writeln!(
        s,
        "{} points, {} rows (one per point and circuit): {} ok, {} invalid (a validity check failed; \
         figures kept, see `warnings`), {} failed; {} rows stopped at the period cap before cyclic steady state.\n",
        plan.total_points,
        t.rows.len(),
        t.rows.len() - invalid.len() - failed.len(),
        invalid.len(),
        failed.len(),
        unsteady
    );
    let _ = writeln!(
        s,
        "Best points and crossovers below use the `ok` rows only: invalid and failed rows are left out \
         (the verdict counts count them apart; they are listed at the end).\n"
    );
    let _ = writeln!(
        s,
        "Solver: {}; cyclic steady state when efficiency and flow duty change \
         by less than {} between periods and the state and stored energy repeat (docs/simulate.md), \
         at most {} periods (base case; a sweep's `set` may change these).",
        plan.solver,
        fmt_f64(plan.steady_tolerance),
        plan.max_periods
    );
    if !plan.overrides.is_empty() {
        let _ = writeln!(s, "Overrides: `{}`.", plan.overrides.join("`, `"));
    }
    // the work of the simulated rows (throttling rows are analytic)
    let work = crate::work::Work::sum(t.rows.iter().map(|r| crate::work::Work::from_cells(|c| Some(t.text(r, c)))));
    let _ = writeln!(
        s,
        "{}",
        work.sentence(t.rows.iter().map(|r| r.point).collect::<std::collections::BTreeSet<_>>().len())
    );
    if let Some(tg) = &plan.target {
        let _ = writeln!(
            s,
            "\nTarget flow duty {}: at each point the command duty is the duty of a grid over {}..{} \
             (cells of at most the tolerance) at which the model's flow duty crosses the target less half \
             the tolerance, |flow duty - target| <= {} (at most {} simulations per circuit; docs/sweep.md). \
             The `duty` column holds the duty found; `target_residual` the flow duty error left; `target_slope` \
             the slope of flow duty over duty between the last two runs.",
            fmt_f64(tg.flow_duty),
            fmt_f64(tg.duty_range.0),
            fmt_f64(tg.duty_range.1),
            fmt_f64(tg.tolerance),
            tg.max_evaluations
        );
    }
    let _ = writeln!(
        s,
        "\nEfficiency is Eq 4.1 with tank-referenced pressures; the throttling reference delivers the flow fraction \
         equal to the control valve duty (or the target flow duty) at that efficiency, without simulation."
    );
    for (si, sw) in plan.sweeps.iter().enumerate() {
        let _ = writeln!(s, "\n## `{}`: {}\n", sw.name, sw.title);
        for a in &sw.axes {
            let lo = a.values.iter().cloned().fold(f64::INFINITY, f64::min);
            let hi = a.values.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
            let _ =
                writeln!(s, "- axis `{}`: {} values from {} to {}", a.key, a.values.len(), fmt_f64(lo), fmt_f64(hi));
        }
        let names: Vec<&str> = sw.circuits.iter().map(|c| c.name()).collect();
        let _ = writeln!(s, "- circuits: {}; {} points\n", names.join(", "), sw.points);
        let _ = writeln!(s, "Best points:\n");
        let _ = writeln!(s, "| circuit | efficiency % | point | control valve duty % | flow duty % | verdict |");
        let _ = writeln!(s, "|---|---|---|---|---|---|");
        for &c in &sw.circuits {
            let rows = t.series(si, c);
            let best = |proper_only: bool| {
                rows.iter()
                    .filter(|r| r.trusted() && (!proper_only || t.text(r, "verdict") == "proper"))
                    .filter_map(|r| t.num(r, "efficiency").map(|e| (e, *r)))
                    .fold(None, |acc: Option<(f64, &Row)>, (e, r)| match acc {
                        Some((b, _)) if b >= e => acc,
                        _ => Some((e, r)),
                    })
            };
            let mut lines = vec![(c.name().to_string(), best(false))];
            if c == Architecture::SoftSwitch {
                lines.push(("soft-switch, proper operation only".into(), best(true)));
            }
            for (label, b) in lines {
                match b {
                    Some((_, r)) => {
                        let _ = writeln!(
                            s,
                            "| {label} | {} | {} | {} | {} | {} |",
                            pct(t.num(r, "efficiency")),
                            axis_text(t, sw, r),
                            pct(t.num(r, "control_valve_duty")),
                            pct(t.num(r, "flow_duty")),
                            match t.text(r, "verdict") {
                                "" => "-",
                                v => v,
                            }
                        );
                    }
                    None => {
                        let _ = writeln!(s, "| {label} | - | no ok point | - | - | - |");
                    }
                }
            }
        }
        if sw.circuits.contains(&Architecture::SoftSwitch) {
            let rows = t.series(si, Architecture::SoftSwitch);
            let mut counts: Vec<(String, usize)> = Vec::new();
            for r in &rows {
                let v = match r.status {
                    Status::Ok => t.text(r, "verdict").to_string(),
                    other => other.name().to_string(),
                };
                match counts.iter_mut().find(|(k, _)| *k == v) {
                    Some((_, n)) => *n += 1,
                    None => counts.push((v, 1)),
                }
            }
            counts.sort();
            let list: Vec<String> = counts.iter().map(|(k, n)| format!("{k}: {n}")).collect();
            let _ = writeln!(s, "\nSoft switch verdicts (thesis section 4.1) over the points: {}.", list.join(", "));
        }
        if super::breakdown::is_breakdown(sw.points) {
            s.push_str(&super::breakdown::summary_table(t, si));
        } else if sw.axes.len() == 1 {
            let _ = writeln!(s, "\nCrossovers of the efficiency curves (x = {}):\n", x_label(plan, sw, x_axis));
            let mut any = false;
            for (i, &a) in sw.circuits.iter().enumerate() {
                for &b in &sw.circuits[i + 1..] {
                    for c in crossings(t, sw, si, a, b, x_axis) {
                        if !any {
                            let _ = writeln!(
                                s,
                                "| curves | between {k} = | and {k} = | x at crossing | efficiency % | higher after |",
                                k = sw.axes[0].key
                            );
                            let _ = writeln!(s, "|---|---|---|---|---|---|");
                            any = true;
                        }
                        let _ = writeln!(
                            s,
                            "| {} / {} | {} | {} | {:.2} | {:.2} | {} |",
                            a.name(),
                            b.name(),
                            c.from,
                            c.to,
                            c.x,
                            100.0 * c.efficiency,
                            c.higher_after.name()
                        );
                    }
                }
            }
            if !any {
                let _ = writeln!(s, "none found.");
            }
        }
    }
    for (title, rows, what) in [("Failed rows", &failed, ERROR_COLUMN), ("Invalid rows", &invalid, WARNINGS_COLUMN)] {
        if rows.is_empty() {
            continue;
        }
        let _ = writeln!(s, "\n## {title}\n");
        for r in rows.iter().take(LISTED_ROWS) {
            let sw = &plan.sweeps[r.sweep];
            let detail = match what {
                WARNINGS_COLUMN => warnings_text(t.text(r, WARNINGS_COLUMN)),
                _ => t.text(r, what).to_string(),
            };
            let _ = writeln!(
                s,
                "- point {} (`{}`, {}), {}: {}",
                r.point,
                sw.name,
                axis_text(t, sw, r),
                r.circuit.name(),
                detail
            );
        }
        if rows.len() > LISTED_ROWS {
            let _ = writeln!(s, "- ... and {} more (see points.csv)", rows.len() - LISTED_ROWS);
        }
    }
    Ok(std::fs::write(path, s).map_err(|e| anyhow::anyhow!("cannot write {}: {e}", path.display()))?)
}
