//! Running one point: build its case, simulate each circuit (or root-find the duty for a target
//! flow duty), giving a typed result per row ([`PointResult`]); [`row_cells`], the writers' one
//! step, turns a result into the row's output cells.

use super::flat::{FlatError, flatten, fmt_f64};
use super::spec::{Plan, SweepDef, Target, set_value, tidy};
use crate::runner::{Stop, StopWhen};
use crate::work::Work;
use softswitch_core::circuit::{Architecture, throttling_efficiency};
use softswitch_core::components::SPOOL;
use softswitch_core::components::load_path::load_port_area;
use softswitch_core::keys::spec;
use softswitch_core::ledger::{Ledger, Line};
use softswitch_core::metrics::{PeriodAccumulator, PeriodReport};
use softswitch_core::simulate::{Clock, simulate_with};
use softswitch_core::valve::spool_step;
use softswitch_core::{Case, Circuit, Model, RunReport};

/// Columns that come before the report's own: identity, axis values, status.
pub const STATUS_COLUMN: &str = "status";
/// Column holding the error message of a failed row.
pub const ERROR_COLUMN: &str = "error";
/// The derived unlock-distance column (sleeve shim + lock-open travel), mm.
pub const UNLOCK_COLUMN: &str = "unlock_distance_mm";
/// With a target flow duty: the slope of flow duty over command duty between the search's last
/// two runs (empty when one run landed), where a later search of the point starts.
pub const SLOPE_COLUMN: &str = "target_slope";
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
    pub fn of_report(report: &RunReport) -> Status {
        if report.valid { Status::Ok } else { Status::Invalid }
    }
}

/// The columns of the ledger lines a report's JSON leaves out when exactly zero (circuits
/// without the component, [`Ledger::OMITTED_WHEN_ZERO`]): columns all the same, 0 in the rows
/// of those circuits.
fn zero_omitted() -> impl Iterator<Item = String> {
    Ledger::OMITTED_WHEN_ZERO.iter().map(|name| format!("ledger.{name}"))
}

/// A report flattened into cells, with the ledger lines its JSON leaves out when zero as 0.
fn flatten_report(report: &RunReport) -> Result<Vec<(String, String)>, String> {
    let mut v = flatten(report).map_err(|e| e.to_string())?;
    for col in zero_omitted() {
        if !v.iter().any(|(k, _)| *k == col) {
            v.push((col, fmt_f64(0.0)));
        }
    }
    Ok(v)
}

/// Names of the flattened `RunReport` fields, in JSON order, without the
/// optional figure groups (see [`optional_columns`]).
pub fn report_columns() -> Vec<String> {
    let case = Case::default();
    match Model::new(&case) {
        Ok(model) => {
            let y = model.initial_state();
            let mut period = PeriodAccumulator::new(&model, &y).finish(&model, &y);
            // every line in its place, those left out when zero included
            for line in Line::ALL {
                *period.ledger.line_mut(line) = 1.0;
            }
            // the run's fields at any value: only the names are read
            let rep = RunReport::unjudged(period);
            flatten(&rep).map(|f| f.into_iter().map(|(k, _)| k).collect()).unwrap_or_default()
        }
        Err(_) => Vec::new(),
    }
}

/// Which of a report's optional figure groups a sweep has columns for: each when its rig option
/// is on in the base case or a sweep or axis turns it on (empty in rows with it off).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Optional {
    /// The instrument model's `as_measured.*` (rig option `instrument`).
    pub as_measured: bool,
    /// The load line's `load_line.*` (rig option `load_line`).
    pub load_line: bool,
    /// The second locking soft switch's `second_switch.*` (its verdict, unlock, reseat, stop and
    /// travel): when a sweep's circuit list holds a circuit with one (`twin`); empty in the rows
    /// of every other circuit.
    pub second_switch: bool,
}

/// Names of the optional figure groups' columns (`as_measured.efficiency`,
/// `load_line.mean_pressure_pa`, ...), in declaration order.
pub fn optional_columns(optional: Optional) -> Vec<String> {
    let names = |v: Result<Vec<(String, String)>, FlatError>, group: &str| -> Vec<String> {
        v.map(|f| f.into_iter().map(|(k, _)| format!("{group}.{k}")).collect()).unwrap_or_default()
    };
    let mut c = Vec::new();
    if optional.as_measured {
        c.extend(names(flatten(&softswitch_core::instrument::AsMeasured::default()), "as_measured"));
    }
    if optional.load_line {
        c.extend(names(flatten(&softswitch_core::metrics::LoadLineReport::default()), "load_line"));
    }
    if optional.second_switch {
        // a report's fields, whatever their values: `None` flattens to an empty cell, not away
        let any = softswitch_core::metrics::SwitchReport {
            verdict: softswitch_core::metrics::Verdict::NotApplicable,
            failures: Default::default(),
            unlock_time_s: None,
            unlock_relative_s: None,
            reseat_time_s: None,
            hits_stop: false,
            max_displacement_m: 0.0,
        };
        c.extend(names(flatten(&any), "second_switch"));
    }
    c
}

/// Every output column of a plan with these axis keys (with the `optional` figure groups).
pub fn columns(axis_keys: &[String], target: bool, optional: Optional) -> Vec<String> {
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
        c.extend(
            ["target_flow_duty", "target_evaluations", "target_residual", SLOPE_COLUMN].iter().map(|s| s.to_string()),
        );
    }
    c.extend(crate::work::COLUMNS.iter().map(|s| s.to_string()));
    c.extend(report_columns());
    c.extend(optional_columns(optional));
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

/// Result of a target-flow-duty search for one circuit ([`find_duty`]).
#[derive(Clone, Debug)]
pub struct Found {
    /// The report of the run at the duty found (its flow duty is within the target's tolerance).
    pub report: RunReport,
    /// The command duty found.
    pub duty: f64,
    /// Runs the search made.
    pub evaluations: u32,
    /// Slope of flow duty over command duty across the crossing cell, between its two runs
    /// (within [`SLOPE_RANGE`]); without a run below the answer (the target reached at the
    /// range's low end), the guess's slope or `None`.
    pub slope: Option<f64>,
}

/// Where a duty search starts: a command duty and the local slope of flow duty over it, as an
/// earlier search of the same point found them ([`find_duty`] starts there).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DutyGuess {
    /// Command duty.
    pub duty: f64,
    /// d(flow duty)/d(duty) there; `None`: 1.
    pub slope: Option<f64>,
}

/// The range a slope estimate is held to: flow duty follows command duty with a slope of order 1
/// (0.8-0.9 where the soft switch operates, measured over the windows of
/// presets/optimize/window.toml); across a change of verdict two runs can give any slope, and a
/// slope out of this range would send the next step too far or nowhere.
pub const SLOPE_RANGE: (f64, f64) = (0.25, 4.0);

/// The flow duty a search aims at: the model's, or with the instrument model on the rig's
/// reading of it (gear meter over Coriolis volume, [`softswitch_core::instrument`]), since
/// section 4.1's measured flow duty is that reading.
pub fn flow_duty_read(period: &PeriodReport) -> f64 {
    period.as_measured.map_or(period.flow_duty, |m| m.flow_duty)
}

/// The command duty whose run gives the target flow duty (as [`flow_duty_read`] reads it),
/// within `target.tolerance`: the **duty of the search grid at which the flow duty crosses the
/// target less half the tolerance** (the search's crossing level: it reaches the level and its
/// grid neighbour below falls short), refined by halving its grid cell where the flow duty jumps
/// across the whole band inside it.
///
/// The answer is a function of the case alone, wherever the search starts: flow duty rises with
/// command duty (slope 0.8-0.9 where the soft switch operates), so on a grid there is one cell
/// whose low end falls short of the crossing level and whose high end reaches it, and every
/// search that finds that cell runs the same duty last (bit for bit the same report). A search
/// that accepted the first run within tolerance could not promise that: flow duty has plateaus
/// and jumps where a verdict changes (docs/optimize.md, "Duty memory"), so several duties lie
/// inside the band. The level sits below the target, not at it, because the steep rise into a
/// plateau crosses it cleanly where a plateau at the target would be crossed back and forth by
/// the solver's noise. Where flow duty is not monotone near the target, searches from different
/// starts may still find different crossings.
///
/// The grid ([`DutyGrid`]) spans `target.duty_range` with steps of at most the tolerance, so
/// the answer's flow duty is within the band unless the slope exceeds 1.5 there. The search
/// starts at `guess` (what an earlier evaluation of a nearby design found for this point), or
/// without one at the duty whose kinematic control valve duty equals the target
/// (the closed-form kinematic valve duty; no simulation). It steps over the grid by secant steps
/// (each at least one grid step, at most 4 times the step before, doubled when a step did not
/// halve the residual, across a plateau or a kink) until two runs straddle the level,
/// then narrows that bracket by interpolation (bisection when interpolation does not halve it)
/// to one grid cell. With memory a search typically takes two runs: the remembered duty and
/// its grid neighbour below.
///
/// `work` counts every run of the search, also when the search fails (a run that errored counts
/// as a simulation with no periods). The error says why a search failed: the target lies
/// outside what the range's ends reach, no duty landed in `target.max_evaluations` runs, or a
/// run errored.
pub fn find_duty(
    case: &Case,
    target: &Target,
    stop: Stop,
    guess: Option<DutyGuess>,
    work: &std::cell::Cell<Work>,
) -> Result<Found, String> {
    let grid = DutyGrid::new(target);
    let tol = target.tolerance;
    // the crossing level: half way down the band, so the answer's residual (edge up to edge +
    // slope x cell) sits inside the band for slopes up to 1.5, centred on the target at slope 1
    let edge = -0.5 * tol;
    let count = std::cell::Cell::new(0u32);
    let eval = |i: u64| -> Result<Run, String> {
        count.set(count.get() + 1);
        let mut c = *case;
        let d = grid.duty(i);
        c.params.duty = d;
        let run = simulate_with(&c, &mut StopWhen(stop));
        let mut w = work.get();
        w.add(run.as_ref().map_or(Work { simulations: 1, ..Work::default() }, Work::of_run));
        work.set(w);
        let o = run.map_err(|e| format!("at duty {}: {e}", fmt_f64(d)))?;
        Ok(Run { at: i, residual: flow_duty_read(&o.report.period) - target.flow_duty, report: o.report })
    };
    let guessed = guess.filter(|g| g.duty.is_finite());
    let start = guessed.map_or_else(|| kinematic_start(case, target), |g| g.duty);
    let mut slope = guessed.and_then(|g| g.slope).filter(|s| s.is_finite()).unwrap_or(1.0);
    slope = slope.clamp(SLOPE_RANGE.0, SLOPE_RANGE.1);
    // the highest run short of the crossing level and the lowest run reaching it
    let (mut short, mut reach): (Option<Run>, Option<Run>) = (None, None);
    let mut at = grid.nearest(start);
    let mut last_step: Option<(i64, bool)> = None; // (grid steps, whether it halved the residual)
    // whether the last runs reached the level, and how many in a row; the bracket's width
    // before the last two runs
    let mut streak = (false, 0u32);
    let mut widths: [Option<u64>; 2] = [None, None];
    loop {
        if count.get() >= target.max_evaluations {
            return Err(no_landing(&grid, target, count.get(), &short, &reach));
        }
        let width = short.as_ref().zip(reach.as_ref()).map(|(s, r)| r.at - s.at);
        let run = eval(at)?;
        streak = match streak {
            (side, n) if side == run.reached(edge) => (side, n + 1),
            _ => (run.reached(edge), 1),
        };
        let from = if run.reached(edge) { reach.replace(run) } else { short.replace(run) };
        match (&short, &reach) {
            (Some(s), Some(r)) if r.at - s.at <= grid.cell() => break,
            (None, Some(r)) if r.at == 0 => break, // reached at the low end of the range
            (Some(s), None) if s.at == grid.last() => return Err(out_of_reach(target, s, true)),
            _ => {}
        }
        at = match (&short, &reach) {
            (Some(s), Some(r)) => {
                // inside the bracket: regula falsi between its ends, with Illinois' weighting (an
                // end kept while the other moved twice or more counts half as much each time, so
                // the interpolation does not creep in from one side across a plateau or kink),
                // on the grid point beyond the crossing it predicts (a good prediction closes the
                // bracket from the other side); a halving when two steps have not halved it
                let cells = (r.at - s.at) / grid.cell();
                let narrowing = (r.at - s.at) as f64;
                let bisect = widths[0].is_some_and(|w| narrowing > 0.5 * w as f64);
                widths = [widths[1], width];
                let (mut gs, mut gr) = (s.residual - edge, r.residual - edge);
                let (last_reached, n) = streak;
                let stale = libm::pow(0.5, f64::from(n.saturating_sub(1)));
                if last_reached {
                    gs *= stale;
                } else {
                    gr *= stale;
                }
                let k = -gs / (gr - gs) * cells as f64;
                let k = if last_reached { libm::floor(k) } else { libm::ceil(k) };
                let k = if bisect || !k.is_finite() { (cells / 2) as f64 } else { k };
                s.at + (k.clamp(1.0, (cells - 1) as f64) as u64) * grid.cell()
            }
            _ => {
                // one side only: a secant step from the run nearest the band's edge toward it
                let run = reach.as_ref().or(short.as_ref()).ok_or("no run")?;
                if let Some(prev) = &from {
                    let s = (run.residual - prev.residual) / (grid.duty(run.at) - grid.duty(prev.at));
                    if s.is_finite() && s > 0.0 {
                        slope = s.clamp(SLOPE_RANGE.0, SLOPE_RANGE.1);
                    }
                    if let Some((ls, _)) = last_step {
                        last_step = Some((ls, (run.residual - edge).abs() <= 0.5 * (prev.residual - edge).abs()));
                    }
                }
                let toward: i64 = if run.reached(edge) { -1 } else { 1 };
                let mut steps = libm::round((edge - run.residual) / slope / grid.step()) as i64;
                if steps.signum() != toward {
                    steps = toward;
                }
                if let Some((ls, halved)) = last_step {
                    if !halved {
                        steps = 2 * ls;
                    }
                    steps = steps.clamp(-4 * ls.abs(), 4 * ls.abs());
                }
                last_step = Some((steps, false));
                let cell = grid.cell() as i64;
                (run.at as i64 + steps * cell).clamp(0, grid.last() as i64) as u64
            }
        };
    }
    // the cell's high end, refined by halving while the flow duty jumps across the band in it
    loop {
        let r = reach.as_ref().ok_or("no run reached")?;
        if r.residual <= tol {
            let slope = short.as_ref().map(|s| {
                let s = (r.residual - s.residual) / (grid.duty(r.at) - grid.duty(s.at));
                s.clamp(SLOPE_RANGE.0, SLOPE_RANGE.1)
            });
            let slope = slope.filter(|s| s.is_finite()).or(guessed.and_then(|g| g.slope));
            let reach = reach.take().ok_or("no run reached")?;
            return Ok(Found { duty: grid.duty(reach.at), report: reach.report, evaluations: count.get(), slope });
        }
        let Some(s) = short.as_ref() else {
            return Err(out_of_reach(target, r, false));
        };
        if r.at - s.at <= 1 || count.get() >= target.max_evaluations {
            return Err(no_landing(&grid, target, count.get(), &short, &reach));
        }
        let run = eval(s.at + (r.at - s.at) / 2)?;
        if run.reached(edge) {
            reach = Some(run);
        } else {
            short = Some(run);
        }
    }
}

/// One run of a duty search: where on the grid, flow duty minus target, the report.
struct Run {
    at: u64,
    residual: f64,
    report: RunReport,
}

impl Run {
    /// Whether the run's flow duty reaches `edge` (residual), the search's crossing level.
    fn reached(&self, edge: f64) -> bool {
        self.residual >= edge
    }
}

/// Halvings of a grid cell a search may make below its grid where the flow duty jumps across
/// the tolerance band: down to about 1e-9 of the range (the old Brent search's floor).
const REFINE_LEVELS: u32 = 30;

/// The duties a search runs at: `a + (b - a) i / 2^(level + REFINE_LEVELS)` over the target's
/// range `a..b`; the search grid proper is every `2^REFINE_LEVELS`-th of them, with
/// `2^level` cells of at most the tolerance. Integer positions make the grid exact: the same
/// position is the same duty bit for bit, from whatever side a search comes.
#[derive(Clone, Copy, Debug)]
pub struct DutyGrid {
    a: f64,
    b: f64,
    level: u32,
}

impl DutyGrid {
    /// The grid of `target`: the fewest halvings of its duty range (at most 22) that make a cell
    /// no wider than the tolerance, so that at a slope up to 1.5 the high end of the crossing
    /// cell is inside the band.
    pub fn new(target: &Target) -> Self {
        let (a, b) = target.duty_range;
        let mut level = 0;
        while level < 22 && (b - a) / (1u64 << level) as f64 > target.tolerance {
            level += 1;
        }
        DutyGrid { a, b, level }
    }

    /// Fine positions per grid cell.
    fn cell(&self) -> u64 {
        1 << REFINE_LEVELS
    }

    /// The position of the range's high end.
    fn last(&self) -> u64 {
        1 << (self.level + REFINE_LEVELS)
    }

    /// The width of a grid cell in duty.
    pub fn step(&self) -> f64 {
        (self.b - self.a) / (1u64 << self.level) as f64
    }

    /// The duty at position `i` (the range's ends exactly at 0 and the last position).
    pub fn duty(&self, i: u64) -> f64 {
        if i >= self.last() { self.b } else { self.a + (self.b - self.a) * (i as f64 / self.last() as f64) }
    }

    /// The grid point nearest duty `d` (clamped to the range), as a position.
    fn nearest(&self, d: f64) -> u64 {
        let cells = (1u64 << self.level) as f64;
        let k = libm::round((d - self.a) / (self.b - self.a) * cells).clamp(0.0, cells);
        (k as u64) << REFINE_LEVELS
    }
}

/// Where a search without memory starts: the duty whose kinematic control valve duty (the
/// flow a throttling valve open as long would pass) equals the target, by bisection of the
/// closed-form duty ([`exact_control_valve_duty`], no simulation); the middle of the range if
/// that cannot be computed. Flow duty runs below it (the soft switch stores and returns flow),
/// which the first secant step corrects.
fn kinematic_start(case: &Case, target: &Target) -> f64 {
    let (mut a, mut b) = target.duty_range;
    let cvd = |d: f64| {
        let mut c = *case;
        c.params.duty = d;
        exact_control_valve_duty(&c)
    };
    // 20 halvings: well inside one grid cell of the default tolerance
    for _ in 0..20 {
        let m = 0.5 * (a + b);
        match cvd(m) {
            Ok(f) if f < target.flow_duty => a = m,
            Ok(_) => b = m,
            Err(_) => return 0.5 * (target.duty_range.0 + target.duty_range.1),
        }
    }
    0.5 * (a + b)
}

/// The error of a search whose target lies beyond an end of the duty range: `run` is the run at
/// that end, the high one (its flow duty only reaches so far) or the low one (already past it).
fn out_of_reach(target: &Target, run: &Run, high: bool) -> String {
    let (end, word) = if high { (target.duty_range.1, "only") } else { (target.duty_range.0, "already") };
    format!(
        "flow duty {} is not bracketed by duty {}..{}: at duty {} the flow duty is {word} {}",
        fmt_f64(target.flow_duty),
        fmt_f64(target.duty_range.0),
        fmt_f64(target.duty_range.1),
        fmt_f64(end),
        fmt_f64(run.residual + target.flow_duty)
    )
}

/// The error of a search that found no duty within tolerance: its runs and the nearest one.
fn no_landing(grid: &DutyGrid, target: &Target, count: u32, short: &Option<Run>, reach: &Option<Run>) -> String {
    let best = [short, reach].into_iter().flatten().min_by(|x, y| x.residual.abs().total_cmp(&y.residual.abs()));
    let (d, off) = best.map_or((f64::NAN, f64::NAN), |r| (grid.duty(r.at), r.residual));
    format!(
        "no duty within tolerance {} after {} evaluations (best: duty {}, flow duty off by {})",
        fmt_f64(target.tolerance),
        count,
        fmt_f64(d),
        fmt_f64(off)
    )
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

/// The figures of a row that ran: a simulated row's report, or a throttling row's flow fraction
/// (its reference figures are analytic, from the core's `throttling_efficiency`).
#[derive(Clone, Debug)]
pub enum Figures {
    /// The report of the run (with a target flow duty, of the run at the duty found).
    Report(Box<RunReport>),
    /// A throttling row (not simulated) delivering this fraction of the pump's flow.
    Throttling(f64),
}

/// What a row's target-flow-duty search gave (its `target_*` cells).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TargetResult {
    /// The flow duty asked for.
    pub flow_duty: f64,
    /// Runs the search made (`None` for a throttling row, which delivers the target exactly).
    pub evaluations: Option<u32>,
    /// Flow duty reached minus the one asked for.
    pub residual: f64,
    /// Slope of flow duty over command duty between the search's last two runs (`None`: one run
    /// landed, or a throttling row), where a later search of the point starts.
    pub slope: Option<f64>,
}

/// The result of one row of a point (one circuit), as the compute step gives it: typed, so
/// only a writer ([`row_cells`], for the journal and the CSV/JSON outputs) turns it into text.
#[derive(Clone, Debug)]
pub struct PointResult {
    /// The point's number in the plan.
    pub point: usize,
    /// The row's circuit.
    pub circuit: Architecture,
    /// The row's case, at the duty found with a target (`None` when the point's case could not
    /// be built: its `set` or axis values are out of range).
    pub case: Option<Case>,
    /// The command duty a target-flow-duty search found.
    pub duty_found: Option<f64>,
    /// Whether the row ran with a valid report, ran with an invalid one, or failed.
    pub status: Status,
    /// Why the row failed (`None` unless `status` is `Failed`).
    pub error: Option<String>,
    /// The runs a simulated row made, a failed one's too (`None` for a throttling row or a case
    /// that could not be built).
    pub work: Option<Work>,
    /// The row's figures (`None` when it failed).
    pub figures: Option<Figures>,
    /// What the target-flow-duty search gave (`None` without a target, or when it failed).
    pub target: Option<TargetResult>,
}

/// The value of parameter column `col` (a key of [`spec`]) of a row, in key units: what its
/// cell shows (`None`: an empty cell, no case or a throttle's command duty at a target), so a
/// typed reader of the row gets the cell's number without the text.
pub fn param_value(plan: &Plan, r: &PointResult, col: &str) -> Option<f64> {
    let s = spec(col)?;
    match &r.case {
        // a throttle at the target flow duty has no command duty
        Some(_) if col == "duty" && plan.target.is_some() && !r.circuit.simulated() => None,
        Some(c) if col == "duty" && r.duty_found.is_some() => Some((s.get)(c) / s.scale),
        Some(c) => Some(tidy((s.get)(c) / s.scale)),
        None => None,
    }
}

/// The cells of a row, in `plan.columns` order: the one place a point's result becomes text
/// (the journal's records and the `points.csv`/`points.json` rows are these cells).
pub fn row_cells(plan: &Plan, r: &PointResult) -> Vec<String> {
    let sweep = plan.locate(r.point).map(|(s, _)| s.name.clone()).unwrap_or_default();
    let mut cells: Vec<(String, String)> = vec![
        ("sweep".into(), sweep),
        ("point".into(), r.point.to_string()),
        ("circuit".into(), r.circuit.name().into()),
    ];
    // parameter columns: the case's value in key units
    for col in &plan.columns {
        if spec(col).is_some() {
            cells.push((col.clone(), param_value(plan, r, col).map(fmt_f64).unwrap_or_default()));
        }
    }
    if let Some(c) = &r.case {
        cells.push((UNLOCK_COLUMN.into(), fmt_f64(tidy(c.params.unlock_distance() * 1e3))));
    }
    cells.push((STATUS_COLUMN.into(), r.status.name().into()));
    cells.push((ERROR_COLUMN.into(), r.error.as_deref().unwrap_or("").replace(['\n', '\r'], " ")));
    if let Some(w) = &r.work {
        cells.extend(w.cells());
    }
    match (&r.figures, &r.case) {
        // the compute step checked that the report flattens
        (Some(Figures::Report(report)), _) => cells.extend(flatten_report(report).unwrap_or_default()),
        (Some(Figures::Throttling(f)), Some(c)) => cells.extend(throttling_cells(c, *f)),
        _ => {}
    }
    if let Some(t) = &r.target {
        cells.push(("target_flow_duty".into(), fmt_f64(t.flow_duty)));
        if let Some(n) = t.evaluations {
            cells.push(("target_evaluations".into(), n.to_string()));
        }
        cells.push(("target_residual".into(), fmt_f64(t.residual)));
        if r.circuit.simulated() {
            cells.push((SLOPE_COLUMN.into(), t.slope.map(fmt_f64).unwrap_or_default()));
        }
    }
    plan.columns
        .iter()
        .map(|col| cells.iter().find(|(k, _)| k == col).map(|(_, v)| v.clone()).unwrap_or_default())
        .collect()
}

/// The rows of a point's results ([`row_cells`] of each).
pub fn rows_of(plan: &Plan, results: &[PointResult]) -> Vec<Vec<String>> {
    results.iter().map(|r| row_cells(plan, r)).collect()
}

/// Compute every row of one point: one result per circuit.
pub fn compute_point(plan: &Plan, base: &Case, point: usize) -> Vec<PointResult> {
    compute_point_until(plan, base, point, &crate::runner::never, None).unwrap_or_default()
}

/// [`compute_point`] whose runs stop once `stop()` is true: `None` when it was asked (the point
/// may be cut short, so it is dropped, to be run again), else the results `compute_point` gives.
/// With a target flow duty, `guess` is where the duty search starts (`None`: the kinematic start);
/// the duty found is the same grid crossing from either where flow duty is monotone ([`find_duty`]).
pub fn compute_point_until(
    plan: &Plan,
    base: &Case,
    point: usize,
    stop: Stop,
    guess: Option<DutyGuess>,
) -> Option<Vec<PointResult>> {
    let Some((sweep, local)) = plan.locate(point) else {
        return Some(Vec::new());
    };
    let case = point_case(base, sweep, local);
    let mut results = Vec::new();
    for &kind in &sweep.circuits {
        // the row's figures, target and status (ok or invalid), or why the row failed
        let mut result: Result<(Figures, Option<TargetResult>, Status), String> = Err(String::new());
        let mut duty_found = None;
        // the runs the row made, kept when it fails
        let work = std::cell::Cell::new(Work::default());
        // a report the row's columns cannot hold fails the row, with why
        let report = |r: RunReport| flatten_report(&r).map(|_| Figures::Report(Box::new(r)));
        if let Ok(case) = &case {
            let c = with_circuit(case, base, kind);
            result = match (kind.simulated(), &plan.target) {
                // throttling rows are analytic: nothing to check, always ok
                (false, None) => c.validate().map_err(|e| e.to_string()).and_then(|_| {
                    let f = kinematic_control_valve_duty(&c)?;
                    Ok((Figures::Throttling(f), None, Status::Ok))
                }),
                (false, Some(t)) => c.validate().map_err(|e| e.to_string()).map(|_| {
                    let target = TargetResult { flow_duty: t.flow_duty, evaluations: None, residual: 0.0, slope: None };
                    (Figures::Throttling(t.flow_duty), Some(target), Status::Ok)
                }),
                (true, None) => simulate_with(&c, &mut StopWhen(stop)).map_err(|e| e.to_string()).and_then(|o| {
                    work.set(Work::of_run(&o));
                    let status = Status::of_report(&o.report);
                    Ok((report(o.report)?, None, status))
                }),
                // the row is the report at the duty found, judged by that report's validity
                (true, Some(t)) => find_duty(&c, t, stop, guess, &work).and_then(|f| {
                    duty_found = Some(f.duty);
                    let target = TargetResult {
                        flow_duty: t.flow_duty,
                        evaluations: Some(f.evaluations),
                        residual: flow_duty_read(&f.report.period) - t.flow_duty,
                        slope: f.slope,
                    };
                    let status = Status::of_report(&f.report);
                    Ok((report(f.report)?, Some(target), status))
                }),
            };
        }
        let (status, error) = match (&case, &result) {
            (Err(e), _) | (Ok(_), Err(e)) => (Status::Failed, Some(e.clone())),
            (Ok(_), Ok((_, _, status))) => (*status, None),
        };
        // the row's case, at the duty found
        let row_case = case.as_ref().ok().map(|c| {
            let mut c = *c;
            if let Some(d) = duty_found {
                c.params.duty = d;
            }
            c
        });
        // every simulated row counts the runs it made, a failed one too (a run that errored
        // before any count: one simulation)
        let work = (kind.simulated() && case.is_ok()).then(|| {
            let w = work.get();
            if w.simulations > 0 { w } else { Work { simulations: 1, ..w } }
        });
        let (figures, target) = match result {
            Ok((f, t, _)) => (Some(f), t),
            Err(_) => (None, None),
        };
        results.push(PointResult {
            point,
            circuit: kind,
            case: row_case,
            duty_found,
            status,
            error,
            work,
            figures,
            target,
        });
    }
    (!stop()).then_some(results)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The baseline preset at flow duty 0.30's neighbourhood, adaptive solver (the search's).
    fn case() -> Case {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../presets/baseline.toml");
        let mut c = softswitch_core::preset::load(&path).unwrap().case;
        c.settings.solver = softswitch_core::Solver::Adaptive;
        c.params.load_pressure = 5.5e6;
        c
    }

    fn target() -> Target {
        Target { flow_duty: 0.30, tolerance: 1e-3, duty_range: (0.05, 0.95), max_evaluations: 40 }
    }

    /// A search and the work it counted.
    fn search(c: &Case, t: &Target, guess: Option<DutyGuess>) -> (Found, Work) {
        let work = std::cell::Cell::new(Work::default());
        let found = find_duty(c, t, &crate::runner::never, guess, &work).unwrap();
        (found, work.get())
    }

    /// Every ledger line has its column, those a report's JSON leaves out when zero too: a row
    /// with the pump's leakage on (a rig option) books it, a row without gives 0, and both fill
    /// the same columns.
    #[test]
    fn a_ledger_line_left_out_when_zero_still_has_its_column() {
        let cols = report_columns();
        for line in zero_omitted() {
            assert!(cols.contains(&line), "{line} is not among {cols:?}");
        }
        let mut c = case();
        c.settings.max_periods = 3;
        let off = flatten_report(&softswitch_core::simulate::simulate(&c).unwrap().report).unwrap();
        c.params.rig.pump_leakage = 1e-12;
        let on = flatten_report(&softswitch_core::simulate::simulate(&c).unwrap().report).unwrap();
        let cell =
            |v: &[(String, String)]| v.iter().find(|(k, _)| k == "ledger.pump_leakage_j").map(|(_, x)| x.clone());
        assert_eq!(cell(&off).as_deref(), Some(fmt_f64(0.0).as_str()));
        let j: f64 = cell(&on).unwrap().parse().unwrap();
        assert!(j > 0.0, "leakage booked {j} J");
        let keys = |v: &[(String, String)]| v.iter().map(|(k, _)| k.clone()).collect::<std::collections::BTreeSet<_>>();
        assert_eq!(keys(&off), keys(&on));
    }

    /// The instrument model's and the load line's figures are columns when asked for, and a row
    /// with the option on fills every one of them with the report's figures; without it the
    /// columns are absent.
    #[test]
    fn optional_figures_have_columns_when_their_option_is_on() {
        let plain = columns(&[], false, Optional::default());
        assert!(!plain.iter().any(|c| c.starts_with("as_measured.") || c.starts_with("load_line.")), "{plain:?}");
        let cols = columns(&[], false, Optional { as_measured: true, ..Optional::default() });
        let am = optional_columns(Optional { as_measured: true, ..Optional::default() });
        assert!(am.iter().any(|c| c == "as_measured.efficiency") && am.len() == 8, "{am:?}");
        assert!(am.iter().all(|c| cols.contains(c)));
        let mut c = case();
        c.settings.max_periods = 3;
        c.params.rig.instrument.enabled = true;
        let report = softswitch_core::simulate::simulate(&c).unwrap().report;
        let cells = flatten_report(&report).unwrap();
        let cell = |k: &str| cells.iter().find(|(n, _)| n == k).map(|(_, v)| v.parse::<f64>().unwrap());
        let m = report.period.as_measured.unwrap();
        assert_eq!(cell("as_measured.efficiency"), Some(m.efficiency));
        assert_eq!(cell("as_measured.pressure_spike_pa"), Some(m.pressure_spike_pa));
        assert!(am.iter().all(|k| cell(k).is_some()), "a column without its cell: {cells:?}");
        let ll = optional_columns(Optional { load_line: true, ..Optional::default() });
        assert!(ll.iter().any(|c| c == "load_line.mean_pressure_pa") && ll.len() == 5, "{ll:?}");
        c.params.rig.instrument.enabled = false;
        c.params.rig.load_line.enabled = true;
        let report = softswitch_core::simulate::simulate(&c).unwrap().report;
        let cells = flatten_report(&report).unwrap();
        let cell = |k: &str| cells.iter().find(|(n, _)| n == k).map(|(_, v)| v.parse::<f64>().unwrap());
        assert_eq!(cell("load_line.mean_pressure_pa"), Some(report.period.load_line.unwrap().mean_pressure_pa));
        assert!(ll.iter().all(|k| cell(k).is_some()), "a column without its cell: {cells:?}");
        assert!(cell("as_measured.efficiency").is_none());
    }

    /// A circuit with a second locking switch brings that switch's columns: the twin's row fills
    /// every one with its second switch's figures, and a plan without such a circuit has none.
    #[test]
    fn a_second_switch_has_columns_of_its_own() {
        let plain = columns(&[], false, Optional::default());
        assert!(!plain.iter().any(|c| c.starts_with("second_switch.")), "{plain:?}");
        let s2 = optional_columns(Optional { second_switch: true, ..Optional::default() });
        assert!(s2.iter().any(|c| c == "second_switch.verdict") && s2.len() == 10, "{s2:?}");
        let mut c = case();
        c.circuit = softswitch_core::Circuit::Twin;
        c.settings.max_periods = 3;
        let report = softswitch_core::simulate::simulate(&c).unwrap().report;
        let cells = flatten_report(&report).unwrap();
        let cell = |k: &str| cells.iter().find(|(n, _)| n == k).map(|(_, v)| v.clone());
        let second = report.period.second_switch.unwrap();
        assert_eq!(cell("second_switch.max_displacement_m"), Some(fmt_f64(second.max_displacement_m)));
        assert_eq!(cell("second_switch.verdict").as_deref(), Some(second.verdict.name()));
        assert!(s2.iter().all(|k| cell(k).is_some()), "a column without its cell: {cells:?}");
    }

    /// With the instrument model on, a search lands the rig's reading of the flow duty (section
    /// 4.1's measured figure), not the model's own, which the meters read differently.
    #[test]
    fn a_search_with_the_instrument_on_lands_the_reading() {
        let mut c = case();
        c.params.rig.instrument.enabled = true;
        let t = Target { tolerance: 2e-5, ..target() };
        let (f, _) = search(&c, &t, None);
        let m = f.report.period.as_measured.unwrap();
        assert!((m.flow_duty - 0.30).abs() <= t.tolerance, "read {} model {}", m.flow_duty, f.report.period.flow_duty);
        assert!(
            (f.report.period.flow_duty - 0.30).abs() > t.tolerance,
            "the meters read the model's {}",
            f.report.period.flow_duty
        );
    }

    /// A search that fails still counts its runs: a flow duty no duty reaches is refused once
    /// the search has run the range's high end, and every run is counted with its periods.
    #[test]
    fn a_failed_search_counts_its_runs() {
        let (c, mut t) = (case(), target());
        t.flow_duty = 0.99;
        let work = std::cell::Cell::new(Work::default());
        let e = find_duty(&c, &t, &crate::runner::never, None, &work).expect_err("0.99 is out of reach");
        assert!(e.contains("not bracketed") && e.contains("at duty 0.95"), "{e}");
        let w = work.get();
        assert!(w.simulations >= 1, "{w:?}");
        assert!(w.periods >= 2 * w.simulations, "{w:?}");
    }

    /// A target below what the range's low end delivers is refused once the search has run
    /// that end, and a search cut short by its run cap says so with its nearest run.
    #[test]
    fn a_target_out_of_reach_or_a_spent_cap_is_an_error() {
        let c = case();
        // below any flow duty (flow duty is at least 0)
        let low = Target { flow_duty: -0.5, ..target() };
        let work = std::cell::Cell::new(Work::default());
        let e = find_duty(&c, &low, &crate::runner::never, None, &work).expect_err("-0.5 is below duty 0.05's");
        assert!(e.contains("not bracketed") && e.contains("already"), "{e}");
        let capped = Target { max_evaluations: 2, ..target() };
        let work = std::cell::Cell::new(Work::default());
        let e = find_duty(&c, &capped, &crate::runner::never, None, &work).expect_err("two runs cannot pin the cell");
        assert!(e.contains("no duty within tolerance") && e.contains("after 2 evaluations"), "{e}");
        assert_eq!(work.get().simulations, 2);
    }

    /// The grid: cells of at most the tolerance, exact ends, the nearest point of a duty.
    #[test]
    fn the_grid_has_cells_of_at_most_the_tolerance_and_exact_ends() {
        for tol in [1e-3, 5e-4, 2e-5] {
            let g = DutyGrid::new(&Target { tolerance: tol, ..target() });
            assert!(g.step() <= tol && 2.0 * g.step() > tol, "{tol}: {}", g.step());
            assert_eq!(g.duty(0), 0.05);
            assert_eq!(g.duty(g.last()), 0.95);
            let i = g.nearest(0.6);
            assert!((g.duty(i) - 0.6).abs() <= 0.5 * g.step() + 1e-15, "{}", g.duty(i));
            assert_eq!(g.nearest(2.0), g.last());
            assert_eq!(g.nearest(-1.0), 0);
        }
    }

    /// The answer is a function of the case alone: searches from memory at the answer, off it
    /// by 0.02 and 0.1 either way, at either end of the range and with no memory all land on the
    /// same grid duty with the same report, bit for bit; memory at the answer takes at most two
    /// runs. The case (baseline at 5.5 MPa) has the plateau at flow duty 0.2917 below the target
    /// that made the old first-within-tolerance search depend on its start.
    #[test]
    fn every_start_lands_on_the_same_duty() {
        let (c, t) = (case(), target());
        let (cold, _) = search(&c, &t, None);
        assert!((cold.report.period.flow_duty - t.flow_duty).abs() <= t.tolerance);
        assert!(cold.report.period.flow_duty >= t.flow_duty - 0.5 * t.tolerance, "{}", cold.report.period.flow_duty);
        let slope = cold.slope.expect("a cold search makes more than one run");
        assert!((SLOPE_RANGE.0..=SLOPE_RANGE.1).contains(&slope), "{slope}");
        let json = |f: &Found| serde_json::to_string(&f.report).unwrap();
        let (same, _) = search(&c, &t, Some(DutyGuess { duty: cold.duty, slope: Some(slope) }));
        assert!(same.evaluations <= 2, "memory at the answer: {} runs", same.evaluations);
        for d in [cold.duty - 0.1, cold.duty - 0.02, cold.duty + 0.02, cold.duty + 0.1, 0.05, 0.95] {
            let (f, work) = search(&c, &t, Some(DutyGuess { duty: d, slope: Some(slope) }));
            assert_eq!(f.duty.to_bits(), cold.duty.to_bits(), "from {d}: {} vs {}", f.duty, cold.duty);
            assert_eq!(json(&f), json(&cold), "from {d}");
            assert_eq!(work.simulations, u64::from(f.evaluations));
        }
        // one grid step below the answer the flow duty falls short of the crossing level
        let mut below = c;
        below.params.duty = cold.duty - DutyGrid::new(&t).step();
        let r = softswitch_core::simulate::simulate(&below).unwrap().report;
        assert!(
            r.period.flow_duty < t.flow_duty - 0.5 * t.tolerance,
            "{} at {}",
            r.period.flow_duty,
            below.params.duty
        );
    }
}
