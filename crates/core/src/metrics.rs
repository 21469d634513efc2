//! Per-period metrics: efficiency (Eq 4.1), flow and valve duty, the energy ledger, peaks,
//! unlock and reseat events, and the proper-operation verdict of thesis section 4.1.

use crate::model::{Eval, Flows, Model};
use crate::state::State;
use crate::steady::SteadyState;
use crate::validity::Warnings;
use crate::valve::{Schedule, SpoolMotion};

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
    /// Dissipated by viscous friction on the pistons (locking and passive).
    pub viscous_friction_j: f64,
    /// Kinetic energy removed by the piston stops (locking and passive).
    pub piston_stops_j: f64,
    /// Throttled in the relief valve (circuit `relief`).
    pub relief_valve_j: f64,
    /// Change over the period of the energy stored in fluid compression, the pistons' motion and
    /// springs.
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
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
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
    /// Maximum passive soft switch piston displacement, m (0 without one).
    pub max_passive_displacement_m: f64,
    /// Whether the passive soft switch piston reached its stroke (it then stops absorbing flow).
    pub passive_hits_stop: bool,
    /// Phase within the period of the first unlock (x_p reaching x_unlock), s.
    pub unlock_time_s: Option<f64>,
    /// Unlock time minus the start of the spool's move to tank (t_off + t_d) of the same
    /// command cycle ([`unlock_relative`]), s: negative is early.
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
    /// Whether the run reached cyclic steady state before the period cap (every criterion of
    /// [`Self::steady_state`] held).
    pub steady_state_reached: bool,
    /// The steady-state test of this period: each criterion's change, tolerance and verdict.
    pub steady_state: SteadyState,
    /// Whether every validity check passed ([`crate::validity`]): a report that is not valid
    /// must not be used as a result.
    pub valid: bool,
    /// The validity checks that failed.
    pub warnings: Warnings,
    /// The thesis solver's estimated error of efficiency and flow duty (the larger), from its
    /// step-halving check (None for the adaptive solver).
    pub euler_step_error: Option<f64>,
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
    max_passive: f64,
    passive_hit_stop: bool,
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

/// What [`PeriodAccumulator::track`] needs of one step.
#[derive(Clone, Copy, Debug)]
struct Track<'a> {
    phase_end: f64,
    event_phase: f64,
    dt: f64,
    before: &'a State,
    after: &'a State,
    motion: SpoolMotion,
    load_open: bool,
    tank_open: bool,
    prev_open: (bool, bool),
    clamped: bool,
}

/// Integrals over a span of time of the quantities the report needs (SI: J, m^3, m^9/s^2).
/// Pressures in the energies are measured from the tank line unless named `_abs_`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Integrals {
    /// (P_switch - P_tank) Q_pump.
    pub pump_j: f64,
    /// (P_load - P_tank) Q_HSV,l (numerator of Eq 4.1).
    pub load_j: f64,
    /// (P_load - P_tank) Q_l through the back check valve.
    pub load_via_back_cv_j: f64,
    /// (P_switch - P_load) Q_HSV,l.
    pub valve_load_path_j: f64,
    /// (P_switch - P_tank) Q_HSV,t.
    pub valve_tank_port_j: f64,
    /// (P_back - P_load) Q_l - (P_back - P_tank) Q_t.
    pub back_check_valves_j: f64,
    /// (P_back - P_tank) Q_lock.
    pub lock_port_j: f64,
    /// (P_switch - P_back) Q_leak,f + (P_back - P_tank) Q_leak,b.
    pub piston_leakage_j: f64,
    /// c v_p^2 (viscous friction on the pistons).
    pub viscous_friction_j: f64,
    /// (P_switch - P_tank) Q_relief.
    pub relief_valve_j: f64,
    /// sum over chambers of (P - P_tank) V/beta_e dP/dt: the change of stored fluid energy.
    pub fluid_storage_j: f64,
    /// sum over clamped chambers of (P - P_tank) Q_net: the energy the cavitation clamp removes.
    pub cavitation_j: f64,
    /// P_switch Q_pump (absolute pressure).
    pub pump_abs_j: f64,
    /// P_load Q_HSV,l (absolute pressure).
    pub load_abs_j: f64,
    /// Q_pump.
    pub volume_pump_m3: f64,
    /// Q_HSV,l.
    pub volume_load_m3: f64,
    /// Q_l through the back check valve.
    pub volume_back_load_m3: f64,
    /// |Q_lock|^3.
    pub lock_flow_cubed: f64,
}

impl Integrals {
    /// Eqs 4.1 and 2.12-2.25 as power terms: the integrands at one instant, from the state, its
    /// flows, the chambers' net inflows and whether each pressure is held by the cavitation clamp.
    #[inline]
    pub fn rates(model: &Model, y: &State, f: &Flows, net_inflow: (f64, f64), clamped: (bool, bool)) -> Self {
        let c = &model.c;
        let pt = c.tank_pressure;
        let ps = y.p_switch - pt;
        let pb = y.p_back - pt;
        let pl = c.load_pressure - pt;
        let (qs, qb) = net_inflow;
        let store_s = if clamped.0 { 0.0 } else { ps * qs };
        let store_b = if clamped.1 { 0.0 } else { pb * qb };
        let cav_s = if clamped.0 { ps * qs } else { 0.0 };
        let cav_b = if clamped.1 { pb * qb } else { 0.0 };
        Integrals {
            pump_j: ps * f.pump,
            load_j: pl * f.valve_load,
            load_via_back_cv_j: pl * f.load_cv,
            valve_load_path_j: (ps - pl) * f.valve_load,
            valve_tank_port_j: ps * f.valve_tank,
            back_check_valves_j: (pb - pl) * f.load_cv - pb * f.tank_cv,
            lock_port_j: pb * f.lock,
            piston_leakage_j: (ps - pb) * f.leak_front + pb * f.leak_back,
            viscous_friction_j: c.piston_friction * y.v_piston * y.v_piston
                + c.passive_friction * y.v_passive * y.v_passive,
            relief_valve_j: ps * f.relief,
            fluid_storage_j: store_s + store_b,
            cavitation_j: cav_s + cav_b,
            pump_abs_j: y.p_switch * f.pump,
            load_abs_j: c.load_pressure * f.valve_load,
            volume_pump_m3: f.pump,
            volume_load_m3: f.valve_load,
            volume_back_load_m3: f.load_cv,
            lock_flow_cubed: libm::fabs(f.lock * f.lock * f.lock),
        }
    }

    /// self += w * other, component by component.
    #[inline]
    pub fn add_scaled(&mut self, w: f64, o: &Integrals) {
        self.pump_j += w * o.pump_j;
        self.load_j += w * o.load_j;
        self.load_via_back_cv_j += w * o.load_via_back_cv_j;
        self.valve_load_path_j += w * o.valve_load_path_j;
        self.valve_tank_port_j += w * o.valve_tank_port_j;
        self.back_check_valves_j += w * o.back_check_valves_j;
        self.lock_port_j += w * o.lock_port_j;
        self.piston_leakage_j += w * o.piston_leakage_j;
        self.viscous_friction_j += w * o.viscous_friction_j;
        self.relief_valve_j += w * o.relief_valve_j;
        self.fluid_storage_j += w * o.fluid_storage_j;
        self.cavitation_j += w * o.cavitation_j;
        self.pump_abs_j += w * o.pump_abs_j;
        self.load_abs_j += w * o.load_abs_j;
        self.volume_pump_m3 += w * o.volume_pump_m3;
        self.volume_load_m3 += w * o.volume_load_m3;
        self.volume_back_load_m3 += w * o.volume_back_load_m3;
        self.lock_flow_cubed += w * o.lock_flow_cubed;
    }
}

/// What one span of a variable-step solver contributes (see [`PeriodAccumulator::add_span`]).
#[derive(Clone, Copy, Debug)]
pub struct SpanRecord<'a> {
    /// Phase (t mod T) at the start of the span, s.
    pub phase_start: f64,
    /// Phase at the end of the span (T at the period's end), s.
    pub phase_end: f64,
    /// Span length, s.
    pub dt: f64,
    /// State at the start of the span.
    pub before: &'a State,
    /// State at the end of the span (after any stop acted).
    pub after: &'a State,
    /// Integrals over the span.
    pub integrals: &'a Integrals,
    /// Spool motion during the span.
    pub motion: SpoolMotion,
    /// Whether the load port is open during the span (spans never straddle a port edge).
    pub load_open: bool,
    /// Whether the tank port is open during the span.
    pub tank_open: bool,
    /// Whether the load and tank ports were open in the previous span.
    pub prev_open: (bool, bool),
    /// Kinetic energy removed by a piston stop at the span's end, J.
    pub stop_energy: f64,
    /// Whether the cavitation clamp held a pressure during the span.
    pub clamped: bool,
}

/// Kinetic plus spring energy of the pistons, J (the passive piston's only where it moves).
pub fn mechanical_energy(model: &Model, y: &State) -> f64 {
    let c = &model.c;
    let lock = 0.5 * c.piston_mass * y.v_piston * y.v_piston
        + c.preload * y.x_piston
        + 0.5 * c.spring_rate * y.x_piston * y.x_piston;
    if c.components.passive_piston.is_free() {
        lock + 0.5 * c.passive_mass * y.v_passive * y.v_passive
            + c.passive_preload * y.x_passive
            + 0.5 * c.passive_spring_rate * y.x_passive * y.x_passive
    } else {
        lock
    }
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
            max_passive: y.x_passive,
            passive_hit_stop: false,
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
        if c.components.passive_piston.is_free() {
            l.viscous_friction_j += c.passive_friction * y.v_passive * r.after.v_passive * dt;
        }
        if c.components.relief_valve {
            l.relief_valve_j += ps * f.relief * dt;
        }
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
        self.track(
            model,
            &Track {
                phase_end: r.phase_end,
                event_phase: r.phase_end,
                dt,
                before: y,
                after: r.after,
                motion: r.motion,
                load_open: a.load_port > 0.0,
                tank_open: a.tank_port > 0.0,
                prev_open: r.prev_open,
                clamped: r.clamped,
            },
        );
    }

    /// Add one span of a variable-step solver: its integrals come from the solver's quadrature
    /// of [`Integrals::rates`]; events, peaks and duties are tracked as in [`Self::add`], with
    /// the valve port events dated at the span's start (spans begin at port openings).
    pub fn add_span(&mut self, model: &Model, r: &SpanRecord) {
        let q = r.integrals;
        let l = &mut self.ledger;
        l.pump_j += q.pump_j;
        l.load_j += q.load_j;
        l.load_via_back_cv_j += q.load_via_back_cv_j;
        l.valve_load_path_j += q.valve_load_path_j;
        l.valve_tank_port_j += q.valve_tank_port_j;
        l.back_check_valves_j += q.back_check_valves_j;
        l.lock_port_j += q.lock_port_j;
        l.piston_leakage_j += q.piston_leakage_j;
        l.viscous_friction_j += q.viscous_friction_j;
        l.relief_valve_j += q.relief_valve_j;
        l.piston_stops_j += r.stop_energy;
        l.cavitation_j += q.cavitation_j;
        self.fluid_storage += q.fluid_storage_j;
        self.pump_abs += q.pump_abs_j;
        self.load_abs += q.load_abs_j;
        self.v_pump += q.volume_pump_m3;
        self.v_load += q.volume_load_m3;
        self.v_back_load += q.volume_back_load_m3;
        self.lock_cubed += q.lock_flow_cubed;
        self.track(
            model,
            &Track {
                phase_end: r.phase_end,
                event_phase: r.phase_start,
                dt: r.dt,
                before: r.before,
                after: r.after,
                motion: r.motion,
                load_open: r.load_open,
                tank_open: r.tank_open,
                prev_open: r.prev_open,
                clamped: r.clamped,
            },
        );
    }

    /// Duties, valve events, peaks, stops, cavitation count, unlock and reseat of one step.
    #[inline]
    fn track(&mut self, model: &Model, r: &Track) {
        let c = &model.c;
        let y = r.before;
        let dt = r.dt;
        let load_open = r.load_open;
        let tank_open = r.tank_open;
        self.duration += dt;
        self.steps += 1;
        if load_open {
            self.load_open_time += dt;
        }
        let ph = r.phase_end;
        let ev = &mut self.events;
        let eph = r.event_phase;
        if r.prev_open.1 && !tank_open && ev.tank_close_s.is_none() {
            ev.tank_close_s = Some(eph);
        }
        if !r.prev_open.0 && load_open && ev.load_open_s.is_none() {
            ev.load_open_s = Some(eph);
        }
        if r.prev_open.0 && !load_open && ev.load_close_s.is_none() {
            ev.load_close_s = Some(eph);
        }
        if !r.prev_open.1 && tank_open && ev.tank_open_s.is_none() {
            ev.tank_open_s = Some(eph);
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
        if n.x_passive > self.max_passive {
            self.max_passive = n.x_passive;
        }
        if c.components.passive_piston.is_free() && n.x_passive >= c.passive_stroke {
            self.passive_hit_stop = true;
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

    /// Note pressures seen between a solver's output points (dense output) for the peaks.
    #[inline]
    pub fn note_pressures(&mut self, p_switch: f64, p_back: f64) {
        if p_switch > self.peak_ps {
            self.peak_ps = p_switch;
        }
        if p_back > self.peak_pb {
            self.peak_pb = p_back;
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
                + l.relief_valve_j
                + l.stored_change_j
                + l.cavitation_j);
        let ratio = |a: f64, b: f64| if b != 0.0 { a / b } else { 0.0 };
        let held = c.piston_hold.is_some();
        // A held piston never leaves or regains its seat: no reseat time to report.
        let reseat = if held {
            None
        } else if self.unlock.is_some() {
            self.reseat_after_unlock
        } else {
            self.last_seat
        };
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
        let unlock_relative_s = self.unlock.map(|u| unlock_relative(&c.schedule, u.phase));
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
            max_passive_displacement_m: self.max_passive,
            passive_hits_stop: self.passive_hit_stop,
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
            steady_state: SteadyState::default(),
            valid: false,
            warnings: Warnings::default(),
            euler_step_error: None,
            period_steps: self.steps,
            steps: 0,
        }
    }
}

/// Time of an unlock at `phase` relative to the start of the spool's move to tank, t_off + t_d,
/// of the command cycle the unlock belongs to, s (negative: early). Phases before the current
/// cycle's load command acts (the load delay, or a hold carried over from the previous period)
/// belong to the previous cycle; every other phase to the current one.
pub fn unlock_relative(s: &Schedule, phase: f64) -> f64 {
    let release = s.t_off + s.tank_delay;
    let carry = release - s.period;
    let cycle_start = if carry > s.load_delay { carry } else { s.load_delay };
    if phase < cycle_start { phase + s.period - release } else { phase - release }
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
