//! The circuit model: the system of components built once per run, and the right-hand side
//! assembled by looping over it. Solvers step any state through [`Model`].

use crate::circuit::{Components, Roles};
use crate::components::body::apply_stops;
use crate::components::volume;
use crate::components::with_shape;
use crate::components::{
    AnyShape, Env, Law, MAX_NODES, MAX_RESTRICTIONS, MAX_STATES, PORTS, Port, Pressures, Restriction,
    RestrictionVisitor, SPOOL, Shape, System, node_slot,
};
use crate::error::Error;
use crate::math;
use crate::params::Case;
use crate::state::{NamedState, Quantity, State, StateComponent};
use crate::valve::{self, Schedule, SpoolMotion};

/// Open areas and flows of every restriction at one instant, in the order of
/// [`System::restrictions`]: areas in m^2 (not multiplied by Cd), flows in m^3/s, each positive
/// from the restriction's first port to its second.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Eval {
    /// Geometric open area of each restriction (0 where it has none).
    pub areas: [f64; MAX_RESTRICTIONS],
    /// Flow through each restriction.
    pub flows: [f64; MAX_RESTRICTIONS],
}

impl Default for Eval {
    fn default() -> Self {
        Eval { areas: [0.0; MAX_RESTRICTIONS], flows: [0.0; MAX_RESTRICTIONS] }
    }
}

/// Per-node quantities (net inflows, volumes, bulk moduli), in the order of [`System::nodes`].
pub type PerNode = [f64; MAX_NODES];

/// Coefficients built once per run from a [`Case`]; the hot loop reads only these.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coeffs {
    /// Valve schedule (Eq 4.3).
    pub schedule: Schedule,
    /// Spool stroke x_max.
    pub spool_stroke: f64,
    /// Spool speed toward load x_max / tt_l.
    pub spool_speed_load: f64,
    /// Spool speed toward tank x_max / tt_t.
    pub spool_speed_tank: f64,
    /// Load port height x_l: the spool position where the load port closes.
    pub load_port_height: f64,
    /// Load port base b_l.
    pub load_port_base: f64,
    /// x_l + x_tt: the spool position where the tank port starts to open.
    pub tank_start: f64,
    /// The driven spool (rig option `spool_flow_force_coefficient` > 0); `None`: the
    /// prescribed spool of Eq 4.3.
    pub spool_drive: Option<valve::SpoolDrive>,
    /// Fixed pressures and orifice constants.
    pub env: Env,
    /// Pressure floor (cavitation clamp), Pa.
    pub pressure_floor: f64,
    /// Blow-up bound, Pa.
    pub pressure_limit: f64,
    /// [`Model::check`]'s bound on each state slot: `pressure_limit` on the nodes' pressures,
    /// infinite elsewhere (one pass over the state instead of two).
    pub check_limits: [f64; MAX_STATES],
    /// The circuit's architecture: which components it has.
    pub components: Components,
    /// The components themselves.
    pub system: System,
    /// Which instance plays which part in the report (the first soft switch's piston, ...).
    pub roles: Roles,
}

impl Coeffs {
    /// Validate a case and build its system.
    pub fn new(case: &Case) -> Result<Self, Error> {
        case.validate()?;
        let p = &case.params;
        let x_max = p.spool_stroke();
        let (system, roles) = case.circuit.system(p);
        let spool_drive = (p.rig.spool_flow_force > 0.0).then(|| {
            let load_path = match system.restrictions[roles.load_path] {
                Restriction::LoadPath(l) => l,
                _ => unreachable!("roles.load_path names the valve's load path"),
            };
            let tank_port = match system.restrictions[roles.tank_port] {
                Restriction::TankPort(t) => t,
                _ => unreachable!("roles.tank_port names the valve's tank port"),
            };
            valve::SpoolDrive {
                gain: p.rig.spool_flow_force * p.discharge_coefficient,
                drive_tank: p.rig.spool_drive_force_tank,
                drive_load: p.rig.spool_drive_force_load,
                load_path,
                tank_port,
                stroke: x_max,
                speed_load: x_max / p.load_transition,
                speed_tank: x_max / p.tank_transition,
            }
        });
        let mut check_limits = [f64::INFINITY; MAX_STATES];
        for l in &mut check_limits[node_slot(0)..node_slot(system.n_nodes)] {
            *l = p.pressure_limit;
        }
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
            tank_start: crate::components::tank_port::tank_port_start(p.load_port_height, p.port_overlap),
            spool_drive,
            env: Env {
                tank_pressure: p.tank_pressure,
                load_pressure: p.load_pressure,
                cd: p.discharge_coefficient,
                sqrt_2_rho: math::sqrt(2.0 / p.density),
                laminar_pressure: 0.0,
                sqrt_laminar_pressure: 0.0,
            },
            pressure_floor: p.pressure_floor,
            pressure_limit: p.pressure_limit,
            check_limits,
            components: case.circuit.components(),
            system,
            roles,
        })
    }
}

/// The circuit as a dynamical system: state, right-hand side and events.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Model {
    /// Precomputed coefficients and the system of components.
    pub c: Coeffs,
    /// The case it was built from.
    pub case: Case,
}

impl Model {
    /// Build the model of a case (validates it).
    pub fn new(case: &Case) -> Result<Self, Error> {
        Ok(Model { c: Coeffs::new(case)?, case: *case })
    }

    /// The system of components.
    #[inline(always)]
    pub fn system(&self) -> &System {
        &self.c.system
    }

    /// Set the laminar transition pressure of every orifice law (the adaptive solver's
    /// regularisation, docs/solver.md; 0 is the thesis' square-root law).
    pub fn set_laminar_pressure(&mut self, p: f64) {
        self.c.env.laminar_pressure = p;
        self.c.env.sqrt_laminar_pressure = math::sqrt(p);
    }

    /// Number of state components ([`System::len`]); solvers work on these alone.
    #[inline(always)]
    pub fn len(&self) -> usize {
        self.c.system.len()
    }

    /// Whether the state is empty (never: every circuit has the spool and a node).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Initial state (model-notes): spool at tank, every pressure at tank pressure (the load
    /// line's, rig option `load_line`, at the load pressure), bodies seated (or at their held
    /// displacement), at rest.
    pub fn initial_state(&self) -> State {
        let sys = &self.c.system;
        let mut s = State::zeros(sys.len());
        s.y[SPOOL] = self.c.spool_stroke;
        for i in 0..sys.n_nodes {
            s.y[node_slot(i)] = self.c.env.tank_pressure;
        }
        // the load line (rig option) starts at the load pressure, its relief valve's setting,
        // so its slow charge (time constant C / K, docs/model.md) costs few periods
        if let Some(n) = self.c.roles.load_line {
            s.y[node_slot(n)] = self.c.env.load_pressure;
        }
        for (ix, b) in sys.bodies_with_slots() {
            s.y[ix] = b.hold().unwrap_or(0.0);
        }
        s
    }

    /// Nominal scale of each state component: the spool's stroke, the load pressure for every
    /// pressure, each body's travel for its position and travel per millisecond for its velocity
    /// (a millisecond: the order of the valve's transition times, Table 2.1). The adaptive
    /// solver's absolute tolerance and the steady-state test use them.
    pub fn nominal_scales(&self) -> [f64; MAX_STATES] {
        const MS: f64 = 1e-3;
        let sys = &self.c.system;
        let mut s = [0.0; MAX_STATES];
        s[SPOOL] = self.c.spool_stroke;
        for i in 0..sys.n_nodes {
            s[node_slot(i)] = self.c.env.load_pressure;
        }
        for (ix, b) in sys.bodies_with_slots() {
            s[ix] = b.travel;
            s[ix + 1] = b.travel / MS;
        }
        s
    }

    /// The name of each state component (`spool`, `p_switch`, `x_piston`, ...).
    pub fn state_names(&self) -> [StateComponent; MAX_STATES] {
        let sys = &self.c.system;
        let mut n = [StateComponent::default(); MAX_STATES];
        for (i, v) in sys.nodes().iter().enumerate() {
            n[node_slot(i)] = StateComponent { quantity: Quantity::Pressure, key: v.key };
        }
        for (ix, b) in sys.bodies_with_slots() {
            n[ix] = StateComponent { quantity: Quantity::Position, key: b.key };
            n[ix + 1] = StateComponent { quantity: Quantity::Velocity, key: b.key };
        }
        n
    }

    /// A state with its components' names, for messages.
    pub fn named(&self, y: &State) -> NamedState {
        NamedState { state: *y, names: self.state_names() }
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

    /// The absolute pressure at `port` in state `y`.
    #[inline(always)]
    pub fn pressure(&self, port: Port, y: &State) -> f64 {
        self.pressures(y)[port.ix()]
    }

    /// The pressure at every port in state `y`.
    #[inline(always)]
    pub fn pressures(&self, y: &State) -> Pressures {
        self.pressures_in(y, AnyShape)
    }

    /// [`Model::pressures`] for a system of shape `s`.
    #[inline(always)]
    pub fn pressures_in<S: Shape>(&self, y: &State, s: S) -> Pressures {
        self.c.env.pressures(&y.y, s.nodes(&self.c.system))
    }

    /// Eqs 2.4-2.24 and 4.2: every restriction's open area, then its flow, at state `y`. Every
    /// orifice law has the laminar core below [`Env::laminar_pressure`] (the adaptive solver's
    /// regularisation); with 0, the thesis' square-root laws exactly, bit for bit.
    #[inline]
    pub fn eval(&self, y: &State) -> Eval {
        let mut e = Eval::default();
        self.eval_into(y, &mut e);
        e
    }

    /// [`Model::eval`] into `e` (the entries of the circuit's restrictions; the hot loop keeps
    /// one `Eval` instead of copying a new one out each step).
    #[inline(always)]
    pub fn eval_into(&self, y: &State, e: &mut Eval) {
        self.eval_at(y, &self.pressures(y), e);
    }

    /// [`Model::eval_into`] with the port pressures `p` of `y` already known (the Euler step
    /// builds them once and shares them with the bodies and the ledger).
    #[inline(always)]
    pub fn eval_at(&self, y: &State, p: &Pressures, e: &mut Eval) {
        self.eval_at_in(y, p, e, AnyShape)
    }

    /// [`Model::eval_at`] for a system of shape `s`.
    #[inline(always)]
    pub fn eval_at_in<S: Shape>(&self, y: &State, p: &Pressures, e: &mut Eval, s: S) {
        let sys = &self.c.system;
        s.each_restriction(sys, &mut AreasAndFlows { env: &self.c.env, p, y: &y.y, e });
    }

    /// Eqs 2.12-2.13 generalised: every node's net inflow from the restrictions' `flows` (in list
    /// order) and then the displacement flows of the bodies moving at the velocities of `v`.
    #[inline]
    pub fn net_inflows(&self, flows: &[f64; MAX_RESTRICTIONS], v: &State) -> PerNode {
        self.net_inflows_in(flows, v, AnyShape)
    }

    /// [`Model::net_inflows`] for a system of shape `s`.
    #[inline(always)]
    pub fn net_inflows_in<S: Shape>(&self, flows: &[f64; MAX_RESTRICTIONS], v: &State, s: S) -> PerNode {
        let sys = &self.c.system;
        // one entry per port: the tank's and the load's collect what leaves the circuit, unused
        let mut q = [0.0; PORTS];
        for (i, &f) in flows[..s.restrictions(sys)].iter().enumerate() {
            let m = s.meta(sys, i);
            q[m.from.ix()] -= f;
            q[m.to.ix()] += f;
        }
        for i in 0..s.bodies(sys) {
            let ix = s.body_slot(sys, i);
            if let Some(d) = s.displaces(sys, i) {
                let qd = d.area * v.y[ix + 1];
                q[d.grows] -= qd;
                if let Some(s) = d.shrinks {
                    q[s] += qd;
                }
            }
        }
        let mut out = [0.0; MAX_NODES];
        out.copy_from_slice(&q[..MAX_NODES]);
        out
    }

    /// Eqs 2.12-2.13's volumes: each node's base volume plus what the bodies at the positions of
    /// `x` add (A x in front of a body, A (x_max - x) behind it).
    #[inline]
    pub fn volumes(&self, x: &State) -> PerNode {
        self.volumes_in(x, AnyShape)
    }

    /// [`Model::volumes`] for a system of shape `s`.
    #[inline(always)]
    pub fn volumes_in<S: Shape>(&self, x: &State, s: S) -> PerNode {
        let sys = &self.c.system;
        let mut v = [0.0; MAX_NODES];
        for (vi, n) in v.iter_mut().zip(&sys.nodes[..s.nodes(sys)]) {
            *vi = n.base;
        }
        for (i, b) in sys.bodies[..s.bodies(sys)].iter().enumerate() {
            let ix = s.body_slot(sys, i);
            if let Some(d) = s.displaces(sys, i) {
                v[d.grows] += d.area * x.y[ix];
                if let Some(s) = d.shrinks {
                    v[s] += d.area * (b.travel - x.y[ix]);
                }
            }
        }
        v
    }

    /// Every node's modulus at its pressure ([`crate::components::volume::Volume::modulus`]:
    /// Eq 2.10 for oil, the accumulator's V / C(P) for a gas-charged node).
    #[inline(always)]
    pub fn bulk_moduli(&self, y: &State) -> PerNode {
        self.bulk_moduli_in(y, AnyShape)
    }

    /// [`Model::bulk_moduli`] for a system of shape `s`.
    #[inline(always)]
    pub fn bulk_moduli_in<S: Shape>(&self, y: &State, s: S) -> PerNode {
        let sys = &self.c.system;
        let nodes = &sys.nodes[..s.nodes(sys)];
        let mut b = [0.0; MAX_NODES];
        if nodes.iter().all(|n| matches!(n.law, volume::Compliance::Oil)) {
            // oil alone (the thesis' chambers): Eq 2.10 for every node in one short loop, whose
            // chains of divisions the processor runs side by side
            for (i, n) in nodes.iter().enumerate() {
                b[i] = n.bulk.at(y.y[node_slot(i)]);
            }
        } else {
            for (i, n) in nodes.iter().enumerate() {
                b[i] = n.modulus(y.y[node_slot(i)]);
            }
        }
        b
    }

    /// The continuous-time right-hand side dy/dt at time `t`, for solvers other than the thesis
    /// Euler scheme. Stops are not applied here: a solver handles them as events.
    pub fn rhs(&self, t: f64, y: &State) -> (State, Eval) {
        let mut d = State::zeros(y.len);
        let mut e = Eval::default();
        self.rhs_into(t, y, &mut d.y, &mut e);
        (d, e)
    }

    /// [`Model::rhs`] into `d` (its first [`Model::len`] components, every one written) and
    /// `e`; returns the nodes' net inflows, which the report's rates reuse. Kept out of line:
    /// one copy serves every Rosenbrock stage and the dense output, where a copy inlined at each
    /// call made the step's code 44 KB and the default sweep about 5 % slower (README, Performance).
    #[inline(never)]
    pub fn rhs_into(&self, t: f64, y: &State, d: &mut [f64], e: &mut Eval) -> PerNode {
        with_shape!(&self.c.system, s => self.rhs_into_in(t, y, d, e, s))
    }

    /// [`Model::rhs_into`] for a system of shape `s`.
    #[inline(always)]
    pub fn rhs_into_in<S: Shape>(&self, t: f64, y: &State, d: &mut [f64], e: &mut Eval, s: S) -> PerNode {
        let c = &self.c;
        let sys = &c.system;
        let p = self.pressures_in(y, s);
        self.eval_at_in(y, &p, e, s);
        let q = self.net_inflows_in(&e.flows, y, s);
        let b = self.bulk_moduli_in(y, s);
        let v = self.volumes_in(y, s);
        d[SPOOL] = self.spool_velocity(y.y[SPOOL], self.motion(t), &p);
        for i in 0..s.nodes(sys) {
            d[node_slot(i)] = volume::rate(b[i], v[i], q[i]);
        }
        for (i, body) in sys.bodies[..s.bodies(sys)].iter().enumerate() {
            let ix = s.body_slot(sys, i);
            let (x, vel) = (y.y[ix], y.y[ix + 1]);
            d[ix] = if body.is_free() { vel } else { 0.0 };
            d[ix + 1] = body.acceleration(&p, x, vel);
        }
        q
    }

    /// Eq 2.2 / 4.3: the spool velocity at position `s` under `motion` with port pressures `p`,
    /// the prescribed one, or the driven spool's ([`valve::SpoolDrive::velocity`]) when it is on.
    #[inline(always)]
    pub fn spool_velocity(&self, s: f64, motion: SpoolMotion, p: &Pressures) -> f64 {
        let c = &self.c;
        match &c.spool_drive {
            None => valve::spool_velocity(s, motion, c.spool_stroke, c.spool_speed_load, c.spool_speed_tank),
            Some(d) => {
                let f = d.forces(&c.env, p, s).toward_tank();
                d.velocity(s, motion, f)
            }
        }
    }

    /// The position of body `i` in state `y`, m.
    #[inline(always)]
    pub fn position(&self, i: usize, y: &State) -> f64 {
        y.y[self.c.system.body_slot(i)]
    }

    /// The acceleration of body `i` at state `y` (0 unless it moves).
    #[inline]
    pub fn acceleration(&self, i: usize, y: &State) -> f64 {
        let sys = &self.c.system;
        let ix = sys.body_slot(i);
        sys.bodies[i].acceleration(&self.pressures(y), y.y[ix], y.y[ix + 1])
    }

    /// One body's Euler update (Eqs 2.25-2.35) in a system of shape `s`, from state `y` with port
    /// pressures `p`: v += a dt, x += v dt (new v), then the stops; a held body stays where it is
    /// held. Returns (x, v, whether a stop acted).
    #[inline(always)]
    pub fn body_step_in<S: Shape>(&self, i: usize, y: &State, p: &Pressures, dt: f64, s: S) -> (f64, f64, bool) {
        let sys = &self.c.system;
        let b = &sys.bodies[i];
        let ix = s.body_slot(sys, i);
        match b.hold() {
            None => {
                let v = y.y[ix + 1] + b.acceleration(p, y.y[ix], y.y[ix + 1]) * dt;
                apply_stops(y.y[ix] + v * dt, v, b.travel)
            }
            Some(x) => (x, 0.0, false),
        }
    }

    /// Whether the valve's load and tank ports are open in `e` (the valve events of Fig 4.1 and
    /// the control valve duty of Fig 4.13).
    #[inline(always)]
    pub fn ports_open(&self, e: &Eval) -> (bool, bool) {
        let r = &self.c.roles;
        (e.areas[r.load_path] > 0.0, e.areas[r.tank_port] > 0.0)
    }

    /// Check a state for NaN or a runaway pressure; the error names the time and the state.
    #[inline]
    pub fn check(&self, t: f64, y: &State) -> Result<(), Error> {
        self.check_first(t, y, y.len)
    }

    /// [`Model::check`] for a system of shape `s` (a state of its length).
    #[inline(always)]
    pub fn check_in<S: Shape>(&self, t: f64, y: &State, s: S) -> Result<(), Error> {
        debug_assert_eq!(y.len, s.len(&self.c.system));
        self.check_first(t, y, s.len(&self.c.system))
    }

    /// [`Model::check`] on the first `len` components of `y` (its length).
    #[inline(always)]
    fn check_first(&self, t: f64, y: &State, len: usize) -> Result<(), Error> {
        let limit = self.c.pressure_limit;
        // one pass without early exits (the hot loop calls this every step): a non-finite
        // component, or a pressure above the limit (the other slots' limit is infinite, which
        // no finite value exceeds); the error path then says which fault it is, a non-finite
        // state first
        let bad = y.y[..len].iter().zip(&self.c.check_limits).fold(false, |b, (v, &l)| b | !v.is_finite() | (*v > l));
        if !bad {
            return Ok(());
        }
        if !y.is_finite() {
            return Err(Error::NonFinite { t, state: self.named(y) });
        }
        Err(Error::Runaway { t, limit, state: self.named(y) })
    }
}

/// Each restriction's open area and flow into an [`Eval`] (Eqs 2.5-2.8, 2.14-2.24), the
/// right-hand side's visit of the restrictions.
struct AreasAndFlows<'a> {
    env: &'a Env,
    p: &'a Pressures,
    y: &'a [f64],
    e: &'a mut Eval,
}

impl RestrictionVisitor for AreasAndFlows<'_> {
    #[inline(always)]
    fn visit<L: Law>(&mut self, i: usize, r: &L) {
        (self.e.areas[i], self.e.flows[i]) = r.area_and_flow(self.env, self.p, self.y);
    }
}
