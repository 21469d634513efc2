//! Decimated traces of a run: an [`Observer`] that keeps the last periods at a fixed interval.

use std::collections::VecDeque;
use std::vec::Vec;

use crate::circuit::Components;
use crate::components::{SPOOL, node_slot};
use crate::simulate::{Observer, Sample};

/// One trace row, SI units (columns listed in [`TraceRow::COLUMNS`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct TraceRow {
    /// Time since the start of the run, s.
    pub t: f64,
    /// Phase within the period, s.
    pub phase: f64,
    /// Zero-based period index.
    pub period: u32,
    /// Load command on (1) or off (0).
    pub command: f64,
    /// Spool position, m.
    pub spool: f64,
    /// Valve load port area, m^2.
    pub area_load: f64,
    /// Valve tank port area, m^2.
    pub area_tank: f64,
    /// Lock port area, m^2.
    pub area_lock: f64,
    /// Switched-volume pressure, Pa.
    pub p_switch: f64,
    /// Back-volume pressure, Pa.
    pub p_back: f64,
    /// Pump flow, m^3/s.
    pub q_pump: f64,
    /// Valve load-path flow, m^3/s.
    pub q_valve_load: f64,
    /// Valve tank-port flow, m^3/s.
    pub q_valve_tank: f64,
    /// Back-to-load check valve flow, m^3/s.
    pub q_load_cv: f64,
    /// Tank-to-back check valve flow, m^3/s.
    pub q_tank_cv: f64,
    /// Lock port flow, m^3/s.
    pub q_lock: f64,
    /// Front leakage, m^3/s.
    pub q_leak_front: f64,
    /// Back leakage, m^3/s.
    pub q_leak_back: f64,
    /// Piston displacement, m.
    pub x_piston: f64,
    /// Piston velocity, m/s.
    pub v_piston: f64,
    /// Load check valve disc lift, m.
    pub x_load_cv: f64,
    /// Tank check valve disc lift, m.
    pub x_tank_cv: f64,
    /// Passive soft switch piston displacement, m.
    pub x_passive: f64,
    /// Passive soft switch piston velocity, m/s.
    pub v_passive: f64,
    /// Relief valve flow, m^3/s.
    pub q_relief: f64,
    /// Accumulator (oil side) pressure, Pa.
    pub p_accumulator: f64,
    /// Accumulator inlet flow (switched volume into the accumulator), m^3/s.
    pub q_accumulator: f64,
    /// Load-line pressure, Pa (rig option `load_line`).
    pub p_load_line: f64,
    /// Load relief valve flow (load line to tank), m^3/s (rig option `load_line`).
    pub q_load_relief: f64,
    /// Second soft switch piston displacement, m (circuit `twin`).
    pub x_piston2: f64,
    /// Second soft switch piston velocity, m/s (circuit `twin`).
    pub v_piston2: f64,
    /// Second soft switch back-volume pressure, Pa (circuit `twin`).
    pub p_back2: f64,
    /// Second soft switch lock port flow, m^3/s (circuit `twin`).
    pub q_lock2: f64,
}

/// Number of trace columns (every circuit's; [`TraceRow::columns_for`] picks a circuit's).
pub const TRACE_COLUMNS: usize = 33;

/// Which component a trace column belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum ColumnOf {
    /// Every circuit has it.
    Always,
    /// Only circuits with a moving passive piston.
    Passive,
    /// Only circuits with a relief valve.
    Relief,
    /// Only circuits with an accumulator.
    Accumulator,
    /// Only runs with the rig's load line (rig option `load_line`).
    LoadLine,
    /// Only circuits with a second locking soft switch (`twin`).
    Switch2,
}

const COLUMN_OF: [ColumnOf; TRACE_COLUMNS] = {
    let mut a = [ColumnOf::Always; TRACE_COLUMNS];
    a[22] = ColumnOf::Passive;
    a[23] = ColumnOf::Passive;
    a[24] = ColumnOf::Relief;
    a[25] = ColumnOf::Accumulator;
    a[26] = ColumnOf::Accumulator;
    a[27] = ColumnOf::LoadLine;
    a[28] = ColumnOf::LoadLine;
    a[29] = ColumnOf::Switch2;
    a[30] = ColumnOf::Switch2;
    a[31] = ColumnOf::Switch2;
    a[32] = ColumnOf::Switch2;
    a
};

impl TraceRow {
    /// Column names with units, in the order of [`TraceRow::values`].
    pub const COLUMNS: [&'static str; TRACE_COLUMNS] = [
        "t_s",
        "phase_s",
        "period",
        "command",
        "spool_m",
        "area_load_m2",
        "area_tank_m2",
        "area_lock_m2",
        "p_switch_pa",
        "p_back_pa",
        "q_pump_m3s",
        "q_valve_load_m3s",
        "q_valve_tank_m3s",
        "q_load_cv_m3s",
        "q_tank_cv_m3s",
        "q_lock_m3s",
        "q_leak_front_m3s",
        "q_leak_back_m3s",
        "x_piston_m",
        "v_piston_ms",
        "x_load_cv_m",
        "x_tank_cv_m",
        "x_passive_m",
        "v_passive_ms",
        "q_relief_m3s",
        "p_accumulator_pa",
        "q_accumulator_m3s",
        "p_load_line_pa",
        "q_load_relief_m3s",
        "x_piston2_m",
        "v_piston2_ms",
        "p_back2_pa",
        "q_lock2_m3s",
    ];

    /// What each column of [`TraceRow::COLUMNS`] holds, with its unit (for tables and bindings).
    pub const DOCS: [&'static str; TRACE_COLUMNS] = [
        "Time since the start of the run, s",
        "Phase within the period, s",
        "Zero-based period index",
        "Load command on (1) or off (0)",
        "Spool position (0 = load port fully open), m",
        "Valve load port area, m^2",
        "Valve tank port area, m^2",
        "Lock port area, m^2",
        "Switched-volume pressure (absolute), Pa",
        "Back-volume pressure (absolute), Pa",
        "Pump flow, m^3/s",
        "Valve load-path flow (switched volume to load), m^3/s",
        "Valve tank-port flow (switched volume to tank), m^3/s",
        "Back-to-load check valve flow, m^3/s",
        "Tank-to-back check valve flow, m^3/s",
        "Lock port flow (back volume to tank), m^3/s",
        "Front leakage (switched to back volume), m^3/s",
        "Back leakage (back volume to tank), m^3/s",
        "Piston displacement, m",
        "Piston velocity, m/s",
        "Load check valve disc lift, m",
        "Tank check valve disc lift, m",
        "Passive soft switch piston displacement, m",
        "Passive soft switch piston velocity, m/s",
        "Relief valve flow (switched volume to tank), m^3/s",
        "Accumulator oil-side pressure (absolute), Pa",
        "Accumulator inlet flow (switched volume into the accumulator), m^3/s",
        "Load-line pressure (absolute; rig option load_line), Pa",
        "Load relief valve flow (load line to tank; rig option load_line), m^3/s",
        "Second soft switch piston displacement (circuit twin), m",
        "Second soft switch piston velocity (circuit twin), m/s",
        "Second soft switch back-volume pressure (absolute; circuit twin), Pa",
        "Second soft switch lock port flow (its back volume to tank; circuit twin), m^3/s",
    ];

    /// The indices into [`TraceRow::COLUMNS`] of the columns a circuit has: every column of a
    /// component the circuit lacks is left out (the thesis circuits keep their 22 columns), and
    /// so are the load line's (see [`TraceRow::columns_for_case`]). From the circuit's
    /// [`Components`] table, for a front end without a model (the browser's column list); the
    /// same as [`TraceRow::columns_of`] of any model of the circuit (a test checks it).
    pub fn columns_for(c: &Components) -> Vec<usize> {
        Self::columns_with(c, false)
    }

    /// The columns of a case: those of the components its model holds ([`TraceRow::columns_of`]),
    /// the load line's among them when its rig option `load_line` is on. A case whose model
    /// cannot be built (it has no trace) gets its circuit's table's.
    pub fn columns_for_case(case: &crate::params::Case) -> Vec<usize> {
        match crate::model::Model::new(case) {
            Ok(model) => Self::columns_of(&model),
            Err(_) => Self::columns_with(&case.circuit.components(), case.params.rig.load_line.enabled),
        }
    }

    /// The columns of the components a model's system holds: a column is kept when the
    /// instance it reads is in the list ([`crate::circuit::Roles`]).
    pub fn columns_of(model: &crate::model::Model) -> Vec<usize> {
        let r = &model.c.roles;
        let sys = model.system();
        let moving = |b: Option<usize>| b.is_some_and(|b| sys.bodies[b].is_free());
        (0..TRACE_COLUMNS)
            .filter(|&i| match COLUMN_OF[i] {
                ColumnOf::Always => true,
                ColumnOf::Passive => moving(r.passive),
                ColumnOf::Relief => r.relief.is_some(),
                ColumnOf::Accumulator => r.accumulator.is_some(),
                ColumnOf::LoadLine => r.load_line.is_some(),
                ColumnOf::Switch2 => r.piston2.is_some(),
            })
            .collect()
    }

    fn columns_with(c: &Components, load_line: bool) -> Vec<usize> {
        (0..TRACE_COLUMNS)
            .filter(|&i| match COLUMN_OF[i] {
                ColumnOf::Always => true,
                ColumnOf::Passive => c.passive_piston.is_free(),
                ColumnOf::Relief => c.relief_valve,
                ColumnOf::Accumulator => c.accumulator,
                ColumnOf::LoadLine => load_line,
                ColumnOf::Switch2 => c.second_switch,
            })
            .collect()
    }

    /// The names of [`TraceRow::columns_for`]'s columns.
    pub fn column_names_for(c: &Components) -> Vec<&'static str> {
        Self::columns_for(c).into_iter().map(|i| Self::COLUMNS[i]).collect()
    }

    /// The values in the order of [`TraceRow::COLUMNS`].
    pub fn values(&self) -> [f64; TRACE_COLUMNS] {
        [
            self.t,
            self.phase,
            self.period as f64,
            self.command,
            self.spool,
            self.area_load,
            self.area_tank,
            self.area_lock,
            self.p_switch,
            self.p_back,
            self.q_pump,
            self.q_valve_load,
            self.q_valve_tank,
            self.q_load_cv,
            self.q_tank_cv,
            self.q_lock,
            self.q_leak_front,
            self.q_leak_back,
            self.x_piston,
            self.v_piston,
            self.x_load_cv,
            self.x_tank_cv,
            self.x_passive,
            self.v_passive,
            self.q_relief,
            self.p_accumulator,
            self.q_accumulator,
            self.p_load_line,
            self.q_load_relief,
            self.x_piston2,
            self.v_piston2,
            self.p_back2,
            self.q_lock2,
        ]
    }

    /// Build a row from an observed sample: the columns of the parts each role names
    /// ([`crate::circuit::Roles`]: the valve, the pump, the first soft switch and the second's piston,
    /// back volume and lock port), 0 where the circuit lacks one.
    pub fn from_sample(s: &Sample) -> Self {
        let model = s.model;
        let (y, a, f) = (&s.state.y, &s.eval.areas, &s.eval.flows);
        let sys = model.system();
        let r = &model.c.roles;
        let area = |i: Option<usize>| i.map_or(0.0, |i| a[i]);
        let flow = |i: Option<usize>| i.map_or(0.0, |i| f[i]);
        let x = |b: Option<usize>| b.map_or(0.0, |b| y[sys.body_slot(b)]);
        let v = |b: Option<usize>| b.map_or(0.0, |b| y[sys.body_slot(b) + 1]);
        let (load_cv, load_disc) = (r.load_cv.map(|p| p.0), r.load_cv.map(|p| p.1));
        let (tank_cv, tank_disc) = (r.tank_cv.map(|p| p.0), r.tank_cv.map(|p| p.1));
        TraceRow {
            t: s.t,
            phase: s.phase,
            period: s.period,
            command: if s.load_command { 1.0 } else { 0.0 },
            spool: y[SPOOL],
            area_load: a[r.load_path],
            area_tank: a[r.tank_port],
            area_lock: area(r.lock_port),
            p_switch: y[node_slot(0)],
            p_back: r.back.map_or(0.0, |n| y[node_slot(n)]),
            q_pump: f[r.pump],
            q_valve_load: f[r.load_path],
            q_valve_tank: f[r.tank_port],
            q_load_cv: flow(load_cv),
            q_tank_cv: flow(tank_cv),
            q_lock: flow(r.lock_port),
            q_leak_front: flow(r.front_gap),
            q_leak_back: flow(r.back_gap),
            x_piston: x(r.piston),
            v_piston: v(r.piston),
            x_load_cv: x(load_disc),
            x_tank_cv: x(tank_disc),
            x_passive: x(r.passive),
            v_passive: v(r.passive),
            q_relief: flow(r.relief),
            p_accumulator: r.accumulator.map_or(0.0, |n| y[node_slot(n)]),
            q_accumulator: flow(r.accumulator_inlet),
            p_load_line: r.load_line.map_or(0.0, |n| y[node_slot(n)]),
            q_load_relief: flow(r.load_relief),
            x_piston2: x(r.piston2),
            v_piston2: v(r.piston2),
            p_back2: r.back2.map_or(0.0, |n| y[node_slot(n)]),
            q_lock2: flow(r.lock_port2),
        }
    }
}

/// Records a row every `interval` seconds of simulated time and keeps the last `keep` periods.
#[derive(Clone, Debug)]
pub struct TraceRecorder {
    interval: f64,
    keep: usize,
    next: f64,
    periods: VecDeque<Vec<TraceRow>>,
    current: Vec<TraceRow>,
}

impl TraceRecorder {
    /// A recorder sampling every `interval` s (e.g. 1e-5) and keeping the last `keep` periods.
    pub fn new(interval: f64, keep: usize) -> Self {
        TraceRecorder { interval, keep: keep.max(1), next: 0.0, periods: VecDeque::new(), current: Vec::new() }
    }

    /// The rows of the kept periods, oldest first.
    pub fn rows(&self) -> Vec<TraceRow> {
        self.periods.iter().flatten().chain(self.current.iter()).copied().collect()
    }
}

impl Observer for TraceRecorder {
    fn observe(&mut self, s: &Sample) {
        // 1e-9 of a sample interval absorbs rounding of n*dt against k*interval.
        if s.t + 1e-9 * self.interval >= self.next {
            self.current.push(TraceRow::from_sample(s));
            self.next = (libm::floor(s.t / self.interval + 1e-9) + 1.0) * self.interval;
        }
    }

    /// The adaptive solver samples its dense output at the recorder's interval (the thesis
    /// solver's steps are decimated to it).
    fn sample_interval(&self) -> Option<f64> {
        Some(self.interval)
    }

    fn period_done(&mut self, _period: u32, _report: &crate::report::RunReport) {
        self.periods.push_back(core::mem::take(&mut self.current));
        while self.periods.len() > self.keep {
            self.periods.pop_front();
        }
    }
}
