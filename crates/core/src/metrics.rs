//! Per-period metrics: efficiency (Eq 4.1), flow and valve duty, the energy ledger, peaks,
//! unlock and reseat events, and the proper-operation verdict of thesis section 4.1.

use crate::model::{Eval, Model};
use crate::state::State;
use crate::valve::SpoolMotion;

/// Energy per period by mechanism, J. Pressures are measured from the tank line (model-notes),
/// so fluid returned to tank carries no energy. `pump` equals the sum of the others.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Ledger {
    /// Hydraulic energy from the pump, integral (P_switch - P_tank) Q_pump dt.
    pub pump_j: f64,
    /// Delivered to load through the valve load path (numerator of Eq 4.1).
    pub load_j: f64,
    /// Delivered to load from the back volume through the back check valve.
    pub load_via_back_cv_j: f64,
    /// Throttled in the valve load port and load-line check valve.
    pub valve_load_path_j: f64,
    /// Throttled in the valve tank port.
    pub valve_tank_port_j: f64,
    /// Throttled in the two check valves behind the piston.
    pub back_check_valves_j: f64,
    /// Throttled in the lock port (and internal piston port).
    pub lock_port_j: f64,
    /// Dissipated by laminar leakage past the piston.
    pub piston_leakage_j: f64,
    /// Dissipated by viscous friction on the piston.
    pub viscous_friction_j: f64,
    /// Kinetic energy removed by the piston stops.
    pub piston_stops_j: f64,
    /// Change over the period of the energy stored in fluid compression, piston motion and spring.
    pub stored_change_j: f64,
    /// Energy lost where the cavitation clamp held a pressure at the floor.
    pub cavitation_j: f64,
    /// pump - (all the above): what the ledger fails to explain (discretisation).
    pub closure_error_j: f64,
}

/// Why the soft switch does not operate properly (thesis section 4.1).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum Verdict {
    /// Unlocks during the transition to tank, stays off the stop, reseats in the period.
    Proper,
    /// Unlocks before the spool starts moving toward tank (t < t_off + t_d).
    EarlyUnlock,
    /// Unlocks after the tank port has begun to open, or never.
    LateUnlock,
    /// Reaches the maximum displacement x_p,max.
    HitsStop,
    /// Does not reseat before the next period starts.
    NoReseat,
    /// The piston is held (locked or no soft switch): the criteria do not apply.
    NotApplicable,
}

impl Verdict {
    /// The criterion in words.
    pub fn describe(&self) -> &'static str {
        match self {
            Verdict::Proper => "proper operation",
            Verdict::EarlyUnlock => "early unlock (before the spool starts moving toward tank)",
            Verdict::LateUnlock => "late or no unlock (after the tank port began to open)",
            Verdict::HitsStop => "piston hits its stop (x_p,max)",
            Verdict::NoReseat => "piston does not reseat before the next period",
            Verdict::NotApplicable => "piston held: criteria do not apply",
        }
    }

    /// Short name (kebab case), as in JSON.
    pub fn name(&self) -> &'static str {
        match self {
            Verdict::Proper => "proper",
            Verdict::EarlyUnlock => "early-unlock",
            Verdict::LateUnlock => "late-unlock",
            Verdict::HitsStop => "hits-stop",
            Verdict::NoReseat => "no-reseat",
            Verdict::NotApplicable => "not-applicable",
        }
    }
}

/// Each proper-operation criterion that failed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Failures {
    /// Unlocked too early.
    pub early_unlock: bool,
    /// Unlocked too late or never.
    pub late_unlock: bool,
    /// Reached x_p,max.
    pub hits_stop: bool,
    /// Did not reseat within the period.
    pub no_reseat: bool,
}

/// Phases within the period of the four valve events of Fig 4.1, s (None if not seen).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ValveEvents {
    /// t1: the tank port closes.
    pub tank_close_s: Option<f64>,
    /// t2: the load port opens.
    pub load_open_s: Option<f64>,
    /// t3: the load port closes.
    pub load_close_s: Option<f64>,
    /// t4: the tank port opens.
    pub tank_open_s: Option<f64>,
}

/// Everything reported for one period (the last one of a run).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct CycleReport {
    /// Eq 4.1 with tank-referenced pressures: load-path energy over pump energy.
    pub efficiency: f64,
    /// Eq 4.1 with absolute pressures.
    pub efficiency_absolute: f64,
    /// Tank-referenced efficiency counting the back volume's flow to load too.
    pub efficiency_with_back_flow: f64,
    /// Volume through the valve load path over pump volume.
    pub flow_duty: f64,
    /// Flow duty counting the back check valve's flow to load too.
    pub flow_duty_with_back_flow: f64,
    /// Fraction of the period the load port is open (A_l > 0), Fig 4.13's x axis.
    pub control_valve_duty: f64,
    /// Energy to load through the valve per period, J (tank-referenced).
    pub energy_load_j: f64,
    /// Energy from the pump per period, J (tank-referenced).
    pub energy_pump_j: f64,
    /// Energy ledger.
    pub ledger: Ledger,
    /// Closure error over pump energy.
    pub closure_error_fraction: f64,
    /// Pump volume per period, m^3.
    pub volume_pump_m3: f64,
    /// Volume to load through the valve per period, m^3.
    pub volume_load_m3: f64,
    /// Net volume from the back volume to load per period, m^3.
    pub volume_back_to_load_m3: f64,
    /// Peak switched-volume pressure, Pa absolute.
    pub peak_switch_pressure_pa: f64,
    /// Peak back-volume pressure, Pa absolute.
    pub peak_back_pressure_pa: f64,
    /// Maximum piston displacement, m.
    pub max_piston_displacement_m: f64,
    /// Phase within the period of the first unlock (x_p reaching x_unlock), s.
    pub unlock_time_s: Option<f64>,
    /// Unlock phase minus the start of the spool's move to tank (t_off + t_d), wrapped to +-T/2, s.
    pub unlock_relative_s: Option<f64>,
    /// Phase at which the piston is seated again after unlocking (or after its last excursion), s.
    pub reseat_time_s: Option<f64>,
    /// Whether the piston reached x_p,max.
    pub hits_stop: bool,
    /// Steps at which the cavitation clamp acted (the run cavitated if nonzero).
    pub cavitation_steps: u64,
    /// Proper-operation verdict: the first criterion that failed.
    pub verdict: Verdict,
    /// Every criterion that failed.
    pub failures: Failures,
    /// The valve events t1-t4.
    pub valve_events: ValveEvents,
    /// Integral of |Q_lock|^3 dt over the period, m^9/s^2: the loss in an internal port of area
    /// A is rho/2 * this / (Cd A)^2 (Fig 3.7 post-processing).
    pub lock_flow_cubed_integral: f64,
    /// Periods simulated in the run.
    pub periods_simulated: u32,
    /// Whether the period-to-period change fell below the tolerance before the cap.
    pub steady_state_reached: bool,
    /// Steps in the reported period.
    pub period_steps: u64,
    /// Steps in the whole run.
    pub steps: u64,
}

#[derive(Clone, Copy, Debug, PartialEq)]
struct Unlock {
    phase: f64,
    motion: SpoolMotion,
    tank_port_open: bool,
}

/// Sums and events over one period, fed one step at a time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PeriodAccumulator {
    ledger: Ledger,
    pump_abs: f64,
    load_abs: f64,
    v_pump: f64,
    v_load: f64,
    v_back_load: f64,
    fluid_storage: f64,
    mech_start: f64,
    duration: f64,
    load_open_time: f64,
    peak_ps: f64,
    peak_pb: f64,
    max_x: f64,
    hit_stop: bool,
    cavitation: u64,
    steps: u64,
    unlock: Option<Unlock>,
    reseat_after_unlock: Option<f64>,
    last_seat: Option<f64>,
    events: ValveEvents,
    lock_cubed: f64,
}

/// What one step contributes: the state before and after, and the step's own quantities.
#[derive(Clone, Copy, Debug)]
pub struct StepRecord<'a> {
    /// Phase (t mod T) at the end of the step, s.
    pub phase_end: f64,
    /// Step length, s.
    pub dt: f64,
    /// State at the start of the step.
    pub before: &'a State,
    /// State at the end of the step.
    pub after: &'a State,
    /// Areas and flows the step used.
    pub eval: &'a Eval,
    /// Spool motion during the step.
    pub motion: SpoolMotion,
    /// Chamber compliances V/beta_e used.
    pub compliance: (f64, f64),
    /// Unclamped pressure changes.
    pub dp_unclamped: (f64, f64),
    /// Kinetic energy removed by stops.
    pub stop_energy: f64,
    /// Cavitation clamp acted.
    pub clamped: bool,
    /// Whether the load and tank ports were open in the previous step.
    pub prev_open: (bool, bool),
}

/// Kinetic plus spring energy of the piston, J.
pub fn mechanical_energy(model: &Model, y: &State) -> f64 {
    let c = &model.c;
    0.5 * c.piston_mass * y.v_piston * y.v_piston
        + c.preload * y.x_piston
        + 0.5 * c.spring_rate * y.x_piston * y.x_piston
}

impl PeriodAccumulator {
    /// Start a period at state `y`.
    pub fn new(model: &Model, y: &State) -> Self {
        PeriodAccumulator {
            ledger: Ledger::default(),
            pump_abs: 0.0,
            load_abs: 0.0,
            v_pump: 0.0,
            v_load: 0.0,
            v_back_load: 0.0,
            fluid_storage: 0.0,
            mech_start: mechanical_energy(model, y),
            duration: 0.0,
            load_open_time: 0.0,
            peak_ps: y.p_switch,
            peak_pb: y.p_back,
            max_x: y.x_piston,
            hit_stop: false,
            cavitation: 0,
            steps: 0,
            unlock: None,
            reseat_after_unlock: None,
            last_seat: None,
            events: ValveEvents::default(),
            lock_cubed: 0.0,
        }
    }

    /// Add one step.
    #[inline]
    pub fn add(&mut self, model: &Model, r: &StepRecord) {
        let c = &model.c;
        let y = r.before;
        let f = &r.eval.flows;
        let a = &r.eval.areas;
        let dt = r.dt;
        let pt = c.tank_pressure;
        let ps = y.p_switch - pt;
        let pb = y.p_back - pt;
        let pl = c.load_pressure - pt;
        let l = &mut self.ledger;
        l.pump_j += ps * f.pump * dt;
        l.load_j += pl * f.valve_load * dt;
        l.load_via_back_cv_j += pl * f.load_cv * dt;
        l.valve_load_path_j += (ps - pl) * f.valve_load * dt;
        l.valve_tank_port_j += ps * f.valve_tank * dt;
        l.back_check_valves_j += ((pb - pl) * f.load_cv - pb * f.tank_cv) * dt;
        l.lock_port_j += pb * f.lock * dt;
        l.piston_leakage_j += ((ps - pb) * f.leak_front + pb * f.leak_back) * dt;
        l.viscous_friction_j += c.piston_friction * y.v_piston * r.after.v_piston * dt;
        l.piston_stops_j += r.stop_energy;
        let dps = r.after.p_switch - y.p_switch;
        let dpb = r.after.p_back - y.p_back;
        self.fluid_storage += ps * r.compliance.0 * dps + pb * r.compliance.1 * dpb;
        l.cavitation_j +=
            ps * r.compliance.0 * (r.dp_unclamped.0 - dps) + pb * r.compliance.1 * (r.dp_unclamped.1 - dpb);
        self.pump_abs += y.p_switch * f.pump * dt;
        self.load_abs += c.load_pressure * f.valve_load * dt;
        self.v_pump += f.pump * dt;
        self.v_load += f.valve_load * dt;
        self.v_back_load += f.load_cv * dt;
        self.lock_cubed += libm::fabs(f.lock * f.lock * f.lock) * dt;
        self.duration += dt;
        self.steps += 1;
        let load_open = a.load_port > 0.0;
        let tank_open = a.tank_port > 0.0;
        if load_open {
            self.load_open_time += dt;
        }
        let ph = r.phase_end;
        let ev = &mut self.events;
        if r.prev_open.1 && !tank_open && ev.tank_close_s.is_none() {
            ev.tank_close_s = Some(ph);
        }
        if !r.prev_open.0 && load_open && ev.load_open_s.is_none() {
            ev.load_open_s = Some(ph);
        }
        if r.prev_open.0 && !load_open && ev.load_close_s.is_none() {
            ev.load_close_s = Some(ph);
        }
        if !r.prev_open.1 && tank_open && ev.tank_open_s.is_none() {
            ev.tank_open_s = Some(ph);
        }
        let n = r.after;
        if n.p_switch > self.peak_ps {
            self.peak_ps = n.p_switch;
        }
        if n.p_back > self.peak_pb {
            self.peak_pb = n.p_back;
        }
        if n.x_piston > self.max_x {
            self.max_x = n.x_piston;
        }
        if c.piston_hold.is_none() && n.x_piston >= c.max_displacement {
            self.hit_stop = true;
        }
        if r.clamped {
            self.cavitation += 1;
        }
        let xu = c.unlock_distance;
        if self.unlock.is_none() && y.x_piston < xu && n.x_piston >= xu {
            self.unlock = Some(Unlock { phase: ph, motion: r.motion, tank_port_open: tank_open });
        }
        if y.x_piston > 0.0 && n.x_piston <= 0.0 {
            self.last_seat = Some(ph);
            if self.unlock.is_some() && self.reseat_after_unlock.is_none() {
                self.reseat_after_unlock = Some(ph);
            }
        }
    }

    /// Close the period at state `y` and build its report (run-level fields left at zero).
    pub fn finish(&self, model: &Model, y: &State) -> CycleReport {
        let c = &model.c;
        let mut l = self.ledger;
        l.stored_change_j = self.fluid_storage + mechanical_energy(model, y) - self.mech_start;
        l.closure_error_j = l.pump_j
            - (l.load_j
                + l.load_via_back_cv_j
                + l.valve_load_path_j
                + l.valve_tank_port_j
                + l.back_check_valves_j
                + l.lock_port_j
                + l.piston_leakage_j
                + l.viscous_friction_j
                + l.piston_stops_j
                + l.stored_change_j
                + l.cavitation_j);
        let ratio = |a: f64, b: f64| if b != 0.0 { a / b } else { 0.0 };
        let held = c.piston_hold.is_some();
        let reseat = if self.unlock.is_some() { self.reseat_after_unlock } else { self.last_seat };
        let mut failures = Failures::default();
        match self.unlock {
            Some(u) => {
                failures.early_unlock = u.motion != SpoolMotion::TowardTank;
                failures.late_unlock = !failures.early_unlock && u.tank_port_open;
                failures.no_reseat = self.reseat_after_unlock.is_none();
            }
            None => failures.late_unlock = true,
        }
        failures.hits_stop = self.hit_stop;
        let verdict = if held {
            failures = Failures::default();
            Verdict::NotApplicable
        } else if failures.early_unlock {
            Verdict::EarlyUnlock
        } else if failures.late_unlock {
            Verdict::LateUnlock
        } else if failures.hits_stop {
            Verdict::HitsStop
        } else if failures.no_reseat {
            Verdict::NoReseat
        } else {
            Verdict::Proper
        };
        let sched = &c.schedule;
        let unlock_relative_s = self.unlock.map(|u| {
            let mut d = u.phase - (sched.t_off + sched.tank_delay);
            let half = 0.5 * sched.period;
            while d >= half {
                d -= sched.period;
            }
            while d < -half {
                d += sched.period;
            }
            d
        });
        CycleReport {
            efficiency: ratio(l.load_j, l.pump_j),
            efficiency_absolute: ratio(self.load_abs, self.pump_abs),
            efficiency_with_back_flow: ratio(l.load_j + l.load_via_back_cv_j, l.pump_j),
            flow_duty: ratio(self.v_load, self.v_pump),
            flow_duty_with_back_flow: ratio(self.v_load + self.v_back_load, self.v_pump),
            control_valve_duty: ratio(self.load_open_time, self.duration),
            energy_load_j: l.load_j,
            energy_pump_j: l.pump_j,
            ledger: l,
            closure_error_fraction: ratio(l.closure_error_j, l.pump_j),
            volume_pump_m3: self.v_pump,
            volume_load_m3: self.v_load,
            volume_back_to_load_m3: self.v_back_load,
            peak_switch_pressure_pa: self.peak_ps,
            peak_back_pressure_pa: self.peak_pb,
            max_piston_displacement_m: self.max_x,
            unlock_time_s: self.unlock.map(|u| u.phase),
            unlock_relative_s,
            reseat_time_s: reseat,
            hits_stop: self.hit_stop,
            cavitation_steps: self.cavitation,
            verdict,
            failures,
            valve_events: self.events,
            lock_flow_cubed_integral: self.lock_cubed,
            periods_simulated: 0,
            steady_state_reached: false,
            period_steps: self.steps,
            steps: 0,
        }
    }
}

/// Energy lost in an internal piston port of area `area` (Fig 3.7): rho/2 * int |Q|^3 / (Cd A)^2.
pub fn internal_port_loss(report: &CycleReport, density: f64, cd: f64, area: f64) -> f64 {
    let cda = cd * area;
    0.5 * density * report.lock_flow_cubed_integral / (cda * cda)
}

/// The throttling reference: a throttle delivering flow fraction `flow_duty` at load pressure
/// has efficiency equal to that fraction (Fig 4.13).
pub fn throttling_efficiency(flow_duty: f64) -> f64 {
    flow_duty
}
