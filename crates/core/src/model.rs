//! The circuit model: coefficients precomputed once per run, and the right-hand side assembled
//! from the component functions. Solvers step any state through [`Model`].

use crate::check_valve::{self, DiscDynamics};
use crate::circuit::{Components, LoadPath, Presence};
use crate::error::Error;
use crate::fluid::BulkModulus;
use crate::layout::Body;
use crate::leakage::{LeakGeometry, annulus_conductance};
use crate::math;
use crate::orifice;
use crate::params::Case;
use crate::passive::PassiveDynamics;
use crate::piston::{self, PistonDynamics};
use crate::pressure;
use crate::relief;
use crate::state::State;
use crate::valve::{self, Schedule, SpoolMotion};

/// Geometric open areas at one instant, m^2 (not multiplied by Cd).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Areas {
    /// Valve load port A_l (Eq 2.5).
    pub load_port: f64,
    /// Valve tank port A_t (Eq 2.6).
    pub tank_port: f64,
    /// Sleeve lock port A_lock (Eq 2.8).
    pub lock_port: f64,
    /// Back-to-load check valve (Eq 2.7).
    pub load_cv: f64,
    /// Tank-to-back check valve (Eq 2.7).
    pub tank_cv: f64,
}

/// Volume flows at one instant, m^3/s, each positive in its named direction.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Flows {
    /// Pump into the switched volume.
    pub pump: f64,
    /// Switched volume to load through the valve and load-line check valve (Eq 2.16).
    pub valve_load: f64,
    /// Switched volume to tank through the valve (Eq 2.14).
    pub valve_tank: f64,
    /// Back volume to load through the back check valve (Eq 2.17).
    pub load_cv: f64,
    /// Tank into the back volume through the tank check valve (Eq 2.18).
    pub tank_cv: f64,
    /// Back volume to tank through the lock port (Eqs 2.19, 4.2).
    pub lock: f64,
    /// Switched volume to back volume past the piston (Eq 2.23).
    pub leak_front: f64,
    /// Back volume to tank past the piston (Eq 2.24).
    pub leak_back: f64,
    /// Switched volume to tank through the relief valve ([`crate::relief`]; 0 without one).
    pub relief: f64,
}

/// Coefficients built once per run from a [`Case`]; the hot loop reads only these.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coeffs {
    /// Valve schedule.
    pub schedule: Schedule,
    /// Spool stroke x_max.
    pub spool_stroke: f64,
    /// Spool speed toward load x_max / tt_l.
    pub spool_speed_load: f64,
    /// Spool speed toward tank x_max / tt_t.
    pub spool_speed_tank: f64,
    /// x_l.
    pub load_port_height: f64,
    /// b_l.
    pub load_port_base: f64,
    /// x_l + x_tt.
    pub tank_start: f64,
    /// r_t (1 - cos(theta/2)) / x_t.
    pub tank_depth_per_travel: f64,
    /// r_t.
    pub tank_port_radius: f64,
    /// Cd.
    pub cd: f64,
    /// sqrt(2 / rho).
    pub sqrt_2_rho: f64,
    /// Cd*A of the load-line check valve.
    pub load_line_cda: f64,
    /// P_load + P_ll.
    pub load_path_threshold: f64,
    /// P_load.
    pub load_pressure: f64,
    /// P_tank.
    pub tank_pressure: f64,
    /// Q_pump.
    pub pump_flow: f64,
    /// Unlock distance x_s + l_pre,r.
    pub unlock_distance: f64,
    /// Sleeve hole diameter.
    pub hole_diameter: f64,
    /// Groove width w.
    pub groove_width: f64,
    /// Number of sleeve holes.
    pub hole_count: f64,
    /// Cd * A_t,in when the internal port is in series (Eq 4.2), else `None` (Eq 2.19).
    pub internal_port_cda: Option<f64>,
    /// Leakage paths.
    pub leak: LeakGeometry,
    /// Piston dynamics.
    pub piston: PistonDynamics,
    /// A_p.
    pub piston_area: f64,
    /// Piston mass.
    pub piston_mass: f64,
    /// Viscous friction coefficient mu A_p,surf / c_p, N s/m.
    pub piston_friction: f64,
    /// Spring rate k_s.
    pub spring_rate: f64,
    /// Preload F_s.
    pub preload: f64,
    /// x_p,max.
    pub max_displacement: f64,
    /// Held piston displacement (locked or no soft switch), or `None` for a free piston.
    pub piston_hold: Option<f64>,
    /// The circuit's components.
    pub components: Components,
    /// Passive piston dynamics.
    pub passive: PassiveDynamics,
    /// Passive piston face area A_pp, m^2.
    pub passive_area: f64,
    /// Passive piston mass, kg.
    pub passive_mass: f64,
    /// Passive piston viscous friction coefficient, N s/m.
    pub passive_friction: f64,
    /// Passive spring rate, N/m.
    pub passive_spring_rate: f64,
    /// Passive spring preload p_spring A_pp, N.
    pub passive_preload: f64,
    /// Passive piston stroke, m.
    pub passive_stroke: f64,
    /// Relief valve gain, m^3/(s Pa).
    pub relief_gain: f64,
    /// Relief valve cracking pressure over tank, Pa.
    pub relief_crack: f64,
    /// Load check valve disc.
    pub load_disc: DiscDynamics,
    /// Tank check valve disc.
    pub tank_disc: DiscDynamics,
    /// Effective disc diameter of the load check valve.
    pub load_cv_diameter: f64,
    /// Effective disc diameter of the tank check valve.
    pub tank_cv_diameter: f64,
    /// Load check valve cracking pressure P_l.
    pub load_cv_crack: f64,
    /// Tank check valve cracking pressure P_t.
    pub tank_cv_crack: f64,
    /// Bulk modulus of the switched volume.
    pub bulk_switch: BulkModulus,
    /// Bulk modulus of the back volume.
    pub bulk_back: BulkModulus,
    /// V_switch.
    pub switch_volume: f64,
    /// V_dead.
    pub dead_volume: f64,
    /// Pressure floor (cavitation clamp), Pa.
    pub pressure_floor: f64,
    /// Blow-up bound, Pa.
    pub pressure_limit: f64,
    /// Laminar transition pressure of the orifice laws, Pa: 0 (the thesis' square-root law, and
    /// always for the Euler solver); the adaptive solver sets its regularisation here.
    pub laminar_pressure: f64,
    /// sqrt(laminar_pressure).
    pub sqrt_laminar_pressure: f64,
    /// Tank port area A_t (Eq 2.6) with the spool at its tank stop (s = x_max), where it rests
    /// most of a period: [`Model::areas`] takes it from here instead of recomputing the same
    /// `acos` (the same function of the same inputs, so the same bits).
    pub tank_port_area_at_stroke: f64,
    /// Lock port area A_lock (Eq 2.8) with the piston on its end stop (x_p = x_p,max), likewise.
    pub lock_port_area_at_stop: f64,
}

impl Coeffs {
    /// Validate a case and precompute its coefficients.
    pub fn new(case: &Case) -> Result<Self, Error> {
        case.validate()?;
        let p = &case.params;
        let x_max = p.spool_stroke();
        let cd = p.discharge_coefficient;
        let disc = |cv: &crate::params::CheckValveParams| DiscDynamics {
            area_over_mass: cv.face_area / cv.mass,
            rate_over_mass: cv.spring_rate / cv.mass,
            crack_over_mass: cv.crack_pressure * cv.face_area / cv.mass,
            friction_over_mass: p.viscosity * cv.surface_area / (cv.clearance * cv.mass),
            max_lift: cv.max_lift,
        };
        let friction = p.viscosity * p.piston_surface / p.piston_gap;
        let pp = &p.passive;
        let passive_area = pp.area();
        let components = case.circuit.components();
        Ok(Coeffs {
            schedule: Schedule {
                period: p.period,
                t_off: p.duty * p.period,
                load_delay: p.load_delay,
                tank_delay: p.tank_delay,
            },
            spool_stroke: x_max,
            spool_speed_load: x_max / p.load_transition,
            spool_speed_tank: x_max / p.tank_transition,
            load_port_height: p.load_port_height,
            load_port_base: p.load_port_base,
            tank_start: valve::tank_port_start(p.load_port_height, p.port_overlap),
            tank_depth_per_travel: valve::tank_depth_per_travel(
                p.tank_port_radius,
                p.tank_port_angle,
                p.tank_port_height,
            ),
            tank_port_radius: p.tank_port_radius,
            cd,
            sqrt_2_rho: math::sqrt(2.0 / p.density),
            load_line_cda: p.load_line_cda,
            load_path_threshold: p.load_pressure + p.load_line_crack,
            load_pressure: p.load_pressure,
            tank_pressure: p.tank_pressure,
            pump_flow: p.pump_flow,
            unlock_distance: p.unlock_distance(),
            hole_diameter: p.sleeve_hole_diameter,
            groove_width: p.groove_width,
            hole_count: p.sleeve_hole_count as f64,
            internal_port_cda: if p.lock_port_series { Some(cd * p.internal_port_area) } else { None },
            leak: LeakGeometry {
                front_land: p.front_land,
                rear_land: p.rear_land,
                shim: p.sleeve_shim,
                close_travel: p.lock_close_travel(),
                open_travel: p.lock_open_travel,
                min_len: p.min_leak_length,
                conductance: annulus_conductance(p.piston_diameter, p.piston_gap, p.viscosity),
            },
            piston: PistonDynamics {
                area_over_mass: p.piston_area / p.piston_mass,
                rate_over_mass: p.spring_rate / p.piston_mass,
                preload_over_mass: p.preload / p.piston_mass,
                friction_over_mass: friction / p.piston_mass,
            },
            piston_area: p.piston_area,
            piston_mass: p.piston_mass,
            piston_friction: friction,
            spring_rate: p.spring_rate,
            preload: p.preload,
            max_displacement: p.max_displacement,
            piston_hold: case.circuit.held_at(),
            components,
            passive: PassiveDynamics {
                area_over_mass: passive_area / pp.mass,
                rate_over_mass: pp.spring_rate / pp.mass,
                preload_over_mass: pp.spring_pressure * passive_area / pp.mass,
                friction_over_mass: pp.friction / pp.mass,
            },
            passive_area,
            passive_mass: pp.mass,
            passive_friction: pp.friction,
            passive_spring_rate: pp.spring_rate,
            passive_preload: pp.spring_pressure * passive_area,
            passive_stroke: pp.stroke,
            relief_gain: p.relief.gain,
            relief_crack: p.relief.crack_pressure,
            load_disc: disc(&p.load_cv),
            tank_disc: disc(&p.tank_cv),
            load_cv_diameter: p.load_cv.diameter,
            tank_cv_diameter: p.tank_cv.diameter,
            load_cv_crack: p.load_cv.crack_pressure,
            tank_cv_crack: p.tank_cv.crack_pressure,
            bulk_switch: BulkModulus::new(
                p.bulk_modulus,
                p.gamma,
                p.atmospheric_pressure,
                p.air_switch,
                p.pressure_floor,
            ),
            bulk_back: BulkModulus::new(p.bulk_modulus, p.gamma, p.atmospheric_pressure, p.air_back, p.pressure_floor),
            switch_volume: p.switch_volume,
            dead_volume: p.dead_volume,
            pressure_floor: p.pressure_floor,
            pressure_limit: p.pressure_limit,
            laminar_pressure: 0.0,
            sqrt_laminar_pressure: 0.0,
            tank_port_area_at_stroke: valve::tank_port_area(
                valve::tank_port_depth(
                    x_max,
                    valve::tank_port_start(p.load_port_height, p.port_overlap),
                    valve::tank_depth_per_travel(p.tank_port_radius, p.tank_port_angle, p.tank_port_height),
                ),
                p.tank_port_radius,
            ),
            lock_port_area_at_stop: piston::lock_port_area(
                p.max_displacement - p.unlock_distance(),
                p.sleeve_hole_diameter,
                p.groove_width,
                p.sleeve_hole_count as f64,
            ),
        })
    }
}

/// What the right-hand side needs beyond the state: areas and flows at that state.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Eval {
    /// Open areas.
    pub areas: Areas,
    /// Flows.
    pub flows: Flows,
}

/// The circuit as a dynamical system: state, right-hand side and events.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Model {
    /// Precomputed coefficients.
    pub c: Coeffs,
    /// The case it was built from.
    pub case: Case,
}

impl Model {
    /// Build the model of a case (validates it).
    pub fn new(case: &Case) -> Result<Self, Error> {
        Ok(Model { c: Coeffs::new(case)?, case: *case })
    }

    /// Initial state (model-notes): spool at tank, both pressures at tank pressure, pistons
    /// seated (or at their held displacement), discs closed.
    pub fn initial_state(&self) -> State {
        State {
            spool: self.c.spool_stroke,
            p_switch: self.c.tank_pressure,
            p_back: self.c.tank_pressure,
            x_piston: self.c.piston_hold.unwrap_or(0.0),
            ..State::default()
        }
    }

    /// Nominal scale of each state component, in [`State::to_array`] order: the spool's stroke,
    /// the load pressure for both pressures, each body's travel for its position and travel per
    /// millisecond for its velocity (a millisecond: the order of the valve's transition times,
    /// Table 2.1). The adaptive solver's absolute tolerance and the steady-state test use them.
    pub fn nominal_scales(&self) -> [f64; State::LEN] {
        const MS: f64 = 1e-3;
        let c = &self.c;
        let p = c.load_pressure;
        let mut s = [c.spool_stroke, p, p, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        for b in Body::ALL {
            let (ix, iv) = b.slots();
            s[ix] = self.travel(b);
            s[iv] = self.travel(b) / MS;
        }
        s
    }

    /// How many leading components of [`State::to_array`] the circuit uses: absent bodies' slots
    /// come last ([`crate::layout`]), and solvers work on these alone.
    #[inline]
    pub fn active_len(&self) -> usize {
        if self.c.components.passive_piston == Presence::Absent { Body::Passive.slots().0 } else { State::LEN }
    }

    /// Whether a body moves, is held or is absent in this circuit.
    #[inline]
    pub fn presence(&self, b: Body) -> Presence {
        match b {
            Body::Piston => self.c.components.lock_piston,
            Body::LoadDisc | Body::TankDisc => Presence::Free,
            Body::Passive => self.c.components.passive_piston,
        }
    }

    /// A body's travel between its stops, m.
    #[inline]
    pub fn travel(&self, b: Body) -> f64 {
        match b {
            Body::Piston => self.c.max_displacement,
            Body::LoadDisc => self.c.load_disc.max_lift,
            Body::TankDisc => self.c.tank_disc.max_lift,
            Body::Passive => self.c.passive_stroke,
        }
    }

    /// A body's mass, kg (the discs' enter no ledger term, [`Body::in_ledger`]).
    #[inline]
    pub fn mass(&self, b: Body) -> f64 {
        match b {
            Body::Piston => self.c.piston_mass,
            Body::Passive => self.c.passive_mass,
            Body::LoadDisc | Body::TankDisc => 0.0,
        }
    }

    /// A free body's acceleration at a state (Eqs 2.25, 2.29, 2.32, and the passive piston's).
    #[inline]
    pub fn acceleration(&self, b: Body, y: &State) -> f64 {
        match b {
            Body::Piston => self.piston_acceleration(y),
            Body::LoadDisc => self.load_disc_acceleration(y),
            Body::TankDisc => self.tank_disc_acceleration(y),
            Body::Passive => self.passive_acceleration(y),
        }
    }

    /// The passive piston's acceleration ([`PassiveDynamics::acceleration`]; 0 unless free).
    #[inline]
    pub fn passive_acceleration(&self, y: &State) -> f64 {
        if self.c.components.passive_piston.is_free() {
            self.c.passive.acceleration(y.p_switch, self.c.tank_pressure, y.x_passive, y.v_passive)
        } else {
            0.0
        }
    }

    /// Phase of time `t` within the period, t mod T.
    #[inline]
    pub fn phase(&self, t: f64) -> f64 {
        math::fmod(t, self.c.schedule.period)
    }

    /// Commanded spool motion at time `t` (Eq 4.3).
    #[inline]
    pub fn motion(&self, t: f64) -> SpoolMotion {
        self.c.schedule.motion(self.phase(t))
    }

    /// Eqs 2.4-2.8: open areas at a state.
    #[inline]
    pub fn areas(&self, y: &State) -> Areas {
        let c = &self.c;
        // at the spool's tank stop and the piston's end stop the areas are precomputed (the
        // same bits: the same functions of the same inputs)
        let tank_port = if y.spool == c.spool_stroke {
            c.tank_port_area_at_stroke
        } else {
            valve::tank_port_area(
                valve::tank_port_depth(y.spool, c.tank_start, c.tank_depth_per_travel),
                c.tank_port_radius,
            )
        };
        let lock_port = if y.x_piston == c.max_displacement {
            c.lock_port_area_at_stop
        } else {
            piston::lock_port_area(y.x_piston - c.unlock_distance, c.hole_diameter, c.groove_width, c.hole_count)
        };
        Areas {
            load_port: valve::load_port_area(y.spool, c.load_port_height, c.load_port_base),
            tank_port,
            lock_port,
            load_cv: check_valve::open_area(c.load_cv_diameter, y.x_load_cv),
            tank_cv: check_valve::open_area(c.tank_cv_diameter, y.x_tank_cv),
        }
    }

    /// Eqs 2.14-2.24 and 4.2: every flow at a state, given its open areas. Every orifice law has
    /// the laminar core below `Coeffs::laminar_pressure` (the adaptive solver's regularisation,
    /// docs/solver.md); with 0, the thesis' square-root laws exactly, bit for bit.
    #[inline]
    pub fn flows(&self, y: &State, a: &Areas) -> Flows {
        let c = &self.c;
        let k = c.sqrt_2_rho;
        let (pl, sp) = (c.laminar_pressure, c.sqrt_laminar_pressure);
        let lock_cda = match c.internal_port_cda {
            Some(cda_in) => orifice::series(cda_in, c.cd * a.lock_port),
            None => c.cd * a.lock_port,
        };
        let dp_load = y.p_switch - c.load_path_threshold;
        Flows {
            pump: c.pump_flow,
            valve_load: match c.components.load_path {
                LoadPath::Valve => {
                    orifice::load_path_flow_laminar(c.cd * a.load_port, c.load_line_cda, k, dp_load, pl, sp)
                }
                // the static load-line check valve alone: no flow below its cracking pressure
                LoadPath::CheckValve if dp_load > 0.0 => orifice::flow_laminar(c.load_line_cda, k, dp_load, pl, sp),
                LoadPath::CheckValve => 0.0,
            },
            valve_tank: orifice::flow_laminar(c.cd * a.tank_port, k, y.p_switch - c.tank_pressure, pl, sp),
            load_cv: check_valve::flow_laminar(
                c.cd * a.load_cv,
                k,
                y.p_back - c.load_pressure - c.load_cv_crack,
                pl,
                sp,
            ),
            tank_cv: check_valve::flow_laminar(
                c.cd * a.tank_cv,
                k,
                c.tank_pressure - y.p_back - c.tank_cv_crack,
                pl,
                sp,
            ),
            lock: orifice::flow_laminar(lock_cda, k, y.p_back - c.tank_pressure, pl, sp),
            leak_front: c.leak.front_flow(y.x_piston, y.p_switch, y.p_back),
            leak_back: c.leak.back_flow(y.x_piston, y.p_back, c.tank_pressure),
            relief: if c.components.relief_valve {
                relief::flow(c.relief_gain, y.p_switch, c.tank_pressure, c.relief_crack)
            } else {
                0.0
            },
        }
    }

    /// Areas and flows at a state.
    #[inline]
    pub fn eval(&self, y: &State) -> Eval {
        let areas = self.areas(y);
        Eval { areas, flows: self.flows(y, &areas) }
    }

    /// Eq 2.25: piston acceleration (zero when the piston is held).
    #[inline]
    pub fn piston_acceleration(&self, y: &State) -> f64 {
        if self.c.piston_hold.is_some() {
            0.0
        } else {
            self.c.piston.acceleration(y.p_switch, y.p_back, y.x_piston, y.v_piston)
        }
    }

    /// Eq 2.32: load check valve disc acceleration (opened by P_back - P_load).
    #[inline]
    pub fn load_disc_acceleration(&self, y: &State) -> f64 {
        self.c.load_disc.acceleration(y.p_back - self.c.load_pressure, y.x_load_cv, y.v_load_cv)
    }

    /// Eq 2.29: tank check valve disc acceleration (opened by P_tank - P_back).
    #[inline]
    pub fn tank_disc_acceleration(&self, y: &State) -> f64 {
        self.c.tank_disc.acceleration(self.c.tank_pressure - y.p_back, y.x_tank_cv, y.v_tank_cv)
    }

    /// Eqs 2.12-2.13: net inflows of the two chambers with the given flows and the velocities of
    /// the locking and the passive piston; the relief flow and the passive piston's displacement
    /// flow leave the switched volume where the circuit has them.
    #[inline]
    pub fn net_inflows(&self, f: &Flows, v_piston: f64, v_passive: f64) -> (f64, f64) {
        let c = &self.c;
        let a_p = c.piston_area;
        let mut q_s = pressure::switch_net_inflow(f.pump, f.valve_load, f.valve_tank, f.leak_front, a_p, v_piston);
        if c.components.relief_valve {
            q_s -= f.relief;
        }
        if c.components.passive_piston.is_free() {
            q_s -= c.passive_area * v_passive;
        }
        (q_s, pressure::back_net_inflow(f.tank_cv, f.leak_front, f.load_cv, f.lock, f.leak_back, a_p, v_piston))
    }

    /// Eqs 2.12-2.13: the chamber volumes at locking piston displacement `x` and passive piston
    /// displacement `x_passive` (the passive chamber adds to the switched volume).
    #[inline]
    pub fn volumes(&self, x: f64, x_passive: f64) -> (f64, f64) {
        let c = &self.c;
        let mut v_s = pressure::switch_volume(c.switch_volume, c.piston_area, x);
        if c.components.passive_piston.is_free() {
            v_s += c.passive_area * x_passive;
        }
        (v_s, pressure::back_volume(c.dead_volume, c.piston_area, c.max_displacement, x))
    }

    /// Eq 2.10 at both chamber pressures.
    #[inline(always)]
    pub fn bulk_moduli(&self, y: &State) -> (f64, f64) {
        (self.c.bulk_switch.at(y.p_switch), self.c.bulk_back.at(y.p_back))
    }

    /// The continuous-time right-hand side dy/dt at time `t`, for solvers other than the thesis
    /// Euler scheme. Stops are not applied here: a solver handles them as events.
    pub fn rhs(&self, t: f64, y: &State) -> (State, Eval) {
        let c = &self.c;
        let e = self.eval(y);
        let (q_s, q_b) = self.net_inflows(&e.flows, y.v_piston, y.v_passive);
        let (b_s, b_b) = self.bulk_moduli(y);
        let (v_s, v_b) = self.volumes(y.x_piston, y.x_passive);
        let passive = c.components.passive_piston.is_free();
        let motion = self.motion(t);
        let held = c.piston_hold.is_some();
        let d = State {
            spool: valve::spool_velocity(y.spool, motion, c.spool_stroke, c.spool_speed_load, c.spool_speed_tank),
            p_switch: pressure::rate(b_s, v_s, q_s),
            p_back: pressure::rate(b_b, v_b, q_b),
            x_piston: if held { 0.0 } else { y.v_piston },
            v_piston: self.piston_acceleration(y),
            x_load_cv: y.v_load_cv,
            v_load_cv: self.load_disc_acceleration(y),
            x_tank_cv: y.v_tank_cv,
            v_tank_cv: self.tank_disc_acceleration(y),
            x_passive: if passive { y.v_passive } else { 0.0 },
            v_passive: self.passive_acceleration(y),
        };
        (d, e)
    }

    /// Check a state for NaN or a runaway pressure; the error names the time and the state.
    #[inline]
    pub fn check(&self, t: f64, y: &State) -> Result<(), Error> {
        if !y.is_finite() {
            return Err(Error::NonFinite { t, state: *y });
        }
        let limit = self.c.pressure_limit;
        if y.p_switch > limit || y.p_back > limit {
            return Err(Error::Runaway { t, limit, state: *y });
        }
        Ok(())
    }
}
