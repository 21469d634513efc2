//! Running one point: build its case, simulate each circuit (or root-find the duty for a target
//! flow duty), and turn the results into output cells.

use super::flat::{flatten, fmt_f64};
use super::spec::{Plan, SweepDef, Target, set_value, tidy};
use crate::runner::{Stop, StopWhen};
use softswitch_core::circuit::{Architecture, throttling_efficiency};
use softswitch_core::components::SPOOL;
use softswitch_core::components::load_path::load_port_area;
use softswitch_core::metrics::PeriodAccumulator;
use softswitch_core::params::spec;
use softswitch_core::simulate::{Clock, simulate_with};
use softswitch_core::valve::spool_step;
use softswitch_core::{Case, Circuit, CycleReport, Model};

/// Columns that come before the report's own: identity, axis values, status.
pub const STATUS_COLUMN: &str = "status";
/// Column holding the error message of a failed row.
pub const ERROR_COLUMN: &str = "error";
/// The derived unlock-distance column (sleeve shim + lock-open travel), mm.
pub const UNLOCK_COLUMN: &str = "unlock_distance_mm";
/// Column holding the failed validity checks of a simulated row (the report's `warnings`).
pub const WARNINGS_COLUMN: &str = "warnings";

/// The `status` of a row.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    /// Simulated with a valid report, or a throttling row (analytic, nothing to check).
    Ok,
    /// Simulated, but the report failed a validity check: its figures are kept, its
    /// `warnings` cell says which checks failed, and it is never used as a trusted result.
    Invalid,
    /// The run errored (or the case could not be built): no figures, the `error` cell says why.
    Failed,
}

impl Status {
    /// The cell text.
    pub fn name(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Invalid => "invalid",
            Status::Failed => "failed",
        }
    }

    /// The status a cell names exactly, or `None` for any other text (a journal checks its rows
    /// with it: a tampered `okk` is corruption, not a failed point).
    pub fn from_name(cell: &str) -> Option<Status> {
        [Status::Ok, Status::Invalid, Status::Failed].into_iter().find(|s| s.name() == cell)
    }

    /// Read a `status` cell: anything but `ok` or `invalid` is a failure.
    pub fn parse(cell: &str) -> Status {
        match cell {
            "ok" => Status::Ok,
            "invalid" => Status::Invalid,
            _ => Status::Failed,
        }
    }

    /// The status of a simulated row whose report has this validity.
    pub fn of_report(report: &CycleReport) -> Status {
        if report.valid { Status::Ok } else { Status::Invalid }
    }
}

/// Ledger lines a report's JSON leaves out when exactly zero (circuits without the component):
/// they are columns all the same, 0 in the rows of those circuits.
const ZERO_OMITTED: [&str; 1] = ["ledger.accumulator_inlet_j"];

/// A report flattened into cells, with the ledger lines its JSON leaves out when zero as 0.
fn flatten_report(report: &CycleReport) -> Result<Vec<(String, String)>, String> {
    let mut v = flatten(report).map_err(|e| e.to_string())?;
    for col in ZERO_OMITTED {
        if !v.iter().any(|(k, _)| k == col) {
            v.push((col.to_string(), fmt_f64(0.0)));
        }
    }
    Ok(v)
}

/// Names of the flattened `CycleReport` fields, in declaration order.
pub fn report_columns() -> Vec<String> {
    let case = Case::default();
    match Model::new(&case) {
        Ok(model) => {
            let y = model.initial_state();
            let mut rep = PeriodAccumulator::new(&model, &y).finish(&model, &y);
            // every line in its place, those left out when zero included
            rep.ledger.accumulator_inlet_j = 1.0;
            flatten(&rep).map(|f| f.into_iter().map(|(k, _)| k).collect()).unwrap_or_default()
        }
        Err(_) => Vec::new(),
    }
}

/// Every output column of a plan with these axis keys.
pub fn columns(axis_keys: &[String], target: bool) -> Vec<String> {
    let mut c: Vec<String> = ["sweep", "point", "circuit"].iter().map(|s| s.to_string()).collect();
    c.extend(axis_keys.iter().cloned());
    if target && !axis_keys.iter().any(|k| k == "duty") {
        c.push("duty".into()); // the duty found
    }
    if axis_keys.iter().any(|k| k == "sleeve_shim_mm" || k == "lock_open_travel_mm") {
        c.push(UNLOCK_COLUMN.into());
    }
    c.push(STATUS_COLUMN.into());
    c.push(ERROR_COLUMN.into());
    if target {
        c.extend(["target_flow_duty", "target_evaluations", "target_residual"].iter().map(|s| s.to_string()));
    }
    c.extend(report_columns());
    c
}

/// The case of a point (circuit not yet chosen), or why it cannot be built.
pub fn point_case(base: &Case, sweep: &SweepDef, local: usize) -> Result<Case, String> {
    let mut case = *base;
    for (k, text) in &sweep.set {
        let v = set_value(text).ok_or_else(|| format!("cannot read `set` value {k} = {text}"))?;
        softswitch_core::preset::set_key(&mut case, k, &v)?;
    }
    for (axis, &i) in sweep.axes.iter().zip(&sweep.indices(local)) {
        let s = spec(&axis.key).ok_or_else(|| format!("unknown key `{}`", axis.key))?;
        (s.set)(&mut case, axis.values[i] * s.scale);
    }
    Ok(case)
}

/// A point's case with the circuit of architecture `kind`: the locked piston is held at the
/// base case's locked displacement (0 unless the preset locks it elsewhere); throttling rows,
/// which are not simulated, keep the soft switch case.
pub fn with_circuit(case: &Case, base: &Case, kind: Architecture) -> Case {
    let locked_at = match base.circuit {
        Circuit::Locked { displacement } => displacement,
        _ => 0.0,
    };
    let mut c = *case;
    c.circuit = kind.circuit(locked_at).unwrap_or(Circuit::SoftSwitch);
    c
}

/// Control valve duty (fraction of the period with the load port open) from the valve kinematics
/// alone, over the second period from the initial spool position: what a throttling reference
/// opened for the same time would deliver. Stepped like the thesis Euler solver (so it equals
/// that solver's measured duty), or exact for the adaptive solver, which dates port edges
/// exactly.
pub fn kinematic_control_valve_duty(case: &Case) -> Result<f64, String> {
    if case.settings.solver == softswitch_core::Solver::Adaptive {
        return exact_control_valve_duty(case);
    }
    let mut c = *case;
    c.circuit = Circuit::NoSoftSwitch;
    let model = Model::new(&c).map_err(|e| e.to_string())?;
    let k = &model.c;
    let dt = c.settings.time_step;
    let clock = Clock::new(c.params.period, dt);
    let mut s = model.initial_state().y[SPOOL];
    let (mut n, mut period, mut open, mut total) = (0u64, 0u32, 0u64, 0u64);
    loop {
        let motion = k.schedule.motion(clock.phase(n));
        s = spool_step(s, motion, k.spool_stroke, k.spool_speed_load, k.spool_speed_tank, dt);
        n += 1;
        if period == 1 {
            total += 1;
            if load_port_area(s, k.load_port_height, k.load_port_base) > 0.0 {
                open += 1;
            }
        }
        if clock.period_ends(n) {
            period += 1;
            if period == 2 {
                return Ok(if total > 0 { open as f64 / total as f64 } else { 0.0 });
            }
        }
        if n > 100_000_000 {
            return Err("period too long for the kinematic valve duty".into());
        }
    }
}

/// [`kinematic_control_valve_duty`] in continuous time: the spool moves at constant speed
/// between the Eq 4.3 breakpoints, so the open time of each segment is found in closed form.
fn exact_control_valve_duty(case: &Case) -> Result<f64, String> {
    let mut c = *case;
    c.circuit = Circuit::NoSoftSwitch;
    let model = Model::new(&c).map_err(|e| e.to_string())?;
    let k = &model.c;
    let sched = k.schedule;
    let x_l = k.load_port_height;
    let mut s = model.initial_state().y[SPOOL];
    let mut open = 0.0;
    for period in 0..2 {
        let mut edges: Vec<f64> = sched.breakpoints().to_vec();
        edges.push(sched.period);
        edges.sort_by(f64::total_cmp);
        edges.dedup();
        for w in edges.windows(2) {
            let (a, b) = (w[0], w[1]);
            if b <= a {
                continue;
            }
            let v = match sched.motion(0.5 * (a + b)) {
                softswitch_core::valve::SpoolMotion::TowardLoad => -k.spool_speed_load,
                softswitch_core::valve::SpoolMotion::Hold => 0.0,
                softswitch_core::valve::SpoolMotion::TowardTank => k.spool_speed_tank,
            };
            // the travel limits (0 and x_max) lie on either side of the port edge x_l, so
            // clamping at them does not change whether the port is open
            let open_here = if v == 0.0 {
                if s < x_l { b - a } else { 0.0 }
            } else {
                let t_edge = a + (x_l - s) / v;
                if v < 0.0 { (b - t_edge.max(a)).max(0.0) } else { (t_edge.min(b) - a).max(0.0) }
            };
            if period == 1 {
                open += open_here;
            }
            s = (s + v * (b - a)).clamp(0.0, k.spool_stroke);
        }
    }
    Ok(open / sched.period)
}

/// Result of a target-flow-duty search for one circuit.
struct Found {
    report: CycleReport,
    duty: f64,
    evaluations: u32,
}

/// Brent's method on duty -> flow duty - target, bracketed by `target.duty_range`.
fn find_duty(case: &Case, target: &Target, stop: Stop) -> Result<Found, String> {
    let count = std::cell::Cell::new(0u32);
    let eval = |d: f64| -> Result<(f64, CycleReport), String> {
        count.set(count.get() + 1);
        let mut c = *case;
        c.params.duty = d;
        let o = simulate_with(&c, &mut StopWhen(stop)).map_err(|e| format!("at duty {}: {e}", fmt_f64(d)))?;
        Ok((o.report.flow_duty - target.flow_duty, o.report))
    };
    let (mut a, mut b) = target.duty_range;
    let (mut fa, ra) = eval(a)?;
    let (mut fb, rb) = eval(b)?;
    let tol = target.tolerance;
    if fa.abs() <= tol {
        return Ok(Found { report: ra, duty: a, evaluations: count.get() });
    }
    if fb.abs() <= tol {
        return Ok(Found { report: rb, duty: b, evaluations: count.get() });
    }
    if fa.signum() == fb.signum() {
        return Err(format!(
            "flow duty {} is not bracketed: flow duty {} at duty {}, {} at duty {}",
            fmt_f64(target.flow_duty),
            fmt_f64(fa + target.flow_duty),
            fmt_f64(a),
            fmt_f64(fb + target.flow_duty),
            fmt_f64(b)
        ));
    }
    let mut best = if fa.abs() < fb.abs() { (a, ra) } else { (b, rb) };
    let (mut c, mut fc) = (a, fa);
    let mut d = b - a;
    let mut e = d;
    while count.get() < target.max_evaluations {
        if fb.signum() == fc.signum() {
            c = a;
            fc = fa;
            d = b - a;
            e = d;
        }
        if fc.abs() < fb.abs() {
            a = b;
            b = c;
            c = a;
            fa = fb;
            fb = fc;
            fc = fa;
        }
        let xtol = 1e-9;
        let m = 0.5 * (c - b);
        if m.abs() <= xtol {
            break;
        }
        if e.abs() >= xtol && fa.abs() > fb.abs() {
            let s = fb / fa;
            let (mut p, mut q);
            if a == c {
                p = 2.0 * m * s;
                q = 1.0 - s;
            } else {
                let qq = fa / fc;
                let r = fb / fc;
                p = s * (2.0 * m * qq * (qq - r) - (b - a) * (r - 1.0));
                q = (qq - 1.0) * (r - 1.0) * (s - 1.0);
            }
            if p > 0.0 {
                q = -q;
            } else {
                p = -p;
            }
            if 2.0 * p < (3.0 * m * q - (xtol * q).abs()).min((e * q).abs()) {
                e = d;
                d = p / q;
            } else {
                d = m;
                e = m;
            }
        } else {
            d = m;
            e = m;
        }
        a = b;
        fa = fb;
        b += if d.abs() > xtol { d } else { xtol.copysign(m) };
        let (f, r) = eval(b)?;
        fb = f;
        if fb.abs() < (best.1.flow_duty - target.flow_duty).abs() {
            best = (b, r);
        }
        if fb.abs() <= tol {
            return Ok(Found { report: r, duty: b, evaluations: count.get() });
        }
    }
    let resid = best.1.flow_duty - target.flow_duty;
    Err(format!(
        "no duty within tolerance {} after {} evaluations (best: duty {}, flow duty off by {})",
        fmt_f64(tol),
        count.get(),
        fmt_f64(best.0),
        fmt_f64(resid)
    ))
}

/// The reference row of a throttling circuit delivering flow fraction `f`, at the core's
/// analytic efficiency ([`throttling_efficiency`], Fig 4.13).
fn throttling_cells(case: &Case, f: f64) -> Vec<(String, String)> {
    let p = &case.params;
    let v_pump = p.pump_flow * p.period;
    let e_pump = (p.load_pressure - p.tank_pressure) * v_pump;
    let n = |k: &str, v: f64| (k.to_string(), fmt_f64(v));
    let eff = throttling_efficiency(f);
    vec![
        n("efficiency", eff),
        n("efficiency_absolute", eff),
        n("efficiency_with_back_flow", eff),
        n("flow_duty", f),
        n("flow_duty_with_back_flow", f),
        n("control_valve_duty", f),
        n("energy_load_j", eff * e_pump),
        n("energy_pump_j", e_pump),
        n("volume_pump_m3", v_pump),
        n("volume_load_m3", f * v_pump),
        n("volume_back_to_load_m3", 0.0),
    ]
}

/// Compute every row of one point: one per circuit, cells in `plan.columns` order.
pub fn compute_point(plan: &Plan, base: &Case, point: usize) -> Vec<Vec<String>> {
    compute_point_until(plan, base, point, &crate::runner::never).unwrap_or_default()
}

/// [`compute_point`] whose runs stop once `stop()` is true: `None` when it was asked (the point
/// may be cut short, so it is dropped, to be run again), else the rows `compute_point` gives.
pub fn compute_point_until(plan: &Plan, base: &Case, point: usize, stop: Stop) -> Option<Vec<Vec<String>>> {
    let Some((sweep, local)) = plan.locate(point) else {
        return Some(Vec::new());
    };
    let case = point_case(base, sweep, local);
    let mut rows = Vec::new();
    for &kind in &sweep.circuits {
        let mut cells: Vec<(String, String)> = vec![
            ("sweep".into(), sweep.name.clone()),
            ("point".into(), point.to_string()),
            ("circuit".into(), kind.name().into()),
        ];
        // the report's cells and the row's status (ok or invalid), or why the row failed
        let mut result: Result<(Vec<(String, String)>, Status), String> = Err(String::new());
        let mut duty_found = None;
        if let Ok(case) = &case {
            let c = with_circuit(case, base, kind);
            result = match (kind.simulated(), &plan.target) {
                // throttling rows are analytic: nothing to check, always ok
                (false, None) => c.validate().map_err(|e| e.to_string()).and_then(|_| {
                    let f = kinematic_control_valve_duty(&c)?;
                    Ok((throttling_cells(&c, f), Status::Ok))
                }),
                (false, Some(t)) => c.validate().map_err(|e| e.to_string()).map(|_| {
                    let mut v = throttling_cells(&c, t.flow_duty);
                    v.push(("target_flow_duty".into(), fmt_f64(t.flow_duty)));
                    v.push(("target_residual".into(), fmt_f64(0.0)));
                    (v, Status::Ok)
                }),
                (true, None) => simulate_with(&c, &mut StopWhen(stop)).map_err(|e| e.to_string()).and_then(|o| {
                    let v = flatten_report(&o.report)?;
                    Ok((v, Status::of_report(&o.report)))
                }),
                // the row is the report at the duty found, judged by that report's validity
                (true, Some(t)) => find_duty(&c, t, stop).and_then(|f| {
                    duty_found = Some(f.duty);
                    let mut v = flatten_report(&f.report)?;
                    v.push(("target_flow_duty".into(), fmt_f64(t.flow_duty)));
                    v.push(("target_evaluations".into(), f.evaluations.to_string()));
                    v.push(("target_residual".into(), fmt_f64(f.report.flow_duty - t.flow_duty)));
                    Ok((v, Status::of_report(&f.report)))
                }),
            };
        }
        let (status, error) = match (&case, &result) {
            (Err(e), _) | (Ok(_), Err(e)) => (Status::Failed, e.replace(['\n', '\r'], " ")),
            (Ok(_), Ok((_, status))) => (*status, String::new()),
        };
        // parameter columns: the case's value in key units
        let value_case = match &case {
            Ok(c) => {
                let mut c = *c;
                if let Some(d) = duty_found {
                    c.params.duty = d;
                }
                Some(c)
            }
            Err(_) => None,
        };
        for col in &plan.columns {
            if let Some(s) = spec(col) {
                let text = match &value_case {
                    // a throttle at the target flow duty has no command duty
                    Some(_) if col == "duty" && plan.target.is_some() && !kind.simulated() => String::new(),
                    Some(c) if col == "duty" && duty_found.is_some() => fmt_f64((s.get)(c) / s.scale),
                    Some(c) => fmt_f64(tidy((s.get)(c) / s.scale)),
                    None => String::new(),
                };
                cells.push((col.clone(), text));
            }
        }
        if let Some(c) = &value_case {
            cells.push((UNLOCK_COLUMN.into(), fmt_f64(tidy(c.params.unlock_distance() * 1e3))));
        }
        cells.push((STATUS_COLUMN.into(), status.name().into()));
        cells.push((ERROR_COLUMN.into(), error));
        if let Ok((v, _)) = result {
            cells.extend(v);
        }
        let row = plan
            .columns
            .iter()
            .map(|col| cells.iter().find(|(k, _)| k == col).map(|(_, v)| v.clone()).unwrap_or_default())
            .collect();
        rows.push(row);
    }
    (!stop()).then_some(rows)
}
