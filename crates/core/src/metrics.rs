//! Per-period metrics: efficiency (Eq 4.1), flow and valve duty, the energy ledger, peaks,
//! unlock and reseat events, and the proper-operation verdict of thesis section 4.1, summed by
//! the [`PeriodAccumulator`] into a [`PeriodReport`]. A leaf: the judges of a period
//! ([`crate::steady`], [`crate::validity`]) import it, never it them.

use crate::components::with_shape;
use crate::components::{LINES, Line, MAX_RESTRICTIONS, PORTS, Port, Pressures, Shape, node_slot};
use crate::instrument::{AsMeasured, InstrumentTrack, Meters, Signals};
use crate::model::{Eval, Model, PerNode};
use crate::state::State;
use crate::valve::{Schedule, SpoolMotion};

pub use crate::ledger::Ledger;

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

/// The figures of one period, as the [`PeriodAccumulator`] measures them: a leaf, judged by
/// [`crate::steady`] (is the run steady?) and [`crate::validity`] (may the result be used?) and
/// wrapped with their judgements in [`crate::report::RunReport`].
///
/// The rule for what belongs here: a figure is a period figure when it is measured or judged
/// from the steps of this one period alone (energies, volumes, duties, peaks, the valve events,
/// the proper-operation verdict of thesis section 4.1, which criteria failed, the period's step
/// count, the rig options' figure groups). What needs more than the period (the previous period
/// or the start state for steady state, the whole run's counters, the solver's step check, the
/// validity limits) is the run's and lives in [`crate::report::RunReport`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PeriodReport {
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
    /// Steps in the reported period.
    pub period_steps: u64,
    /// The second locking soft switch's own criteria (circuit `twin`; `None` otherwise). The
    /// fields above (unlock, reseat, stop, failures) are the first switch's, and `verdict` is
    /// the circuit's ([`circuit_verdict`]). In the JSON report of a twin only (left out when
    /// `None`, so every other circuit's JSON keeps its fields), and the sweep's `second_switch.*`
    /// columns of a sweep whose circuits include one.
    pub second_switch: Option<SwitchReport>,
    /// The period as the rig's instruments report it (rig option `instrument`,
    /// [`crate::instrument`]; `None`, and left out of the JSON, when off).
    pub as_measured: Option<AsMeasured>,
    /// The load line over the period (rig option `load_line`; `None`, and left out of the JSON,
    /// when off).
    pub load_line: Option<LoadLineReport>,
    /// The driven spool's flow forces over the period (rig option
    /// `spool_flow_force_coefficient` > 0; `None`, and left out of the JSON, when off).
    pub spool: Option<SpoolReport>,
}

/// The load line over one period (rig option `load_line`, docs/model.md "Rig load line"):
/// its pressure, which sits above the load pressure by the relief valve's override, and the
/// volume its relief valve passed (what the rig's gear meter reads).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct LoadLineReport {
    /// Time mean of the load-line pressure, Pa absolute.
    pub mean_pressure_pa: f64,
    /// Lowest load-line pressure, Pa absolute.
    pub min_pressure_pa: f64,
    /// Highest load-line pressure, Pa absolute.
    pub max_pressure_pa: f64,
    /// Highest less lowest: the ripple, Pa.
    pub ripple_pa: f64,
    /// Volume through the load relief valve per period, m^3.
    pub volume_relief_m3: f64,
}

/// What a period records of the load line.
#[derive(Clone, Copy, Debug, PartialEq)]
struct LoadLineTrack {
    slot: usize,
    pressure_integral: f64,
    min: f64,
    max: f64,
    v_relief: f64,
}

impl LoadLineTrack {
    fn note(&mut self, p: f64) {
        if p < self.min {
            self.min = p;
        }
        if p > self.max {
            self.max = p;
        }
    }
}

/// The driven spool's flow forces over one period, N (thesis solver: at the start of each step,
/// the forces the step used), to compare with the drive forces `spool_drive_force_tank_n` and
/// `spool_drive_force_load_n`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct SpoolReport {
    /// The drive force toward tank the run used (`spool_drive_force_tank_n`), N.
    pub drive_force_tank_n: f64,
    /// The drive force toward load the run used (`spool_drive_force_load_n`), N.
    pub drive_force_load_n: f64,
    /// Largest flow force on the tank port (pushing toward load), N.
    pub peak_tank_port_force_n: f64,
    /// Largest flow force on the load port (pushing toward tank), N.
    pub peak_load_port_force_n: f64,
    /// Largest net flow force against a move toward tank (while it moves or stalls off its
    /// limits), N: the spool stalls where it reaches `spool_drive_force_tank_n`.
    pub peak_opposing_toward_tank_n: f64,
    /// Largest net flow force against a move toward load, N (against `spool_drive_force_load_n`).
    pub peak_opposing_toward_load_n: f64,
    /// Time the spool was commanded to move, off its travel limits, but stalled, s.
    pub stall_time_s: f64,
}

impl SpoolReport {
    /// Add one step of `dt` from state `y` with port pressures `p` under `motion`.
    fn add(&mut self, model: &Model, y: &State, p: &Pressures, motion: SpoolMotion, dt: f64) {
        let Some(d) = &model.c.spool_drive else { return };
        let c = &model.c;
        let s = y.y[crate::components::SPOOL];
        let f = d.forces(&c.env, p, s);
        self.peak_tank_port_force_n = self.peak_tank_port_force_n.max(f.tank_port);
        self.peak_load_port_force_n = self.peak_load_port_force_n.max(f.load_port);
        let net = f.toward_tank();
        let moving = match motion {
            SpoolMotion::TowardTank if s < c.spool_stroke => {
                self.peak_opposing_toward_tank_n = self.peak_opposing_toward_tank_n.max(-net);
                true
            }
            SpoolMotion::TowardLoad if s > 0.0 => {
                self.peak_opposing_toward_load_n = self.peak_opposing_toward_load_n.max(net);
                true
            }
            _ => false,
        };
        if moving && d.velocity(s, motion, net) == 0.0 {
            self.stall_time_s += dt;
        }
    }
}

/// One locking soft switch's criteria over a period (thesis section 4.1).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct SwitchReport {
    /// Its verdict.
    pub verdict: Verdict,
    /// Every criterion that failed.
    pub failures: Failures,
    /// Phase of its first unlock, s.
    pub unlock_time_s: Option<f64>,
    /// Unlock time relative to the start of the spool's move to tank, s.
    pub unlock_relative_s: Option<f64>,
    /// Phase at which it is seated again, s.
    pub reseat_time_s: Option<f64>,
    /// Whether it reached x_p,max.
    pub hits_stop: bool,
    /// Its largest displacement, m.
    pub max_displacement_m: f64,
}

/// The circuit's verdict from its locking switches' (the first one first): a switch that never
/// unlocks stays idle and is no failure; the circuit operates properly when at least one switch
/// unlocks and every switch that unlocks does so properly; otherwise the first failure of a
/// switch that unlocked, or (none unlocked) the first switch's late unlock. With one switch this
/// is that switch's verdict.
pub fn circuit_verdict(switches: &[SwitchReport]) -> Verdict {
    let Some(first) = switches.first() else { return Verdict::NotApplicable };
    if switches.len() == 1 {
        return first.verdict;
    }
    let mut acting = switches.iter().filter(|s| s.unlock_time_s.is_some()).peekable();
    if acting.peek().is_none() {
        return first.verdict;
    }
    acting.map(|s| s.verdict).find(|v| *v != Verdict::Proper).unwrap_or(Verdict::Proper)
}

#[derive(Clone, Copy, Debug, PartialEq)]
struct Unlock {
    phase: f64,
    motion: SpoolMotion,
    tank_port_open: bool,
}

/// What a period records of one locking piston: its travel, its stop, its unlock and reseat
/// (the criteria of thesis section 4.1).
/// Most locking soft switches a circuit has.
pub const MAX_SWITCHES: usize = 2;

#[derive(Clone, Copy, Debug, PartialEq)]
struct PistonTrack {
    /// Slot of its position.
    slot: usize,
    /// Its unlock point, m.
    unlock_distance: f64,
    /// Its travel x_p,max, m.
    travel: f64,
    /// Whether it moves.
    free: bool,
    max_x: f64,
    hit_stop: bool,
    unlock: Option<Unlock>,
    reseat_after_unlock: Option<f64>,
    last_seat: Option<f64>,
}

impl SwitchReport {
    /// A switch that is held (locked, or a circuit without one): the criteria do not apply.
    pub const HELD: SwitchReport = SwitchReport {
        verdict: Verdict::NotApplicable,
        failures: Failures { early_unlock: false, late_unlock: false, hits_stop: false, no_reseat: false },
        unlock_time_s: None,
        unlock_relative_s: None,
        reseat_time_s: None,
        hits_stop: false,
        max_displacement_m: 0.0,
    };
}

impl PistonTrack {
    /// Thesis section 4.1's criteria for this piston over the period.
    fn judge(&self, schedule: &Schedule) -> SwitchReport {
        if !self.free {
            return SwitchReport { max_displacement_m: self.max_x, ..SwitchReport::HELD };
        }
        // a piston that never unlocks reports its last seat as its reseat time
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
        let verdict = if failures.early_unlock {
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
        SwitchReport {
            verdict,
            failures,
            unlock_time_s: self.unlock.map(|u| u.phase),
            unlock_relative_s: self.unlock.map(|u| unlock_relative(schedule, u.phase)),
            reseat_time_s: reseat,
            hits_stop: self.hit_stop,
            max_displacement_m: self.max_x,
        }
    }
}

/// What a period records of the passive piston.
#[derive(Clone, Copy, Debug, PartialEq)]
struct PassiveTrack {
    slot: usize,
    travel: f64,
    max_x: f64,
    hit_stop: bool,
}

/// Sums and events over one period, fed one step at a time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PeriodAccumulator {
    /// The components' ledger lines so far ([`Line::ALL`] order).
    lines: [f64; LINES],
    /// The ledger's other terms so far (cavitation; the lines are copied in at the end).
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
    peaks: PerNode,
    /// The locking pistons, in the system's order (the first is the report's).
    pistons: [Option<PistonTrack>; MAX_SWITCHES],
    passive: Option<PassiveTrack>,
    cavitation: u64,
    steps: u64,
    events: ValveEvents,
    lock_cubed: f64,
    /// The instruments over the period (rig option `instrument`; `None` when off).
    instrument: Option<InstrumentTrack>,
    /// The load line over the period (rig option `load_line`; `None` when off).
    load_line: Option<LoadLineTrack>,
    /// The driven spool's forces (rig option `spool_flow_force_coefficient`; `None` when off).
    spool: Option<SpoolReport>,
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
    /// Each node's compliance V/beta_e used.
    pub compliance: &'a PerNode,
    /// Each node's unclamped pressure change.
    pub dp_unclamped: &'a PerNode,
    /// Kinetic energy removed by stops.
    pub stop_energy: f64,
    /// Cavitation clamp acted.
    pub clamped: bool,
    /// Whether the load and tank ports were open in the previous step.
    pub prev_open: (bool, bool),
    /// Whether they are open in this step ([`Model::ports_open`] of `eval`).
    pub open: (bool, bool),
    /// The pressure at every port at the start of the step ([`Model::pressures`] of `before`).
    pub pressures: &'a Pressures,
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
    /// The components' ledger lines ([`Line::ALL`] order): the pump's (P - P_tank) Q_pump, each
    /// restriction's throttling (P_from - P_to) Q, the load line's delivered P_load Q, the
    /// pistons' friction c v^2.
    pub lines: [f64; LINES],
    /// sum over nodes of (P - P_tank) V/beta_e dP/dt: the change of stored fluid energy.
    pub fluid_storage_j: f64,
    /// sum over clamped nodes of (P - P_tank) Q_net: the energy the cavitation clamp removes.
    pub cavitation_j: f64,
    /// P Q_pump (absolute pressure).
    pub pump_abs_j: f64,
    /// P_load Q_HSV,l (absolute pressure).
    pub load_abs_j: f64,
    /// Q_pump.
    pub volume_pump_m3: f64,
    /// Q_HSV,l.
    pub volume_load_m3: f64,
    /// Q_l through the back check valves to load.
    pub volume_back_load_m3: f64,
    /// |Q_lock|^3, summed over lock ports.
    pub lock_flow_cubed: f64,
    /// The load-line pressure P_L, Pa absolute (rig option `load_line`; 0 without it).
    pub load_line_pressure: f64,
    /// Q through the load relief valve (rig option `load_line`).
    pub volume_relief_m3: f64,
}

/// What the report reads of the restrictions besides the ledger lines, by the line each books
/// to: volumes and absolute energies of the pump and of the load deliveries, and the lock
/// port's cubed flow.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Extras {
    pump_abs: f64,
    load_abs: f64,
    v_pump: f64,
    v_load: f64,
    v_back_load: f64,
    v_relief: f64,
    lock_cubed: f64,
}

/// Each restriction's power at state `y` with flows `flows`, summed per line in list order: the
/// pump's input (P_to - P_tank) Q, every other restriction's throttling (P_from - P_to) Q, and the
/// load line's delivered (P_load - P_tank) Q; tank-referenced (model-notes). With them, the
/// extras the report reads (volumes, absolute energies, the lock ports' cubed flow).
#[inline(always)]
fn restriction_powers<S: Shape>(
    model: &Model,
    p: &Pressures,
    flows: &[f64; MAX_RESTRICTIONS],
    lines: &mut [f64; LINES],
    s: S,
) -> Extras {
    let env = &model.c.env;
    let mut e = Extras::default();
    // every port's gauge pressure (Env::gauge), once per call instead of twice per restriction
    let mut g = [0.0; PORTS];
    for (gi, pi) in g.iter_mut().zip(p) {
        *gi = pi - env.tank_pressure;
    }
    let sys = model.system();
    for (i, &q) in flows[..s.restrictions(sys)].iter().enumerate() {
        let m = s.meta(sys, i);
        let power = if m.line == Line::Pump {
            e.pump_abs += p[m.to.ix()] * q;
            e.v_pump += q;
            g[m.to.ix()] * q
        } else {
            (g[m.from.ix()] - g[m.to.ix()]) * q
        };
        lines[m.line.index()] += power;
        if m.line == Line::LockPort {
            e.lock_cubed += libm::fabs(q * q * q);
        }
        if let Some(d) = m.delivers {
            // delivered energy at the fixed load; into the load-line node (rig option
            // `load_line`) only the throttling above, the load relief valve delivering
            if m.to == Port::LOAD {
                lines[d.index()] += g[Port::LOAD.ix()] * q;
                if d == Line::Load {
                    e.load_abs += env.load_pressure * q;
                }
            }
            if d == Line::Load {
                e.v_load += q;
            } else {
                e.v_back_load += q;
            }
        }
        if m.line == Line::Load {
            // the load relief valve: its throttling is the delivered energy (above)
            e.load_abs += p[m.from.ix()] * q;
            e.v_relief += q;
        }
    }
    e
}

impl Integrals {
    /// Eqs 4.1 and 2.12-2.25 as power terms: the integrands at one instant, from the state, its
    /// flows, the nodes' net inflows and whether each pressure is held by the cavitation clamp.
    #[inline]
    pub fn rates(
        model: &Model,
        y: &State,
        flows: &[f64; MAX_RESTRICTIONS],
        net_inflow: &PerNode,
        clamped: &[bool],
    ) -> Self {
        with_shape!(model.system(), s => Self::rates_in(model, y, flows, net_inflow, clamped, s))
    }

    /// [`Integrals::rates`] for a system of shape `s`.
    #[inline(always)]
    fn rates_in<S: Shape>(
        model: &Model,
        y: &State,
        flows: &[f64; MAX_RESTRICTIONS],
        net_inflow: &PerNode,
        clamped: &[bool],
        s: S,
    ) -> Self {
        let sys = model.system();
        let env = &model.c.env;
        let mut out = Integrals::default();
        let x = restriction_powers(model, &model.pressures_in(y, s), flows, &mut out.lines, s);
        for (i, b) in sys.bodies[..s.bodies(sys)].iter().enumerate() {
            let ix = s.body_slot(sys, i);
            if let Some(e) = b.energy {
                let v = y.y[ix + 1];
                out.lines[Line::ViscousFriction.index()] += e.friction * v * v;
            }
        }
        let mut store = 0.0;
        let mut cav = 0.0;
        for n in 0..s.nodes(sys) {
            let pn = y.y[node_slot(n)] - env.tank_pressure;
            if clamped[n] {
                cav += pn * net_inflow[n];
            } else {
                store += pn * net_inflow[n];
            }
        }
        out.fluid_storage_j = store;
        out.cavitation_j = cav;
        out.pump_abs_j = x.pump_abs;
        out.load_abs_j = x.load_abs;
        out.volume_pump_m3 = x.v_pump;
        out.volume_load_m3 = x.v_load;
        out.volume_back_load_m3 = x.v_back_load;
        out.lock_flow_cubed = x.lock_cubed;
        out.load_line_pressure = model.c.roles.load_line.map_or(0.0, |n| y.y[node_slot(n)]);
        out.volume_relief_m3 = x.v_relief;
        out
    }

    /// self += w * other, component by component.
    #[inline]
    pub fn add_scaled(&mut self, w: f64, o: &Integrals) {
        for (a, b) in self.lines.iter_mut().zip(&o.lines) {
            *a += w * b;
        }
        self.fluid_storage_j += w * o.fluid_storage_j;
        self.cavitation_j += w * o.cavitation_j;
        self.pump_abs_j += w * o.pump_abs_j;
        self.load_abs_j += w * o.load_abs_j;
        self.volume_pump_m3 += w * o.volume_pump_m3;
        self.volume_load_m3 += w * o.volume_load_m3;
        self.volume_back_load_m3 += w * o.volume_back_load_m3;
        self.lock_flow_cubed += w * o.lock_flow_cubed;
        self.load_line_pressure += w * o.load_line_pressure;
        self.volume_relief_m3 += w * o.volume_relief_m3;
    }

    /// Energy from the pump, J.
    pub fn pump_j(&self) -> f64 {
        self.lines[Line::Pump.index()]
    }

    /// Energy delivered to load through the valve, J.
    pub fn load_j(&self) -> f64 {
        self.lines[Line::Load.index()]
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

/// Kinetic plus spring energy of the bodies in the ledger (the pistons), J.
pub fn mechanical_energy(model: &Model, y: &State) -> f64 {
    let mut e = 0.0;
    for (ix, b) in model.system().bodies_with_slots() {
        if b.energy.is_some() {
            e += b.mechanical_energy(y.y[ix], y.y[ix + 1]);
        }
    }
    e
}

impl PeriodAccumulator {
    /// Start a period at state `y`.
    pub fn new(model: &Model, y: &State) -> Self {
        let sys = model.system();
        let roles = &model.c.roles;
        let mut peaks = [0.0; crate::components::MAX_NODES];
        for (n, p) in peaks.iter_mut().enumerate().take(sys.n_nodes) {
            *p = y.y[node_slot(n)];
        }
        let mut pistons = [None; MAX_SWITCHES];
        let locking = sys.bodies_with_slots().filter(|(_, b)| b.kind == crate::components::body::Kind::LockingPiston);
        for (t, (slot, b)) in pistons.iter_mut().zip(locking) {
            *t = Some(PistonTrack {
                slot,
                unlock_distance: sys.edge_of(slot).unwrap_or(f64::INFINITY),
                travel: b.travel,
                free: b.is_free(),
                max_x: y.y[slot],
                hit_stop: false,
                unlock: None,
                reseat_after_unlock: None,
                last_seat: None,
            });
        }
        debug_assert!(roles.piston.is_none_or(|i| pistons[0].is_some_and(|t| t.slot == sys.body_slot(i))));
        let passive = roles.passive.map(|i| {
            let slot = sys.body_slot(i);
            PassiveTrack { slot, travel: sys.bodies[i].travel, max_x: y.y[slot], hit_stop: false }
        });
        PeriodAccumulator {
            lines: [0.0; LINES],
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
            peaks,
            pistons,
            passive,
            cavitation: 0,
            steps: 0,
            events: ValveEvents::default(),
            lock_cubed: 0.0,
            instrument: None,
            load_line: roles.load_line.map(|n| {
                let slot = node_slot(n);
                let p = y.y[slot];
                LoadLineTrack { slot, pressure_integral: 0.0, min: p, max: p, v_relief: 0.0 }
            }),
            spool: model.c.spool_drive.map(|d| SpoolReport {
                drive_force_tank_n: d.drive_tank,
                drive_force_load_n: d.drive_load,
                ..SpoolReport::default()
            }),
        }
    }

    /// Show this period to the instruments, their meters in state `meters` at its start
    /// (`None`: the instrument model is off, and nothing is done).
    pub fn start_instrument(&mut self, model: &Model, meters: Option<Meters>) {
        self.instrument = InstrumentTrack::start(model, meters);
    }

    /// The instruments' meters at this point (to carry into the next period).
    pub fn instrument_meters(&self) -> Option<Meters> {
        self.instrument.map(|t| t.meters())
    }

    /// Add one step of a system of shape `s`: each line sums its components' powers at the
    /// step's start, then scales by the step (the thesis solver's step loop, compiled per
    /// circuit shape).
    #[inline(always)]
    pub fn add_in<S: Shape>(&mut self, model: &Model, r: &StepRecord, s: S) {
        let sys = model.system();
        let env = &model.c.env;
        let y = r.before;
        let flows = &r.eval.flows;
        let dt = r.dt;
        let mut lines = [0.0; LINES];
        let x = restriction_powers(model, r.pressures, flows, &mut lines, s);
        for (i, b) in sys.bodies[..s.bodies(sys)].iter().enumerate() {
            let ix = s.body_slot(sys, i);
            if let Some(e) = b.energy {
                lines[Line::ViscousFriction.index()] += e.friction * y.y[ix + 1] * r.after.y[ix + 1];
            }
        }
        for (l, p) in self.lines.iter_mut().zip(&lines) {
            *l += p * dt;
        }
        self.lines[Line::PistonStops.index()] += r.stop_energy;
        let l = &mut self.ledger;
        let mut store = 0.0;
        let mut cav = 0.0;
        for n in 0..s.nodes(sys) {
            let slot = node_slot(n);
            let pn = y.y[slot] - env.tank_pressure;
            let dp = r.after.y[slot] - y.y[slot];
            store += pn * r.compliance[n] * dp;
            cav += pn * r.compliance[n] * (r.dp_unclamped[n] - dp);
        }
        self.fluid_storage += store;
        l.cavitation_j += cav;
        self.pump_abs += x.pump_abs * dt;
        self.load_abs += x.load_abs * dt;
        self.v_pump += x.v_pump * dt;
        self.v_load += x.v_load * dt;
        self.v_back_load += x.v_back_load * dt;
        self.lock_cubed += x.lock_cubed * dt;
        if let Some(t) = &mut self.load_line {
            // at the step's start, as every other integral of the step
            t.pressure_integral += y.y[t.slot] * dt;
            t.v_relief += x.v_relief * dt;
            t.note(r.after.y[t.slot]);
        }
        let (load_open, tank_open) = r.open;
        if let Some(sp) = &mut self.spool {
            sp.add(model, y, r.pressures, r.motion, dt);
        }
        if let Some(inst) = &mut self.instrument {
            // the thesis solver's flows hold over the step; pressures move linearly
            let u0 = Signals::at(model, y, flows);
            let u1 = Signals::at(model, r.after, flows);
            inst.span(r.phase_end - dt, r.phase_end, &u0, &u1, load_open);
        }
        self.track(
            &Track {
                phase_end: r.phase_end,
                event_phase: r.phase_end,
                dt,
                before: y,
                after: r.after,
                motion: r.motion,
                load_open,
                tank_open,
                prev_open: r.prev_open,
                clamped: r.clamped,
            },
            s.nodes(sys),
        );
    }

    /// Add one span of a variable-step solver: its integrals come from the solver's quadrature
    /// of [`Integrals::rates`]; events, peaks and duties are tracked as in [`Self::add_in`], with
    /// the valve port events dated at the span's start (spans begin at port openings).
    pub fn add_span(&mut self, model: &Model, r: &SpanRecord) {
        let q = r.integrals;
        for line in Line::ALL {
            if line != Line::PistonStops {
                self.lines[line.index()] += q.lines[line.index()];
            }
        }
        self.lines[Line::PistonStops.index()] += r.stop_energy;
        self.ledger.cavitation_j += q.cavitation_j;
        self.fluid_storage += q.fluid_storage_j;
        self.pump_abs += q.pump_abs_j;
        self.load_abs += q.load_abs_j;
        self.v_pump += q.volume_pump_m3;
        self.v_load += q.volume_load_m3;
        self.v_back_load += q.volume_back_load_m3;
        self.lock_cubed += q.lock_flow_cubed;
        if let Some(t) = &mut self.load_line {
            t.pressure_integral += q.load_line_pressure;
            t.v_relief += q.volume_relief_m3;
            t.note(r.after.y[t.slot]);
        }
        if let Some(sp) = &mut self.spool {
            // the driven spool's forces at the span's two ends (the peaks), its stall time
            // from the start's state over the span, as the thesis solver's steps
            sp.add(model, r.before, &model.pressures(r.before), r.motion, r.dt);
            sp.add(model, r.after, &model.pressures(r.after), r.motion, 0.0);
        }
        if let Some(inst) = &mut self.instrument {
            // linear between the accepted points, flows from the states there (docs/model.md)
            let u0 = Signals::at(model, r.before, &model.eval(r.before).flows);
            let u1 = Signals::at(model, r.after, &model.eval(r.after).flows);
            inst.span(r.phase_start, r.phase_end, &u0, &u1, r.load_open);
        }
        self.track(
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
            model.system().n_nodes,
        );
    }

    /// Duties, valve events, peaks, stops, cavitation count, unlock and reseat of one step.
    #[inline(always)]
    fn track(&mut self, r: &Track, n_nodes: usize) {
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
        for (i, peak) in self.peaks.iter_mut().enumerate().take(n_nodes) {
            let p = n.y[node_slot(i)];
            if p > *peak {
                *peak = p;
            }
        }
        for t in self.pistons.iter_mut().flatten() {
            let (x0, x1) = (y.y[t.slot], n.y[t.slot]);
            if x1 > t.max_x {
                t.max_x = x1;
            }
            if t.free && x1 >= t.travel {
                t.hit_stop = true;
            }
            let xu = t.unlock_distance;
            if t.unlock.is_none() && x0 < xu && x1 >= xu {
                t.unlock = Some(Unlock { phase: ph, motion: r.motion, tank_port_open: tank_open });
            }
            if x0 > 0.0 && x1 <= 0.0 {
                t.last_seat = Some(ph);
                if t.unlock.is_some() && t.reseat_after_unlock.is_none() {
                    t.reseat_after_unlock = Some(ph);
                }
            }
        }
        if let Some(t) = &mut self.passive {
            let x1 = n.y[t.slot];
            if x1 > t.max_x {
                t.max_x = x1;
            }
            if x1 >= t.travel {
                t.hit_stop = true;
            }
        }
        if r.clamped {
            self.cavitation += 1;
        }
    }

    /// Note pressures seen between a solver's output points (dense output) for the peaks.
    #[inline]
    pub fn note_pressures(&mut self, y: &[f64], n_nodes: usize) {
        for (i, peak) in self.peaks.iter_mut().enumerate().take(n_nodes) {
            let p = y[node_slot(i)];
            if p > *peak {
                *peak = p;
            }
        }
        if let Some(t) = &mut self.load_line {
            t.note(y[t.slot]);
        }
    }

    /// Close the period at state `y` and build its figures.
    pub fn finish(&self, model: &Model, y: &State) -> PeriodReport {
        let c = &model.c;
        let mut l = self.ledger;
        for line in Line::ALL {
            *l.line_mut(line) = self.lines[line.index()];
        }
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
                + l.accumulator_inlet_j
                + l.pump_leakage_j
                + l.stored_change_j
                + l.cavitation_j);
        let ratio = |a: f64, b: f64| if b != 0.0 { a / b } else { 0.0 };
        let judged = self.pistons.map(|t| t.map(|t| t.judge(&c.schedule)));
        // the pistons are tracked from the first slot on, so the judged ones come first
        let n = judged.iter().flatten().count();
        let list = judged.map(|s| s.unwrap_or(SwitchReport::HELD));
        let first = list[0];
        let verdict = circuit_verdict(&list[..n.max(1)]);
        let failures = first.failures;
        let unlock_relative_s = first.unlock_relative_s;
        let reseat = first.reseat_time_s;
        let hit_stop = first.hits_stop;
        let back = c.roles.back.map_or(0.0, |b| self.peaks[b]);
        PeriodReport {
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
            peak_switch_pressure_pa: self.peaks[0],
            peak_back_pressure_pa: back,
            max_piston_displacement_m: first.max_displacement_m,
            max_passive_displacement_m: self.passive.map_or(0.0, |t| t.max_x),
            passive_hits_stop: self.passive.is_some_and(|t| t.hit_stop),
            unlock_time_s: first.unlock_time_s,
            unlock_relative_s,
            reseat_time_s: reseat,
            hits_stop: hit_stop,
            cavitation_steps: self.cavitation,
            verdict,
            failures,
            valve_events: self.events,
            lock_flow_cubed_integral: self.lock_cubed,
            period_steps: self.steps,
            second_switch: judged[1],
            as_measured: self.instrument.map(|t| t.figures()),
            load_line: self.load_line.map(|t| LoadLineReport {
                mean_pressure_pa: ratio(t.pressure_integral, self.duration),
                min_pressure_pa: t.min,
                max_pressure_pa: t.max,
                ripple_pa: t.max - t.min,
                volume_relief_m3: t.v_relief,
            }),
            spool: self.spool,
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
pub fn internal_port_loss(report: &PeriodReport, density: f64, cd: f64, area: f64) -> f64 {
    let cda = cd * area;
    0.5 * density * report.lock_flow_cubed_integral / (cda * cda)
}

/// The throttling reference: a throttle delivering flow fraction `flow_duty` at load pressure
/// has efficiency equal to that fraction (Fig 4.13).
pub fn throttling_efficiency(flow_duty: f64) -> f64 {
    flow_duty
}

#[cfg(test)]
mod tests {
    use super::*;

    fn switch(verdict: Verdict, unlocked: bool) -> SwitchReport {
        SwitchReport { verdict, unlock_time_s: unlocked.then_some(0.1), ..SwitchReport::HELD }
    }

    /// One switch: its own verdict. Two: an idle (never unlocking) switch is no failure, a
    /// switch that unlocks must do so properly, and with neither unlocking the first's verdict.
    #[test]
    fn the_circuit_verdict_judges_every_switch_that_acts() {
        use Verdict::*;
        assert_eq!(circuit_verdict(&[switch(EarlyUnlock, true)]), EarlyUnlock);
        assert_eq!(circuit_verdict(&[switch(Proper, true), switch(LateUnlock, false)]), Proper);
        assert_eq!(circuit_verdict(&[switch(LateUnlock, false), switch(Proper, true)]), Proper);
        assert_eq!(circuit_verdict(&[switch(Proper, true), switch(HitsStop, true)]), HitsStop);
        assert_eq!(circuit_verdict(&[switch(EarlyUnlock, true), switch(Proper, true)]), EarlyUnlock);
        assert_eq!(circuit_verdict(&[switch(LateUnlock, false), switch(LateUnlock, false)]), LateUnlock);
        assert_eq!(circuit_verdict(&[]), NotApplicable);
    }
}
